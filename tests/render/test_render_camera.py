"""``animkit render`` camera, background, loops and contact shadow (issue 14): real pixels, hand-computed sizes.

The symmetric model is a box with a nose on its +Z side, mirror-symmetric about x = 0:
a yaw of +a and -a must give mirrored silhouettes.  Silhouettes are taken on a magenta
background (MAGENTA), which no shaded face of the models comes near.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.cli import main
from animkit.render.renderer import BACKGROUND
from animkit.render.shadow import STRENGTH, blur, gaussian_taps, shadow_box, top_view
from animkit.render.target import unpremultiply

BG = np.round(np.asarray(BACKGROUND) * 255).astype(int)
MAGENTA = np.array([255, 0, 255])


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], np.float32)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return v, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])


def write_symmetric_model(path: Path) -> Path:
    """A .glb of a body box (x -0.5..0.5, y 0..2, z -0.3..0.3) and a nose box towards +Z, symmetric about x = 0."""
    body, nose = _box((-0.5, 0.0, -0.3), (0.5, 2.0, 0.3)), _box((-0.15, 1.2, 0.3), (0.15, 1.5, 0.9))
    positions = np.concatenate([body[0], nose[0]])
    indices = np.concatenate([body[1], nose[1] + 8])
    scene = animkit.Scene(nodes=[animkit.Node("figure", mesh=0)], meshes=[animkit.Mesh("figure", positions, indices)])
    animkit.save(scene, path)
    return path


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("pygltflib")
    return write_symmetric_model(tmp_path_factory.mktemp("model") / "figure.glb")


def render(args: list[str], out: Path) -> np.ndarray:
    from PIL import Image

    assert main(["render", *args, "-o", str(out), "--quiet", "--force"]) == 0
    with Image.open(out) as im:
        return np.asarray(im).astype(int)


def silhouette(image: np.ndarray, background: np.ndarray = MAGENTA) -> np.ndarray:
    return np.abs(image[..., :3] - background).max(-1) > 12


FLAT = ["--no-ground", "--no-shadow", "--background", "#ff00ff"]  # silhouettes: the figure alone on magenta


def test_mirrored_yaws_of_a_symmetric_model_give_mirrored_silhouettes(gl: None, model: Path, tmp_path: Path) -> None:
    plain = ["--size", "128x128", *FLAT]
    shots = {yaw: silhouette(render([str(model), *plain, "--yaw", str(yaw)], tmp_path / f"y{yaw}.png"))
             for yaw in (0, 40, -40, 120, -120)}
    for a, b in ((40, -40), (120, -120)):
        mismatch = np.mean(shots[a] != shots[b][:, ::-1]) / shots[a].mean()
        assert mismatch < 0.03, (a, b, mismatch)  # only edge pixels may differ
    turned = np.mean(shots[0] != shots[40]) / shots[0].mean()
    assert turned > 0.15  # the yaw turned the picture: the nose shows at the side, the box is wider


def test_distance_and_fov_scale_the_figure_as_perspective_says(gl: None, model: Path, tmp_path: Path) -> None:
    """The area of the figure goes as 1 / distance^2 and as 1 / tan(fov / 2)^2 (a far, small figure)."""
    plain = [str(model), "--size", "200x200", *FLAT, "--pitch", "0"]
    near = silhouette(render([*plain, "--distance", "8"], tmp_path / "near.png")).sum()
    far = silhouette(render([*plain, "--distance", "16"], tmp_path / "far.png")).sum()
    assert far / near == pytest.approx(0.25, rel=0.08)
    wide = silhouette(render([*plain, "--distance", "8", "--fov", "50"], tmp_path / "wide.png")).sum()
    expected = (np.tan(np.radians(35 / 2)) / np.tan(np.radians(50 / 2))) ** 2  # 0.46
    assert wide / near == pytest.approx(expected, rel=0.08)


def test_pitch_looks_from_above(gl: None, model: Path, tmp_path: Path) -> None:
    """Seen from +X (yaw 90) nearly orthographically, the body (2 tall, 1 deep along the view) spans
    2 cos(pitch) + 1 sin(pitch) vertically: 2 level, 1.33 at 80 degrees."""
    plain = [str(model), "--size", "200x200", *FLAT, "--yaw", "90", "--distance", "40", "--fov", "5"]
    height = {}
    for pitch in (0, 80):
        rows = np.flatnonzero(silhouette(render([*plain, "--pitch", str(pitch)], tmp_path / f"p{pitch}.png")).any(axis=1))
        height[pitch] = np.ptp(rows) + 1
    expected = 2.0 / (2 * np.cos(np.radians(80)) + np.sin(np.radians(80)))
    assert height[0] / height[80] == pytest.approx(expected, rel=0.05)


def test_background_colour_at_the_corners(gl: None, tmp_path: Path) -> None:
    for colour, rgb in (("#ff8000", (255, 128, 0)), ("navy", (0, 0, 128)), ("#fff", (255, 255, 255))):
        im = render(["--demo", "--size", "64x64", "--no-ground", "--background", colour], tmp_path / "c.png")
        corners = im[[0, 0, -1, -1], [0, -1, 0, -1]]
        assert (corners == rgb).all(), (colour, corners)
        assert silhouette(im, np.array(rgb)).mean() > 0.03  # and the figure on it


def test_transparent_png_is_rgba_with_alpha_0_where_nothing_is_drawn(gl: None, tmp_path: Path) -> None:
    args = ["--demo", "--size", "96x96", "--yaw", "30"]
    rgba = render([*args, "--background", "transparent", "--no-shadow"], tmp_path / "t.png")
    assert rgba.shape == (96, 96, 4)
    assert (rgba[[0, 0, -1, -1], [0, -1, 0, -1], 3] == 0).all()
    opaque = silhouette(render([*args, *FLAT], tmp_path / "o.png"))
    drawn = rgba[..., 3] > 0
    assert np.mean(drawn != opaque) < 0.01  # alpha covers the figure and nothing else: no floor unless asked
    assert (rgba[..., 3][opaque & (rgba[..., 3] > 0)] > 0).all() and np.mean(rgba[..., 3][opaque] == 255) > 0.7  # 4x MSAA edges
    with_floor = render([*args, "--background", "transparent", "--ground"], tmp_path / "f.png")
    assert np.mean(with_floor[..., 3] > 0) > drawn.mean() + 0.1  # --ground asks for the floor back


def test_shadow_darkens_the_floor_under_the_feet_and_nothing_else(gl: None, tmp_path: Path) -> None:
    args = ["--demo", "--size", "128x128", "--pitch", "30", "--time", "0"]
    lit = render([*args, "--no-shadow"], tmp_path / "lit.png")
    shaded = render(args, tmp_path / "shaded.png")
    darker = (lit - shaded).max(-1)
    assert (shaded <= lit + 1).all()  # a shadow only darkens
    where = np.argwhere(darker > 6)
    assert where.shape[0] > 40
    alone_figure = silhouette(render([*args, *FLAT], tmp_path / "fig.png"))
    figure = np.argwhere(alone_figure)
    bottom, (left, right) = figure[:, 0].max(), (figure[:, 1].min(), figure[:, 1].max())
    assert where[:, 0].min() > figure[:, 0].min() + 0.7 * (bottom - figure[:, 0].min())  # near the feet
    assert left - 12 <= where[:, 1].min() and where[:, 1].max() <= right + 12
    alone = render([*args, "--background", "transparent"], tmp_path / "alone.png")  # the shadow without a floor
    outside = alone[..., 3][~alone_figure]
    assert 0 < outside.max() <= round(255 * STRENGTH) + 1  # a semi-transparent dark patch, at most STRENGTH


def test_loops_repeat_the_frames(gl: None, tmp_path: Path) -> None:
    from PIL import Image

    out = tmp_path / "w.gif"
    assert main(["render", "--demo", "-o", str(out), "--end", "0.3", "--fps", "10", "--loops", "3", "--size", "48x48",
                 "--quiet"]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 12
        frames = []
        for k in range(12):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")).astype(int))
    for k in range(4):
        assert np.array_equal(frames[k], frames[k + 4]) and np.array_equal(frames[k], frames[k + 8])
    assert not np.array_equal(frames[0], frames[2])


@pytest.mark.parametrize(("argv", "match"), [
    (["--loops", "2"], "--loops is for .gif and .mp4"),
    (["--loops", "0"], "--loops must be 1 or more"),
    (["--pitch", "90"], "--pitch must be between -89 and 89"),
    (["--fov", "0"], "--fov must be between 1 and 170"),
    (["--distance", "-1"], "--distance must be positive"),
    (["--background", "nocolour"], "'nocolour' is not a colour"),
])
@pytest.mark.extra("render")  # colour names come from Pillow
def test_camera_mistakes_are_one_line_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str],
                                             match: str) -> None:
    out = tmp_path / "x.png"
    assert main(["render", "--demo", "-o", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("animkit render: error:") and match in err, err
    assert not out.exists()


def test_transparent_needs_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", "--demo", "-o", str(tmp_path / "x.gif"), "--background", "transparent"]) == 2
    assert "--background transparent needs a .png output" in capsys.readouterr().err


def test_render_json_is_the_only_thing_on_stdout(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "f.png"
    assert main(["render", "--demo", "-o", str(out), "--start", "0", "--end", "0.2", "--fps", "10", "--size", "32x32",
                 "--yaw", "45", "--background", "white", "--json"]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    names = [f"f_{k:04d}.png" for k in range(3)]
    assert [Path(f["path"]).name for f in report["files"]] == names
    assert [f["bytes"] for f in report["files"]] == [(tmp_path / n).stat().st_size for n in names]
    assert report["frames"] == 3 and report["size"] == [32, 32] and report["animation"] == "walk"
    assert report["camera"]["yaw_deg"] == 45 and report["background"] == "#ffffff" and report["shadow"] is True
    assert report["times_s"] == [0.0, 0.2] and set(report["seconds"]) == {"load", "render", "total"}
    assert "rendering" not in captured.err  # no progress either


# -- the library pieces --------------------------------------------------------------------------


def test_shadow_square_and_top_view_by_hand() -> None:
    lo, hi = np.array([-1.0, 0.5, -0.5]), np.array([1.0, 2.5, 0.5])
    x0, z0, size, floor_y, height = shadow_box(lo, hi)
    assert (x0, z0, size, floor_y, height) == (-1.5, -1.5, 3.0, 0.5, 2.0)  # 1.5 x the widest floor extent, 2
    m = top_view((x0, z0, size, floor_y, height))
    for world, clip in (((-1.5, 9.0, -1.5), (-1, -1)), ((1.5, -3.0, 1.5), (1, 1)), ((0.0, 1.0, 0.75), (0, 0.5))):
        np.testing.assert_allclose((m @ [*world, 1.0])[[0, 1, 3]], [*clip, 1.0], atol=1e-12)
    taps = gaussian_taps(2.0)
    assert taps.size == 13 and taps.sum() == pytest.approx(1.0) and taps[4] == pytest.approx(taps[8])
    dot = np.zeros((32, 32), np.float32)
    dot[10, 20] = 1.0
    soft = blur(dot, taps)  # a point spreads into the outer product of the taps, centred on it
    np.testing.assert_allclose(soft[4:17, 14:27], np.outer(taps, taps), atol=1e-7)
    assert soft.sum() == pytest.approx(1.0) and soft[:3].max() == 0.0


def test_unpremultiply_by_hand() -> None:
    rgba = np.array([[[64, 32, 0, 128], [0, 0, 0, 0], [200, 100, 50, 255]]], np.uint8)
    np.testing.assert_array_equal(unpremultiply(rgba), [[[128, 64, 0, 128], [0, 0, 0, 0], [200, 100, 50, 255]]])


def test_framed_camera_distance_is_from_the_box_centre() -> None:
    from animkit.render.camera import framed_camera

    lo, hi = np.array([-1.0, 0.0, -1.0]), np.array([1.0, 2.0, 1.0])
    cam = framed_camera(lo, hi, "front", azimuth=90.0, elevation=30.0, distance=5.0, fov_y=50.0)
    np.testing.assert_allclose(cam.eye, [5 * np.cos(np.radians(30)), 1 + 5 * np.sin(np.radians(30)), 0.0], atol=1e-12)
    assert cam.fov_y == 50.0
    with pytest.raises(ValueError, match="distance must be positive"):
        framed_camera(lo, hi, distance=0.0)


def test_hex_colours_need_no_pillow(monkeypatch: pytest.MonkeyPatch) -> None:
    import argparse
    import sys

    from animkit.cli.render import opaque_colour

    monkeypatch.setitem(sys.modules, "PIL", None)  # as without the render extra: names refused, #hex parsed
    assert opaque_colour("#ff8000") == (1.0, 128 / 255, 0.0) and opaque_colour(" #f80 ") == (1.0, 136 / 255, 0.0)
    with pytest.raises(argparse.ArgumentTypeError, match="colour names need Pillow"):
        opaque_colour("white")
