"""Autodesk FBX: binary 7.x (32- and 64-bit record offsets, zlib arrays) and ASCII 6.1 / 7.x.

Spec: no public one; the readers real files are written for (Blender's ``parse_fbx.py`` /
``import_fbx.py``, Assimp's FBX importer, three.js's FBXLoader) and Autodesk's FbxAnimCurveDef
reference.  The format page is ``docs/formats/fbx.md``.

Supported
    * binary (``binary``) and ASCII (``text``) files into one node tree (``tree``); hostile input
      gives a FormatError naming the byte offset (binary) or line (ASCII), zlib inflation is capped
      by each array's declared size and ``max_inflated_bytes`` in all, time is linear;
    * the object graph: objects, OO / OP connections, ``Definitions`` templates (``document``);
      FBX 6.x objects keyed by name, ``Connect`` links, ``Properties60``;
    * Models with the full transform: pre / post rotation, rotation order, rotation and scaling
      pivots and offsets, geometric transforms baked into the geometry only (``transform``);
    * GlobalSettings axes and UnitScaleFactor on the root node: +Y up, metres (``convert``);
    * meshes: polygons fanned (concave ones ear-clipped), normals, every UV set, colours and
      materials with every mapping and reference mode, split into glTF vertices (``geometry``);
    * skins from clusters (inverse bind ``inv(TransformLink) @ Transform``) and blend shapes as
      morph targets, in-between shapes each a target weighted by the channel's percent
      (``meshes``, ``inbetweens``); materials with colours and textures found inside the model's
      folder, embedded texture bytes kept (``materials``);
    * every AnimationStack with channels as a clip: constant / linear / cubic keys, Euler curves
      in the model's rotation order rebuilt as quaternion tracks within ``tolerance``, morph
      weights from DeformPercent (``animation``); the layers of a stack blended by BlendMode, Weight
      (animated too) and the rotation / scale accumulation modes, as ufbx does (``layers``);
    * FBX 6.x ``Takes`` (ASCII and binary) as stacks: linear, constant and cubic ``Key`` lists with
      explicit and automatic slopes, as ufbx reads them (``takes``).

Dropped, and counted in ``scene.source`` (an ``io.report.FBXReport``): blend shapes repeating a full weight of their
channel, polygons of fewer than 3 corners, cameras' and lights' optics (their nodes stay), 6.x Take channels other than a
Model's T / R / S, NURBS and other non-mesh geometry.

Options: ``tolerance`` (default 1e-5) of the animation resampling; ``max_inflated_bytes``
(default 1 GiB) for all zlib arrays together.

Pipeline: ``binary.parse_binary`` / ``text.parse_text`` (bytes -> FBXNode tree),
``document.read_document`` (the file's terms), ``convert.build_scene`` -> Scene.
"""

from __future__ import annotations

import os
from pathlib import Path

from animkit.errors import FormatError, SourcePath, UnsupportedFeatureError
from animkit.io.collada.animation import TOLERANCE
from animkit.io.fbx.binary import is_binary, parse_binary
from animkit.io.fbx.convert import build_scene
from animkit.io.fbx.document import Document, read_document
from animkit.io.fbx.text import is_ascii_fbx, parse_text
from animkit.io.fbx.tree import FBXNode
from animkit.io.registry import Format
from animkit.io.report import FBX_CHANGES, FBXReport, changes_from_counts
from animkit.scene.model import Scene

__all__ = ["FBXNode", "FORMAT", "Document", "from_bytes", "load", "parse", "read_document", "sniff"]


def sniff(head: bytes) -> bool:
    """Binary FBX magic, or ASCII text starting with an FBX comment or section."""
    return is_binary(head) or is_ascii_fbx(head)


def parse(data: bytes, path: SourcePath = None, max_inflated_bytes: int | None = None) -> Document:
    """The object graph of FBX bytes (binary or ASCII)."""
    if not data[:64].strip() and not data.strip():  # (the whole file copied only where it starts blank)
        raise FormatError("the file is empty", path, offset=0)
    binary = is_binary(data[:64])
    if binary:
        root, version = parse_binary(data, path, max_inflated_bytes)
    else:
        if data[:64].find(b"\0") >= 0 and not data.startswith(b";"):
            raise FormatError("binary data that is not a binary FBX file", path, offset=0)
        root, version = parse_text(data, path)
    if root.child("Objects") is None:
        raise FormatError("no Objects section", path, offset=0 if binary else None, line=None if binary else 1)
    return read_document(root, version, binary, path)


def from_bytes(data: bytes, path: str | os.PathLike[str] | None = None, tolerance: float = TOLERANCE,
               max_inflated_bytes: int | None = None) -> Scene:
    """A Scene from FBX bytes; ``path`` names the file in errors and locates its textures."""
    doc = parse(data, path, max_inflated_bytes)
    del data  # (the tree copies what it keeps but long raw arrays: where no one else holds the file's bytes, they
    # are freed before the build, whose arrays then reuse that memory in place of growing the heap)
    if 0 < doc.version < 6000:
        raise UnsupportedFeatureError(f"{path}: FBX version {doc.version} (before 6.0) is not supported")
    folder = Path(path).parent if path is not None else None
    objects = len(doc.objects)  # the file's own (6.x Takes add stacks and curves)
    try:
        scene, report = build_scene(doc, folder, tolerance)
    except MemoryError:  # pragma: no cover
        raise FormatError("the file's counts need more memory than is available", path) from None
    scene.source = FBXReport(file="" if path is None else str(path), version=doc.version, binary=doc.binary,
                             objects=objects, ticks_per_second=doc.ticks_per_second,
                             changes=changes_from_counts(report, FBX_CHANGES))
    return scene


def load(path: str | os.PathLike[str], tolerance: float = TOLERANCE, max_inflated_bytes: int | None = None) -> Scene:
    """Load a .fbx file (binary or ASCII)."""
    p = Path(path)
    scene = from_bytes(p.read_bytes(), p, tolerance, max_inflated_bytes)
    scene.name = p.stem
    return scene


FORMAT = Format(
    "fbx",
    (".fbx",),
    sniff=sniff,
    load=load,
    description="Autodesk FBX (binary 7.x, ASCII 6.1 / 7.x): meshes, skins, blend shapes, node animation, stacks",
    options={"tolerance": "largest matrix error of resampled animation (default 1e-5)",
             "max_inflated_bytes": "cap on all zlib arrays together, bytes (default 1 GiB)"},
)
