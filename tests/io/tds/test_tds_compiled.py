"""The compiled walk of 3DS triangle objects (``_native.tds_tri``) against editor.read_tri_object's Python walk:
the same objects on the corpus, on fixtures with every sub-chunk, and on damaged files, where both raise the
same FormatError (the compiled walk declines and the Python walk raises)."""

from __future__ import annotations

import numpy as np
import pytest

import tds_writer as w
from animkit.errors import FormatError
from animkit.io import tds
from animkit.io.tds import editor
from helpers import corpus_dir

pytestmark = pytest.mark.skipif(not editor.COMPILED, reason="animkit._native not built")


def _parse(data: bytes, compiled: bool, monkeypatch) -> object:
    """The parse's objects as plain values (or the FormatError's text), walked in C or in Python only."""
    with monkeypatch.context() as m:
        m.setattr(editor, "COMPILED", compiled)
        try:
            with np.errstate(all="ignore"):
                found = tds.parse(data, "f.3ds")[0]
        except FormatError as exc:
            return f"FormatError {exc} @ {exc.offset}"
    out = []
    for obj in found.objects:
        row: list[object] = [obj.name, obj.groups and [(g, a.dtype.str, a.tobytes()) for g, a in obj.groups], obj.color,
                             obj.offset]
        for name in ("vertices", "faces", "face_flags", "uvs", "matrix", "smoothing", "vertex_flags"):
            a = getattr(obj, name)
            row.append(None if a is None else (a.dtype.str, a.shape, a.flags.c_contiguous, a.tobytes()))
        out.append(row)
    return out


def _corpus() -> list[bytes]:
    root = corpus_dir() / "assimp" / "3DS"
    return [p.read_bytes() for p in sorted(root.rglob("*")) if p.suffix.lower() == ".3ds" and p.stat().st_size]


def _fixture() -> bytes:
    body = w.chunk(0x4100, b"",
                   w.chunk(0x4110, np.array([3], "<u2").tobytes() + np.arange(9, dtype="<f4").tobytes()),
                   w.chunk(0x4111, np.array([3, 1, 2, 3], "<u2").tobytes()),
                   w.chunk(0x4140, np.array([3], "<u2").tobytes() + np.linspace(0, 1, 6, dtype="<f4").tobytes()),
                   w.mesh_matrix(np.diag([2.0, 3.0, 4.0, 1.0])),
                   w.chunk(0x4165, b"\x07"),
                   w.chunk(0x4120, np.array([2, 0, 1, 2, 7, 2, 1, 0, 5], "<u2").tobytes(),
                           w.chunk(0x4130, w.cstr("a\xe9") + np.array([1, 1], "<u2").tobytes()),
                           w.chunk(0x4130, w.cstr("b") + np.array([2, 0, 1], "<u2").tobytes()),
                           w.chunk(0x4150, np.array([1, 6], "<u4").tobytes()),
                           w.chunk(0x1234, b"xyz")),
                   w.chunk(0x9999, b"skipped"))
    return w.file([w.chunk(0x4000, w.cstr("obj"), body), w.tri_object("cube", [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
                                                                     [(0, 1, 2)])])


def test_compiled_walk_gives_the_python_objects(monkeypatch):
    for data in [*_corpus(), _fixture()]:
        got = _parse(data, True, monkeypatch)
        assert isinstance(got, list) and got
        assert got == _parse(data, False, monkeypatch)


def test_compiled_walk_on_damaged_files_gives_the_python_objects_or_error(monkeypatch):
    """Bytes changed, chunk lengths changed and files cut short: the same objects, or the same error."""
    rng = np.random.default_rng(5)
    files = [_fixture(), *(d for d in _corpus() if len(d) < 40_000)]
    for t in range(600):
        data = bytearray(files[t % len(files)])
        kind = t % 3
        for _ in range(int(rng.integers(1, 4))):
            at = int(rng.integers(0, len(data)))
            if kind == 0:
                data[at] = int(rng.integers(0, 256))
            elif kind == 1:  # a chunk length (after a plausible id) nudged
                heads = [i for i in range(len(data) - 6) if data[i + 1] in (0x41, 0x40)]
                if heads:
                    i = heads[int(rng.integers(0, len(heads)))]
                    data[i + 2:i + 6] = (int.from_bytes(data[i + 2:i + 6], "little") + int(rng.integers(-9, 9))
                                         & 0xFFFFFFFF).to_bytes(4, "little")
            else:
                del data[at:]
                break
        data = bytes(data)
        assert _parse(data, True, monkeypatch) == _parse(data, False, monkeypatch), t


def _chunks(data: bytes, start: int, end: int, compiled: bool, monkeypatch) -> object:
    from animkit.io.tds import chunks

    with monkeypatch.context() as m:
        m.setattr(chunks, "COMPILED", compiled)
        try:
            return [tuple(ch) + (type(ch).__name__, ch.body) for ch in chunks.children(data, start, end, "f.3ds")]
        except FormatError as exc:
            return f"FormatError {exc} @ {exc.offset}"


def test_compiled_chunk_list_is_the_generator_walk(monkeypatch):
    """tds_chunks against chunks.walk: every chunk's children on the corpus and a fixture, and random byte ranges
    of damaged files (a stray tail, short or overlong lengths), the same chunks or error."""
    from animkit.io.tds import chunks

    if not chunks.COMPILED:
        pytest.skip("animkit._native not built")
    rng = np.random.default_rng(6)
    for data in [*_corpus(), _fixture()]:
        todo = [(0, len(data))]
        while todo:
            start, end = todo.pop()
            got = _chunks(data, start, end, True, monkeypatch)
            assert got == _chunks(data, start, end, False, monkeypatch)
            if isinstance(got, list):
                todo.extend((ch[1] + 6, ch[2]) for ch in got[:8] if ch[0] in (0x4D4D, 0x3D3D, 0x4000, 0xAFFF, 0xB000))
        for _ in range(200):
            damaged = bytearray(data[: int(rng.integers(0, len(data) + 1))])
            if damaged:
                damaged[int(rng.integers(0, len(damaged)))] = int(rng.integers(0, 256))
            start = int(rng.integers(0, len(damaged) + 1))
            end = int(rng.integers(start, len(damaged) + 1))
            assert (_chunks(bytes(damaged), start, end, True, monkeypatch)
                    == _chunks(bytes(damaged), start, end, False, monkeypatch))
