"""Binary FBX read through a memory map (``fbx.load`` of a file of ``MAP_AT_LEAST`` bytes or more) against the
same bytes read: the same record tree from ``binary.parse_binary`` (compiled and Python walks; raw arrays copied out
of the map, zlib arrays inflated), the same Scene from ``fbx.load`` or the same FormatError, on every corpus FBX and
on files built or damaged here."""

from __future__ import annotations

import mmap
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io import fbx
from animkit.io.fbx import binary
from animkit.io.fbx.tree import FBXNode
from helpers import corpus_dir
from scene_fingerprint import flatten


def _corpus_fbx() -> list[Path]:
    return sorted(p for p in (corpus_dir() / "assimp" / "FBX").rglob("*") if p.suffix.lower() == ".fbx")


def _same_node(a: FBXNode, b: FBXNode) -> None:
    assert (a.name, a.where, len(a.props), len(a.children)) == (b.name, b.where, len(b.props), len(b.children))
    for p, q in zip(a.props, b.props, strict=True):
        assert type(p) is type(q), (a.name, p, q)
        if isinstance(p, np.ndarray):
            assert p.dtype == q.dtype and p.tobytes() == q.tobytes() and p.flags.writeable == q.flags.writeable
        else:
            assert p == q
    for x, y in zip(a.children, b.children, strict=True):
        _same_node(x, y)


def _tree(data: Any, compiled: bool) -> FBXNode | str:
    try:
        return binary.parse_binary(data, "m.fbx", compiled=compiled)[0]
    except FormatError as exc:
        return str(exc)


def _mapped(path: Path, compiled: bool) -> FBXNode | str:
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mapped:
        return _tree(mapped, compiled)


def _check(path: Path) -> None:
    data = path.read_bytes()
    for compiled in (True, False) if binary.COMPILED else (False,):
        read, mapped = _tree(data, compiled), _mapped(path, compiled)
        assert type(read) is type(mapped), path
        if isinstance(read, str):
            assert read == mapped
        else:
            assert isinstance(mapped, FBXNode)
            _same_node(read, mapped)


def _raw_arrays_file() -> bytes:
    """A binary FBX 7.4 file of one record per array: raw (encoding 0) and zlib arrays of every type."""
    out = bytearray(binary.MAGIC + b"\x1a\x00" + struct.pack("<I", 7400))
    rng = np.random.default_rng(3)
    for code in "fdlibc":
        values = rng.integers(-50, 50, 37).astype(binary.ARRAYS[code]).tobytes()
        for encoding, body in ((0, values), (1, zlib.compress(values))):
            prop = code.encode() + struct.pack("<III", 37, encoding, len(body)) + body + b"S" + struct.pack("<I", 2) + b"ok"
            out += struct.pack("<IIIB", len(out) + 14 + len(prop), 2, len(prop), 1) + b"A" + prop
    return bytes(out + bytes(13))


def test_binary_trees_from_a_memory_map_equal_those_from_bytes_on_the_corpus() -> None:
    files = [p for p in _corpus_fbx() if binary.is_binary(p.read_bytes()[:32])]
    assert len(files) > 10
    for path in files:
        _check(path)


def test_binary_trees_from_a_memory_map_equal_those_from_bytes_on_made_and_damaged_files(tmp_path: Path) -> None:
    good = _raw_arrays_file()
    rng = np.random.default_rng(8)
    cases = [good, good[:-13], good[:200]]
    for _ in range(40):
        bad = bytearray(good)
        bad[int(rng.integers(27, len(bad)))] ^= 1 << int(rng.integers(0, 8))
        cases.append(bytes(bad))
    for i, case in enumerate(cases):
        path = tmp_path / f"{i}.fbx"
        path.write_bytes(case)
        _check(path)
    assert isinstance(_tree(good, True), FBXNode)


def _load(path: Path) -> list[Any] | str:
    try:
        return _exact(flatten(fbx.load(path)))
    except FormatError as exc:
        return str(exc)


def _from_bytes(path: Path) -> list[Any] | str:
    try:
        scene = fbx.from_bytes(path.read_bytes(), path)
    except FormatError as exc:
        return str(exc)
    scene.name = path.stem
    return _exact(flatten(scene))


def _exact(fields: dict[str, Any]) -> list[Any]:
    """The flattened Scene's fields with arrays as (dtype, shape, bytes): comparable with ``==``, bit for bit."""
    return [(k, (v.dtype.str, v.shape, v.tobytes()) if isinstance(v, np.ndarray) else v) for k, v in fields.items()]


def test_load_maps_binary_files_and_gives_the_scene_of_their_bytes(monkeypatch: pytest.MonkeyPatch,
                                                                   tmp_path: Path) -> None:
    """Every corpus FBX and a cut binary one, the binary ones all mapped (``MAP_AT_LEAST`` 0), the ASCII ones read."""
    maps = []
    real = mmap.mmap

    def counting(*args: Any, **kwargs: Any) -> mmap.mmap:
        maps.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(fbx, "MAP_AT_LEAST", 0)
    monkeypatch.setattr(mmap, "mmap", counting)
    duck = corpus_dir() / "assimp/FBX/nonbsd/2013_BINARY/duck.fbx"
    cut = tmp_path / "cut.fbx"
    cut.write_bytes(duck.read_bytes()[:300_000])
    files = [*_corpus_fbx(), cut]
    for path in files:
        assert _load(path) == _from_bytes(path), path
    assert len(maps) == sum(binary.is_binary(p.read_bytes()[:32]) for p in files) > 10
    assert "offset" in str(_load(cut))
