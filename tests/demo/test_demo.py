"""The demo character, `animkit demo` and `animkit info --demo`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.cli import main
from animkit.demo.character import build_character
from animkit.demo.run import OUTPUTS, PLAYBACK_HZ, run_demo
from animkit.ops.bake import bake, bake_frames

JOINTS = ["pelvis", "spine", "chest", "neck", "head"] + [
    f"{part}_{side}" for side in "lr" for part in ("shoulder", "upper_arm", "forearm", "hand", "thigh", "shin", "foot")
]
NODES = len(JOINTS) + 1  # the joints, then the node holding the mesh and its skin
FPS = 30.0  # run_demo's and `animkit demo`'s default
WALK_S, WAVE_S = 1.0, 2.0  # the clips' durations (demo/character.py: walk_clip, wave_clip)


def frames_of(seconds: float, rate: float) -> int:
    """Frames sampled from 0 to ``seconds`` inclusive at ``rate`` per second (both ends stored)."""
    return round(seconds * rate) + 1


# The mesh, counted from the grid sizes of the pieces in demo/character.py (body_pieces).  A lathe
# (capsule) has cap + cylinder + cap rows of (segments + 1) columns; its first and last rows sit on
# the poles, so the quads touching them keep one triangle of their two.  A sphere is a lathe with no
# cylinder; a box is 6 faces of a (2 + 1)^2 grid.
def lathe(segments: int = 16, rings: int = 6, cap_rings: int = 4) -> tuple[int, int]:
    """(vertices, triangles) of ``capsule(..., segments, rings, cap_rings)``."""
    rows = cap_rings + rings + 1 + cap_rings
    return rows * (segments + 1), 2 * segments * (rows - 2)


def ball(segments: int = 16, rings: int = 6) -> tuple[int, int]:
    """(vertices, triangles) of ``sphere(..., segments, rings)``."""
    return lathe(segments, 0, rings)


BOX = (6 * 3 * 3, 6 * 2 * 2 * 2)  # box(subdivisions=2)
TRUNK = [lathe(), lathe(rings=8), lathe(rings=2), ball(), ball(8, 3), ball(8, 3), ball(8, 3)]  # hips .. eyes
SIDE = [ball(rings=5), lathe(), lathe(), lathe(rings=3), lathe(), lathe(), BOX]  # shoulder .. shoe
VERTICES = sum(v for v, _ in TRUNK) + 2 * sum(v for v, _ in SIDE)
TRIANGLES = sum(t for _, t in TRUNK) + 2 * sum(t for _, t in SIDE)


@pytest.fixture(scope="module")
def scene() -> animkit.Scene:
    return build_character()


def world_of(scene: animkit.Scene, clip: str, t: float, name: str) -> np.ndarray:
    return animkit.evaluate(scene, clip, t).node_world[scene.node_index(name), :3, 3]


def test_character_mesh(scene: animkit.Scene) -> None:
    assert animkit.validate(scene, raise_errors=False) == []
    (mesh,) = scene.meshes
    assert (mesh.num_vertices, mesh.num_triangles) == (VERTICES, TRIANGLES)
    assert mesh.skinned and mesh.normals is not None and mesh.uvs is not None
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    assert mesh.uvs.min() >= 0.0 and mesh.uvs.max() <= 1.0
    lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    assert lo[1] == pytest.approx(0.0, abs=1e-6) and hi[1] == pytest.approx(1.8, abs=0.01)  # +Y up, 1.8 m
    np.testing.assert_allclose(lo[0], -hi[0], atol=1e-6)  # left-right symmetric
    # facing +Z: the nose is the front-most point at head height
    head = mesh.positions[mesh.positions[:, 1] > 1.6]
    assert head[:, 2].max() > 0.12 and head[:, 2].min() > -0.12


def test_character_skeleton(scene: animkit.Scene) -> None:
    (skin,) = scene.skins
    names = [scene.nodes[int(j)].name for j in skin.joints]
    assert skin.num_joints == len(JOINTS) and set(JOINTS) == set(names)
    assert scene.nodes[scene.node_index("hand_l")].parent == scene.node_index("forearm_l")
    assert scene.nodes[scene.node_index("shin_r")].parent == scene.node_index("thigh_r")
    # rest pose: the skin's bind matrices put the joints where the mesh is
    np.testing.assert_allclose(world_of(scene, "walk", 0.0, "pelvis")[1], 0.95, atol=1e-6)
    np.testing.assert_allclose(np.linalg.inv(skin.inverse_bind[names.index("foot_l")])[:3, 3], [0.1, 0.09, 0.0], atol=1e-6)


def test_walk_cycle(scene: animkit.Scene) -> None:
    walk = scene.animation("walk")
    assert walk.duration == pytest.approx(WALK_S)
    assert {scene.nodes[c.node].name for c in walk.channels if c.path == "rotation"} >= {
        "thigh_l", "thigh_r", "shin_l", "upper_arm_l", "upper_arm_r"}
    for s in walk.samplers:  # a loop: the last key is the first
        assert s.interpolation == "LINEAR"
        np.testing.assert_allclose(s.values[-1], s.values[0], atol=1e-6)
    # the feet move: the left foot swings 0.3 m ahead at t = 0.25 while the right is behind
    foot_l0, foot_l1 = world_of(scene, "walk", 0.0, "foot_l"), world_of(scene, "walk", 0.25, "foot_l")
    assert np.linalg.norm(foot_l1 - foot_l0) > 0.3
    assert foot_l1[2] > 0.25 and world_of(scene, "walk", 0.25, "foot_r")[2] < -0.25
    # half a cycle later the legs have swapped (mirror in x)
    np.testing.assert_allclose(world_of(scene, "walk", 0.75, "foot_r") * [-1, 1, 1],
                               world_of(scene, "walk", 0.25, "foot_l"), atol=1e-6)
    # the arms swing opposite to the legs
    assert world_of(scene, "walk", 0.25, "hand_l")[2] < -0.1 < 0.1 < world_of(scene, "walk", 0.25, "hand_r")[2]


def test_wave(scene: animkit.Scene) -> None:
    wave = scene.animation("wave")
    assert wave.duration == pytest.approx(WAVE_S)
    rest = world_of(scene, "wave", 0.0, "hand_r")
    up = world_of(scene, "wave", 1.0, "hand_r")
    # the right wrist at rest: shoulder (-0.19, 1.42, 0) + upper arm 0.28 m + forearm 0.25 m, 20 degrees from the body
    arm, spread = 0.28 + 0.25, np.radians(20.0)
    np.testing.assert_allclose(rest, [-(0.19 + arm * np.sin(spread)), 1.42 - arm * np.cos(spread), 0.0], atol=1e-6)
    assert up[1] > 1.6  # the right hand is up at head height
    np.testing.assert_allclose(world_of(scene, "wave", 1.0, "hand_l"), world_of(scene, "wave", 0.0, "hand_l"), atol=0.08)


@pytest.mark.parametrize("clip", ["walk", "wave"])
def test_skeletal_and_baked_agree_at_frame_times(scene: animkit.Scene, clip: str) -> None:
    height = float(np.ptp(scene.meshes[0].positions[:, 1]))
    frames = bake_frames(scene, clip, fps=FPS)
    baked = bake(scene, clip, fps=FPS)
    assert frames.num_frames == frames_of(scene.animation(clip).duration, FPS)
    worst = 0.0
    for t in frames.times[::3]:
        skeletal = animkit.evaluate(scene, clip, t).meshes[0].positions
        explicit = animkit.evaluate(baked, clip, t).meshes[0].positions
        worst = max(worst, float(np.linalg.norm(skeletal - explicit, axis=1).max()))
    assert worst <= 1e-4 * height


def test_run_demo_report_and_files(tmp_path) -> None:
    report = run_demo(tmp_path, "walk", FPS, force=False, repeats=1, video=False)
    frames, played = frames_of(WALK_S, FPS), frames_of(WALK_S, PLAYBACK_HZ)
    assert (report["num_vertices"], report["num_frames"], report["num_joints"]) == (VERTICES, frames, len(JOINTS))
    d = report["max_distance"]
    assert d["at_frames_m"] <= 1e-4 * report["height_m"]
    assert 1e-4 < d["between_frames_m"] < 0.05  # lerp departs from slerp between frames, by centimetres
    assert d["baked_scene_vs_frame_lerp_m"] < 1e-5
    mem = report["memory_bytes"]
    v, f = report["num_vertices"], report["num_frames"]
    assert mem["explicit"]["frames"] == f * v * 3 * 4 + f * 8  # float32 frames + float64 times
    # + float32 frame normals, then stored once: float32 uvs (2) and RGBA colours (4), uint32 triangles
    assert mem["explicit"]["total"] == mem["explicit"]["frames"] + f * v * 3 * 4 + v * (2 + 4) * 4 + TRIANGLES * 3 * 4
    # the baked Scene is those frames (and normals, uvs, colours, triangles) plus its base pose and
    # int32 one-hot frames: 2 * V * 12 + F * 4 more, no F x F weights matrix
    assert mem["baked_scene"] == mem["explicit"]["total"] + 2 * v * 3 * 4 + f * 4
    assert mem["skeletal"]["total"] < mem["explicit"]["total"]
    assert set(report["time_per_frame_us"]) == {"skeletal_evaluate", "skeletal_pose", "skeletal_skin_positions",
                                                "explicit_frame_lerp", "explicit_evaluate"}
    assert all(x > 0 for x in report["time_per_frame_us"].values())
    for name in OUTPUTS:
        assert (tmp_path / name).is_file()
    with np.load(tmp_path / "baked.npz") as z:
        assert z["positions"].shape == (frames, v, 3) and z["positions"].dtype == np.float32
        assert z["play_positions"].shape == (played, v, 3)
    with np.load(tmp_path / "skeletal.npz") as z:
        assert z["positions"].shape == (played, v, 3) and z["times"][-1] == pytest.approx(WALK_S)
    assert json.loads((tmp_path / "report.json").read_text())["num_frames"] == frames
    assert report["video"] is None
    with pytest.raises(FileExistsError, match="--force"):
        run_demo(tmp_path, repeats=1, video=False)


def test_cli_demo_writes_and_refuses_to_overwrite(tmp_path, capsys) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--animation", "wave", "--json", "--no-video"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["animation"] == "wave" and report["num_frames"] == frames_of(WAVE_S, FPS)
    assert all((out / n).is_file() for n in OUTPUTS)
    assert main(["demo", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["demo", "--out", str(out), "--force", "--no-video"]) == 0
    assert "memory" in capsys.readouterr().out


def test_animkit_demo_command_exits_zero(tmp_path) -> None:
    """The main job as a user runs it (video included when rendering is available here)."""
    proc = subprocess.run([sys.executable, "-m", "animkit", "demo", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "largest vertex distance" in proc.stdout
    assert all((tmp_path / n).is_file() for n in OUTPUTS)
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["video"] is None or Path(report["video"]).is_file()


def test_info_demo_json_keys(capsys) -> None:
    assert main(["info", "--demo", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert {"format", "meshes", "num_nodes", "skins", "animations", "materials", "memory_bytes"} <= set(info)
    (mesh,) = info["meshes"]
    assert set(mesh) == {"name", "num_vertices", "num_triangles", "has_normals", "has_uvs", "skinned",
                         "num_morph_targets"}
    assert (mesh["num_vertices"], mesh["num_triangles"]) == (VERTICES, TRIANGLES)
    assert mesh["skinned"] and mesh["has_normals"] and mesh["has_uvs"]
    assert info["format"] == "demo" and info["num_nodes"] == NODES and info["skins"] == [{"num_joints": len(JOINTS)}]
    assert [(a["name"], a["duration_s"]) for a in info["animations"]] == [("walk", WALK_S), ("wave", WAVE_S)]
    assert set(info["animations"][0]) == {"name", "duration_s", "num_channels", "num_keys"}
    assert info["memory_bytes"] > 0


def test_an_old_video_alone_stops_the_demo_before_it_writes_anything(tmp_path) -> None:
    from animkit.demo.run import VIDEO

    (tmp_path / VIDEO).write_bytes(b"an earlier video")
    with pytest.raises(FileExistsError, match=VIDEO):
        run_demo(tmp_path, repeats=1, video=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == [VIDEO]
    assert (tmp_path / VIDEO).read_bytes() == b"an earlier video"
