"""``animkit render``: PNG / numbered PNGs / GIF / MP4, options, one-line errors (exit status 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.cli import main
from animkit.render.renderer import BACKGROUND
from helpers import corpus_dir
from test_md3 import surface, write_md3
from test_md3_player import CFG_EXAMPLE

BG = np.round(np.asarray(BACKGROUND) * 255).astype(int)


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str], match: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("animkit render: error:") and match in err, err


def test_png_of_the_demo_at_one_time(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    out = tmp_path / "walk.png"
    assert main(["render", "--demo", "-o", str(out), "--time", "0.25", "--size", "200x150", "--view", "side"]) == 0
    assert "wrote" in capsys.readouterr().out
    im = np.asarray(Image.open(out))
    assert im.shape == (150, 200, 3)
    assert np.std(im) > 10  # not a blank picture


def test_never_overwrites_without_force(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "a.png"
    out.write_bytes(b"keep me")
    one_line_error(capsys, ["render", "--demo", "-o", str(out)], "exists; pass --force")
    assert out.read_bytes() == b"keep me"
    assert main(["render", "--demo", "-o", str(out), "--force", "--size", "64x64", "--quiet"]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_gif_has_one_frame_per_step(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    out = tmp_path / "walk.gif"
    assert main(["render", "--demo", "-o", str(out), "--start", "0", "--end", "0.5", "--fps", "10",
                 "--size", "96x96", "--skeleton"]) == 0
    assert "rendering walk.gif" in capsys.readouterr().err  # the progress bar
    with Image.open(out) as im:
        assert im.n_frames == 6 and im.size == (96, 96)
        assert im.info["duration"] == 100


# imageio_ffmpeg.read_frames leaves ffmpeg's pipe to the collector
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_mp4_frames_size_and_rate(gl: None, tmp_path: Path) -> None:
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="pip install imageio-ffmpeg")
    out = tmp_path / "wave.mp4"
    assert main(["render", "--demo", "--animation", "wave", "-o", str(out), "--end", "0.5", "--fps", "20",
                 "--size", "128x96", "--view", "orbit", "--quiet"]) == 0
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8) for f in reader]
    assert meta["size"] == (128, 96) and meta["fps"] == 20.0
    assert len(frames) == 11


def test_png_range_writes_numbered_frames(gl: None, tmp_path: Path) -> None:
    out = tmp_path / "f.png"
    assert main(["render", "--demo", "-o", str(out), "--start", "0", "--end", "0.2", "--fps", "10", "--size", "48x48",
                 "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f_0000.png", "f_0001.png", "f_0002.png"]
    assert main(["render", "--demo", "-o", str(out), "--start", "0", "--end", "0.2", "--fps", "10", "--quiet"]) == 2


def test_cpu_and_gpu_skinning_from_the_command_line_agree(gl: None, tmp_path: Path) -> None:
    from PIL import Image

    for mode in ("gpu", "cpu"):
        assert main(["render", "--demo", "-o", str(tmp_path / f"{mode}.png"), "--time", "0.4", "--size", "128x128",
                     "--skinning", mode, "--quiet"]) == 0
    a, b = (np.asarray(Image.open(tmp_path / f"{m}.png")).astype(int) for m in ("gpu", "cpu"))
    assert np.mean(np.abs(a - b).max(-1) > 24) < 0.01


@pytest.mark.parametrize(("argv", "match"), [
    (["render", "--demo", "-o", "x.jpg"], "must end in .png, .gif, .mp4"),
    (["render", "nothere.md2", "-o", "x.png"], "no such file"),
    (["render", "--demo", "-o", "x.png", "--size", "big"], "--size must look like 640x480"),
    (["render", "--demo", "-o", "x.png", "--animation", "dance"], "no animation named 'dance'"),
    (["render", "--demo", "-o", "x.png", "--animation", "7"], "has 2 animations"),
    (["render", "--demo", "-o", "x.png", "--time", "1", "--end", "2"], "--time and --end"),
    (["render", "--demo", "-o", "x.png", "--legs", "LEGS_RUN"], "need a Quake 3 player folder"),
    (["render", "--demo", "-o", "x.mp4", "--size", "101x100"], "even width and height"),
    (["render", "--demo", "-o", "x.gif", "--fps", "0"], "fps must be > 0"),
])
def test_mistakes_are_one_line_errors(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                      monkeypatch: pytest.MonkeyPatch, argv: list[str], match: str) -> None:
    monkeypatch.chdir(tmp_path)
    one_line_error(capsys, argv, match)
    assert not list(tmp_path.iterdir())  # nothing written


def test_weapon_on_a_single_md3_is_a_one_line_error(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = corpus_dir() / "assimp" / "MD3" / "nonbsd" / "watercan.md3"
    one_line_error(capsys, ["render", str(model), "-o", str(tmp_path / "w.png"), "--weapon", "gun.md3"],
                   f"{model}: --weapon is for Quake 3 player folders (lower/upper/head.md3 + animation.cfg); "
                   "this is an .md3 file")


def test_quake3_player_legs_torso_weapon(gl: None, tmp_path: Path) -> None:
    from PIL import Image

    models = corpus_dir() / "openarena" / "models"
    out = tmp_path / "major.png"
    assert main(["render", str(models / "players" / "major"), "-o", str(out), "--legs", "LEGS_RUN", "--torso",
                 "TORSO_ATTACK", "--weapon", str(models / "weapons2" / "shotgun" / "shotgun.md3"), "--time", "0.2",
                 "--size", "160x160", "--view", "side", "--no-ground", "--quiet"]) == 0
    im = np.asarray(Image.open(out)).astype(int)
    figure = np.abs(im - im[0, 0]).max(-1) > 12
    assert 0.03 < figure.mean() < 0.6


def test_still_model_video_is_a_four_second_turntable(gl: None, tmp_path: Path) -> None:
    from PIL import Image

    model = corpus_dir() / "assimp" / "X" / "test.x"
    out = tmp_path / "cube.gif"
    assert main(["render", str(model), "-o", str(out), "--fps", "5", "--view", "orbit", "--size", "64x64", "--quiet"]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 20
        first = np.asarray(im.convert("RGB")).astype(int)
        im.seek(5)
        quarter = np.asarray(im.convert("RGB")).astype(int)
    assert np.mean(np.abs(first - quarter).max(-1) > 24) > 0.05  # the camera went a quarter of the way round


# -- a player with an empty surface (issue 18) ---------------------------------------------------


def _quad(name: str, frames: int, bottom: float, top: float, half_width: float = 8.0) -> dict:
    """An .md3 surface: one upright quad facing Quake +X (the front camera), the same in every frame."""
    corners = np.array([[0, -half_width, bottom], [0, half_width, bottom], [0, half_width, top], [0, -half_width, top]])
    return surface(name, np.repeat(np.round(corners * 64)[None], frames, axis=0), [(0, 1, 2), (0, 2, 3)])


def write_hollow_player(folder: Path, hollow: bool = True) -> Path:
    """A Quake 3 player of three quads; with ``hollow`` the torso also has a surface with vertices far
    away and no triangles (the case that crashed ``animkit render``), the head one with no vertices."""
    folder.mkdir(parents=True)
    far = np.repeat(np.array([[[0, 0, 400 * 64], [0, 64, 400 * 64], [64, 0, 400 * 64]]]), 3, axis=0)
    extra_upper = [surface("hollow", far, [])] if hollow else []
    extra_head = [surface("void", np.zeros((1, 0, 3)), [])] if hollow else []
    (folder / "lower.md3").write_bytes(write_md3(3, {"tag_torso": np.array([[0, 0, 5]] * 3)}, [_quad("legs", 3, -12, 5)]))
    upper_tags = {"tag_torso": np.zeros((3, 3)), "tag_head": np.array([[0, 0, 8]] * 3),
                  "tag_weapon": np.array([[2, 0, 3]] * 3)}
    (folder / "upper.md3").write_bytes(write_md3(3, upper_tags, [_quad("torso", 3, 0, 8, 10), *extra_upper]))
    (folder / "head.md3").write_bytes(write_md3(1, {"tag_head": np.zeros((1, 3))}, [*extra_head, _quad("head", 1, 0, 6, 4)]))
    (folder / "animation.cfg").write_text(CFG_EXAMPLE)
    return folder


def test_player_with_an_empty_surface_renders_its_other_surfaces(gl: None, tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    hollow = write_hollow_player(tmp_path / "hollow" / "models" / "players" / "test")
    plain = write_hollow_player(tmp_path / "plain" / "models" / "players" / "test", hollow=False)
    assert [m.num_triangles for m in animkit.load(hollow).meshes] == [2, 2, 0, 0, 2]
    pictures = {}
    for name, player in (("hollow", hollow), ("plain", plain)):
        for skinning in ("gpu", "cpu"):
            out = tmp_path / f"{name}_{skinning}.png"
            assert main(["render", str(player), "-o", str(out), "--legs", "LEGS_RUN", "--torso", "TORSO_STAND",
                         "--time", "0.05", "--size", "96x96", "--skinning", skinning, "--no-ground", "--quiet"]) == 0
            pictures[name, skinning] = np.asarray(Image.open(out)).astype(int)
    assert capsys.readouterr().err == ""  # no warning: there is something to draw
    figure = np.abs(pictures["hollow", "gpu"] - BG).max(-1) > 12
    assert 0.15 < figure.mean() < 0.7  # the three quads, framed without the far-away hollow vertices
    assert figure[:, 48].sum() > 0.6 * 96  # legs, torso and head: a column through the middle of the picture
    for key, image in pictures.items():
        assert np.array_equal(image, pictures["plain", "gpu"]), key  # the empty surfaces change nothing


def test_nothing_to_draw_is_one_warning_line_and_the_floor(gl: None, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    model = tmp_path / "hollow.md3"
    model.write_bytes(write_md3(2, {}, [surface("hollow", np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]] * 2), [])]))
    out = tmp_path / "floor.png"
    assert main(["render", str(model), "-o", str(out), "--size", "64x64", "--quiet"]) == 0
    assert capsys.readouterr().err.splitlines() == [
        "animkit render: warning: nothing to draw: its one mesh has no triangles; the picture shows the floor"]
    im = np.asarray(Image.open(out)).astype(int)
    assert np.mean(np.abs(im - BG).max(-1) > 12) > 0.2  # the checker floor
    assert not np.any((im[..., 0] > 200) & (im[..., 1] > 160) & (im[..., 2] < 90))  # no skeleton unless asked


def test_png_range_names_the_numbered_files(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "new" / "f.png"  # the folder is made
    assert main(["render", "--demo", "-o", str(out), "--start", "0", "--end", "0.3", "--fps", "10", "--size", "32x32"]) == 0
    first, last = out.parent / "f_0000.png", out.parent / "f_0003.png"
    assert capsys.readouterr().out.startswith(f"wrote 4 files {first} ... {last}: 4 frames of 'walk' at 32x32")
    assert sorted(p.name for p in out.parent.iterdir()) == ["f_0000.png", "f_0001.png", "f_0002.png", "f_0003.png"]


def test_skeleton_on_a_model_without_one_says_so(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from test_cli import FRAMES_X

    path = tmp_path / "tri.x"  # one node holding a mesh: no bones, no tags
    path.write_text(FRAMES_X)
    assert main(["render", str(path), "-o", str(tmp_path / "t.png"), "--skeleton", "--size", "32x32",
                 "--ticks-per-second", "30"]) == 0
    assert capsys.readouterr().err.strip() == f"animkit render: warning: --skeleton: {path} has no skeleton or tags to draw"
    assert main(["render", "--demo", "-o", str(tmp_path / "d.png"), "--skeleton", "--size", "32x32"]) == 0
    assert "warning" not in capsys.readouterr().err
