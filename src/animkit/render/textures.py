"""Texture images for the renderer: TGA, BMP, PCX, JPG, PNG (anything Pillow reads).

The only module of ``animkit.render`` that reads files.  ``load_textures(scene, model_path)``
opens each material's resolved ``texture_paths`` (the loaders resolve names
inside the model's folder; a relative path, as the Quake loaders give relative
to the game-data root, is looked up in the model's folder and then each folder
above it, nearest first) and returns ``material index -> (H, W, 4) uint8``
RGBA arrays, row 0 at the image top (glTF's v = 0).  Unreadable or missing
images are skipped with a warning: the mesh is then drawn in its base colour.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from animkit.errors import require
from animkit.scene.model import Scene

SLOTS = ("diffuse", "base_color", "baseColor", "albedo")
EXTENSIONS = (".tga", ".bmp", ".pcx", ".jpg", ".jpeg", ".png")
MAX_SIDE = 4096


def read_image(path: str | os.PathLike[str], max_side: int = MAX_SIDE) -> np.ndarray:
    """(H, W, 4) uint8 RGBA of one image file; images wider than ``max_side`` are shrunk."""
    image_module = require("PIL.Image", "texture loading", "render")
    with image_module.open(path) as im:
        im.load()
        rgba = im.convert("RGBA")
    if max(rgba.size) > max_side:
        scale = max_side / max(rgba.size)
        rgba = rgba.resize((max(1, int(rgba.width * scale)), max(1, int(rgba.height * scale))))
    return np.asarray(rgba, dtype=np.uint8).copy()


def material_texture_path(scene: Scene, material: int) -> str | None:
    """The resolved diffuse texture path of a material (first known slot), or None."""
    paths = scene.materials[material].texture_paths
    for slot in SLOTS:
        if paths.get(slot):
            return paths[slot]
    return next((p for p in paths.values() if p), None)


def locate(path: str, model_path: str | os.PathLike[str] | None = None) -> Path:
    """An absolute texture path as is; a relative one under the model's folder or the nearest folder above."""
    p = Path(path)
    if p.is_absolute() or model_path is None:
        return p
    start = Path(model_path).resolve()
    folder = start if start.is_dir() else start.parent
    for base in (folder, *folder.parents):
        if (base / p).is_file():
            return base / p
    return p


def load_textures(scene: Scene, model_path: str | os.PathLike[str] | None = None) -> dict[int, np.ndarray]:
    """material index -> (H, W, 4) uint8 for every material whose texture file can be read."""
    out: dict[int, np.ndarray] = {}
    cache: dict[str, np.ndarray] = {}
    for m in range(len(scene.materials)):
        path = material_texture_path(scene, m)
        if path is None:
            continue
        key = str(locate(path, model_path))
        if key not in cache:
            try:
                cache[key] = read_image(key)
            except (OSError, ValueError, SyntaxError) as exc:  # Pillow raises these for bad images
                warnings.warn(f"{key}: texture not readable ({exc}); drawing the base colour", stacklevel=2)
                continue
        out[m] = cache[key]
    return out
