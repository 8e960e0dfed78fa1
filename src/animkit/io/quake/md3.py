"""Quake 3 ``.md3`` models and (with ``animkit.io.quake.player``) players built from parts.

Spec: ioquake3 ``code/qcommon/qfiles.h`` (md3Header_t, md3Frame_t, md3Tag_t,
md3Surface_t), ``renderergl1/tr_model.c`` (R_LoadMD3, R_LerpTag) and
``tr_surface.c`` (lat/long normals), and assimp's MD3 loader; the format page is
docs/formats/md3.md.

Supported: every frame of every surface (int16 positions / 64, lat/long normals),
frame bounds, tags per frame, several surfaces, shaders (resolved through the
tree's ``scripts/*.shader`` or as image names with .tga/.jpg fallback), tag-only
files (no surfaces) and surfaces with 0 vertices.  A folder with ``lower.md3``,
``upper.md3``, ``head.md3`` and ``animation.cfg`` is a Quake 3 player (see
``animkit.io.quake.player``; ``player_animation`` combines a legs and a torso clip).
Not read: the per-surface ``numSkins`` field (unused by ioq3), LOD switching at run
time (pick a LOD with ``lod=``).

Scene of one file: a root node turning Quake's Z-up into +Y up (facing +Z), a part node (its
extras hold the frame bounds: ``frame_mins`` / ``frame_maxs`` / ``frame_origin`` (F, 3),
``frame_radius`` (F,)), under it one node per
surface (a Mesh whose morph targets are every frame's displacement from frame 0)
and one child node per tag (translation / rotation keys per frame).  With more
than one frame there is one Animation ``frames`` playing them all at ``fps``.
Triangles are reversed to counter-clockwise front faces (Quake 3 culls GL_FRONT).

Writing: ``animkit.io.quake.md3_write`` (``animkit.save(scene, "x.md3", fps=15)``)
bakes any animated Scene into frames, with tags.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.binary import check_range, read_array, read_file
from animkit.io.paths import as_path
from animkit.io.quake import tags as _tags
from animkit.io.quake.common import QUAKE_TO_GLTF, Clip, memory_comparison, read_header, weights_sampler
from animkit.io.quake.normals import latlong_normals, latlong_rows
from animkit.io.quake.skins import Textures, surface_key, tree_root
from animkit.io.quake.tags import TAG_MAX_STEP_DEG, part_tag_samplers, tag_rotations
from animkit.io.report import MD3Report, MemoryComparison, QuakeClip, QuakeSurface
from animkit.scene.model import MESH_MADE, Animation, Channel, Mesh, MorphSource, Node, Sampler, Scene, instances
from animkit.scene.validate import finite_arrays

try:
    from animkit import _native
except ImportError:  # not built: the NumPy path runs (``tags.COMPILED`` is then False)
    _native = None

MAGIC = b"IDP3"
VERSION = 15
XYZ_SCALE = 1.0 / 64.0
MAX_FRAMES, MAX_TAGS, MAX_SURFACES, MAX_SHADERS = 1024, 16, 32, 256
MAX_VERTS, MAX_TRIANGLES = 4096, 8192
FPS = 15.0  # a single .md3 carries no rate; Quake 3 players set theirs in animation.cfg

HEADER = np.dtype([
    ("ident", "S4"), ("version", "<i4"), ("name", "S64"), ("flags", "<i4"), ("num_frames", "<i4"),
    ("num_tags", "<i4"), ("num_surfaces", "<i4"), ("num_skins", "<i4"), ("ofs_frames", "<i4"),
    ("ofs_tags", "<i4"), ("ofs_surfaces", "<i4"), ("ofs_end", "<i4"),
])
FRAME = np.dtype([("mins", "<f4", 3), ("maxs", "<f4", 3), ("origin", "<f4", 3), ("radius", "<f4"), ("name", "S16")])
TAG = np.dtype([("name", "S64"), ("origin", "<f4", 3), ("axis", "<f4", (3, 3))])
SURFACE = np.dtype([
    ("ident", "S4"), ("name", "S64"), ("flags", "<i4"), ("num_frames", "<i4"), ("num_shaders", "<i4"),
    ("num_verts", "<i4"), ("num_triangles", "<i4"), ("ofs_triangles", "<i4"), ("ofs_shaders", "<i4"),
    ("ofs_st", "<i4"), ("ofs_xyznormals", "<i4"), ("ofs_end", "<i4"),
])
SHADER = np.dtype([("name", "S64"), ("index", "<i4")])
HEADER_STRUCT, SURFACE_STRUCT = struct.Struct("<4si64s9i"), struct.Struct("<4s64s10i")
"""HEADER and SURFACE as struct formats: one unpack gives every field as a Python int."""
HEADER_INTS = tuple(n for n in HEADER.names or () if n not in ("ident", "name"))
SURFACE_INTS = tuple(n for n in SURFACE.names or () if n not in ("ident", "name"))
XYZ_NORMAL = np.dtype([("xyz", "<i2", 3), ("normal", "<u2")])
_I4, _F4 = np.dtype("<i4"), np.dtype("<f4")
CCW = np.array([0, 2, 1])
"""A triangle's corners in counter-clockwise order (Quake 3's are clockwise)."""
SURFACE_SIZE, HEADER_SIZE, FRAME_SIZE, TAG_SIZE = SURFACE.itemsize, HEADER.itemsize, FRAME.itemsize, TAG.itemsize
FRAME_NAME_OFFSET = FRAME.itemsize - 16
"""Where a FRAME record's name (its last field, char[16]) starts."""
_SCALE = np.float32(XYZ_SCALE)
SURFACE_WHAT = f"surface header (1 x {SURFACE_SIZE} bytes)"


@dataclass
class MD3Surface:
    """One surface in the file's terms: triangles (T, 3) int32, st (V, 2) float32,
    xyz (F, V, 3) int16 (1/64 units), normal (F, V) uint16 lat/long."""

    name: str
    shaders: list[str]
    triangles: np.ndarray
    st: np.ndarray
    xyz: np.ndarray
    normal: np.ndarray
    offset: int = 0

    def positions(self, frame: int | None = None) -> np.ndarray:
        """(F, V, 3) float32 positions in Quake units (Z up); (V, 3) of one ``frame``.

        The int16 triples sit in 8-byte records (a normal follows each); those of
        every frame are first copied out as 6-byte items (one step per vertex:
        NumPy's 3-wide loops cost several times that), then converted
        contiguously.  One frame (a few hundred vertices, where the calls cost
        more than the loops) takes one multiply, cast to float32 on the way (the
        same numbers: int16 and the scale 1/64 are exact in float32).
        """
        if frame is not None:
            one: np.ndarray = np.multiply(self.xyz[frame], _SCALE, dtype=np.float32)
            return one
        xyz = self.xyz
        if xyz.size and xyz.strides[-1] == xyz.itemsize:
            xyz = xyz.view(f"V{3 * xyz.itemsize}").copy().view(xyz.dtype).reshape(xyz.shape)
        out = xyz.astype(np.float32)
        out *= np.float32(XYZ_SCALE)
        return out

    def normals(self, frame: int | None = None) -> np.ndarray:
        """(F, V, 3) float32 unit normals decoded as tr_surface.c does (lat = high byte), through the table;
        (V, 3) of one ``frame``.

        The table's rows are gathered as 12-byte items (one step per vertex: a 3-wide float gather costs
        half as much again).
        """
        packed = self.normal if frame is None else self.normal[frame]
        rows = latlong_rows().take(packed)
        return rows.view(np.float32).reshape(packed.shape + (3,))

    def frame(self, frame: int) -> tuple[np.ndarray, np.ndarray]:
        """``(positions(frame), normals(frame))``: (V, 3) float32 each, decoded in one C call where compiled
        (``_native.md3_frame``: the same numbers)."""
        xyz, packed = self.xyz[frame], self.normal[frame]
        if _tags.COMPILED and xyz.dtype.char == "h" and packed.dtype.char == "H" and xyz.ndim == 2:
            pos, nrm = np.empty(xyz.shape, np.float32), np.empty(xyz.shape, np.float32)
            if _native.md3_frame(xyz, packed, latlong_normals(), pos, nrm):
                return pos, nrm
        return self.positions(frame), self.normals(frame)

    def morph_deltas(self) -> tuple[np.ndarray, np.ndarray]:
        """(F, V, 3) float32 position and normal displacements of every frame from frame 0 (morph targets)."""
        frames, normals = self.positions(), self.normals()
        frames -= frames[0].copy()
        normals -= normals[0].copy()
        return frames, normals


@dataclass
class MD3File:
    """An .md3 in its own terms: frames (F,) FRAME records, tags (F, T) TAG records."""

    name: str
    frames: np.ndarray
    tags: np.ndarray
    surfaces: list[MD3Surface] = field(default_factory=list)
    header: dict[str, int] = field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return int(self.frames.shape[0])

    @property
    def tag_names(self) -> list[str]:
        """The tags' names (char[64], up to the trailing NULs), latin-1 (one C call where compiled)."""
        if not self.tags.size:
            return []
        first = self.tags[0]
        if _tags.COMPILED and first.dtype is TAG and first.flags.c_contiguous:
            names: list[str] = _native.latin1_names(first, TAG_SIZE, 0, 64)
            return names
        return [n.decode("latin-1") for n in self.tags["name"][0].tolist()]

    @property
    def frame_names(self) -> list[str]:
        """The frames' names (char[16], up to the trailing NULs), latin-1 (one C call where compiled)."""
        frames = self.frames
        if _tags.COMPILED and frames.dtype is FRAME and frames.flags.c_contiguous:
            compiled: list[str] = _native.latin1_names(frames, FRAME_SIZE, FRAME_NAME_OFFSET, 16)
            return compiled
        names = frames["name"].tolist()
        joined = b"\0".join(names)
        if joined.count(b"\0") == len(names) - 1:  # no NUL inside a name: one decode and one split
            return joined.decode("latin-1").split("\0") if names else []
        return [n.decode("latin-1") for n in names]

    def tag(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """origins (F, 3) and axis rows (F, 3, 3) float64 of the tag called ``name``."""
        t = self.tag_names.index(name)
        return self.tags["origin"][:, t].astype(np.float64), self.tags["axis"][:, t].astype(np.float64)

    def tags_float64(self, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """origins (F, T, 3) and axis rows (F, T, 3, 3) float64 of the tags ``names`` (all tags: kept for
        the next call, e.g. the next clip of a player)."""
        cached = self.__dict__.get("_tags_float64")
        if cached is None:
            cached = self.__dict__["_tags_float64"] = (self.tags["origin"].astype(np.float64),
                                                       self.tags["axis"].astype(np.float64))
        if names == self.tag_names:
            return cached
        cols = [self.tag_names.index(n) for n in names]
        return cached[0][:, cols], cached[1][:, cols]

    def file_frame_bytes(self) -> int:
        """Bytes of the file's own animation data: frames, tags and packed vertices."""
        verts = sum(s.xyz.shape[0] * s.xyz.shape[1] * XYZ_NORMAL.itemsize for s in self.surfaces)
        return int(self.frames.nbytes + self.tags.size * TAG.itemsize + verts)


def _name(raw: bytes, what: str, path: SourcePath, offset: int, strict: bool) -> str:
    """A fixed char[N] field; ``strict`` names (shaders) must hold a NUL."""
    if strict and b"\0" not in raw and len(raw) >= 64:
        raise FormatError(f"{what} has no terminating NUL within 64 bytes", path, offset=offset)
    return raw.split(b"\0", 1)[0].decode("latin-1")


def _check_count(value: int, limit: int, what: str, path: SourcePath, offset: int, minimum: int = 0) -> None:
    if not minimum <= value <= limit:
        raise FormatError(f"{what} = {value}, expected {minimum}..{limit}", path, offset=offset)


def parse_header(data: bytes, path: SourcePath = None) -> dict[str, Any]:
    """The 108-byte header, each count checked against ioq3's limits and each block against the file size."""
    if not data or data[:4] != MAGIC or len(data) < HEADER_SIZE:
        read_header(data, MAGIC, HEADER, "MD3", path)  # the empty-file, magic and size checks: raises
    _, version, name, *counts = HEADER_STRUCT.unpack_from(data, 0)
    hdr = {"version": version, **dict(zip(HEADER_INTS[1:], counts, strict=True))}
    hdr["name"] = name.split(b"\0", 1)[0].decode("latin-1")
    if hdr["version"] != VERSION:
        raise FormatError(f"MD3 version {hdr['version']}, expected {VERSION}", path, offset=4)
    _check_count(hdr["num_frames"], MAX_FRAMES, "numFrames", path, 76, 1)
    _check_count(hdr["num_tags"], MAX_TAGS, "numTags", path, 80)
    _check_count(hdr["num_surfaces"], MAX_SURFACES, "numSurfaces", path, 84)
    if hdr["ofs_end"] > len(data):
        raise FormatError(f"ofsEnd = {hdr['ofs_end']} but the file has {len(data)} bytes (truncated)", path, offset=104)
    return hdr


def _surface_block(data: bytes, start: int, s: dict[str, int], key: str, dtype: np.dtype, count: int,
                   path: SourcePath) -> np.ndarray:
    """``count`` records of ``dtype`` at ``start + s[key]`` (a view); the error message is built only on failure."""
    ofs = s[key]
    if ofs < 0:
        raise FormatError(f"surface {key} = {ofs} is negative", path, offset=start)
    at = start + ofs
    if 0 <= count and at + count * dtype.itemsize <= len(data):
        return np.frombuffer(data, dtype=dtype, count=count, offset=at)
    return read_array(data, at, dtype, count, f"surface at byte {start}: {key[4:]}", path)  # raises


def parse_surface(data: bytes, start: int, num_frames: int, path: SourcePath = None) -> tuple[MD3Surface, int]:
    """One surface at ``start`` (its offsets are relative to it); returns it and the next surface's offset.

    The header's fields are unpacked to locals and each block is taken where it fits; the dict and the
    messages of ``_surface_block`` are made only when a check fails (the same checks, in the same order).
    """
    if start < 0 or start + SURFACE_SIZE > len(data):
        check_range(data, start, SURFACE_SIZE, SURFACE_WHAT, path)  # raises
    ident, _, *ints = SURFACE_STRUCT.unpack_from(data, start)
    _, frames, num_shaders, nv, nt, ofs_tris, ofs_shaders, ofs_st, ofs_xyz, ofs_end = ints
    if ident != MAGIC:
        shown = ident.rstrip(b"\0")  # as NumPy's S4 shows it
        raise FormatError(f"surface magic {shown!r}, expected {MAGIC!r}", path, offset=start)
    if frames != num_frames:
        raise FormatError(f"surface numFrames = {frames}, header says {num_frames}", path, offset=start + 72)
    if not (0 <= num_shaders <= MAX_SHADERS and 0 <= nv <= MAX_VERTS and 0 <= nt <= MAX_TRIANGLES):
        _check_count(num_shaders, MAX_SHADERS, "surface numShaders", path, start + 76)
        _check_count(nv, MAX_VERTS, "surface numVerts", path, start + 80)
        _check_count(nt, MAX_TRIANGLES, "surface numTriangles", path, start + 84)
    if ofs_end < SURFACE_SIZE:
        raise FormatError(f"surface ofsEnd = {ofs_end} is inside its own header", path, offset=start + 104)
    size = len(data)

    def block(ofs: int, key: str, dtype: np.dtype, count: int) -> np.ndarray:
        at = start + ofs
        if ofs >= 0 and at + count * dtype.itemsize <= size:
            return np.frombuffer(data, dtype=dtype, count=count, offset=at)
        return _surface_block(data, start, dict(zip(SURFACE_INTS, ints, strict=True)), key, dtype, count, path)

    shaders_raw = block(ofs_shaders, "ofs_shaders", SHADER, num_shaders)
    base = start + ofs_shaders
    shaders = [_name(bytes(data[base + 68 * i:base + 68 * i + 64]), "shader name", path, base + 68 * i, True)
               for i in range(len(shaders_raw))]
    tris = block(ofs_tris, "ofs_triangles", _I4, 3 * nt).reshape(nt, 3)
    if nt and int(tris.view(np.uint32).max()) >= nv:  # a negative index reads as 2**31 or more
        i = int(np.argmax(np.any((tris < 0) | (tris >= nv), axis=1)))
        why = "the surface has no vertices" if nv == 0 else f"outside its {nv} vertices"
        raise FormatError(f"triangle {i} indexes {tris[i].tolist()}: {why}", path, offset=start + ofs_tris + 12 * i)
    st = block(ofs_st, "ofs_st", _F4, 2 * nv).reshape(nv, 2)
    xn = block(ofs_xyz, "ofs_xyznormals", XYZ_NORMAL, nv * num_frames).reshape(num_frames, nv)
    name = _name(bytes(data[start + 4:start + 68]), "surface name", path, start + 4, False)
    surf = MD3Surface(name, shaders, tris.astype(np.int64), st.astype(np.float32), xn["xyz"], xn["normal"], start)
    if not finite_arrays((surf.st,)):  # one C call where compiled (a fresh float32 copy: the C path takes it)
        raise FormatError("surface texture coordinates are not finite", path, offset=start + ofs_st)
    return surf, start + ofs_end


def _copied(records: np.ndarray) -> np.ndarray:
    """A copy of a 1-D run of packed records, made as one copy of its bytes (``copy`` of a structured array
    goes field by field, twice the time; the same bytes)."""
    copy: np.ndarray = records.view(np.uint8).copy().view(records.dtype)
    return copy


def tag_arrays(tags: np.ndarray, compiled: bool | None = None) -> tuple[tuple[np.ndarray, np.ndarray], bool]:
    """float64 origins (F, T, 3) and axes (F, T, 3, 3) of C-contiguous TAG records (F, T), and whether all are
    finite.  ``compiled``: None reads them with ``_native.tag_records`` (one pass) when ``tags.COMPILED``; False
    takes NumPy's two field casts and ``finite_arrays`` (the same numbers)."""
    if compiled is None:
        compiled = _tags.COMPILED
    if compiled:
        out = (np.empty(tags.shape + (3,)), np.empty(tags.shape + (3, 3)))
        finite = _native.tag_records(tags, *out)
        if finite >= 0:
            return out, bool(finite)
    cast = (tags["origin"].astype(np.float64), tags["axis"].astype(np.float64))
    return cast, finite_arrays(cast)


def parse(data: bytes, path: SourcePath = None) -> MD3File:
    """Bytes -> MD3File, each block read with one NumPy call; FormatError on any inconsistency.

    The tags' float64 origins and axes (``MD3File.tags_float64``) are made here: their finiteness is the
    tags' (one check of both), and the scene's tag keys read them.
    """
    hdr = parse_header(data, path)
    nf, nt = hdr["num_frames"], hdr["num_tags"]
    frames = _copied(read_array(data, hdr["ofs_frames"], FRAME, nf, "frames", path))
    tags = _copied(read_array(data, hdr["ofs_tags"], TAG, nf * nt, "tags", path)).reshape(nf, nt)
    if not np.isfinite(frames["mins"]).all():
        raise FormatError("frame bounds are not finite", path, offset=hdr["ofs_frames"])
    tags64, finite = tag_arrays(tags)
    if not finite:
        for arr, what in zip(tags64, ("tag origins", "tag axes"), strict=True):
            if not np.isfinite(arr).all():
                raise FormatError(f"{what} are not finite", path, offset=hdr["ofs_tags"])
    surfaces, at = [], hdr["ofs_surfaces"]
    for _ in range(hdr["num_surfaces"]):
        surf, at = parse_surface(data, at, nf, path)
        surfaces.append(surf)
    md3 = MD3File(hdr["name"], frames, tags, surfaces, hdr)
    md3.__dict__["_tags_float64"] = tags64
    return md3


# -- Scene building blocks (also used by q3player) ------------------------------------------------


@dataclass
class Part:
    """Where one .md3 landed in a Scene: its node, its surface nodes and its tag nodes by name."""

    name: str
    md3: MD3File
    node: int
    mesh_nodes: list[int] = field(default_factory=list)
    tag_nodes: dict[str, int] = field(default_factory=dict)

    @property
    def nodes(self) -> list[int]:
        return [self.node, *self.mesh_nodes, *self.tag_nodes.values()]


def surface_mesh(surf: MD3Surface, frame_names: list[str], material: int | None) -> Mesh:
    """A surface as a Mesh: frame 0 as base, every frame as a morph target (when F > 1 and V > 0).

    Only frame 0 is decoded here; the morph targets are a ``MorphSource`` (``MD3Surface.morph_deltas``)
    decoded when first read, so a load costs frame 0 whatever the frame count.  The Mesh is made without its
    ``__init__`` (``model.instances``), from its arrays in the form ``__init__`` would store them.
    """
    base, base_normals = surf.frame(0)  # (V, 3) float32, C-contiguous
    animated = surf.xyz.shape[0] > 1 and surf.xyz.shape[1] > 0
    # clockwise in Quake 3 -> counter-clockwise; uint32 and C-contiguous, as Mesh keeps them (a column gather gives
    # Fortran order, which Mesh would convert element by element)
    indices = surf.triangles.astype(np.uint32).take(CCW, axis=1)
    uvs = np.ascontiguousarray(surf.st, dtype=np.float32).reshape(-1, 2)  # as Mesh stores them (the same array here)
    mesh: Mesh = instances(*MESH_MADE, ([surf.name], [base], [indices], [base_normals], [uvs], [None], [None], [None], [[]],
                                  [material], [{}]))[0]
    if animated:
        mesh.set_morph_source(MorphSource(int(surf.xyz.shape[0]), surf.morph_deltas), frame_names)
    mesh.extras.update({"kind": "md3_surface", "shaders": list(surf.shaders), "base_frame": 0})
    return mesh


def add_part(scene: Scene, md3: MD3File, name: str, parent: int, root: Path,
             skin: dict[str, str] | None = None, skip_tags: tuple[str, ...] = ()) -> Part:
    """Append one .md3 to ``scene`` under node ``parent``: part node, surface nodes, tag nodes.

    ``root``: the tree root as ``tree_root`` gives it.  ``skin`` maps surface keys to
    textures (a .skin file); otherwise a surface shows its first shader.  ``skip_tags``
    are the part's own copies of the tag it hangs from (ioq3 ignores them; assimp
    removes them).
    """
    part = Part(name, md3, len(scene.nodes))
    bounds = {f"frame_{k}": md3.frames[k].astype(np.float32) for k in ("mins", "maxs", "origin", "radius")}
    scene.nodes.append(Node(name=name, parent=parent, extras={"kind": "md3_part", "md3_name": md3.name, **bounds}))
    textures = Textures(root)
    frame_names = md3.frame_names if md3.surfaces else []  # decoded once for all surfaces
    for surf in md3.surfaces:
        if skin is not None:
            texture = skin.get(surface_key(surf.name), "")
        else:
            texture = surf.shaders[0] if surf.shaders else ""
        material = None
        if texture:
            material = len(scene.materials)
            scene.materials.append(textures.material(f"{name}:{surf.name}", texture))
        scene.meshes.append(surface_mesh(surf, frame_names, material))
        part.mesh_nodes.append(len(scene.nodes))
        scene.nodes.append(Node(name=f"{name}:{surf.name}", parent=part.node, mesh=len(scene.meshes) - 1,
                                extras={"kind": "md3_surface"}))
    names = md3.tag_names
    if names:  # frame 0's rotations of all tags in one call, as (T, 1, 4): no hemisphere flips from tag to tag
        rots, origins = tag_rotations(md3.tags_float64(names)[1][0][:, None]), md3.tags["origin"][0]
    for t, tag in enumerate(names):
        if tag in skip_tags:
            continue
        part.tag_nodes[tag] = len(scene.nodes)
        scene.nodes.append(Node(name=f"{name}:{tag}", parent=part.node, translation=origins[t],
                                rotation=rots[t, 0], extras={"kind": "md3_tag", "tag": tag}))
    return part


def part_channels(part: Part, clip: Clip, interpolation: str, substeps: int = 1,
                  samplers: list[Sampler] | None = None,
                  max_step_deg: float | None = TAG_MAX_STEP_DEG) -> tuple[list[Sampler], list[Channel]]:
    """Samplers and channels playing ``clip`` (frames of this part) on the part's meshes and tags.

    Appends to ``samplers`` when given (channel sampler indices count from its length).
    """
    samplers = [] if samplers is None else samplers
    channels: list[Channel] = []
    if part.md3.num_frames < 2:
        return samplers, channels
    weights = None
    keys = clip.keys()  # the weights' and the tags' (read there, not kept)
    for node in part.mesh_nodes:
        if weights is None:
            samplers.append(weights_sampler(clip, part.md3.num_frames, interpolation, keys))
            weights = len(samplers) - 1
        channels.append(Channel(weights, node, "weights"))
    if not part.tag_nodes:
        return samplers, channels
    origins, axes = part.md3.tags_float64(list(part.tag_nodes))
    pairs = part_tag_samplers(origins, axes, clip, interpolation, substeps, max_step_deg, keys=keys)
    for node, (trans, rot) in zip(part.tag_nodes.values(), pairs, strict=True):
        samplers.extend([trans, rot])
        channels.extend([Channel(len(samplers) - 2, node, "translation"), Channel(len(samplers) - 1, node, "rotation")])
    return samplers, channels


def drop_weightless(scene: Scene, channels: list[Channel]) -> list[Channel]:
    """Drop weights channels of meshes without morph targets (0-vertex surfaces)."""
    def targets(c: Channel) -> int:
        mesh = scene.nodes[c.node].mesh
        assert mesh is not None  # a weights channel drives a mesh's node
        return scene.meshes[mesh].num_morph_targets
    return [c for c in channels if c.path != "weights" or targets(c)]


def surface_info(md3: MD3File) -> list[dict[str, Any]]:
    return [{"name": s.name, "vertices": int(s.xyz.shape[1]), "triangles": int(s.triangles.shape[0]),
             "shader": s.shaders[0] if s.shaders else "-"} for s in md3.surfaces]


def to_scene(md3: MD3File, path: Path, fps: float = FPS, interpolation: str = "LINEAR", tag_substeps: int = 1,
             tag_max_step_deg: float | None = TAG_MAX_STEP_DEG) -> Scene:
    """One .md3 file -> Scene (see the module docstring)."""
    scene = Scene(name=path.stem, source_format="md3")
    scene.nodes.append(Node(name=path.stem, rotation=QUAKE_TO_GLTF, extras={"kind": "md3_model", "axes": "Quake Z-up"}))
    part = add_part(scene, md3, path.stem, 0, tree_root(path))
    clip = Clip("frames", 0, md3.num_frames, 0, 1.0 / fps, False, fps)
    samplers, channels = part_channels(part, clip, interpolation, tag_substeps, None, tag_max_step_deg)
    info = clip.info()
    if channels:
        scene.animations.append(Animation("frames", samplers, drop_weightless(scene, channels), extras={"clip": info}))
    render_verts = sum(s.xyz.shape[1] for s in md3.surfaces)
    scene.source = MD3Report(
        file=str(path), name=md3.name or "-", frames=md3.num_frames, tags=", ".join(md3.tag_names) or "-",
        surfaces=len(md3.surfaces), fps=fps, interpolation=interpolation,
        surface_rows=[QuakeSurface(**s) for s in surface_info(md3)], clips=[QuakeClip(**info)],
        memory=MemoryComparison(**memory_comparison(md3.file_frame_bytes(), md3.num_frames, render_verts)))
    return scene


def read(path: str | os.PathLike[str]) -> MD3File:
    """Parse the .md3 at ``path`` (FormatError names the file)."""
    p = as_path(path)
    try:
        return parse(read_file(p), p)
    except FormatError as exc:
        raise exc if exc.path else exc.with_path(p) from None


def load(path: str | os.PathLike[str], fps: float = FPS, interpolation: str = "LINEAR", tag_substeps: int = 1,
         tag_max_step_deg: float | None = TAG_MAX_STEP_DEG) -> Scene:
    """Read an .md3 file (a player folder is the ``q3player`` format: ``animkit.io.quake.player``).

    fps : rate of the file's ``frames`` clip; interpolation : LINEAR (lerp)
    or STEP (frame animation); tag_substeps : tag keys per frame step computed
    with Quake 3's tag lerp (1 = keys at frames only); tag_max_step_deg : a frame
    step turning a tag more than this gets extra Quake 3 keys (None = never).
    """
    p = as_path(path)
    if interpolation not in ("STEP", "LINEAR"):
        raise ValueError(f"interpolation must be STEP or LINEAR, not {interpolation!r}")
    return checked_finite(to_scene(read(p), p, fps, interpolation, tag_substeps, tag_max_step_deg), p)


def checked_finite(scene: Scene, path: Path) -> Scene:
    """``scene``, after ``animkit.load``'s check for NaN and infinity (the md3 format's ``checks_finite``), with the
    error that check gives.  Looked at: the node rotations and every sampler's times and values.  The rest is finite
    by construction or checked by ``parse``: positions (int16 / 64), normals (the lat/long table), texture
    coordinates and tag origins (the node translations; checked), default translations and scales, indices."""
    from animkit.io.registry import nonfinite_error
    from animkit.scene.validate import finite_arrays, nonfinite

    arrays = [node.rotation for node in scene.nodes]
    for anim in scene.animations:
        for smp in anim.samplers:
            arrays += (smp.times, smp.values)
    if finite_arrays(arrays):
        return scene
    bad = next(nonfinite(scene), None)  # names the array, as animkit.load does
    if bad is None:  # pragma: no cover - nonfinite looks at a superset of these arrays
        return scene
    raise nonfinite_error(f"non-finite numbers: {bad}", path)
