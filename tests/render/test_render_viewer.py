"""``animkit view`` in a real window under Xvfb: screenshot pixels, the on-screen text, the keys.

When DISPLAY is unset the fixture starts its own Xvfb (``-displayfd`` picks a free
display) and stops it afterwards.  Each run is a subprocess, so the window's
OpenGL context never mixes with the offscreen tests' contexts.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from animkit.render.renderer import BACKGROUND
from helpers import REPO

BG = np.round(np.asarray(BACKGROUND) * 255).astype(int)
TIMEOUT = 120


@pytest.fixture(scope="module")
def display() -> Iterator[str]:
    pytest.importorskip("pyglet", reason="pyglet not installed: pip install 'animkit[view]'")
    pytest.importorskip("moderngl", reason="moderngl not installed: pip install 'animkit[render]'")
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    if shutil.which("Xvfb") is None:
        pytest.skip("no DISPLAY and no Xvfb for the window test (apt-get install xvfb)")
    read, write = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                            pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as fh:
        number = fh.readline().strip()
    if not number:
        proc.kill()
        pytest.skip("Xvfb did not start")
    try:
        yield f":{number}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def run(display: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    src = str(REPO / "src")  # this checkout's animkit, not an installed one
    env = dict(os.environ, DISPLAY=display, PYTHONPATH=os.pathsep.join(filter(None, [src, os.environ.get("PYTHONPATH")])))
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT)


def test_view_screenshot_shows_the_figure_and_the_frame_rate(display: str, tmp_path: Path) -> None:
    from PIL import Image

    shot = tmp_path / "view.png"
    result = run(display, ["-m", "animkit", "view", "--demo", "--frames", "12", "--screenshot", str(shot),
                           "--size", "480x360", "--skeleton"], tmp_path)
    if result.returncode != 0 and "no usable OpenGL" in result.stderr:
        pytest.skip(result.stderr.strip())
    assert result.returncode == 0, result.stderr
    im = np.asarray(Image.open(shot)).astype(int)
    assert im.shape == (360, 480, 3)
    picture = im[80:300]  # below the status text, above the help text
    figure = np.abs(picture - BG).max(-1) > 12
    assert figure.mean() > 0.05
    yellow = (picture[..., 0] > 200) & (picture[..., 1] > 160) & (picture[..., 2] < 90)
    assert yellow.sum() > 50  # --skeleton
    text = im[8:52, 8:300]
    assert np.sum(text.min(-1) > 200) > 100  # white status text, with the fps, in the top-left box


SCRIPT = """
import json, sys
import numpy as np
import animkit
from pyglet.window import key
from animkit.render.viewer import Viewer

scene = animkit.demo_character()
v = Viewer(scene, list(scene.animations), (320, 240))
v.playing = False
yellow = lambda im: int(np.sum((im[..., 0] > 200) & (im[..., 1] > 160) & (im[..., 2] < 90)))
out = {}
v.draw(); a = v.screenshot()
v.on_key_press(key.S, 0); v.draw(); b = v.screenshot()
out["yellow"] = [yellow(a), yellow(b)]
v.on_key_press(key.N, 0); out["clip"] = v.animation.name
v.on_key_press(key.P, 0); out["clip_back"] = v.animation.name
v.on_key_press(key.RIGHT, 0); v.on_key_press(key.RIGHT, 0); out["scrub"] = v.clip_seconds()
v.on_key_press(key.PLUS, 0); out["speed"] = v.speed
v.on_key_press(key.SPACE, 0); out["playing"] = v.playing
v.on_key_press(key.L, 0); out["morph"] = v.morph_mode
v.on_key_press(key.C, 0); out["skinning"] = v.renderer.skinning
v.on_key_press(key.S, 0); v.on_key_press(key.G, 0); out["ground"] = v.ground
v.draw(); c = v.screenshot()
v.on_mouse_drag(0, 0, 150, 0, 1, 0); v.draw(); d = v.screenshot()
v.on_mouse_scroll(0, 0, 0, 5); v.draw(); e = v.screenshot()
bg = np.round(np.asarray(v.renderer.background) * 255).astype(int)
mask = lambda im: np.abs(im.astype(int) - bg).max(-1) > 12
out["orbit_changed"] = float(np.mean(mask(c[60:200]) ^ mask(d[60:200])))
out["zoom_share"] = [float(mask(d[60:200]).mean()), float(mask(e[60:200]).mean())]
print(json.dumps(out))
"""


def test_viewer_keys_and_mouse(display: str, tmp_path: Path) -> None:
    result = run(display, ["-c", SCRIPT], tmp_path)
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out["yellow"][0] == 0 and out["yellow"][1] > 50  # S toggles the skeleton
    assert out["clip"] == "wave" and out["clip_back"] == "walk"
    assert out["scrub"] == pytest.approx(2 / 30, abs=1e-9)
    assert out["speed"] == pytest.approx(1.25) and out["playing"] is True
    assert out["morph"] == "nearest" and out["skinning"] == "cpu" and out["ground"] is False
    assert out["orbit_changed"] > 0.01
    assert out["zoom_share"][1] > out["zoom_share"][0] * 1.3


def test_view_without_display_is_one_line(tmp_path: Path) -> None:
    pytest.importorskip("pyglet", reason="pyglet not installed: pip install 'animkit[view]'")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = subprocess.run([sys.executable, "-m", "animkit", "view", "--demo", "--frames", "1"], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=TIMEOUT)
    if sys.platform != "linux":
        pytest.skip("DISPLAY only decides on Linux/X11")
    assert result.returncode == 2
    err = result.stderr.strip()
    assert "\n" not in err and "no display for a window" in err and "xvfb-run" in err


def test_view_player_with_an_empty_surface_shows_its_other_surfaces(display: str, tmp_path: Path) -> None:
    """Issue 18: ``animkit view`` on a Quake 3 player with a surface without triangles."""
    from PIL import Image

    from test_render_cli import write_hollow_player

    player = write_hollow_player(tmp_path / "models" / "players" / "hollow")
    shot = tmp_path / "view.png"
    result = run(display, ["-m", "animkit", "view", str(player), "--frames", "4", "--screenshot", str(shot),
                           "--size", "320x240"], tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # no traceback, no warning
    im = np.asarray(Image.open(shot)).astype(int)
    picture = im[60:190]  # below the status text, above the help text
    grey = (np.abs(picture - picture.mean(-1, keepdims=True)).max(-1) < 6) & (picture.min(-1) > 90)
    assert grey.mean() > 0.1  # the lit quads: about 0.3 of it (the floor alone, 0.01; the background is blue-grey)


def test_view_camera_and_background_options(display: str, tmp_path: Path) -> None:
    """--background paints the window, --yaw turns the opening orbit (the demo from its side: a narrower figure)."""
    from PIL import Image

    shots = {}
    for yaw in ("0", "90"):
        shot = tmp_path / f"view{yaw}.png"
        result = run(display, ["-m", "animkit", "view", "--demo", "--frames", "3", "--screenshot", str(shot), "--size",
                               "320x240", "--background", "#ffffff", "--yaw", yaw, "--pitch", "5", "--no-shadow"],
                     tmp_path)
        if result.returncode != 0 and "no usable OpenGL" in result.stderr:
            pytest.skip(result.stderr.strip())
        assert result.returncode == 0, result.stderr
        shots[yaw] = np.asarray(Image.open(shot)).astype(int)
    for im in shots.values():
        assert (im[0, -1] == 255).all() and (im[60, -1] == 255).all()  # the top-right corner: no text there
    widths = {yaw: np.ptp(np.flatnonzero((np.abs(im[60:150] - 255).max(-1) > 12).any(axis=0))) for yaw, im in shots.items()}
    assert widths["90"] < 0.8 * widths["0"]  # arms out to the sides from the front; from the side, not
