"""Quake 2 ``.md2`` models: every frame, as vertex animation.

Spec: id Software's Quake 2 source (``qcommon/qfiles.h`` dmdl_t, ``ref_gl/gl_model.c``
Mod_LoadAliasModel, ``ref_gl/gl_mesh.c`` frame lerp) and assimp's MD2 loader; the
format page is docs/formats/md2.md.

Supported: the header validated field by field against the file size, skins (64-byte
names, resolved inside the model's tree), texture coordinates (pixels / skin size),
triangles with separate position and texture indices unified into render vertices,
every frame (scale, translate, name, packed vertices, normals from the 162-entry
table), frames grouped into named clips by their names at Quake 2's 10 frames per
second (both overridable).  Not read: the GL command list (the triangle list is
complete without it); skins are not decoded (PCX images are only named).

Scene: one root node (turning Quake's Z-up into +Y up as assimp does, then facing the model
+Z as glTF assets face) holding one mesh
whose base positions are frame 0 and whose morph targets are every frame's
displacement from it (``target_names`` = frame names; a load decodes frame 0 only, the
targets when first read); each clip is an Animation
with a one-hot ``weights`` channel, LINEAR (Quake 2's lerp) unless
``interpolation="STEP"`` (frame animation).  Triangles are reversed to the Scene's
counter-clockwise front faces (Quake 2 draws clockwise ones).

Writing: ``animkit.io.quake.md2_write`` (``animkit.save(scene, "x.md2", fps=10)``)
bakes any animated Scene into frames.
"""

from __future__ import annotations

import math
import os
import struct
from dataclasses import dataclass
from functools import partial
from itertools import accumulate, groupby, repeat
from operator import itemgetter, sub
from pathlib import Path
from typing import Any, cast

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath
from animkit.io.binary import read_array
from animkit.io.quake.common import IMAGE_EXTENSIONS, QUAKE_TO_GLTF, Clip, memory_comparison, read_header, weights_samplers
from animkit.io.quake.normals import ANORMS_BYTE
from animkit.io.quake.skins import Textures, tree_root
from animkit.io.report import MD2Report, MemoryComparison, QuakeClip
from animkit.scene.model import (
    MESH_MADE,
    NODES_MADE,
    Animation,
    Channel,
    Interpolation,
    Material,
    Mesh,
    MorphSource,
    Node,
    Sampler,
    Scene,
    instances,
)

try:
    from animkit import _native as _built
except ImportError:  # not built: the NumPy / Python passes run
    _built = None
_NATIVE: Any = _built if _built is not None and not native_disabled() and hasattr(_built, "md2_clip_bases") else None
"""animkit._native where built with md2_clip_bases (and ANIMKIT_NO_NATIVE unset at import), else None."""

MAGIC = b"IDP2"
VERSION = 8
FPS = 10.0  # Quake 2 advances one model frame per 0.1 s server frame (g_local.h FRAMETIME)

HEADER = np.dtype([
    ("ident", "S4"), ("version", "<i4"), ("skinwidth", "<i4"), ("skinheight", "<i4"),
    ("framesize", "<i4"), ("num_skins", "<i4"), ("num_xyz", "<i4"), ("num_st", "<i4"),
    ("num_tris", "<i4"), ("num_glcmds", "<i4"), ("num_frames", "<i4"), ("ofs_skins", "<i4"),
    ("ofs_st", "<i4"), ("ofs_tris", "<i4"), ("ofs_frames", "<i4"), ("ofs_glcmds", "<i4"),
    ("ofs_end", "<i4"),
])
ST = np.dtype([("s", "<i2"), ("t", "<i2")])
TRIANGLE = np.dtype([("xyz", "<i2", 3), ("st", "<i2", 3)])
FRAME_HEAD = 40  # f32 scale[3], f32 translate[3], char name[16]
_HEADER_FIELDS = (HEADER.names or ())[1:]
_REACH = float(np.finfo(np.float32).max) / 2
_HEADER_INTS = struct.Struct(f"<{len(_HEADER_FIELDS)}i")  # the header's int32 fields after ident, as HEADER reads them

# (count field, offset field, element size) of every block
_BLOCKS = (("num_skins", "ofs_skins", 64), ("num_st", "ofs_st", 4), ("num_tris", "ofs_tris", 12),
           ("num_frames", "ofs_frames", None), ("num_glcmds", "ofs_glcmds", 4))


@dataclass
class MD2File:
    """An .md2 in its own terms.

    st : (S, 2) int16 pixels; tris : (T,) TRIANGLE records; scale, translate :
    (F, 3) float32; packed : (F, V, 4) uint8 (x, y, z, lightnormalindex).
    """

    header: dict[str, int]
    skins: list[str]
    st: np.ndarray
    tris: np.ndarray
    scale: np.ndarray
    translate: np.ndarray
    names: list[str]
    packed: np.ndarray

    @property
    def num_frames(self) -> int:
        return int(self.packed.shape[0])

    def positions(self, vertices: np.ndarray | None = None, frames: slice = slice(None)) -> np.ndarray:
        """(F, V, 3) float32 decoded positions: packed * scale + translate (Quake units, Z up).

        ``vertices``: decode only these (V',) vertices, in that order; ``frames``: only these frames.  One batched
        matrix product per frame, ``[x, y, z, 1] @ [diag(scale); translate]``:
        the same float32 roundings as ``x * scale + translate`` (the other terms
        are exact zeros), without the slow 3-wide broadcast loops.
        """
        packed = self.packed[frames] if vertices is None else np.take(self.packed[frames], vertices, axis=1)
        homogeneous = packed.astype(np.float32)
        homogeneous[..., 3] = 1.0
        affine = np.zeros((packed.shape[0], 4, 3), np.float32)
        affine[:, [0, 1, 2], [0, 1, 2]] = self.scale[frames]
        affine[:, 3] = self.translate[frames]
        positions: np.ndarray = np.matmul(homogeneous, affine)
        return positions

    def normals(self, vertices: np.ndarray | None = None, frames: slice = slice(None)) -> np.ndarray:
        """(F, V, 3) float32 unit normals from the table (indices past 161 clamped); ``vertices``, ``frames`` as above."""
        index = self.packed[frames, :, 3]
        index = index if vertices is None else np.take(index, vertices, axis=1)
        return np.take(ANORMS_BYTE, index, axis=0)


def _field_offset(name: str) -> int:
    assert HEADER.fields is not None  # a structured dtype
    return int(HEADER.fields[name][1])


def parse_header(data: bytes, path: SourcePath = None) -> dict[str, int]:
    """The 68-byte header, each field checked against the limits and the file size."""
    if len(data) >= HEADER.itemsize and data[:4] == MAGIC:  # the usual case: one unpack, no record object
        hdr = dict(zip(_HEADER_FIELDS, _HEADER_INTS.unpack_from(data, 4), strict=True))
    else:  # raises what a file too short or of another kind deserves
        h = read_header(data, MAGIC, HEADER, "MD2", path)
        hdr = {name: int(h[name]) for name in _HEADER_FIELDS}

    def bad(name: str, why: str) -> FormatError:
        return FormatError(f"MD2 header {name} = {hdr[name]}: {why}", path, offset=_field_offset(name))

    if hdr["version"] != VERSION:
        raise bad("version", f"expected {VERSION}")
    for name in ("skinwidth", "skinheight", "num_xyz", "num_frames", "num_tris", "num_st"):
        if hdr[name] <= 0:
            raise bad(name, "must be positive (a model needs vertices, triangles, texture coordinates and frames)")
    for name in ("num_skins", "num_glcmds"):
        if hdr[name] < 0:
            raise bad(name, "negative count")
    if hdr["framesize"] < FRAME_HEAD + 4 * hdr["num_xyz"]:
        raise bad("framesize", f"smaller than the {FRAME_HEAD + 4 * hdr['num_xyz']} bytes {hdr['num_xyz']} vertices need")
    if hdr["ofs_end"] > len(data):
        raise bad("ofs_end", f"the file has only {len(data)} bytes (truncated)")
    for count, ofs, size in _BLOCKS:
        nbytes = hdr[count] * (hdr["framesize"] if size is None else size)
        if hdr[count] and (hdr[ofs] < HEADER.itemsize or hdr[ofs] + nbytes > len(data)):
            raise bad(ofs, f"{count} = {hdr[count]} needs {nbytes} bytes there, past the end ({len(data)} bytes)")
    return hdr


def _skins(data: bytes, hdr: dict[str, int], path: SourcePath) -> list[str]:
    raw = read_array(data, hdr["ofs_skins"], "S1", 64 * hdr["num_skins"], "skins", path).tobytes()
    names = []
    for i in range(hdr["num_skins"]):
        field = raw[64 * i:64 * (i + 1)]
        if b"\0" not in field:
            raise FormatError("skin name has no terminating NUL within 64 bytes", path, offset=hdr["ofs_skins"] + 64 * i)
        names.append(field.split(b"\0", 1)[0].decode("latin-1"))
    return names


def _triangles(data: bytes, hdr: dict[str, int], path: SourcePath) -> np.ndarray:
    tris = read_array(data, hdr["ofs_tris"], TRIANGLE, hdr["num_tris"], "triangles", path)
    index = tris.view(np.dtype("<i2")).reshape(-1, 6)  # xyz[3], st[3] per triangle
    if index.min() >= 0 and index[:, :3].max() < hdr["num_xyz"] and index[:, 3:].max() < hdr["num_st"]:
        return tris  # every index in range: three reductions; else the checks below find the first triangle out
    bad = np.any((tris["xyz"] < 0) | (tris["xyz"] >= hdr["num_xyz"]), axis=1)
    bad |= np.any((tris["st"] < 0) | (tris["st"] >= hdr["num_st"]), axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise FormatError(f"triangle {i} indexes {tris['xyz'][i].tolist()} / st {tris['st'][i].tolist()} outside "
                          f"{hdr['num_xyz']} vertices / {hdr['num_st']} texture coordinates",
                          path, offset=hdr["ofs_tris"] + TRIANGLE.itemsize * i)
    return tris


def parse(data: bytes, path: SourcePath = None) -> MD2File:
    """Bytes -> MD2File, every block read with one NumPy call; FormatError on any inconsistency."""
    hdr = parse_header(data, path)
    nf, nv, fs = hdr["num_frames"], hdr["num_xyz"], hdr["framesize"]
    block = read_array(data, hdr["ofs_frames"], np.dtype(np.uint8), nf * fs, "frames", path).reshape(nf, fs)
    head = np.ascontiguousarray(block[:, :24]).view("<f4").astype(np.float32)
    # every decoded position (0..255 * scale + translate) must be a finite float32
    with np.errstate(all="ignore"):  # inf and NaN are what this looks for
        size = np.abs(head.astype(np.float64))
        reach = size[:, :3] * 255.0 + size[:, 3:]  # inf or NaN where a scale or translate is not finite
        fine = bool(reach.max() < _REACH)  # NaN propagates through max and fails the comparison
        bad = None if fine else np.any(~(reach < _REACH), axis=1)
    if bad is not None:
        frame = int(np.argmax(bad))
        raise FormatError(f"frame {frame} has a non-finite or out-of-range scale or translate", path,
                          offset=hdr["ofs_frames"] + fs * frame)
    packed = block[:, FRAME_HEAD:FRAME_HEAD + 4 * nv].reshape(nf, nv, 4)
    st = read_array(data, hdr["ofs_st"], ST, hdr["num_st"], "texture coordinates", path)
    st = st.view(np.dtype("<i2")).reshape(-1, 2).astype(np.int16)  # (s, t) rows
    return MD2File(hdr, _skins(data, hdr, path), st, _triangles(data, hdr, path), head[:, :3], head[:, 3:],
                   frame_names(block[:, 24:40], block), packed)


def frame_names(fields: np.ndarray, frames: np.ndarray | None = None) -> list[str]:
    """(F, 16) uint8 char[16] fields -> their names: the bytes before the first NUL, as Latin-1.

    ``frames``: the (F, framesize) uint8 C-contiguous frame records holding ``fields`` at byte 24, where compiled
    read by one ``_native.latin1_names`` call (each field without its trailing NULs, as Latin-1): the names when
    none holds a NUL (one before other bytes).  Else the rows read as ``S16`` (NumPy drops trailing NULs) joined by
    NUL and split once: the names when no field holds a NUL before other bytes (the lengths then add up to the count
    of non-NUL bytes); else field by field.
    """
    if _NATIVE is not None and frames is not None and frames.flags.c_contiguous and frames.dtype == np.uint8:
        names: list[str] = _NATIVE.latin1_names(frames, frames.shape[1], FRAME_HEAD - 16, 16)
        if "\0" not in "".join(names):
            return names
    joined = b"\0".join(fields.view("S16").reshape(-1).tolist())
    if len(joined) - (fields.shape[0] - 1) == np.count_nonzero(fields):
        return joined.decode("latin-1").split("\0")
    text = fields.tobytes().decode("latin-1")
    width = fields.shape[1]
    return [text[i:i + width].split("\0", 1)[0] for i in range(0, len(text), width)]


# -- clips --------------------------------------------------------------------------------------

_DIGIT_CHARS = "0123456789"  # ASCII only, as a frame number is


def clip_base(frame_name: str) -> str:
    """A frame name without its frame number: ``stand01`` -> ``stand``, ``pain203`` -> ``pain2``.

    Three digits not starting with 0 are read as sequence digit + two-digit frame
    (Quake 2's pain1xx / death3xx convention), so the three pain and death
    sequences stay apart; ``run001`` is still ``run``.
    """
    name = frame_name.strip()
    prefix = name.rstrip(_DIGIT_CHARS)  # the frame number is the run of digits that ends the name
    if len(name) - len(prefix) == 3 and name[len(prefix)] != "0":
        prefix = name[:len(prefix) + 1]
    return prefix or name or "frames"


def clip_bases(names: list[str], compiled: bool | None = None) -> list[str]:
    """``[clip_base(n) for n in names]``: one C pass over a list of names where compiled (``_native.md2_clip_bases``;
    what it declines, and without it, the passes below), else the per-name steps as C-level passes over all the names
    (``map``): strip, cut the digits, then the three-digit and empty cases where there are any.  ``compiled``: None
    asks the C pass where built, False only the passes below."""
    if (_NATIVE is not None if compiled is None else compiled) and type(names) is list:
        bases: list[str] | None = _NATIVE.md2_clip_bases(names)
        if bases is not None:
            return bases
    stripped = list(map(str.strip, names))
    bases = list(map(str.rstrip, stripped, repeat(_DIGIT_CHARS)))
    digits = list(map(sub, map(len, stripped), map(len, bases)))
    if 3 in digits:
        for i in [i for i, d in enumerate(digits) if d == 3]:
            cut = len(bases[i])
            if stripped[i][cut] != "0":
                bases[i] = stripped[i][:cut + 1]
    if "" in bases:
        bases = [b or s or "frames" for b, s in zip(bases, stripped, strict=True)]
    return bases


def group_clips(names: list[str], fps: float = FPS) -> list[Clip]:
    """Runs of consecutive frames with the same ``clip_base`` -> Clips at ``fps``."""
    seen: dict[str, int] = {}
    clip_names, firsts, counts = [], [], []
    start = 0
    for base, run in groupby(clip_bases(names)):
        count = len(list(run))
        seen[base] = seen.get(base, 0) + 1
        clip_names.append(base if seen[base] == 1 else f"{base}_{seen[base]}")
        firsts.append(start)
        counts.append(count)
        start += count
    # Clip(name, first, count, 0, 1.0 / fps, False, fps) each, made in one ``instances`` call
    template = {"name": "", "first": 0, "count": 0, "loop": 0, "frame_s": 1.0 / fps, "reversed": False, "fps": fps}
    return instances(Clip, template, _CLIP_NAMES, (clip_names, firsts, counts))


def run_samplers(counts: list[int], num_frames: int, frame_s: float, interpolation: str) -> list[Sampler]:
    """``weights_samplers`` of clips that play runs of ``counts`` frames laid end to end from frame 0 (what
    ``group_clips`` makes: no loop, not reversed, one rate), element for element: the frames are one ``arange``,
    the times each run's steps times ``frame_s``."""
    bounds = list(accumulate(counts, initial=0))
    starts = np.repeat(np.array(bounds[:-1], np.float64), counts)  # each frame's run's first frame (exact integers)
    times = np.subtract(np.arange(num_frames, dtype=np.float64), starts) * frame_s
    frames = np.arange(num_frames, dtype=np.int32)
    cuts = list(zip(bounds[:-1], bounds[1:], strict=True))
    return Sampler.one_hot_many([times[a:b] for a, b in cuts], [frames[a:b] for a, b in cuts], num_frames,
                                cast(Interpolation, interpolation))


def _clips(names: list[str], fps: float, clips: Any, path: SourcePath) -> list[Clip]:
    if clips is None:
        return group_clips(names, fps)
    out = []
    for c in clips:
        clip = c if isinstance(c, Clip) else Clip(str(c[0]), int(c[1]), int(c[2]), 0, 1.0 / fps, False, fps)
        if clip.first < 0 or clip.count <= 0 or clip.first + clip.count > len(names):
            raise FormatError(f"clip {clip.name!r} frames {clip.first}+{clip.count} outside the {len(names)} frames", path)
        out.append(clip)
    return out


_CLIP_NAMES = ("name", "first", "count")
_MESH_STORED: dict[str, Any] = {**MESH_MADE[1], "_morph_source": None}
"""A Mesh's ``__dict__`` after ``__init__`` and ``set_morph_source``, in order."""
_MESH_NAMES = ("name", "positions", "indices", "normals", "uvs", "target_names", "material", "extras", "_morph_source")
_NODE_NAMES = ("name", "translation", "rotation", "scale", "mesh", "extras")
_ROW_NAMES = ("name", "first", "last", "frames", "loop", "fps", "reversed", "duration_s")
"""``Clip.info``'s keys, in order: the fields of a QuakeClip ``instances`` sets (its ``part`` stays None)."""
_QUAKE_CLIP_STORED: dict[str, Any] = {"name": "", "part": None, **dict.fromkeys(_ROW_NAMES[1:])}
_ANIMATION_NAMES = ("name", "samplers", "channels", "extras")
_ANIMATION_STORED: dict[str, Any] = dict.fromkeys(_ANIMATION_NAMES)
"""An Animation's ``__dict__`` in field order (``instances`` sets each field)."""


# -- Scene --------------------------------------------------------------------------------------


def render_mesh(md2: MD2File, name: str = "") -> Mesh:
    """Unify (position, texture) index pairs into render vertices; every frame as a morph target.

    Only frame 0 is decoded here (the base); the morph targets are a ``MorphSource``
    (``_morph_deltas``) decoded when first read, so a load costs frame 0 whatever the
    frame count.  The positions are finite by construction: ``parse`` checked every
    frame's scale and translate.
    """
    hdr = md2.header
    corners = md2.tris["xyz"].astype(np.int64) * hdr["num_st"] + md2.tris["st"]
    keys, inverse = unique_inverse(corners.reshape(-1), hdr["num_xyz"] * hdr["num_st"])
    xyz, st = keys // hdr["num_st"], keys % hdr["num_st"]
    base, base_normals = md2.positions(xyz, slice(0, 1))[0], md2.normals(xyz, slice(0, 1))[0]
    uvs = md2.st[st].astype(np.float32) / np.array([hdr["skinwidth"], hdr["skinheight"]], np.float32)
    indices = inverse.reshape(-1, 3)[:, [0, 2, 1]].astype(np.uint32, order="C")  # clockwise in Quake -> counter-clockwise
    # Mesh(name, base, indices, base_normals, uvs, material=0) then set_morph_source: every array is in its stored
    # form already ((V, 3) / (V, 2) float32 and (T, 3) uint32, C-contiguous), so made as ``__init__`` stores it
    source = MorphSource(md2.num_frames, partial(_morph_deltas, md2, xyz))
    extras = {"kind": "md2_frames", "source_vertex": xyz, "base_frame": 0}
    made: Mesh = instances(Mesh, _MESH_STORED, _MESH_NAMES, (
        [name], [base], [indices], [base_normals], [uvs], [list(md2.names)], [0], [extras], [source]))[0]
    return made


def unique_inverse(values: np.ndarray, bound: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(values, return_inverse=True)`` of (N,) int64 values in [0, bound), by one plain sort: each value
    shifted left past its position's bits and or-ed with the position (int32 when that fits, the cheaper sort),
    so the sorted array holds the sorted values and the permutation argsort would give (ties in position order)."""
    shift = max(int(values.shape[0] - 1).bit_length(), 1)
    if (bound << shift) > np.iinfo(np.int64).max:  # no room for the positions: NumPy's argsort
        keys, inverse = np.unique(values, return_inverse=True)
        return keys, inverse
    wide = np.dtype(np.int32) if (bound << shift) <= np.iinfo(np.int32).max else np.dtype(np.int64)
    packed = np.sort(np.left_shift(values.astype(wide), shift) | np.arange(values.shape[0], dtype=wide))
    ordered = packed >> shift
    first = np.empty(ordered.shape[0], bool)
    first[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=first[1:])
    inverse = np.empty(ordered.shape[0], np.intp)
    inverse[packed & ((1 << shift) - 1)] = np.cumsum(first) - 1
    return ordered[first].astype(np.int64), inverse


def _morph_deltas(md2: MD2File, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, V, 3) float32 position and normal displacements of the render vertices ``xyz`` from frame 0:
    the decoded frames themselves, frame 0 subtracted in place."""
    frames, normals = md2.positions(xyz), md2.normals(xyz)
    frames -= frames[0].copy()
    normals -= normals[0].copy()
    return frames, normals


def _suffix(name: str) -> str:
    """``Path(name).suffix`` of a file name (no separator in it), without making the Path."""
    dot = name.rfind(".")
    return name[dot:] if 0 < dot < len(name) - 1 else ""


def _materials(md2: MD2File, path: Path, skin: str | None) -> list[Material]:
    root = tree_root(path)
    names = [skin] if skin else list(md2.skins)
    if not names:  # no skin in the file: an image named after the model beside it, by convention
        stem = path.stem.lower()
        beside = sorted(n for n in os.listdir(path.parent)  # names (the suffix as Path(n).suffix gives it)
                        if n.lower().startswith(stem) and _suffix(n).lower() in IMAGE_EXTENSIONS)
        names = beside[:1]
    if not names:
        return []
    textures = Textures(root)
    return [textures.material(f"skin{i}", n) for i, n in enumerate(names)]


def to_scene(md2: MD2File, path: Path, fps: float = FPS, interpolation: str = "LINEAR",
             clips: Any = None, skin: str | None = None) -> Scene:
    """MD2File -> Scene (see the module docstring)."""
    if interpolation not in ("STEP", "LINEAR"):
        raise ValueError(f"interpolation must be STEP or LINEAR, not {interpolation!r}")
    mesh = render_mesh(md2, path.stem)
    materials = _materials(md2, path, skin)
    if not materials:
        mesh.material = None
    # Node(name=path.stem, rotation=QUAKE_TO_GLTF, mesh=0, extras=...), its arrays as __init__ stores them
    root = instances(Node, NODES_MADE[1], _NODE_NAMES, ([path.stem], [np.zeros(3)], [QUAKE_TO_GLTF], [np.ones(3)],
                                                        [0], [{"kind": "md2_model", "axes": "Quake Z-up"}]))[0]
    clip_list = _clips(md2.names, fps, clips, path)
    if clips is None:  # ``c.info()`` of clips that neither loop nor play reversed, at ``fps``
        rows = [{"name": c.name, "first": c.first, "last": c.first + c.count - 1, "frames": c.count, "loop": 0,
                 "fps": fps, "reversed": False, "duration_s": round(float(c.count - 1) * c.frame_s, 6)}
                for c in clip_list]
    else:
        rows = [c.info() for c in clip_list]
    samplers = (weights_samplers(clip_list, md2.num_frames, interpolation) if clips is not None else
                run_samplers([c.count for c in clip_list], md2.num_frames, 1.0 / fps, interpolation))
    n = len(clip_list)  # Animation(clip.name, [sampler], [Channel(0, 0, "weights")], extras={"clip": dict(row)}) each:
    channels = Channel.many([0] * n, [0] * n, ["weights"] * n)
    animations = instances(Animation, _ANIMATION_STORED, _ANIMATION_NAMES, (
        [c.name for c in clip_list], [[s] for s in samplers], [[c] for c in channels], [{"clip": dict(r)} for r in rows]))
    hdr = md2.header
    # [QuakeClip(**row) for row in rows], in one ``instances`` call of the rows' columns
    columns = tuple(map(list, zip(*map(itemgetter(*_ROW_NAMES), rows), strict=True))) if rows else ()
    table = instances(QuakeClip, _QUAKE_CLIP_STORED, _ROW_NAMES, columns) if rows else []
    report = MD2Report(
        file=str(path), frames=md2.num_frames, vertices_per_frame=hdr["num_xyz"], render_vertices=mesh.num_vertices,
        triangles=hdr["num_tris"], skin_size=f"{hdr['skinwidth']}x{hdr['skinheight']}",
        skins=", ".join(md2.skins) or "-", fps=fps, interpolation=interpolation, clips=table,
        memory=MemoryComparison(**memory_comparison(md2.num_frames * hdr["framesize"], md2.num_frames,
                                                    mesh.num_vertices)))
    return Scene(nodes=[root], meshes=[mesh], animations=animations, materials=materials, name=path.stem,
                 source_format="md2", extras={"md2_skins": list(md2.skins)}, source=report)


def load(path: str | os.PathLike[str], fps: float = FPS, interpolation: str = "LINEAR",
         clips: Any = None, skin: str | None = None) -> Scene:
    """Read an .md2 file.

    fps : frames per second of every clip (Quake 2: 10); interpolation : LINEAR
    (keyframe lerp) or STEP (frame animation); clips : None to group frames by
    name, or a list of (name, first_frame, num_frames) / Clip; skin : texture
    name to use instead of the file's skins.
    """
    p = Path(path)
    data = p.read_bytes()
    try:
        md2 = parse(data, p)
    except FormatError as exc:
        raise exc if exc.path else exc.with_path(p) from None
    return checked_finite(to_scene(md2, p, fps, interpolation, clips, skin), p, None if clips is not None else fps)


def checked_finite(scene: Scene, path: Path, fps: float | None = None) -> Scene:
    """``scene``, after ``animkit.load``'s check for NaN and infinity (the md2 format's ``checks_finite``), with the
    error that check gives.  Looked at: the key times, ``steps * frame_s`` (``fps``: the rate of clips grouped from
    the frame names, whose steps are 0 .. F - 1: their times are finite when ``F / fps`` is; None: clips given, so
    each sampler's times are looked at).  The rest is finite by construction or checked by ``parse``: positions
    (bytes times a checked scale plus a checked translate), normals (the table), texture coordinates (int16 over
    positive sizes), the root's transform, the empty one-hot values; the morph targets are pending."""
    from animkit.io.registry import nonfinite_error
    from animkit.scene.validate import finite_arrays, nonfinite

    num_frames = scene.meshes[0].num_morph_targets if scene.meshes else 0
    if fps is not None and math.isfinite(num_frames * (1.0 / fps)):
        return scene
    if fps is None and finite_arrays([smp.times for anim in scene.animations for smp in anim.samplers]):
        return scene
    bad = next(nonfinite(scene), None)  # names the array, as animkit.load does
    if bad is None:
        return scene
    raise nonfinite_error(f"non-finite numbers: {bad}", path)
