"""The record walk's shared strings and sized property lists (``_fbxbin.tree``: a cache of short record names and
ASCII ``S`` values, property lists made at their length up to 64) and ``unique_corners``' small-count sorts
(insertion sort, 8-bit radix digits) against their references: the Python walk's tree, value for value and type for
type, and ``collada.geometry.unique_rows``."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from animkit.io.collada.geometry import unique_rows
from animkit.io.fbx import binary, geometry
from animkit.io.fbx.tree import FBXNode

needs_fbxbin = pytest.mark.skipif(not binary.COMPILED, reason="animkit.io.fbx._fbxbin is not built, or ANIMKIT_NO_NATIVE is set")


def _string(code: bytes, raw: bytes) -> bytes:
    return code + struct.pack("<I", len(raw)) + raw


def _file(records: list[tuple[bytes, list[bytes]]]) -> bytes:
    """A binary FBX 7.4 file of these top-level records (name, encoded properties)."""
    out = bytearray(binary.MAGIC + b"\x1a\x00" + struct.pack("<I", 7400))
    for name, props in records:
        body = b"".join(props)
        out += struct.pack("<IIIB", len(out) + 13 + len(name) + len(body), len(props), len(body), len(name)) + name + body
    return bytes(out + bytes(13))


def _same(a: FBXNode, b: FBXNode) -> None:
    assert (a.name, a.where, len(a.props), len(a.children)) == (b.name, b.where, len(b.props), len(b.children))
    for p, q in zip(a.props, b.props, strict=True):
        assert type(p) is type(q) and p == q, (a.name, p, q)
    for x, y in zip(a.children, b.children, strict=True):
        _same(x, y)


def _both(data: bytes) -> FBXNode:
    fast, slow = binary.parse_binary(data, "c.fbx", compiled=True)[0], binary.parse_binary(data, "c.fbx", compiled=False)[0]
    _same(fast, slow)
    return fast


@needs_fbxbin
def test_cached_names_and_strings_equal_the_python_walk() -> None:
    """Record names and S values of the same bytes, repeated and interleaved: latin-1 names with bytes over 0x7f
    (whose S values decode as UTF-8, with replacement), valid UTF-8, empty, 1 to 8 bytes, just over 8, 48 (the
    longest cached) and 49 bytes, 255-byte names; property counts 0, 1, 64 (the longest list made at its length),
    65 and 200."""
    words = [b"", b"P", b"Pr", b"Model", b"Vertices", b"Vertices2", b"Properties70", b"N\xe9", b"\xc3\xa9t\xc3\xa9",
             b"\xff\xfe", b"A" * 48, b"A" * 49, b"B" * 47 + b"\xe9", b"C" * 255, b"Lcl Translation",
             b"Lcl Translatioo", b"Name\x00\x01Model"]
    records = []
    for round_ in range(3):
        for i, w in enumerate(words):
            props = [_string(b"S", v) for v in words[i:] + words[:i]] + [b"I" + struct.pack("<i", round_)]
            records.append((w[:255], props))
            records.append((words[-1 - i][:255], [_string(b"S", w)]))
    for count in (0, 1, 63, 64, 65, 200):
        records.append((b"Many", [_string(b"S", words[k % len(words)]) if k % 3 else b"D" + struct.pack("<d", k / 7)
                                  for k in range(count)]))
    root = _both(_file(records))
    assert root.children[14].name == "N\xe9"  # a latin-1 name ...
    assert root.children[15].props[0] == "N\ufffd"  # ... and the same bytes as an S value just after: UTF-8, replaced


@needs_fbxbin
def test_cached_strings_equal_the_python_walk_on_random_names() -> None:
    """Many short random names and S values over a few bytes (ASCII and not) that collide in the cache's slots."""
    rng = np.random.default_rng(5)
    alphabet = np.frombuffer(b"ab\x00\x01\x7f\x80\xc3\xa9Z", np.uint8)
    for _ in range(20):
        records = []
        for _ in range(300):
            name = alphabet[rng.integers(0, alphabet.size, int(rng.integers(0, 12)))].tobytes()
            props = [_string(b"S", alphabet[rng.integers(0, alphabet.size, int(rng.integers(0, 60)))].tobytes())
                     for _ in range(int(rng.integers(0, 4)))]
            records.append((name, props))
        _both(_file(records))


@needs_fbxbin
@pytest.mark.parametrize("distinct", [1, 2, 23, 24, 25, 300, 4095, 4096, 4097])
def test_unique_corners_small_sorts_equal_unique_rows(distinct: int) -> None:
    """Distinct key counts about the insertion sort's (24) and the 8-bit digits' (below 4096) limits, keys over
    spans from 2 up to 2**61 (every digit pass), repeated in random order."""
    rng = np.random.default_rng(distinct)
    for span in (2**61, 2**20, 5000):
        keys = np.unique(rng.integers(0, span, 3 * distinct + 10, dtype=np.int64))[:distinct]
        if keys.size < distinct:
            continue
        rows = rng.permutation(np.concatenate([keys, keys[rng.integers(0, distinct, 2 * distinct)]]))
        columns = [rows, rng.integers(0, 1, rows.size, dtype=np.int64)]
        got = geometry.unique_corners(columns, compiled=True)
        want = unique_rows(np.stack(columns, axis=1))
        assert all(np.array_equal(a, b) and a.dtype == b.dtype for a, b in zip(got, want, strict=True))
        first, inverse = np.empty(rows.size, np.int64), np.empty(rows.size, np.int64)
        assert binary._fbxbin.unique_corners(columns, first, inverse) == distinct
