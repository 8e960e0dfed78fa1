"""Hostile .x files (issue 13 items 1 and 2): bounded time for separator runs, bounded memory for MSZIP.

Each case is generated from the corpus's skinned cube.  Before the fixes a cube
with 16 KiB of NUL padding took 52 s to load, 8,000 trailing spaces 15 s (a
trailing separator run was rescanned from each of its bytes), a run of
``1#AE`` glued to a name took exponential time, a digit run beside ``1.#IND``
cubic time, and an MSZIP file declaring 1 GiB inflated it all, joined from pieces.
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import time
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.errors import FormatError
from animkit.io.x import from_bytes, mszip, tokens
from helpers import REPO, corpus_dir

QUICK_S = 1.0
"""Every case here takes milliseconds now; a second leaves room for a loaded CI machine."""


def _cube() -> bytes:
    return (corpus_dir() / "assimp" / "X" / "test_cube_text.x").read_bytes()


def _timed_load(data: bytes, **options: object) -> tuple[animkit.Scene | FormatError, float]:
    """(the Scene or the FormatError, seconds) of loading ``data``."""
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result: animkit.Scene | FormatError = from_bytes(data, **options)
        except FormatError as exc:
            result = exc
    return result, time.perf_counter() - start


@pytest.mark.parametrize("tail", [b"\0" * 16384, b" " * 8000, b",;\r\n\t" * 20000, b"\0 ;" * 50000],
                         ids=["16KiB NUL", "8000 spaces", "100k separators", "150k mixed"])
def test_trailing_separator_runs_load_quickly(tail: bytes, tokenizer: str) -> None:
    cube = _cube()
    plain, _ = _timed_load(cube)
    padded, seconds = _timed_load(cube + tail)
    assert seconds < QUICK_S
    assert isinstance(padded, animkit.Scene)
    assert padded.meshes[0].num_vertices == plain.meshes[0].num_vertices == 24
    assert np.array_equal(padded.meshes[0].positions, plain.meshes[0].positions)


def test_separator_runs_inside_the_file_load_quickly(tokenizer: str) -> None:
    """A long run between two tokens was always linear; it must stay so (and keep the numbers)."""
    cube = _cube()
    at = cube.index(b"Mesh")
    padded, seconds = _timed_load(cube[:at] + b" ,;\0" * 100000 + cube[at:])
    assert seconds < QUICK_S
    assert isinstance(padded, animkit.Scene) and padded.meshes[0].num_triangles == 12


def test_backtracking_inputs_fail_quickly(tokenizer: str) -> None:
    """Number-like text that the tokenizer's number pattern could split many ways: an error, at once."""
    cube = _cube()
    for junk in (b"1" + b"#AE1" * 20000 + b"x", b"1" * 200000 + b" 1.#IND"):
        result, seconds = _timed_load(cube + b"\nHeader {" + junk + b"}\n")
        assert seconds < QUICK_S
        assert isinstance(result, (animkit.Scene, FormatError))
    ind = tokens.IND_VALUE.sub(b"0", b"1" * 100000 + b" -1.#IND00 2")
    assert ind.endswith(b" 0 2")  # the value itself is still replaced


def test_content_end() -> None:
    assert tokens.content_end(b"ab ,;\n\t\x0b\x0c") == 2
    assert tokens.content_end(b" ;," * 10000) == 0
    assert tokens.content_end(b"") == 0
    assert tokens.content_end(b"x" + b" " * 100000) == 1


def _zeros_file(body_head: bytes, inflated: int, declared: int | None = None) -> bytes:
    """A tzip .x: ``body_head`` then NUL bytes up to ``inflated`` body bytes, in 32 KiB MSZIP blocks.

    Blocks of zeros deflate to a few dozen bytes and, with the previous block as
    history, all the same: the file is built without compressing every block.
    ``declared`` replaces the decompressed size the header gives (default: the true one).
    """
    first = body_head + bytes(mszip.BLOCK_MAX - len(body_head))
    out = [mszip.compress(first)[4:]]
    comp = zlib.compressobj(9, zlib.DEFLATED, -15, zdict=bytes(mszip.WINDOW))
    zero = comp.compress(bytes(mszip.BLOCK_MAX)) + comp.flush()
    full, rest = divmod(inflated - mszip.BLOCK_MAX, mszip.BLOCK_MAX)
    out.append((struct.pack("<HH", mszip.BLOCK_MAX, len(zero) + 2) + b"CK" + zero) * full)
    if rest:
        comp = zlib.compressobj(9, zlib.DEFLATED, -15, zdict=bytes(mszip.WINDOW))
        tail = comp.compress(bytes(rest)) + comp.flush()
        out.append(struct.pack("<HH", rest, len(tail) + 2) + b"CK" + tail)
    size = inflated + 16 if declared is None else declared
    return b"xof 0303tzip0032" + struct.pack("<I", size) + b"".join(out)


def test_mszip_of_64MiB_zeros_is_refused_at_once() -> None:
    """The issue's case: a small file inflating to 64 MiB of zeros, refused by the default cap."""
    data = _zeros_file(_cube()[16:], 64 << 20)
    assert len(data) < 200_000
    result, seconds = _timed_load(data)
    assert seconds < QUICK_S
    assert isinstance(result, FormatError) and "more than the" in str(result) and result.offset == 16
    assert mszip.inflation_cap(len(data)) == 64 * len(data)
    assert mszip.inflation_cap(100 << 20) == 512 << 20


def test_mszip_padding_within_a_raised_cap_loads(tokenizer: str) -> None:
    data = _zeros_file(_cube()[16:], 8 << 20)
    result, seconds = _timed_load(data, max_inflated_bytes=16 << 20)
    assert seconds < QUICK_S
    assert isinstance(result, animkit.Scene) and result.meshes[0].num_vertices == 24
    result, _ = _timed_load(data, max_inflated_bytes=1 << 20)
    assert isinstance(result, FormatError) and "max_inflated_bytes option" in str(result)


def test_mszip_blocks_past_the_declared_size_are_refused() -> None:
    data = _zeros_file(_cube()[16:], 1 << 20, declared=(256 << 10) + 16)
    result, _ = _timed_load(data, max_inflated_bytes=64 << 20)
    assert isinstance(result, FormatError) and "inflate to more than the 262144 bytes" in str(result)


_MEASURE = """
import json, sys, tracemalloc
sys.path.insert(0, sys.argv[1])
from animkit.errors import FormatError
from animkit.io.x import from_bytes
data = open(sys.argv[2], "rb").read()
cap = None if sys.argv[3] == "-" else int(sys.argv[3])
tracemalloc.start()
try:
    from_bytes(data, max_inflated_bytes=cap)
    outcome = "loaded"
except FormatError as exc:
    outcome = str(exc)
print(json.dumps({"peak": tracemalloc.get_traced_memory()[1], "outcome": outcome}))
"""


def _peak(tmp_path: Path, data: bytes, cap: int | None) -> tuple[int, str]:
    """Peak traced bytes and outcome of ``from_bytes`` in a fresh process (the file's own bytes excluded)."""
    path = tmp_path / "bomb.x"
    path.write_bytes(data)
    done = subprocess.run([sys.executable, "-c", _MEASURE, str(REPO / "src"), str(path), "-" if cap is None else str(cap)],
                          capture_output=True, text=True, check=True, timeout=120)
    found = json.loads(done.stdout.strip().splitlines()[-1])
    return found["peak"], found["outcome"]


def test_mszip_bomb_is_refused_without_allocating(tmp_path: Path) -> None:
    """1.7 MB declaring (and really holding) 1 GiB: refused with under 1 MB allocated."""
    bomb = _zeros_file(_cube()[16:], 1 << 30)
    assert 1_000_000 < len(bomb) < 2_500_000
    peak, outcome = _peak(tmp_path, bomb, None)
    assert "declares 1073741840 decompressed bytes, more than the" in outcome
    assert peak < 1 << 20


def test_mszip_inflates_into_one_buffer(tmp_path: Path) -> None:
    """Allowed to inflate 32 MiB: the peak is that one buffer (+ small change), not pieces + their join."""
    size = 32 << 20
    peak, outcome = _peak(tmp_path, _zeros_file(_cube()[16:], size), 64 << 20)
    assert outcome == "loaded"
    assert size < peak < size + (6 << 20)
    declared = 128 << 20  # allowed by the cap, but the blocks hold only 32 MiB: the stated bound is the declared size
    peak, outcome = _peak(tmp_path, _zeros_file(_cube()[16:], size, declared=declared + 16), 256 << 20)
    assert "hold 33554432 of the 134217728 bytes" in outcome
    assert peak < declared + (6 << 20)


def test_tokenizer_accepts_an_inflated_buffer() -> None:
    """The tokenizers read the bytearray MSZIP gives in place (NULs become spaces there, no copy)."""
    body = bytearray(b"Header { 1; 0; 1; }\0\0\0")
    ts = tokens.tokenize_text(body)
    assert ts.data is body and body.endswith(b"   ")
    assert [tokens.KIND_NAMES[k] for k in ts.kinds] == ["name", "'{'", "numbers", "'}'"]
    assert tokens.numbers(ts, [ts.values[2]]).tolist() == [1.0, 0.0, 1.0]
