"""The compiled text .x tokenizer (animkit.io.x._xtext) gives exactly what the regex reference gives.

Tokens (kinds, values, offsets), the plain decimals of every number run (bit for
bit) and the errors, on the corpus, on every corpus file as parsed XFile, and on
random text built from the bytes the grammar cares about.
"""

from __future__ import annotations

import random

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io.x import tokens as tk
from animkit.io.x.parser import parse_objects
from animkit.io.x.templates import read_file
from animkit.io.x.tokens import strict_numbers
from helpers import corpus_dir, fuzz_examples, same_records

pytest.importorskip("animkit.io.x._xtext", reason="the compiled tokenizer is not built")

TEXT_FILES = ("BCN_Epileptic.X", "Testwuson.X", "anim_test.x", "kwxport_test_cubewithvcolors.x", "test.x",
              "test_cube_text.x")


def _outcome(data: bytes, compiled: bool) -> tuple:
    """What a tokenizer makes of ``data``: the token lists and each indexed run's numbers, or the error."""
    try:
        ts = tk.tokenize_text(data, compiled=compiled)
    except FormatError as exc:
        return ("error", str(exc))
    numbers = sorted((start, ts.every[lo:hi].tobytes()) for start, (lo, hi) in ts.ranges.items())
    return ("tokens", ts.kinds, ts.values, ts.offsets, numbers)


@pytest.mark.parametrize("name", TEXT_FILES)
def test_corpus_tokens_and_files_are_identical(name: str) -> None:
    data = (corpus_dir() / "assimp" / "X" / name).read_bytes()
    body = data[16:]
    fast, slow = _outcome(body, True), _outcome(body, False)
    assert fast == slow
    assert fast[0] == "tokens" and len(fast[4]) > 0  # the files' numbers went through the indexed path
    head = {"version": "03.03", "encoding": "text", "float_bits": 32}
    files = []
    for compiled in (True, False):
        ts = tk.tokenize_text(body, compiled=compiled)
        objects, _ = parse_objects(ts)
        with strict_numbers():
            files.append(read_file(ts, objects, head))
    assert same_records(files[0], files[1])


def test_numbers_by_the_numbers() -> None:
    ts = tk.tokenize_text(b"Mesh { 3; -1.5, 2;.25 ;\n 123456789012345; -0., 7.;; }", compiled=True)
    assert tk.KIND_NAMES[ts.kinds[2]] == "numbers"
    got = tk.numbers(ts, [ts.values[2]])
    assert got.tolist() == [3.0, -1.5, 2.0, 0.25, 123456789012345.0, -0.0, 7.0]
    assert np.signbit(got[5])
    # 16 digits, exponents, '+' and 1.#IND are left to the per-object parser (not indexed), with its values
    ts = tk.tokenize_text(b"A { 1234567890123456; 1e3; +2; -1.#IND00; }", compiled=True)
    assert ts.ranges == {}
    assert tk.numbers(ts, [ts.values[2]]).tolist() == [1234567890123456.0, 1000.0, 2.0, 0.0]


@pytest.mark.parametrize("body, message", [
    (b"Header { " + b"n" * 5000 + b" }", "a name of 5000 bytes"),
    (b'Header { "open', "a string without its closing quote"),
    (b'Header { "' + b"s" * 4097 + b'" }', "a string of 4097 bytes"),
    (b"Header { <1234-5678 \n }", "a GUID without its closing '>'"),
])
def test_errors_are_the_same(body: bytes, message: str) -> None:
    fast, slow = _outcome(body, True), _outcome(body, False)
    assert fast == slow and fast[0] == "error" and message in fast[1] and "line 1" in fast[1]


def _random_text(rng: random.Random) -> bytes:
    alphabet = rng.choice([b"0123456789.-+eE#INDQAZ ,;\n\t\r\x0b\x0c{}\"<>[]()abx_/\xe9",
                           b"0123456789 ,;.-\n", b"19.-e#IND ;"])
    size = rng.choice([4, 12, 40, 120])
    return bytes(rng.choice(alphabet) for _ in range(rng.randint(0, size)))


def test_random_text_gives_the_same_outcome() -> None:
    """Number runs glued to names, exponents, 1.#IND, unclosed strings and GUIDs, comments (2,000 cases here;
    300,000 such cases ran clean while the tokenizer was written)."""
    rng = random.Random(20261217)
    for _ in range(fuzz_examples(2000)):
        data = _random_text(rng)
        assert _outcome(data, True) == _outcome(data, False), data


def test_bytearray_input_and_latin1_names() -> None:
    body = bytearray(b'Frame caf\xe9 { "na\xefve"; 1.5; }\0\0')
    fast = _outcome(bytes(body.replace(b"\0", b" ")), True)
    assert fast == _outcome(bytes(body.replace(b"\0", b" ")), False)
    ts = tk.tokenize_text(body, compiled=True)
    assert ts.values[1] == "caf\xe9" and ts.values[3] == "na\xefve"
