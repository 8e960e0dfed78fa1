"""Binary FBX (7.x) records -> ``FBXNode`` tree.

Layout [B-PARSE, A-FBXBIN]: a 27-byte header (``Kaydara FBX Binary  \\0\\x1a\\0`` + u32 version),
then node records ``EndOffset, NumProperties, PropertyListLen`` (u32 each below version 7500,
u64 from 7500), ``NameLen`` u8, the name, the properties, then the children closed by a null
record (13 or 25 zero bytes).  The top level ends with a null record too; the footer after it is
ignored.  A record whose properties end before ``EndOffset`` has children.

Checks, before anything is allocated: every end offset lies inside its parent record and past
its own header; the properties fit ``PropertyListLen``; an array's declared size is
``count x element size`` bytes and, for a zlib array (encoding 1), at most ``MAX_ZLIB_RATIO``
times its compressed length (zlib cannot do better), inflated with that declared size as the
cap and required to give exactly that many bytes; all inflated arrays together stay under
``max_inflated_bytes``.  Any violation is a ``FormatError`` naming its byte offset.  The walk
is an explicit stack, so nesting costs no recursion, and every step consumes bytes: time is
linear in the file.

zlib arrays are inflated by libdeflate (the ``deflate`` package, about twice zlib's speed) where
it is installed, and by zlib where it is not or where libdeflate refuses the stream (zlib then
gives the array or the error).  libdeflate checks the stream's Adler-32 as zlib does, so what it
accepts is the data its writer checksummed, whichever of the two reads it.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import SourcePath
from animkit.io.fbx.tree import FBXNode, Where

try:  # the compiled record walk, built with the package when a C compiler is there
    from animkit.io.fbx import _fbxbin
except ImportError:  # pragma: no cover - depends on the build
    _fbxbin = None  # type: ignore[assignment]  # not built: the Python path runs

INFLATE: Callable[[memoryview, int], bytes | bytearray] | None
"""``inflate(buffer, size)`` -> the ``size`` bytes of a zlib stream, raising where it refuses it (libdeflate's,
or None: zlib only).  Both walks use it first and zlib where it refuses; tests set it to None for zlib alone."""
try:  # libdeflate: zlib streams of known size at about twice zlib's speed (a dependency; zlib where it is absent)
    from deflate import zlib_decompress as INFLATE
except ImportError:  # pragma: no cover - depends on the install
    INFLATE = None

COMPILED = _fbxbin is not None and not native_disabled()
"""Whether binary FBX records are walked by the compiled ``_fbxbin`` (built, and ANIMKIT_NO_NATIVE unset)."""

MAGIC = b"Kaydara FBX Binary  \x00"
HEADER = 27
MAX_ZLIB_RATIO = 1100  # deflate's best is about 1032:1
DEFAULT_MAX_INFLATED = 1 << 30
SCALARS = {"Y": ("<h", 2), "C": ("<B", 1), "B": ("<B", 1), "Z": ("<b", 1), "I": ("<i", 4), "F": ("<f", 4),
           "D": ("<d", 8), "L": ("<q", 8)}
ARRAYS = {"f": "<f4", "d": "<f8", "l": "<i8", "i": "<i4", "b": "u1", "c": "u1"}
_SCALARS = {ord(c): (struct.Struct(fmt).unpack_from, size, c in "CB") for c, (fmt, size) in SCALARS.items()}
"""Type byte -> (unpack, size, is a bool) of the scalar properties."""
_STRINGS = frozenset(b"SR")
_ARRAY_CODES = frozenset(ord(c) for c in ARRAYS)
_U32 = struct.Struct("<I").unpack_from
_ARRAY_HEAD = struct.Struct("<III").unpack_from
_DTYPES = {c: np.dtype(t) for c, t in ARRAYS.items()}
_RAW_DTYPES = tuple(_DTYPES[c] for c in "fdlibc")  # the order _fbxbin.tree reads them in


def is_binary(head: bytes) -> bool:
    return head[:18] == MAGIC[:18]


class _Reader:
    """Property decoding with the file's bounds and the inflation budget."""

    def __init__(self, data: bytes, where: Where, max_inflated: int) -> None:
        self.data, self.where, self.budget = data, where, max_inflated

    def fail(self, reason: str, offset: int) -> Exception:
        return self.where.error(reason, offset)

    def props(self, pos: int, count: int, end: int) -> list[Any]:
        if count > end - pos:
            raise self.fail(f"{count} properties cannot fit in {end - pos} bytes", pos)
        out: list[Any] = []
        append = out.append
        data = self.data
        scalars, strings = _SCALARS, _STRINGS
        for _ in range(count):
            if pos >= end:
                raise self.fail("property list ends before its properties", pos)
            code = data[pos]
            pos += 1
            scalar = scalars.get(code)
            if scalar is not None:
                unpack, size, flag = scalar
                if pos + size > end:
                    raise self.fail(f"property {chr(code)!r} runs past its record", pos)
                value = unpack(data, pos)[0]
                if code == 67 and value < 128 and chr(value).isalpha():  # a C holding a letter (6.x Key modes), as ASCII
                    append(chr(value))
                else:
                    append(value != 0 if flag else value)
                pos += size
            elif code in strings:
                if pos + 4 > end:
                    raise self.fail("string length runs past its record", pos)
                n = _U32(data, pos)[0]
                stop = pos + 4 + n
                if stop > end:
                    raise self.fail(f"string of {n} bytes runs past its record", pos)
                raw = data[pos + 4:stop]
                append(raw.decode("utf-8", "replace") if code == 83 else bytes(raw))
                pos = stop
            elif code in _ARRAY_CODES:
                value, pos = self.array(chr(code), pos, end)
                append(value)
            else:
                raise self.fail(f"unknown property type {chr(code)!r}", pos - 1)
        if pos != end:
            raise self.fail(f"property list is {end - pos} bytes longer than its properties", pos)
        return out

    def array(self, code: str, pos: int, end: int) -> tuple[np.ndarray, int]:
        if pos + 12 > end:
            raise self.fail("array header runs past its record", pos)
        count, encoding, stored = _ARRAY_HEAD(self.data, pos)
        dtype = _DTYPES[code]
        size = count * dtype.itemsize
        body = pos + 12
        if body + stored > end:
            raise self.fail(f"array of {stored} stored bytes runs past its record", pos)
        if encoding == 0:
            if stored != size:
                raise self.fail(f"raw array of {count} x {dtype.itemsize} bytes stores {stored}", pos)
            raw: bytes | bytearray = self.data[body:body + stored]
        elif encoding == 1:
            if size > MAX_ZLIB_RATIO * stored + 64:
                raise self.fail(f"zlib array declares {size} bytes from {stored}: more than zlib can inflate", pos)
            if size > self.budget:
                raise self.fail("zlib arrays inflate past the cap of max_inflated_bytes", pos)
            self.budget -= size
            raw = self.inflate(body, stored, size)
        else:
            raise self.fail(f"array encoding {encoding} (0 raw, 1 zlib)", pos + 4)
        arr = np.frombuffer(raw, dtype=dtype, count=count)
        if code == "b":
            arr = arr.astype(bool)
        elif arr.flags.writeable:  # over libdeflate's bytearray: read-only as the tree's other arrays
            arr.flags.writeable = False
        return arr, body + stored

    def inflate(self, body: int, stored: int, size: int) -> bytes | bytearray:
        """The ``size`` bytes of the zlib stream at ``body``: ``INFLATE``'s, or zlib's where it refuses the stream."""
        if INFLATE is not None:
            try:
                raw = INFLATE(memoryview(self.data)[body:body + stored], size)
            except Exception:  # refused (libdeflate's DeflateError): zlib reads it, or says why not
                pass
            else:
                if type(raw) in (bytes, bytearray) and len(raw) == size:  # as _fbxbin takes it
                    return raw
        z = zlib.decompressobj()
        try:
            raw = z.decompress(self.data[body:body + stored], size)
        except zlib.error as exc:
            raise self.fail(f"zlib array: {exc}", body) from None
        if len(raw) != size or z.unconsumed_tail:
            raise self.fail(f"zlib array inflates to other than its declared {size} bytes", body)
        return raw


def parse_binary(data: bytes, path: SourcePath = None, max_inflated_bytes: int | None = None,
                 compiled: bool | None = None) -> tuple[FBXNode, int]:
    """(root node holding the top-level records, FBX version) of a binary FBX file.

    ``compiled``: None walks the records with the compiled ``_fbxbin`` when it is built (``COMPILED``),
    True requires it, False uses the Python walk.  Where the compiled walk finds a broken record the
    Python walk reads the file again, for its error.
    """
    where = Where(path, True)
    if len(data) < HEADER or not is_binary(data):
        raise where.error("not a binary FBX file (no 'Kaydara FBX Binary' header)", 0)
    (version,) = struct.unpack_from("<I", data, 23)
    wide = version >= 7500
    budget = DEFAULT_MAX_INFLATED if max_inflated_bytes is None else max_inflated_bytes
    if COMPILED if compiled is None else compiled:
        if _fbxbin is None:
            raise ImportError("animkit.io.fbx._fbxbin is not built (it is compiled when animkit is installed)")
        root = FBXNode("", [], [], 0)
        if _fbxbin.tree(data, wide, FBXNode, root, _Reader(data, where, budget).array, np.frombuffer, _RAW_DTYPES,
                        INFLATE):
            return root, version
    return _walk(data, where, wide, budget), version


def _walk(data: bytes, where: Where, wide: bool, budget: int) -> FBXNode:
    """The Python record walk (the reference of ``_fbxbin``)."""
    head = struct.Struct("<QQQB" if wide else "<IIIB")
    reader = _Reader(data, where, budget)
    read_props, unpack, head_size = reader.props, head.unpack_from, head.size
    root = FBXNode("", [], [], 0)
    stack: list[tuple[FBXNode, int]] = [(root, len(data))]
    parent, end = root, len(data)
    pos = HEADER
    while True:
        if pos == end and parent is not root:  # children without a closing null record
            stack.pop()
            parent, end = stack[-1]
            continue
        if pos + head_size > end:
            if parent is root:
                break  # no top-level null record (nor footer): the records read so far are the file
            raise where.error(f"record header needs {head_size} bytes, {end - pos} left in {parent.name!r}", pos)
        stop, count, length, name_len = unpack(data, pos)
        if stop == 0:
            if count or length or name_len:
                raise where.error("record with end offset 0 that is not a null record", pos)
            pos += head_size
            if parent is root:
                break
            if pos != end:
                raise where.error(f"{parent.name!r} ends at byte {end}, its children at {pos}", pos)
            stack.pop()
            parent, end = stack[-1]
            continue
        name_at = pos + head_size
        props_at = name_at + name_len
        props_end = props_at + length
        if not props_end <= stop <= end:
            raise where.error(f"record end offset {stop} outside its parent (bytes {props_end}..{end})", pos)
        node = FBXNode(data[name_at:props_at].decode("latin-1"), read_props(props_at, count, props_end)
                       if count or length else [], [], pos)
        parent.children.append(node)
        pos = props_end
        if pos < stop:
            stack.append((node, stop))
            parent, end = node, stop
    return root
