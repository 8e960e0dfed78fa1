"""The .3ds chunk tree: ids, the bounds-checked walker and small payload readers.

A chunk is ``u16 id, u32 length`` (the length counts the 6 header bytes, the
payload and all sub-chunks).  ``children`` yields the chunks inside a byte
range and raises FormatError (with the chunk's offset) when a length is
shorter than a header or runs past its parent's end; nothing is read past the
end of the chunk that holds it.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath

try:
    from animkit import _native as _built
except ImportError:  # not built (no compiler at install time): the generator walks
    _built = None
_native: Any = _built
COMPILED = _native is not None and not native_disabled() and hasattr(_native, "tds_chunks")
"""Whether ``children`` asks ``_native.tds_chunks`` first (built, and ANIMKIT_NO_NATIVE unset at import)."""

# root and editor
M3DMAGIC, MLIBMAGIC, CMAGIC = 0x4D4D, 0x3DAA, 0xC23D
M3D_VERSION, MDATA, MESH_VERSION, MASTER_SCALE, AMBIENT_LIGHT = 0x0002, 0x3D3D, 0x3D3E, 0x0100, 0x2100
MAT_ENTRY, NAMED_OBJECT, N_TRI_OBJECT = 0xAFFF, 0x4000, 0x4100
POINT_ARRAY, POINT_FLAG_ARRAY, FACE_ARRAY, MSH_MAT_GROUP, SMOOTH_GROUP = 0x4110, 0x4111, 0x4120, 0x4130, 0x4150
TEX_VERTS, MESH_MATRIX, MESH_COLOR = 0x4140, 0x4160, 0x4165
N_DIRECT_LIGHT, DL_SPOTLIGHT, N_CAMERA = 0x4600, 0x4610, 0x4700
# colours and percentages
COLOR_F, COLOR_24, LIN_COLOR_24, LIN_COLOR_F = 0x0010, 0x0011, 0x0012, 0x0013
INT_PERCENTAGE, FLOAT_PERCENTAGE = 0x0030, 0x0031
# materials
MAT_NAME, MAT_AMBIENT, MAT_DIFFUSE, MAT_SPECULAR = 0xA000, 0xA010, 0xA020, 0xA030
MAT_SHININESS, MAT_SHIN2PCT, MAT_TRANSPARENCY, MAT_SELF_ILPCT, MAT_TWO_SIDE = 0xA040, 0xA041, 0xA050, 0xA084, 0xA081
MAT_MAPNAME, MAT_MAP_TILING = 0xA300, 0xA351
MAT_MAP_USCALE, MAT_MAP_VSCALE, MAT_MAP_UOFFSET, MAT_MAP_VOFFSET, MAT_MAP_ANG = 0xA354, 0xA356, 0xA358, 0xA35A, 0xA35C
MAP_SLOTS = {
    0xA200: "diffuse", 0xA33A: "diffuse2", 0xA210: "opacity", 0xA230: "bump", 0xA204: "specular",
    0xA33C: "shininess", 0xA33D: "emissive", 0xA220: "reflection",
}
# keyframer
KFDATA, KFHDR, KFSEG, KFCURTIME = 0xB000, 0xB00A, 0xB008, 0xB009
AMBIENT_NODE_TAG, OBJECT_NODE_TAG, CAMERA_NODE_TAG, TARGET_NODE_TAG = 0xB001, 0xB002, 0xB003, 0xB004
LIGHT_NODE_TAG, L_TARGET_NODE_TAG, SPOTLIGHT_NODE_TAG = 0xB005, 0xB006, 0xB007
NODE_KINDS = {
    AMBIENT_NODE_TAG: "ambient", OBJECT_NODE_TAG: "object", CAMERA_NODE_TAG: "camera", TARGET_NODE_TAG: "camera_target",
    LIGHT_NODE_TAG: "light", L_TARGET_NODE_TAG: "light_target", SPOTLIGHT_NODE_TAG: "spotlight",
}
NODE_ID, NODE_HDR, INSTANCE_NAME, PRESCALE, PIVOT, BOUNDBOX, MORPH_SMOOTH = (
    0xB030, 0xB010, 0xB011, 0xB012, 0xB013, 0xB014, 0xB015)
POS_TRACK, ROT_TRACK, SCL_TRACK, FOV_TRACK, ROLL_TRACK, COL_TRACK = 0xB020, 0xB021, 0xB022, 0xB023, 0xB024, 0xB025
MORPH_TRACK, HOT_TRACK, FALL_TRACK, HIDE_TRACK = 0xB026, 0xB027, 0xB028, 0xB029
NO_PARENT = 0xFFFF
HEADER = 6


class Chunk(NamedTuple):
    """One chunk: ``id``, ``start`` (offset of its header), ``end`` (one past its last byte)."""

    id: int
    start: int
    end: int

    @property
    def body(self) -> int:
        """Offset of the payload (just past the 6-byte header)."""
        return self.start + HEADER


def children(data: bytes, start: int, end: int, path: SourcePath = None) -> Iterator[Chunk]:
    """The chunks laid end to end in ``data[start:end]``.

    Raises FormatError for a header that does not fit, a length under 6 bytes
    (which would never advance) or a chunk running past ``end`` (its parent),
    when the walk reaches it.  Where compiled, one C call lists them all when
    every header is sound (``_native.tds_chunks``); otherwise ``walk`` yields them.
    """
    if COMPILED:
        laid = _native.tds_chunks(data, start, end, Chunk)
        if laid is not None:
            return iter(laid)
    return walk(data, start, end, path)


def walk(data: bytes, start: int, end: int, path: SourcePath = None) -> Iterator[Chunk]:
    """``children`` one chunk at a time in Python (the reference, and the path that raises)."""
    pos = start
    while pos < end:
        if end - pos < HEADER:
            raise FormatError(f"{end - pos} stray bytes where a 6-byte chunk header should start", path, offset=pos)
        cid, length = struct.unpack_from("<HI", data, pos)
        if length < HEADER:
            raise FormatError(f"chunk 0x{cid:04X} has length {length}, shorter than its 6-byte header", path, offset=pos)
        if pos + length > end:
            raise FormatError(f"chunk 0x{cid:04X} of {length} bytes runs {pos + length - end} bytes past its parent",
                              path, offset=pos)
        yield Chunk(cid, pos, pos + length)
        pos += length


def need(chunk: Chunk, offset: int, size: int, what: str, path: SourcePath = None) -> None:
    """Raise FormatError unless ``size`` bytes at ``offset`` lie inside ``chunk``."""
    if size < 0 or offset + size > chunk.end:
        raise FormatError(f"{what} needs {size} bytes but chunk 0x{chunk.id:04X} ends {chunk.end - offset} bytes later",
                          path, offset=offset)


_STRUCTS: dict[str, tuple[struct.Struct, bool]] = {}
"""``unpack``'s compiled formats: fmt -> (its little-endian Struct, whether it holds a float)."""


def unpack(fmt: str, data: bytes, chunk: Chunk, offset: int, what: str, path: SourcePath = None) -> tuple[Any, ...]:
    """Little-endian ``struct`` fields at ``offset``, inside ``chunk``; a float that is NaN or infinite is a
    FormatError naming the field and its offset (nothing non-finite gets past the reader)."""
    compiled = _STRUCTS.get(fmt)
    if compiled is None:
        compiled = _STRUCTS[fmt] = (struct.Struct("<" + fmt), "f" in fmt)
    layout, floats = compiled
    if offset + layout.size > chunk.end:
        need(chunk, offset, layout.size, what, path)  # raises
    values = layout.unpack_from(data, offset)
    if floats and not all(map(math.isfinite, values)):
        raise FormatError(f"{what}: a non-finite number", path, offset=offset)
    return values


def array(data: bytes, chunk: Chunk, offset: int, dtype: np.dtype | list[Any] | str, count: int, what: str,
          path: SourcePath = None) -> np.ndarray:
    """``count`` records of a structured dtype at ``offset``, checked against the chunk before reading; a
    record holding a NaN or infinite float is a FormatError naming the field and the record's offset."""
    dt = np.dtype(dtype)
    need(chunk, offset, count * dt.itemsize, f"{what} ({count} x {dt.itemsize} bytes)", path)
    out = np.frombuffer(data, dtype=dt, count=count, offset=offset)
    if count == 0:  # nothing to check (and no rows to reshape into)
        return out
    for name in dt.names or (None,):
        field = out if name is None else out[name]
        if field.dtype.kind == "f" and not np.isfinite(field).all():  # one pass; where only when it fails
            k = int(np.argmax(~np.isfinite(field.reshape(count, -1)).all(axis=1)))
            raise FormatError(f"{what}: record {k} holds a non-finite number", path, offset=offset + k * dt.itemsize)
    return out


def cstr(data: bytes, chunk: Chunk, offset: int, what: str, path: SourcePath = None) -> tuple[str, int]:
    """A NUL-terminated Latin-1 string inside ``chunk``; returns it and the offset past the NUL."""
    stop = data.find(b"\0", offset, chunk.end)
    if stop < 0:
        raise FormatError(f"{what}: no NUL terminator inside chunk 0x{chunk.id:04X}", path, offset=offset)
    return data[offset:stop].decode("latin-1"), stop + 1


def colour(data: bytes, parent: Chunk, path: SourcePath = None) -> np.ndarray | None:
    """The RGB colour (3,) float64 in [0, 1] held by a colour chunk's sub-chunks; linear forms win (lib3ds)."""
    found: dict[int, np.ndarray] = {}
    for ch in children(data, parent.body, parent.end, path):
        if ch.id in (COLOR_F, LIN_COLOR_F):
            found[ch.id] = np.array(unpack("3f", data, ch, ch.body, "float colour", path), np.float64)
        elif ch.id in (COLOR_24, LIN_COLOR_24):
            found[ch.id] = np.array(unpack("3B", data, ch, ch.body, "byte colour", path), np.float64) / 255.0
    for cid in (LIN_COLOR_F, LIN_COLOR_24, COLOR_F, COLOR_24):
        if cid in found:
            return found[cid]
    return None


def percentage(data: bytes, parent: Chunk, path: SourcePath = None) -> float | None:
    """A percentage sub-chunk as a fraction: INT_PERCENTAGE / 100, FLOAT_PERCENTAGE as stored (lib3ds)."""
    for ch in children(data, parent.body, parent.end, path):
        if ch.id == INT_PERCENTAGE:
            percent: float = unpack("h", data, ch, ch.body, "percentage", path)[0] / 100.0
            return percent
        if ch.id == FLOAT_PERCENTAGE:
            return float(unpack("f", data, ch, ch.body, "percentage", path)[0])
    return None
