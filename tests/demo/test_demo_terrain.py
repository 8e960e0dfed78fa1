"""``animkit demo --terrain`` and ``animkit sample --terrain``: the gaps, the knees, the files, the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from animkit.cli import main
from animkit.demo.terrain import CELL, NPZ, REPORT, VIDEO, demo_terrain, hills, run_terrain_demo
from test_bvh import MINIMAL
from test_demo import NODES

SECONDS, FPS = 3.0, 30.0  # run_terrain_demo's defaults
FRAMES = round(SECONDS * FPS)  # clock times k / fps for k < seconds * fps (no closing frame)
EXTENT = (-1.2, 1.2, -1.0, 5.0)  # xmin, xmax, zmin, zmax of the hills (metres)
GRID = (round((EXTENT[3] - EXTENT[2]) / CELL) + 1, round((EXTENT[1] - EXTENT[0]) / CELL) + 1)  # (H, W) at 5 cm


def grid_height(heights: np.ndarray, extent: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Reference bilinear interpolation of a (H, W) grid (SciPy), inside the extent."""
    from scipy.interpolate import RegularGridInterpolator

    xs = np.linspace(extent[0], extent[1], heights.shape[1])
    zs = np.linspace(extent[2], extent[3], heights.shape[0])
    x, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(z, float))
    return RegularGridInterpolator((zs, xs), heights)(np.stack([z, x], axis=-1).reshape(-1, 2)).reshape(x.shape)


def soles(world: np.ndarray, ankles: list[int], foot_height: float = 0.09) -> np.ndarray:
    """(..., F, 3) points 9 cm down each foot's up axis (+Y in the demo foot's frame)."""
    feet = np.take(world, ankles, axis=-3)  # (..., F, 4, 4)
    up = feet[..., :3, 1]  # the second column: the foot's +Y in world space
    return feet[..., :3, 3] - foot_height * up / np.linalg.norm(up, axis=-1, keepdims=True)


@pytest.fixture(scope="module")
def report_and_files(tmp_path_factory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("terrain")
    return run_terrain_demo(out, video=False), out


def test_the_grid_is_the_hills():
    terrain = demo_terrain()
    assert terrain.extent == EXTENT and terrain.heights.shape == GRID
    assert terrain.heights.max() == pytest.approx(0.2) and terrain.heights.min() == pytest.approx(-0.2)
    x, z = np.array([0.1, -0.33, 0.7]), np.array([0.75, 2.1, 4.4])
    np.testing.assert_allclose(terrain.height(x, z), hills(x, z), atol=2e-3)  # 5 cm cells: bilinear within 2 mm


def test_adapted_feet_rest_on_the_ground_baked_ones_do_not(report_and_files):
    report, _ = report_and_files
    gap = report["gap_cm"]
    assert report["frames"] == FRAMES and report["stance_frames"] == {"left": 45, "right": 45}  # found: half the walk
    for leg in ("left", "right"):
        assert gap["adapted"][leg] < 1e-4  # the goal is 1 cm; the solver puts the sole on the ground
        assert 15.0 < gap["baked"][leg] < 25.0  # 20.1 and 21.3 cm: the hills are +-20 cm
        assert 5.0 < report["baked_sinks_cm"][leg] < 12.0 and report["baked_floats_cm"][leg] > 15.0
        assert gap["clip_on_flat"][leg] == pytest.approx(5.33, abs=0.05)  # the walk's heel lifts before toe-off
    assert report["knee_max_deg"]["adapted"] <= 180.0 + 1e-6  # never past straight
    least_bend = 5.0  # walk_clip's knees bend 5 + 50 max(0, cos)^2 degrees: 5..55
    assert report["knee_max_deg"]["baked"] == pytest.approx(180.0 - least_bend, abs=1e-4)
    assert report["knee_min_deg"]["adapted"] > 60.0
    low, high = report["pelvis_offset_m"]
    assert -0.3 < low < -0.15 and 0.1 < high < 0.25
    assert report["walk_speed_m_s"] == pytest.approx(1.30, abs=0.01)
    assert report["video"] is None


def test_the_files_tell_the_same_story(report_and_files):
    """An independent check from the .npz alone: soles against SciPy's bilinear grid."""
    report, out = report_and_files
    assert json.loads((out / REPORT).read_text())["gap_cm"] == report["gap_cm"]
    data = np.load(out / NPZ)
    names = list(data["node_names"])
    ankles = [names.index("foot_l"), names.index("foot_r")]
    heights, extent = data["terrain_heights"], data["terrain_extent"]
    assert heights.shape == GRID and extent.tolist() == list(EXTENT)
    for method, limit in (("adapted", 1e-6), ("baked", None)):
        sole = soles(data[f"{method}_node_world"], ankles)
        gap = sole[..., 1] - grid_height(heights, extent, sole[..., 0], sole[..., 2])
        np.testing.assert_allclose(gap, data[f"{method}_gap"], atol=1e-7)  # foot height 0.09 in float32
        worst = np.abs(gap[data["planted"]]).max()
        if limit is not None:
            assert worst < limit
        else:
            assert worst == pytest.approx(max(report["gap_cm"]["baked"].values()) / 100.0)
    assert data["times"].shape == (FRAMES,) and data["adapted_node_world"].shape == (FRAMES, NODES, 4, 4)


def test_demo_refuses_to_overwrite(report_and_files):
    _, out = report_and_files
    with pytest.raises(FileExistsError, match="--force"):
        run_terrain_demo(out, video=False)


def test_cli_demo_terrain(tmp_path, capsys):
    assert main(["demo", "--terrain", "--no-video", "--out", str(tmp_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["gap_cm"]["adapted"]["left"] < 1e-4 and report["gap_cm"]["baked"]["left"] > 15.0
    assert main(["demo", "--terrain", "--no-video", "--out", str(tmp_path)]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["demo", "--terrain", "--no-video", "--out", str(tmp_path), "--force"]) == 0
    assert "sole-ground gap" in capsys.readouterr().out


def test_cli_sample_terrain(tmp_path):
    """At 1.5 s (clip time 0.5) the left foot is mid-stance: its sole is on the hills the file stores."""
    out = tmp_path / "x.npz"
    assert main(["sample", "--demo", "--animation", "walk", "--terrain", "--time", "1.5", "-o", str(out)]) == 0
    data = np.load(out)
    names = list(data["node_names"])
    assert names[:2] == ["pelvis", "spine"] and len(names) == NODES
    heights, extent = data["terrain_heights"], data["terrain_extent"]
    assert heights.shape == GRID and extent.shape == (4,)
    world = data["node_world"]
    left = soles(world[None], [names.index("foot_l")])[0, 0]
    assert left[1] == pytest.approx(float(grid_height(heights, extent, left[0], left[2])), abs=1e-6)
    assert left[2] == pytest.approx(-0.25 + 1.5 * 1.2989, abs=0.35)  # where the walk has got to
    up = world[names.index("foot_l"), :3, 1]
    slope = np.array([0.0, 1.0, 0.0]) - up / np.linalg.norm(up)
    assert np.linalg.norm(slope) > 0.05  # the foot is tilted along the hill, not level
    positions = data["mesh_0_positions"]
    lowest = positions[np.argmin(positions[:, 1])]
    assert lowest[1] == pytest.approx(float(grid_height(heights, extent, lowest[0], lowest[2])), abs=0.03)


def test_every_sample_names_its_nodes(tmp_path):
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    out = tmp_path / "pose.npz"
    assert main(["sample", str(path), "--time", "0", "-o", str(out)]) == 0
    data = np.load(out)  # plain strings: no pickle needed
    assert data["node_names"].tolist() == ["Hips", "Spine", "EndSite_Spine"]
    assert "terrain_heights" not in data


def test_sample_terrain_needs_legs(tmp_path, capsys):
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    assert main(["sample", str(path), "--terrain", "--time", "0", "-o", str(tmp_path / "x.npz")]) == 2
    assert "no legs found by name" in capsys.readouterr().err


# imageio_ffmpeg.read_frames leaves ffmpeg's pipes to the collector
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_video_side_by_side(gl: None, tmp_path: Path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="pip install imageio-ffmpeg")
    seconds, fps, (width, height) = 0.4, 10.0, (160, 96)  # each panel; adapted and baked side by side
    report = run_terrain_demo(tmp_path, seconds=seconds, fps=fps, size=(width, height))
    assert report["video"] == str(tmp_path / VIDEO)
    reader = imageio_ffmpeg.read_frames(report["video"])
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8).reshape(height, 2 * width, 3) for f in reader]
    assert meta["size"] == (2 * width, height) and len(frames) == round(seconds * fps)
    green = (frames[0][..., 1].astype(int) - frames[0][..., 0] > 20) & (frames[0][..., 1] > 80)
    assert green[:, :width].sum() > 200 and green[:, width:].sum() > 200  # the hills in both panels
