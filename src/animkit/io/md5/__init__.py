"""Doom 3 MD5: ``.md5mesh`` skeletal meshes with every ``.md5anim`` beside them.

Spec: id Software's DOOM-3 source (``neo/renderer/Model_md5.cpp``, ``neo/d3xp/anim/Anim.cpp``,
``idlib/math/Quat.cpp``, ``JointTransform.h``) and Assimp's MD5 loader; what is read and
how it maps to the Scene: docs/formats/md5.md.

Supported
    * ``.md5mesh`` (MD5Version 10): joints (object space, made parent-relative),
      meshes with their shader, vertices (uv, weight range), triangles and weights;
      bind-pose positions ``sum(bias x (joint position + joint rotation of offset))``
      as Doom 3 computes them, skin weights normalised by their sum, every
      influence kept (K = the largest weight count); area-weighted normals
      computed (the file has none); triangles reversed to counter-clockwise fronts.
    * every ``.md5anim`` in the mesh's folder (``animations=False`` loads none) whose
      hierarchy names the mesh's joints with the same parents: one clip each,
      named after the file; the base frame with the components the flags animate
      (Tx Ty Tz Qx Qy Qz in that order from ``startIndex``), key k at
      ``k / frameRate`` s, LINEAR (lerp / slerp, Doom 3's blend); joints without
      flags get one key of the base frame.  Raw root motion is kept (Doom 3's
      ``totaldelta`` is game logic); the per-frame bounds are in the clip's extras.
      An anim that does not fit the skeleton is skipped with a warning.
    * an ``.md5anim`` alone: the skeleton at its base frame and the clip, no mesh;
    * a folder holding one ``.md5mesh``;
    * materials named after the shader; textures looked for inside the model's
      folder only: the shader as an image path (any usual extension), then
      Assimp's ``_d`` / ``_local`` / ``_s`` / ``_h`` suffixes.

Not supported: ``.md5camera`` (UnsupportedFeatureError), Doom 3 ``.mtr`` material
scripts, Doom's loop rule (it treats frame F-1 as frame 0; the clip keeps every frame).

Axes and units: Doom 3 is Z-up.  Exactly as Assimp does, the root node ``<MD5_Root>``
turns it +Y up: rotation -90 degrees about X, ``(x, y, z) -> (x, z, -y)``; meshes and
joints stay in the file's space below it.  The size of a Doom unit is not fixed
(about an inch); ``scale`` (default 1) scales the root node.

Pipeline: ``parse.read_md5mesh(text) -> MD5MeshFile``, ``parse.read_md5anim(text) ->
MD5AnimFile`` (the files' own terms), ``convert`` -> Scene.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from animkit.errors import FormatError, UnsupportedFeatureError
from animkit.io.md5.convert import add_animations, anim_scene, mesh_scene
from animkit.io.md5.parse import MD5AnimFile, MD5MeshFile, compiled_anim, compiled_mesh, read_md5anim, read_md5mesh
from animkit.io.registry import Format
from animkit.io.report import MD5Anim, MD5Report
from animkit.scene.model import Scene

__all__ = ["FORMAT", "MD5AnimFile", "MD5MeshFile", "load", "read_md5anim", "read_md5mesh", "sniff"]


def sniff(head: bytes) -> bool:
    """True for text starting (after blanks and ``//`` comments) with ``MD5Version``."""
    text = head.lstrip()
    while text.startswith(b"//"):
        text = text.partition(b"\n")[2].lstrip()
    return text.startswith(b"MD5Version")


def _data(path: Path) -> bytes:
    """The file's bytes (the compiled readers take them as they are), checked for what no MD5 file holds."""
    data = path.read_bytes()
    if not data or data.isspace():  # not data.strip(): a copy of the whole file
        raise FormatError("the file is empty", path, offset=0)
    if b"\0" in data:
        raise FormatError("binary data in a text MD5 file", path, offset=data.index(b"\0"))
    return data


def _anim(path: Path) -> MD5AnimFile:
    """The .md5anim at ``path``: its bytes read by the compiled ``md5_anim``, else its text by ``read_md5anim``."""
    data = _data(path)
    got = compiled_anim(data)
    return got if got is not None else read_md5anim(data.decode("latin-1"), path)


def _kind(text: str, path: Path) -> str:
    """``mesh``, ``anim`` or ``camera`` from the keys the file has (else from its extension)."""
    for word, kind in (("numCuts", "camera"), ("numMeshes", "mesh"), ("numFrames", "anim")):
        if word in text and re.search(rf"^[^\S\n]*{word}\b", text, re.M):  # not \s*: from every line start; `in` first
            return kind
    return "anim" if path.suffix.lower() == ".md5anim" else "mesh"


def _mesh_in(folder: Path) -> Path:
    meshes = sorted(p for p in folder.iterdir() if p.suffix.lower() == ".md5mesh" and p.is_file())
    if len(meshes) != 1:
        names = ", ".join(p.name for p in meshes)
        raise UnsupportedFeatureError(f"{folder}: the folder holds {len(meshes)} .md5mesh files ({names}); load one")
    return meshes[0]


def load(path: str | os.PathLike[str], animations: bool = True, scale: float = 1.0) -> Scene:
    """Load an .md5mesh (with every fitting .md5anim beside it), an .md5anim alone, or a folder."""
    p = Path(path)
    if p.is_dir():
        p = _mesh_in(p)
    data = _data(p)
    # The compiled whole-file reader of the kind the suffix names first, on the bytes (no text made): a file it
    # reads has no line that starts with numCuts, nor numFrames (mesh) / numMeshes (anim), as those words would be
    # tokens it refuses, so ``_kind`` would name that kind too (and is not run: it searches the whole text).
    by_suffix = p.suffix.lower() == ".md5anim"
    fast: MD5AnimFile | MD5MeshFile | None = compiled_anim(data) if by_suffix else compiled_mesh(data)
    text = "" if fast is not None else data.decode("latin-1")
    kind = _kind(text, p) if fast is None else ("anim" if by_suffix else "mesh")
    if kind == "camera":
        raise UnsupportedFeatureError(f"{p}: .md5camera files are not supported")
    if kind == "anim":
        scene = anim_scene(fast if isinstance(fast, MD5AnimFile) else read_md5anim(text, p), p.stem, scale)
        scene.source = MD5Report(file=str(p), joints=len(scene.nodes) - 1, meshes=0,
                                 animations=[MD5Anim(p.stem, scene.animations[0].extras["num_frames"])])
        return scene
    md5 = fast if isinstance(fast, MD5MeshFile) else read_md5mesh(text, p)
    scene = mesh_scene(md5, p.parent, scale)
    scene.name = p.stem
    anims = []
    if animations:
        for a in sorted(q for q in p.parent.iterdir() if q.suffix.lower() == ".md5anim" and q.is_file()):
            anims.append((a.stem, _anim(a)))
    report = add_animations(scene, anims, p)
    scene.source = MD5Report(file=str(p), joints=len(md5.joint_names), meshes=len(md5.meshes),
                             commandline=md5.commandline, animations=report, changes=MD5Report.skipped(report))
    return scene


def accepts_dir(folder: Path) -> bool:
    return any(p.suffix.lower() == ".md5mesh" for p in folder.iterdir())


def _options() -> dict[str, Any]:
    return {"animations": "load every fitting .md5anim beside the mesh (default True)",
            "scale": "scale of the root node, file units to scene units (default 1)"}


FORMAT = Format("md5", (".md5mesh", ".md5anim"), sniff=sniff, load=load, accepts_dir=accepts_dir,
                description="Doom 3 MD5 (.md5mesh + .md5anim)", options=_options())
