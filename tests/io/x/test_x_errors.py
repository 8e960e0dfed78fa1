"""DirectX .x: bad input raises FormatError with a line or byte offset, never another exception or a hang."""

from __future__ import annotations

import contextlib
import random
import re
import signal
import struct
import warnings
from pathlib import Path

import pytest

import animkit
from animkit import FormatError
from animkit.io.x import from_bytes
from helpers import corpus_dir, fuzz_examples
from test_x_encodings import MINIMAL, MINIMAL_TOKENS, binary_body, x_file

HEAD = b"xof 0303txt 0032\n"


def write(tmp_path: Path, data: bytes, name: str = "bad.x") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def load_quietly(path: Path, **options: object) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return animkit.load(path, **options)


def from_bytes_quietly(data: bytes) -> animkit.Scene:
    """Bytes -> Scene without the registry (which would wrap a stray exception as FormatError)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return from_bytes(data, "mem.x")


def assert_format_error(tmp_path: Path, data: bytes, match: str) -> FormatError:
    with pytest.raises(FormatError, match=match) as info:
        load_quietly(write(tmp_path, data))
    err = info.value
    assert not err.reason.startswith("unexpected"), f"the loader did not raise it itself: {err}"
    assert err.line is not None or err.offset is not None, f"no position in {err}"
    return err


@pytest.mark.parametrize(("data", "match"), [
    (b"", "the file is empty"),
    (b"xof 0303", "less than the 16-byte"),
    (b"xaf 0303txt 0032\nFrame A {}", "magic"),
    (b"xof 03a3txt 0032\nFrame A {}", "version"),
    (b"xof 0303cmp 0032\nFrame A {}", "unknown .x format"),
    (b"xof 0303txt 0016\nFrame A {}", "float size"),
])
def test_bad_headers(tmp_path: Path, data: bytes, match: str) -> None:
    assert_format_error(tmp_path, data, match)


TEXT_CASES = [
    (b"Frame A {\n Frame B {\n }\n", r"Frame 'A' is not closed"),
    (b"Frame A { }\n}\n", "without a matching"),
    (b"Mesh M { 1000; 0;0;0;; 0;; }", r"vertices needs 3000 numbers|nVertices is 1000"),
    (b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,5;; }", r"vertex index 5 is outside 0..2"),
    (b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 2; 3;0,1,2;; }", "faces do not fit"),
    (b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; SkinWeights { \"B\"; 1; 7; 1.0; "
     b"1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1;; } }", r"skin weight vertex: index 7"),
    (b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; MeshMaterialList { 1; 1; 3;; } }", "face material: index 3"),
    (b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; MeshMaterialList { 1; 2; 0,0;; } }", "2 face material indices"),
    (b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; MeshTextureCoords { 2; 0;0;, 1;1;; } }", "2 texture coordinates"),
    (b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; MeshNormals { 5; 0;0;1;; 0;; } }", "nNormals is 5, more than the 1"),
    (b"Frame A {}\nAnimationSet S { Animation { {A} AnimationKey { 7; 1; 0;3;1,1,1;;; } } }", "unknown key type 7"),
    (b"Frame A {}\nAnimationSet S { Animation { {A} AnimationKey { 0; 1; 0;3;1,1,1;;; } } }", "needs 4"),
    (b"Frame A {}\nAnimationSet S { Animation { {A} AnimationKey { 2; 9; 0;3;1,1,1;;; } } }", "nKeys is 9, more than the 2"),
    (b"Frame A { junk 1; }", "expected '{' after 'junk'"),
    (b"Frame A { { 1 } }", "opens neither"),
    (b"Material M { 1;1;1;1;; 1; 0;0;0;; 0;0;0;; TextureFilename { \"abc; } }", "closing quote"),
    (b"template T { <1234 DWORD a; }", "closing '>'"),
    (b"Frame A { FrameTransformMatrix { 1,0,0; } }", "frameMatrix needs 16"),
    (b"Frame A { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1..5;; } }", "unreadable numbers"),
]


@pytest.mark.parametrize(("body", "match"), TEXT_CASES)
def test_bad_text_data(tmp_path: Path, body: bytes, match: str) -> None:
    err = assert_format_error(tmp_path, HEAD + body, match)
    assert err.line is not None


def test_error_names_the_line(tmp_path: Path) -> None:
    body = b"Frame A {\n}\nFrame B {\n Mesh M {\n  2; 0;0;0;;\n }\n}\n"
    err = assert_format_error(tmp_path, HEAD + body, "nVertices is 2, more than the 1")
    assert err.line == 5 and "bad.x" in str(err) and "line 5" in str(err)


def test_huge_names_and_strings(tmp_path: Path) -> None:
    long = b"N" * 100_000
    assert_format_error(tmp_path, HEAD + b"Frame " + long + b" { }", "a name of 100000 bytes")
    mat = b"Material M { 1;1;1;1;; 1; 0;0;0;; 0;0;0;; TextureFilename { \"" + long + b"\"; } }"
    assert_format_error(tmp_path, HEAD + mat, "a string of 100000 bytes")
    data = x_file(binary_body([("N", "Frame"), ("N", "N" * 100_000), "{", "}"]), b"bin ")
    assert_format_error(tmp_path, data, "a name of 100000 bytes")


def test_nesting_10000_deep_is_an_error_not_a_recursion_error(tmp_path: Path) -> None:
    deep = b"Frame a {\n" * 10_000 + b"}\n" * 10_000
    err = assert_format_error(tmp_path, HEAD + deep, "nested more than 1000 deep")
    assert err.line == 1002  # line 1 is the header, frame n is on line n + 1
    tokens = [("N", "Frame"), ("N", "a"), "{"] * 10_000 + ["}"] * 10_000
    assert_format_error(tmp_path, x_file(binary_body(tokens), b"bin "), "nested more than 1000 deep")


def test_deep_but_allowed_hierarchy_loads(tmp_path: Path) -> None:
    chain = b"".join(b"Frame f%d { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 1,0,0,1;; }\n" % i for i in range(900))
    scene = load_quietly(write(tmp_path, HEAD + chain + b"}" * 900))
    assert len(scene.nodes) == 900 and scene.nodes[899].parent == 898
    frame = animkit.evaluate(scene, None, 0.0)
    assert frame.node_world[899][0, 3] == pytest.approx(900.0)


def _compressed_cube() -> bytes:
    return (corpus_dir() / "assimp" / "X" / "test_cube_compressed.x").read_bytes()


def test_bad_compressed_blocks(tmp_path: Path) -> None:
    data = _compressed_cube()
    raw_size, comp_size = struct.unpack_from("<HH", data, 20)
    claim = data[:22] + struct.pack("<H", 60000) + data[24:]
    assert_format_error(tmp_path, claim, "runs past the end of the file")
    assert_format_error(tmp_path, data[:24] + b"XX" + data[26:], "'CK' signature")
    assert_format_error(tmp_path, data[:20] + struct.pack("<H", 40000) + data[22:], "declares 40000 bytes")
    assert_format_error(tmp_path, data[:20] + struct.pack("<H", raw_size - 1) + data[22:], "not the")
    assert_format_error(tmp_path, data[:16] + struct.pack("<I", 100) + data[20:], "more than the 84 bytes")
    (total,) = struct.unpack_from("<I", data, 16)
    assert_format_error(tmp_path, data[:16] + struct.pack("<I", total + 1000) + data[20:], "truncated")
    # past the cap (64x the file's 775 bytes): refused before inflating anything
    assert_format_error(tmp_path, data[:16] + struct.pack("<I", 10 ** 9) + data[20:], "more than the 49600 allowed")
    assert_format_error(tmp_path, data[:30] + bytes(16) + data[46:], "does not inflate|not the")
    assert_format_error(tmp_path, data[:18], "needs a 4-byte size")


def test_bad_binary_tokens(tmp_path: Path) -> None:
    good = binary_body(MINIMAL_TOKENS)
    four_byte_terminator = struct.pack("<HI", 2, 3) + b"abc" + struct.pack("<I", 20)
    assert_format_error(tmp_path, x_file(four_byte_terminator, b"bin "), "unknown binary token 0")
    assert_format_error(tmp_path, x_file(struct.pack("<H", 99) + good, b"bin "), "unknown binary token 99")
    huge = struct.pack("<HI", 7, 0xFFFFFFFF) + b"\0" * 16
    assert_format_error(tmp_path, x_file(huge, b"bin "), "float list of 4294967295 values")
    assert_format_error(tmp_path, x_file(struct.pack("<HI", 6, 1 << 30), b"bin "), "integer list of 1073741824")
    assert_format_error(tmp_path, x_file(good + b"\x0b", b"bin "), "ends inside a token")


def _cuts(data: bytes):
    for n in range(len(data)):
        yield n, data[:n]


@pytest.mark.parametrize("source", ["minimal text", "cube binary", "cube compressed"])
def test_truncation_at_every_byte(tmp_path: Path, source: str) -> None:
    if source == "minimal text":
        data = MINIMAL.encode()
    else:
        data = (corpus_dir() / "assimp" / "X" / f"test_cube_{source.split()[1]}.x").read_bytes()
    loaded = 0
    for n, cut in _cuts(data):
        try:
            from_bytes_quietly(cut)
        except FormatError as err:
            assert not err.reason.startswith("unexpected"), f"cut at {n}: {err}"
            assert err.line is not None or err.offset is not None
            continue
        loaded += 1
        if source == "minimal text":  # a valid prefix ends between top-level objects
            assert cut.count(b"{") == cut.count(b"}"), n
    assert loaded < len(data) // 10
    if source == "cube compressed":
        assert loaded == 0


class _Timeout(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds: int):
    """Fail instead of hanging (Unix; a no-op elsewhere)."""
    if not hasattr(signal, "SIGALRM"):
        yield
        return

    def fire(signum, frame):
        raise _Timeout(f"a load took more than {seconds} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One random corruption: flipped bytes, a cut, a duplicated or deleted range, a huge count, a changed number."""
    b = bytearray(data)
    how = rng.randrange(8)
    if how >= 6 and data[8:11] == b"txt":  # a number of the text replaced: counts, indices, key types
        spans = [m.span() for m in re.finditer(rb"\d+(?:\.\d+)?", data[16:])]
        if spans:
            start, end = spans[rng.randrange(len(spans))]
            new = rng.choice([b"0", b"1", b"2", b"3", b"4", b"-1", b"16", b"4294967295", b"1e300", b"0.5"])
            return data[:16 + start] + new + data[16 + end:]
    pos = rng.randrange(16, len(b)) if len(b) > 16 else 0
    if how == 0:
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] = rng.randrange(256)
    elif how == 1:
        del b[pos:pos + rng.randint(1, 64)]
    elif how == 2:
        b[pos:pos] = b[pos:pos + rng.randint(1, 64)]
    elif how == 3:
        b[pos:pos] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
    elif how == 4:
        b[pos:pos + 4] = rng.choice([b"\xff\xff\xff\xff", b"9999", b"\x00\x00\x01\x00", b"{{{{", b"}}}}"])
    else:
        b = b[:pos]
    return bytes(b)


def test_fuzz_corpus_files(tmp_path: Path) -> None:
    """Mutated corpus files load or raise FormatError: no other exception, no hang (ANIMKIT_FUZZ_EXAMPLES)."""
    folder = corpus_dir() / "assimp" / "X"
    sources = [(folder / n).read_bytes() for n in ("test_cube_text.x", "test_cube_binary.x", "test_cube_compressed.x",
                                                   "test.x", "kwxport_test_cubewithvcolors.x")]
    sources.append(MINIMAL.encode())
    sources.append(x_file(binary_body(MINIMAL_TOKENS, 64), b"bin ", 64))
    big = (folder / "Testwuson.X").read_bytes()
    rng = random.Random(20261213)
    examples = fuzz_examples(300)
    outcomes = {"loaded": 0, "FormatError": 0}
    for i in range(examples):
        source = big if i % 50 == 49 else rng.choice(sources)
        data = mutate(source, rng)
        with time_limit(20):
            try:
                scene = from_bytes_quietly(data) if i % 10 else load_quietly(write(tmp_path, data, "fuzz.x"))
                assert animkit.validate(scene, raise_errors=False) == [], f"example {i}"
                outcomes["loaded"] += 1
            except FormatError as err:
                assert "unexpected" not in err.reason, f"example {i}: {err}"
                outcomes["FormatError"] += 1
    assert outcomes["FormatError"] > examples // 10


def test_errors_in_compressed_files_name_the_decompressed_position(tmp_path: Path) -> None:
    body = binary_body([("N", "Frame"), ("N", "A"), "{", ("N", "Mesh"), "{", ("I", [5]), ("F", [0.0, 1.0]), "}", "}"])
    err = assert_format_error(tmp_path, x_file(body, b"bzip"), r"nVertices is 5.*\(in the decompressed data\)")
    assert err.offset == 16 + body.index(struct.pack("<H", 1) + struct.pack("<I", 4) + b"Mesh")
    text = b"Frame A {\n Mesh {\n  5; 0;0;0;;\n 0;;\n }\n}\n"
    err = assert_format_error(tmp_path, x_file(text, b"tzip"), "in the decompressed data")
    assert err.line == 2


def test_non_finite_keys_name_the_array_and_its_line(tmp_path: Path) -> None:
    """A key value overflowing float64 in text (1e999 reads as infinity) is a FormatError naming the sampler and the
    number's line (found again on the error path: the check runs on the Scene, after the tokens' offsets are gone)."""
    from test_x_encodings import MINIMAL

    text = MINIMAL.replace("30;3;1.0,2.0,0.0;;;", "30;3;1e999,2.0,0.0;;;")
    assert text != MINIMAL
    with pytest.raises(FormatError, match="animation keys hold numbers that are not finite") as info:
        load_quietly(write(tmp_path, text.encode()))
    assert "animation 0 ('Walk') sampler 1 values: 1 non-finite values (first at row 1)" in str(info.value)
    assert info.value.line == next(k for k, line in enumerate(text.splitlines(), 1) if "1e999" in line)


def test_key_times_past_float64_at_a_tiny_rate_are_the_registrys_error(tmp_path: Path) -> None:
    """Ticks over a ticks_per_second of 1e-300 overflow to infinity: the .x format checks every array the
    registry's check would (it says so, ``checks_finite``), key times included, with the registry's message."""
    text = (b"xof 0303txt 0032\nFrame A { FrameTransformMatrix { 1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1;; } }\n"
            b"AnimationSet S { Animation { { A } AnimationKey { 2; 2; 0; 3; 1,2,3;;, 1e300; 3; 1,2,3;;; } } }\n")
    path = write(tmp_path, text)
    assert animkit.formats()["x"].checks_finite
    with pytest.raises(FormatError) as info:
        load_quietly(path, ticks_per_second=1e-300)
    assert str(info.value) == (f"{path}, line 3: non-finite numbers: animation 0 ('S') sampler 0 times: 1 non-finite "
                               "values (first at row 1); the file has no number that is not finite; the first past "
                               "float32's range is here")


@pytest.mark.parametrize(("old", "new"), [
    ("0.0;1.0;0.0;;", "0.0;-1e400;0.0;;"),  # past float64 (a 'nan' word is a syntax error; '#' starts a comment)
    ("0.0;1.0;0.0;;", "0.0;1e39;0.0;;"),  # finite in the file, past float32: the vertex is infinite
    ("0.0;1.0;0.0;;", "1.#IND;1e999;0.0;;"),  # MSVC's 1.#IND reads as 0.0: the rest of its line is searched
])
def test_non_finite_vertices_name_their_line_in_text_and_compressed_text(tmp_path: Path, old: str, new: str) -> None:
    from test_x_encodings import MINIMAL, x_file

    text = MINIMAL.replace(old, new, 1).replace("// minimal", "// inf nan 1e999 minimal")  # comments are skipped
    assert text != MINIMAL
    line = next(k for k, row in enumerate(text.splitlines(), 1) if new in row)
    err = assert_format_error(tmp_path, text.encode(), r"vertices hold numbers that are not finite")
    assert err.line == line, err
    body = text.encode()[16:]
    err = assert_format_error(tmp_path, x_file(body, b"tzip"), r"not finite.*\(in the decompressed data\)")
    assert err.line == line, err


@pytest.mark.parametrize("float_bits", [32, 64])
def test_non_finite_floats_name_their_byte_in_binary_and_compressed_binary(tmp_path: Path, float_bits: int) -> None:
    from test_x_encodings import MINIMAL_TOKENS, binary_body, x_file

    tokens = [("F", [1.0, float("inf"), 0.0]) if t == ("F", [1, 2, 0]) else t for t in MINIMAL_TOKENS]
    assert tokens != MINIMAL_TOKENS
    body = binary_body(tokens, float_bits)
    size = float_bits // 8
    inf = struct.pack("<f" if size == 4 else "<d", float("inf"))
    for kind in (b"bin ", b"bzip"):
        err = assert_format_error(tmp_path, x_file(body, kind, float_bits), "animation keys hold numbers that are not")
        assert err.offset == 16 + body.index(inf), (kind, err)
