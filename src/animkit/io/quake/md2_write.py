"""Quake 2 ``.md2`` writer: any animated Scene baked into frames (``animkit.io.quake.bake``).

Layout (id's ``qfiles.h``; docs/formats/md2.md): the 68-byte header, one
skin name, texture coordinates in skin pixels, triangles (clockwise, position and
texture indices the same), the frames (scale and translate so that each frame's
box spans the bytes 0..255 per axis, the nearest of the 162 table normals by
dot product, 16-byte names) and the GL command list (one 3-vertex fan per
triangle, then 0), which Quake 2's renderer draws from and which puts bytes
after the frames, as assimp's header check wants.

Limits (Quake 2's ``qfiles.h``; Quake 2 refuses files past them, assimp only
warns): 2048 vertices, 4096 triangles, 512 frames, 480 pixels of skin height,
63-character skin names; ``FormatLimitError`` names the one passed.  All mesh
instances are merged into the one mesh MD2 holds.  The quantisation step of a
frame is its box size / 255 per axis: a round trip is exact to half of that.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from animkit.errors import FormatLimitError, LossyConversionWarning
from animkit.io.quake.bake import QuakeBake, bake_quake
from animkit.io.quake.md2 import HEADER, MAGIC, ST, TRIANGLE, VERSION
from animkit.io.quake.normals import ANORMS
from animkit.scene.model import Scene

MAX_VERTS, MAX_TRIANGLES, MAX_FRAMES, MAX_SKIN_HEIGHT, MAX_SKINNAME = 2048, 4096, 512, 480, 64
DEFAULT_SKIN = (256, 256)


def check_limits(num_vertices: int, num_triangles: int, num_frames: int) -> None:
    """FormatLimitError naming the first Quake 2 limit passed."""
    for what, n, limit, hint in (("vertices", num_vertices, MAX_VERTS, "simplify the mesh"),
                                 ("triangles", num_triangles, MAX_TRIANGLES, "simplify the mesh"),
                                 ("frames", num_frames, MAX_FRAMES, "lower --fps or pick one --animation")):
        if n > limit:
            raise FormatLimitError(f"MD2 holds at most {limit} {what} (Quake 2's qfiles.h); this model has {n}: {hint}")
        if n == 0:
            raise FormatLimitError(f"MD2 needs at least one of the {what}; this model has none")


def nearest_normal(normals: np.ndarray) -> np.ndarray:
    """(...,) uint8 index of the table normal with the largest dot product with each unit normal."""
    index: np.ndarray = np.argmax(np.asarray(normals) @ ANORMS.T, axis=-1).astype(np.uint8)
    return index


def pack_frames(positions: np.ndarray, normals: np.ndarray, names: list[str]) -> bytes:
    """Frames as stored: per frame scale[3], translate[3], name[16], then (x, y, z, normal) bytes per vertex."""
    lo, hi = positions.min(axis=1), positions.max(axis=1)  # (F, 3)
    scale = np.where(hi > lo, (hi - lo) / 255.0, 1.0).astype(np.float32)
    translate = lo.astype(np.float32)
    packed = np.rint((positions - translate[:, None].astype(np.float64)) / scale[:, None].astype(np.float64))
    verts = np.empty(positions.shape[:2] + (4,), np.uint8)
    verts[..., :3] = np.clip(packed, 0, 255)
    verts[..., 3] = nearest_normal(normals)
    head = np.zeros(len(names), np.dtype([("scale", "<f4", 3), ("translate", "<f4", 3), ("name", "S16")]))
    head["scale"], head["translate"] = scale, translate
    head["name"] = [n.encode("latin-1")[:15] for n in names]
    return b"".join(h.tobytes() + v.tobytes() for h, v in zip(head, verts, strict=True))


def glcmds(num_triangles: int, uvs: np.ndarray, triangles: np.ndarray) -> bytes:
    """One fan of 3 per triangle: -3, then (s, t, vertex) for each corner; 0 ends the list."""
    rec = np.dtype([("s", "<f4"), ("t", "<f4"), ("index", "<i4")])
    fan = np.zeros((num_triangles, 3), rec)
    fan["s"], fan["t"], fan["index"] = uvs[triangles, 0], uvs[triangles, 1], triangles
    out = np.empty(num_triangles, np.dtype([("count", "<i4"), ("corners", rec, 3)]))
    out["count"], out["corners"] = -3, fan
    return out.tobytes() + np.int32(0).tobytes()


def _skin(texture: str) -> list[str]:
    if not texture:
        return []
    if len(texture.encode("latin-1", "replace")) >= MAX_SKINNAME:
        warnings.warn(f"skin name {texture!r} is longer than MD2's 63 characters; written without a skin",
                      LossyConversionWarning, stacklevel=3)
        return []
    return [texture]


def encode(baked: QuakeBake, skin_size: tuple[int, int] = DEFAULT_SKIN) -> bytes:
    """The bytes of an .md2 holding ``baked`` (its surfaces merged into one mesh)."""
    offsets = np.cumsum([0] + [s.positions.shape[1] for s in baked.surfaces])
    positions = np.concatenate([s.positions for s in baked.surfaces], axis=1)
    normals = np.concatenate([s.normals for s in baked.surfaces], axis=1)
    triangles = np.concatenate([s.triangles + o for s, o in zip(baked.surfaces, offsets, strict=False)])
    uvs = np.concatenate([s.uvs if s.uvs is not None else np.zeros((s.positions.shape[1], 2))
                          for s in baked.surfaces]).astype(np.float64)
    nv, nt, nf = positions.shape[1], triangles.shape[0], positions.shape[0]
    check_limits(nv, nt, nf)
    width, height = skin_size
    if height > MAX_SKIN_HEIGHT:
        raise FormatLimitError(f"MD2 skins are at most {MAX_SKIN_HEIGHT} pixels high (Quake 2); asked for {height}")
    skins = _skin(next((s.texture for s in baked.surfaces if s.texture), ""))
    st = np.zeros(nv, ST)
    st["s"], st["t"] = np.rint(uvs[:, 0] * width), np.rint(uvs[:, 1] * height)
    tris = np.zeros(nt, TRIANGLE)
    tris["xyz"] = tris["st"] = triangles
    blocks = [b"".join(s.encode("latin-1").ljust(64, b"\0") for s in skins), st.tobytes(), tris.tobytes(),
              pack_frames(positions, normals, baked.frame_names), glcmds(nt, uvs, triangles)]
    ofs = np.cumsum([HEADER.itemsize] + [len(b) for b in blocks])
    header = np.zeros(1, HEADER)
    values = {"ident": MAGIC, "version": VERSION, "skinwidth": width, "skinheight": height,
              "framesize": 40 + 4 * nv, "num_skins": len(skins), "num_xyz": nv, "num_st": nv, "num_tris": nt,
              "num_glcmds": len(blocks[4]) // 4, "num_frames": nf, "ofs_skins": ofs[0], "ofs_st": ofs[1],
              "ofs_tris": ofs[2], "ofs_frames": ofs[3], "ofs_glcmds": ofs[4], "ofs_end": ofs[5]}
    for key, value in values.items():
        header[key] = value
    return header.tobytes() + b"".join(blocks)


def save(scene: Scene, path: str | os.PathLike[str], fps: float = 10.0, animations: list[str] | None = None,
         scale: float = 1.0, skin_size: tuple[int, int] = DEFAULT_SKIN, force: bool = True) -> QuakeBake:
    """Bake ``scene`` at ``fps`` (every clip, or ``animations``) and write it as an .md2 (atomically).

    scale : Quake units per scene unit.  Returns what was baked (its frames are
    what a reader should get back, within the quantisation step).
    """
    from animkit.io.atomic import atomic_bytes

    baked = bake_quake(scene, fps, animations, scale)
    atomic_bytes(Path(path), encode(baked, skin_size), force=force)
    return baked
