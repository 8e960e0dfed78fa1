"""Quake 3 ``.md3`` writer: any animated Scene baked into frames (``animkit.io.quake.bake``).

Layout (docs/formats.md section 4, ioq3's ``qfiles.h``): the 108-byte header,
one frame record per frame (bounds, origin 0, radius, name), the tags frame by
frame, then one surface per mesh instance (its header, one shader naming the
texture, triangles clockwise, texture coordinates, and per frame the int16
positions in 1/64 units with lat/long normals).  Normals are encoded with the
exact inverse of the renderer's decoder (``round(angle * 256 / 2 pi)``, where
id's tools use 255/360 and shrink every angle a little), so axis normals come
back exactly.  Tags: nodes named ``tag_*`` (or MD3 tags read from a file, or
the ones asked for), their origin and axis rows per frame.

Limits (``qfiles.h``): 1024 frames, 16 tags, 32 surfaces, 4096 vertices and
8192 triangles per surface, 63-character names, positions within +-512 units
(int16 / 64); ``FormatLimitError`` names the one passed.  ioq3's renderer also
refuses surfaces of 1000 vertices or 2000 triangles or more
(SHADER_MAX_VERTEXES / SHADER_MAX_INDEXES): that gives a warning.  A round trip
is exact to 1/128 unit per axis (half a step).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from animkit.errors import FormatLimitError
from animkit.io.quake.bake import QuakeBake, Surface, bake_quake
from animkit.io.quake.md3 import (
    FRAME,
    HEADER,
    MAGIC,
    MAX_FRAMES,
    MAX_SURFACES,
    MAX_TAGS,
    MAX_TRIANGLES,
    MAX_VERTS,
    SHADER,
    SURFACE,
    TAG,
    VERSION,
    XYZ_NORMAL,
    XYZ_SCALE,
)
from animkit.scene.model import Scene

IOQ3_MAX_VERTS, IOQ3_MAX_TRIANGLES = 1000, 2000
MAX_NAME = 63


def encode_normals(normals: np.ndarray) -> np.ndarray:
    """(...,) uint16 lat << 8 | lng of unit normals, the inverse of tr_surface.c's decoder."""
    n = np.asarray(normals, dtype=np.float64)
    step = 256.0 / (2.0 * np.pi)
    lat = np.rint(np.arctan2(n[..., 1], n[..., 0]) * step).astype(np.int64) % 256
    lng = np.rint(np.arccos(np.clip(n[..., 2], -1.0, 1.0)) * step).astype(np.int64) % 256
    return ((lat << 8) | lng).astype(np.uint16)


def _name(text: str, what: str) -> bytes:
    raw = text.encode("latin-1", "replace")
    if len(raw) > MAX_NAME:
        raise FormatLimitError(f"MD3 {what} {text!r} is longer than {MAX_NAME} characters")
    return raw


def check_limits(baked: QuakeBake) -> None:
    """FormatLimitError naming the first Quake 3 limit passed; a warning past ioq3's renderer limits."""
    counts = (("frames", baked.num_frames, MAX_FRAMES, "lower --fps or pick one --animation"),
              ("tags", len(baked.tags), MAX_TAGS, "name fewer tag_ nodes"),
              ("surfaces", len(baked.surfaces), MAX_SURFACES, "merge meshes"))
    for what, n, limit, hint in counts:
        if n > limit:
            raise FormatLimitError(f"MD3 holds at most {limit} {what} (Quake 3's qfiles.h); this model has {n}: {hint}")
    if not baked.surfaces:
        raise FormatLimitError("MD3 needs at least one surface (assimp refuses files without); this model has no mesh")
    for s in baked.surfaces:
        nv, nt = s.positions.shape[1], s.triangles.shape[0]
        for what, n, limit in (("vertices", nv, MAX_VERTS), ("triangles", nt, MAX_TRIANGLES)):
            if n > limit:
                raise FormatLimitError(f"MD3 surface {s.name!r} has {n} {what}; the format holds {limit}")
        if nv >= IOQ3_MAX_VERTS or nt >= IOQ3_MAX_TRIANGLES:
            warnings.warn(f"MD3 surface {s.name!r} has {nv} vertices / {nt} triangles: ioq3's renderer refuses "
                          f"{IOQ3_MAX_VERTS} / {IOQ3_MAX_TRIANGLES} or more (other readers load it)", stacklevel=3)
        reach = float(np.abs(s.positions).max(initial=0.0))
        if reach / XYZ_SCALE > 32767:
            raise FormatLimitError(f"MD3 positions reach {reach:.4g} units; int16 / 64 holds +-512: pass a smaller scale")


def encode_surface(s: Surface, num_frames: int) -> bytes:
    """One surface: header, shader, triangles, st, xyz + normals of every frame (offsets from its start)."""
    nv, nt = s.positions.shape[1], s.triangles.shape[0]
    shader = np.zeros(1, SHADER)
    shader["name"] = _name(s.texture, "shader name")
    st = (s.uvs if s.uvs is not None else np.zeros((nv, 2))).astype("<f4")
    xyz = np.zeros((num_frames, nv), XYZ_NORMAL)
    xyz["xyz"] = np.rint(s.positions / XYZ_SCALE)
    xyz["normal"] = encode_normals(s.normals)
    blocks = [shader.tobytes(), s.triangles.astype("<i4").tobytes(), st.tobytes(), xyz.tobytes()]
    ofs = np.cumsum([SURFACE.itemsize] + [len(b) for b in blocks])
    head = np.zeros(1, SURFACE)
    values = {"ident": MAGIC, "name": _name(s.name, "surface name"), "num_frames": num_frames, "num_shaders": 1,
              "num_verts": nv, "num_triangles": nt, "ofs_shaders": ofs[0], "ofs_triangles": ofs[1],
              "ofs_st": ofs[2], "ofs_xyznormals": ofs[3], "ofs_end": ofs[4]}
    for key, value in values.items():
        head[key] = value
    return head.tobytes() + b"".join(blocks)


def frames_block(baked: QuakeBake) -> bytes:
    """Frame records: bounds over every surface, origin 0, radius from it, the frame's name."""
    pos = np.concatenate([s.positions for s in baked.surfaces], axis=1)
    frames = np.zeros(baked.num_frames, FRAME)
    if pos.shape[1]:
        frames["mins"], frames["maxs"] = pos.min(axis=1), pos.max(axis=1)
        frames["radius"] = np.linalg.norm(pos, axis=-1).max(axis=1)
    frames["name"] = [n.encode("latin-1")[:15] for n in baked.frame_names]
    return frames.tobytes()


def tags_block(baked: QuakeBake) -> bytes:
    """Tags frame-major: tag t of frame f at f * numTags + t."""
    tags = np.zeros((baked.num_frames, len(baked.tags)), TAG)
    for t, (name, (origins, axes)) in enumerate(baked.tags.items()):
        tags["name"][:, t] = _name(name, "tag name")
        tags["origin"][:, t], tags["axis"][:, t] = origins, axes
    return tags.tobytes()


def encode(baked: QuakeBake, name: str = "") -> bytes:
    """The bytes of an .md3 holding ``baked``."""
    check_limits(baked)
    blocks = [frames_block(baked), tags_block(baked)] + [encode_surface(s, baked.num_frames) for s in baked.surfaces]
    ofs = np.cumsum([HEADER.itemsize] + [len(b) for b in blocks])
    header = np.zeros(1, HEADER)
    values = {"ident": MAGIC, "version": VERSION, "name": _name(name, "model name"), "num_frames": baked.num_frames,
              "num_tags": len(baked.tags), "num_surfaces": len(baked.surfaces), "ofs_frames": ofs[0],
              "ofs_tags": ofs[1], "ofs_surfaces": ofs[2], "ofs_end": ofs[-1]}
    for key, value in values.items():
        header[key] = value
    return header.tobytes() + b"".join(blocks)


def save(scene: Scene, path: str | os.PathLike[str], fps: float = 15.0, animations: list[str] | None = None,
         scale: float = 1.0, tags: dict[str, str] | None = None, force: bool = True) -> QuakeBake:
    """Bake ``scene`` at ``fps`` (every clip, or ``animations``) and write it as an .md3 (atomically).

    scale : Quake units per scene unit; tags : extra node name -> tag name.
    Returns what was baked.
    """
    from animkit.io.atomic import atomic_bytes

    baked = bake_quake(scene, fps, animations, scale, tags)
    atomic_bytes(Path(path), encode(baked, Path(path).stem), force=force)
    return baked
