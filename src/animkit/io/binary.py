"""Bounds-checked little-endian reading over ``bytes``.

Pure functions, no cursor objects: each takes the data, an offset and a
description of what is read, checks the range against the data's length
*before* allocating, and raises ``FormatError(path, offset)`` naming the field.
"""

from __future__ import annotations

import os
import struct
from typing import Any

import numpy as np

from animkit.errors import FormatError, SourcePath


def read_file(path: str | os.PathLike[str], limit: int | None = None) -> bytes:
    """The bytes of the file at ``path`` (the first ``limit`` at most), as ``Path.read_bytes`` gives them.

    Through ``os.open`` / ``os.read``: a buffered file object costs several times the read of a small
    file or a head (the format sniff, a loader's per-load fixed cost).
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_BINARY", 0))
    try:
        want = os.fstat(fd).st_size if limit is None else limit
        chunks: list[bytes] = []
        got = 0
        while limit is None or got < limit:  # until the end (a short read, a file that grew) or the limit
            chunk = os.read(fd, max(want - got, 1 << 16) if limit is None else limit - got)
            if not chunk:
                break
            chunks.append(chunk)
            got += len(chunk)
        return chunks[0] if len(chunks) == 1 else b"".join(chunks)
    finally:
        os.close(fd)


def check_range(data: bytes | memoryview, offset: int, size: int, what: str, path: SourcePath = None) -> None:
    """Raise FormatError unless ``data[offset:offset+size]`` lies inside the data."""
    if offset < 0 or size < 0 or offset + size > len(data):
        raise FormatError(
            f"{what} needs {size} bytes at byte {offset}, but the file has {len(data)} bytes",
            path, offset=offset,
        )


def unpack(fmt: str, data: bytes | memoryview, offset: int, what: str, path: SourcePath = None) -> tuple[Any, ...]:
    """struct.unpack_from with a bounds check; ``fmt`` is little-endian unless it says otherwise."""
    if fmt[0] not in "<>!=@":
        fmt = "<" + fmt
    size = struct.calcsize(fmt)
    check_range(data, offset, size, what, path)
    return struct.unpack_from(fmt, data, offset)


def read_array(
    data: bytes | memoryview,
    offset: int,
    dtype: np.dtype | str | list[Any],
    count: int,
    what: str,
    path: SourcePath = None,
) -> np.ndarray:
    """``count`` records of ``dtype`` (give explicit endianness) starting at ``offset``.

    Returns a read-only view into ``data``; copy it to keep or modify.
    """
    dt = np.dtype(dtype)
    if count < 0:
        raise FormatError(f"{what}: negative count {count}", path, offset=offset)
    check_range(data, offset, count * dt.itemsize, f"{what} ({count} x {dt.itemsize} bytes)", path)
    return np.frombuffer(data, dtype=dt, count=count, offset=offset)


def cstring(data: bytes | memoryview, offset: int, size: int, what: str, path: SourcePath = None) -> str:
    """A NUL-padded fixed-size byte field decoded as Latin-1 (never fails on odd bytes)."""
    check_range(data, offset, size, what, path)
    raw = bytes(data[offset:offset + size])
    return raw.split(b"\0", 1)[0].decode("latin-1")


def zstring(data: bytes | memoryview, offset: int, end: int, what: str, path: SourcePath = None) -> tuple[str, int]:
    """A NUL-terminated string starting at ``offset`` that must end before ``end``.

    Returns the text and the offset just past the terminator.
    """
    end = min(end, len(data))
    stop = bytes(data[offset:end]).find(b"\0")
    if stop < 0:
        raise FormatError(f"{what}: no NUL terminator before byte {end}", path, offset=offset)
    return bytes(data[offset:offset + stop]).decode("latin-1"), offset + stop + 1
