"""FBX ``Material`` / ``Texture`` / ``Video`` -> ``Material`` [T-FBX, A-FBXMAT].

Colours: ``DiffuseColor`` (else ``Diffuse``) with alpha ``Opacity`` (else 1 - ``TransparencyFactor``
when a ``TransparentColor`` or factor is given, else 1), ``SpecularColor``, ``EmissiveColor``,
``AmbientColor``, ``Shininess`` / ``ShininessExponent``.  Textures: each ``Texture`` connected to
the material by a property (``DiffuseColor`` -> ``diffuse``, ``NormalMap`` -> ``normal`` ...),
named as the file gives it (``RelativeFilename``, else ``FileName``); the file is looked for only
inside the model's folder (``animkit.io.paths.resolve_inside``: ``..`` and absolute paths are
reduced to their file name).  Embedded ``Video/Content`` (binary bytes, or base64 in ASCII) is kept
in ``extras["embedded_textures"][slot]`` = ``{"name", "mime_type", "data"}``; nothing is written.
"""

from __future__ import annotations

import base64
import binascii
from pathlib import Path
from typing import Any

import numpy as np

from animkit.io.fbx.document import Document, Obj
from animkit.io.numtext import base64_strict
from animkit.io.paths import Listings, resolve_inside
from animkit.scene.model import Material

SLOTS = {"DiffuseColor": "diffuse", "Diffuse": "diffuse", "NormalMap": "normal", "Bump": "bump",
         "SpecularColor": "specular", "EmissiveColor": "emissive", "TransparentColor": "opacity",
         "ReflectionColor": "reflection", "ShininessExponent": "shininess", "AmbientColor": "ambient",
         "Maya|TEX_color_map": "diffuse", "Maya|TEX_normal_map": "normal", "Maya|TEX_ao_map": "occlusion"}
MIME = {b"\x89PNG": "image/png", b"\xff\xd8\xff": "image/jpeg", b"BM": "image/bmp", b"DDS ": "image/vnd-ms.dds"}


def _color(m: Obj, *names: str) -> np.ndarray | None:
    for name in names:
        vals = m.props.get(name)
        if vals and len(vals) >= 3 and all(isinstance(v, (int, float)) for v in vals[:3]):
            return np.maximum(np.array(vals[:3], np.float64), 0.0)  # (np.clip(.., 0.0, None)'s own call)
    return None


def _number(m: Obj, *names: str) -> float | None:
    for name in names:
        v = m.prop(name)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return float(v)
    return None


def _text(node: Any, name: str) -> str:
    c = node.child(name)
    v = c.scalar("") if c is not None else ""
    return v if isinstance(v, str) else ""


def _content(video: Obj) -> bytes | None:
    c = video.node.child("Content")
    if c is None:
        return None
    raw = [p for p in c.props if isinstance(p, (bytes, str))]
    if not raw:
        return None
    if isinstance(raw[0], bytes):
        return raw[0] or None
    text = [p for p in raw if isinstance(p, str)]  # ASCII Content: base64 in strings (a stray raw value is not text)
    joined = "".join(text)
    data = base64_strict(joined)
    if data is None:  # blanks, line breaks or anything unusual: the reference decoder skips or refuses them
        try:
            data = base64.b64decode(joined, validate=False)
        except (binascii.Error, ValueError):
            return None
    return data or None


def make_material(doc: Document, m: Obj, folder: Path | None, listings: Listings | None = None) -> Material:
    """The Material of ``m``; ``listings``: the folder listings of this load's texture look-ups (one made here by default)."""
    diffuse = _color(m, "DiffuseColor", "Diffuse")
    opacity = _number(m, "Opacity")
    if opacity is None and "TransparencyFactor" in m.props and _color(m, "TransparentColor") is not None:
        opacity = 1.0 - (_number(m, "TransparencyFactor") or 0.0)
    base = np.ones(4)
    if diffuse is not None:
        base[:3] = diffuse
    base[3] = 1.0 if opacity is None else min(max(opacity, 0.0), 1.0)
    mat = Material(m.name, base, ambient=_rgba(_color(m, "AmbientColor", "Ambient")),
                   specular=_rgba(_color(m, "SpecularColor", "Specular")),
                   emissive=_rgba(_color(m, "EmissiveColor", "Emissive")),
                   shininess=_number(m, "Shininess", "ShininessExponent"),
                   extras={"kind": "fbx_material", "shading": str(m.prop("ShadingModel", ""))})
    for tex, prop in doc.kids(m.id, "Texture"):
        slot = SLOTS.get(prop or "DiffuseColor", (prop or "").lower())
        if slot in mat.textures:
            continue
        _attach(doc, mat, slot, tex, folder, listings)
    return mat


def _rgba(c: np.ndarray | None) -> np.ndarray | None:
    if c is None:
        return None
    out = np.empty(4)  # (np.append(c, 1.0)'s values)
    out[:3] = c
    out[3] = 1.0
    return out


def _attach(doc: Document, mat: Material, slot: str, tex: Obj, folder: Path | None, listings: Listings | None) -> None:
    relative, absolute = _text(tex.node, "RelativeFilename"), _text(tex.node, "FileName") or _text(tex.node, "Filename")
    videos = [v for v, _ in doc.kids(tex.id, "Video")]
    for v in videos:
        relative = relative or _text(v.node, "RelativeFilename")
        absolute = absolute or _text(v.node, "Filename") or _text(v.node, "FileName")
    name = relative or absolute
    if not name:
        return
    mat.textures[slot] = name
    if folder is not None:
        listings = Listings() if listings is None else listings
        found = resolve_inside(folder, relative, listings=listings) if relative else None
        found = found or (resolve_inside(folder, absolute, listings=listings) if absolute else None)
        if found is not None:
            mat.texture_paths[slot] = str(found)
    for v in videos:
        if v.id not in doc.contents:  # decoded once: every Texture and Material naming the Video shares the bytes
            doc.contents[v.id] = _content(v)
        data = doc.contents[v.id]
        if data is not None:
            mime = next((t for magic, t in MIME.items() if data.startswith(magic)), "application/octet-stream")
            mat.extras.setdefault("embedded_textures", {})[slot] = {"name": name, "mime_type": mime, "data": data}
            break
