"""``.skin`` files, ``.shader`` scripts and texture resolution inside the model's tree (never outside it)."""

from __future__ import annotations

import os
import re
from functools import lru_cache
from pathlib import Path

from animkit.io.paths import Listings, real_path, resolve_inside
from animkit.io.quake.common import IMAGE_EXTENSIONS
from animkit.scene.model import Material

# -- skins, shaders, textures --------------------------------------------------------------------


def surface_key(name: str) -> str:
    """ioq3's surface name for skin matching: lower case, a final ``_x`` cut off."""
    key = name.lower()
    if len(key) > 2 and key[-2] == "_":
        key = key[:-2]
    return key


def parse_skin(text: str) -> dict[str, str]:
    """``.skin`` lines ``surface,texture`` -> {surface_key: texture}; tag lines are skipped."""
    out: dict[str, str] = {}
    for line in text.replace("\r", "\n").split("\n"):
        name, sep, tex = line.strip().partition(",")
        name, tex = name.strip(), tex.strip().strip('"')
        if not sep or not tex or name.lower().startswith("tag_"):
            continue
        out[surface_key(name)] = tex
    return out


def tree_root(path: str | os.PathLike[str]) -> Path:
    """The game-data root above a model (the folder holding ``models/``), else its folder.

    Texture names in Quake files are relative to that root; they are resolved
    only inside it.  The path is resolved (and looked at: a folder or a file) on every call; the walk up
    its resolved text is a function of that text, kept for the next load.
    """
    real = real_path(path)
    return _root_above(real if os.path.isdir(real) else os.path.dirname(real))


@lru_cache(maxsize=256)
def _root_above(folder: str) -> Path:
    """``tree_root`` of a resolved folder: the folder above the last ``models`` in it (any case), else itself."""
    here = folder
    while True:
        up, leaf = os.path.split(here)
        if leaf.lower() == "models":
            return Path(up)
        if up == here:
            return Path(folder)
        here = up


_IMAGE_EXTENSION = re.compile(r"\.[A-Za-z0-9]{2,4}$")
"""A name's extension, dropped to look the name up as a shader."""
_SHADER_TOKENS = re.compile(r'"[^"]*"|[{}]|[^\s{}]+')


def _shader_images(text: str) -> dict[str, str]:
    """{shader name (lower): first stage image} of one .shader script."""
    text = re.sub(r"/\*.*?\*/", " ", re.sub(r"//[^\n]*", " ", text), flags=re.S)
    out: dict[str, str] = {}
    depth, name, tokens = 0, "", _SHADER_TOKENS.findall(text)
    for i, tok in enumerate(tokens):
        if tok == "{":
            depth += 1
        elif tok == "}":
            depth = max(depth - 1, 0)
        elif depth == 0:
            name = tok.strip('"').lower()
        elif depth == 2 and tok.lower() in ("map", "clampmap", "animmap") and i + 1 < len(tokens):
            args = tokens[i + 1:i + 3]
            image = args[1] if tok.lower() == "animmap" and len(args) > 1 else args[0]
            if not image.startswith("$") and name and name not in out:
                out[name] = image.strip('"')
    return out


@lru_cache(maxsize=16)
def shader_table(root: str) -> dict[str, str]:
    """Every ``scripts/*.shader`` under ``root``: {shader name: image}."""
    out: dict[str, str] = {}
    folders = [e for e in Path(root).iterdir() if e.name.lower() == "scripts" and e.is_dir()]
    for folder in folders:
        for f in sorted(folder.iterdir()):
            if f.suffix.lower() == ".shader" and f.is_file():
                for k, v in _shader_images(f.read_text("latin-1")).items():
                    out.setdefault(k, v)
    return out


def resolve_texture(root: Path, name: str, listings: Listings | None = None) -> tuple[str, Path | None]:
    """A skin/shader name -> (image name, file inside ``root`` or None).

    Like ioq3: a shader script of that name (extension dropped) gives its first
    stage image; otherwise the name is an image, tried as given and then with
    .tga / .jpg (and the other usual extensions).  ``listings``: folder listings
    shared by the lookups of one load.
    """
    if not name:
        return name, None
    stem = _IMAGE_EXTENSION.sub("", name.replace("\\", "/")).lower()
    image = shader_table(str(root)).get(stem, name)
    found = resolve_inside(root, image, IMAGE_EXTENSIONS, listings=listings)
    if found is None and image != name:
        found = resolve_inside(root, name, IMAGE_EXTENSIONS, listings=listings)
    return image, found


class Textures:
    """Texture names resolved inside one tree ``root`` for one load: each name, and each folder listing,
    looked up once whatever the number of surfaces naming it.  ``root`` as ``tree_root`` gives it
    (resolved already: it is not resolved again)."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.listings = Listings()
        self.listings.roots[os.fspath(root)] = root
        self.found: dict[str, tuple[str, Path | None]] = {}

    def material(self, surface: str, name: str) -> Material:
        """A Material for ``surface`` showing texture ``name``."""
        if name not in self.found:
            self.found[name] = resolve_texture(self.root, name, self.listings)
        image, found = self.found[name]
        mat = Material(name=surface, textures={"diffuse": image} if image else {})
        if found is not None:
            mat.texture_paths["diffuse"] = str(found)
        if image != name:
            mat.extras["shader"] = name
        return mat


def texture_material(root: Path, surface: str, name: str) -> Material:
    """A Material for ``surface`` showing texture ``name`` resolved inside ``root`` (one lookup; many: ``Textures``)."""
    return Textures(root.resolve()).material(surface, name)
