"""Every model of the shared corpus renders, and its picture shows it (issue 18).

Every file some loader accepts (found by content / extension as ``animkit.load``
finds them; the zero-byte files of ``invalid/`` are rejected before any loader
runs) and every Quake 3 player folder is drawn once, 64x64 without MSAA, with its
textures, at 37 % of its first clip, on the GPU path and the CPU path.  Each
picture must differ from the picture of the bare floor under the same camera.
One OpenGL context serves all of them; the whole file takes 6-10 s on a 2-core machine.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import animkit
from animkit.errors import AnimkitError
from helpers import corpus_dir, corpus_path

SIZE = (64, 64)
MIN_MODEL_PIXELS = 40  # of 4096; the smallest corpus model (shotgun_hand.md3, tag axes only) covers about 90


def corpus_models(root: Path) -> list[Path]:
    """Every file a registered format detects (non-empty), and every folder a format loads (players)."""
    from animkit.io.registry import detect, formats

    folder_formats = [f for f in formats().values() if f.accepts_dir is not None]
    found = []
    for path in sorted(root.rglob("*")):
        if "oracle" in path.relative_to(root).parts:
            continue
        if path.is_dir():
            if any(f.accepts_dir(path) for f in folder_formats):
                found.append(path)
            continue
        if path.stat().st_size == 0:
            continue  # invalid/empty.x, invalid/empty.3ds: rejected as empty files (test_x_errors, test_tds_errors)
        try:
            detect(path)
        except AnimkitError:
            continue  # textures, shader scripts, readmes, manifests
        found.append(path)
    return found


ROOT = corpus_path()
MODELS = corpus_models(ROOT) if ROOT.is_dir() else []  # none: the parametrized test is skipped


@pytest.fixture(scope="module")
def ctx(gl: None) -> Iterator[Any]:
    from animkit.render.context import offscreen_context

    context = offscreen_context()
    yield context
    context.release()


def test_the_corpus_has_the_models_this_file_expects() -> None:
    root = corpus_dir()
    names = {p.relative_to(root).as_posix() for p in MODELS}
    assert len(MODELS) >= 47, sorted(names)
    assert {"openarena/models/players/major", "openarena/models/players/gargoyle", "assimp/BVH/01_01.bvh",
            "openarena/models/weapons2/shotgun/shotgun_hand.md3", "assimp/X/test_cube_compressed.x"} <= names
    assert not any("invalid" in n for n in names)


def _floor(ctx: Any, cam: Any, bounds: Any) -> np.ndarray:
    from animkit.render.renderer import Renderer

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "nothing to draw": the bare floor is the point here
        floor = Renderer(animkit.Scene(), SIZE, ctx=ctx, samples=0)
    try:
        return floor.render(floor.frame(None, 0.0), cam, bounds=bounds)
    finally:
        floor.release()


@pytest.mark.parametrize("path", MODELS, ids=[p.relative_to(ROOT).as_posix() for p in MODELS])
@pytest.mark.filterwarnings("ignore::animkit.LossyConversionWarning")
def test_every_corpus_model_is_in_its_picture(ctx: Any, path: Path) -> None:
    from animkit.anim.evaluate import resolve_animation
    from animkit.render.camera import animation_bounds, framed_camera
    from animkit.render.renderer import Renderer
    from animkit.render.textures import load_textures

    scene = animkit.load(path)
    clip = resolve_animation(scene, None)
    t = 0.0 if clip is None else clip.start + 0.37 * (clip.duration - clip.start)
    bounds = animation_bounds(scene, clip, samples=8)
    cam = framed_camera(*bounds, "orbit", 1.0)
    textures = load_textures(scene, path)
    floor = _floor(ctx, cam, bounds)
    pictures = {}
    for skinning in ("gpu", "cpu"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)  # "nothing to draw" would fail here
            renderer = Renderer(scene, SIZE, skinning=skinning, textures=textures, ctx=ctx, samples=0)
        try:
            pictures[skinning] = renderer.render(renderer.frame(clip, t), cam, bounds=bounds)
        finally:
            renderer.release()
    for skinning, image in pictures.items():
        assert image.shape == (*SIZE[::-1], 3)
        model_pixels = int(np.sum(np.abs(image.astype(int) - floor).max(-1) > 24))
        assert model_pixels >= MIN_MODEL_PIXELS, (skinning, model_pixels)
    changed = np.abs(pictures["gpu"].astype(int) - pictures["cpu"]).max(-1) > 24
    assert changed.mean() < 0.01  # both paths draw the same picture
