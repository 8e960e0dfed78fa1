"""The readers' batched and compiled paths against plain per-element references written here.

FBX: ``read_curves`` decodes every curve of a layer in one pass over the concatenated arrays; each
curve must come out as the per-key rules of ``animation.read_curve`` give it alone (a key's attribute
from the running sum of the clipped ref counts, its mode from the flags, its slopes from the data row,
sorted by time, the last of a repeated time kept), with curves of every shape mixed in one batch.

Baking: the incremental refinement of ``bake_node`` (only new segments probed) gives the keys of probing
every segment every round, as its docstring states it.

FBX binary: the compiled record walk (``_fbxbin``) gives the Python walk's tree on every binary corpus
file, and on damaged copies (truncated, bytes changed) the same tree or the same FormatError.  FBX ASCII: the
compiled tokenizer (``_fbxbin.text``) likewise, on every ASCII corpus file and on random and damaged texts.
Both walks state the ``C``-letter rule (6.x Key modes) on their own: each is checked on all 256 bytes.
"""

from __future__ import annotations

import os
from types import SimpleNamespace

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io.fbx import binary
from animkit.io.fbx.animation import read_curves
from animkit.io.fbx.document import Document, Obj
from animkit.io.fbx.tree import FBXNode, Where
from helpers import corpus_dir

needs_fbxbin = pytest.mark.skipif(binary._fbxbin is None, reason="animkit.io.fbx._fbxbin is not built")

TICKS = 46186158000


def _reference_curve(ticks, values, flags, refs, data) -> dict | None:
    """One curve decoded key by key (plain Python)."""
    k = len(ticks)
    if k == 0:
        return None
    flags = list(flags) or [4]
    refs = list(refs) if len(refs) == len(flags) else [k] * len(flags)
    rows = len(data) // 4
    keys = []
    for j in range(k):
        total, attr = 0, len(flags)
        for a, r in enumerate(refs):
            total += min(max(r, 0), k)
            if total > j:
                attr = a
                break
        attr = min(attr, len(flags) - 1)
        f = int(flags[attr])
        mode = 0 if f & 0x2 else 2 if f & 0x8 else 1
        if rows:
            row = min(attr, rows - 1)
            slopes = (float(data[4 * row]), float(data[4 * row + 1]))
        else:
            slopes, mode = (0.0, 0.0), 1 if mode == 2 else mode
        keys.append((int(ticks[j]), j, float(values[j]), mode, bool(f & 0x100), slopes))
    keys.sort(key=lambda key: (key[0], key[1]))
    kept = [key for i, key in enumerate(keys) if i == len(keys) - 1 or keys[i + 1][0] != key[0]]
    return {"times": [key[0] / TICKS for key in kept], "values": [key[2] for key in kept],
            "mode": [key[3] for key in kept], "next_value": [key[4] for key in kept],
            "slopes": [key[5] for key in kept]}


def test_batched_fbx_curves_match_the_per_key_reference() -> None:
    rng = np.random.default_rng(7)
    doc = Document(7400, True, Where("x.fbx", True), FBXNode(""))
    for _ in range(150):
        objs, expected = [], []
        for i in range(int(rng.integers(1, 10))):
            k = int(rng.integers(0, 7))
            ticks = (rng.integers(0, 4, k) * TICKS // 30 if rng.random() < 0.5
                     else np.sort(rng.integers(0, 10**9, k))).astype(np.int64)
            values = rng.standard_normal(k).astype(np.float32)
            nf = int(rng.integers(0, 4))
            flags = rng.choice([2, 4, 8, 0x102, 0x108, 10], nf).astype(np.int32)
            refs = rng.integers(-2, 5, nf if rng.random() < 0.8 else nf + 1).astype(np.int32)
            data = rng.standard_normal(int(rng.integers(0, 4 * max(nf, 1) + 3))).astype(np.float32)
            kids = [FBXNode("KeyTime", [ticks]), FBXNode("KeyValueFloat", [values]),
                    FBXNode("KeyAttrFlags", [flags]), FBXNode("KeyAttrRefCount", [refs]),
                    FBXNode("KeyAttrDataFloat", [data])]
            objs.append(Obj(i, "AnimationCurve", f"c{i}", "", FBXNode("AnimationCurve", [], kids), {}))
            expected.append(_reference_curve(ticks.tolist(), values.astype(np.float64).tolist(), flags.tolist(),
                                             refs.tolist(), data.astype(np.float64).tolist()))
        for got, want in zip(read_curves(doc, objs), expected, strict=True):
            assert (got is None) == (want is None)
            if got is None:
                continue
            np.testing.assert_allclose(got.times, want["times"], rtol=1e-15, atol=0)
            assert got.values.tolist() == want["values"]
            assert got.mode.tolist() == want["mode"]
            assert got.next_value.tolist() == want["next_value"]
            assert got.slopes.tolist() == [list(s) for s in want["slopes"]]
            assert got.all_linear == all(m == 1 for m in want["mode"][:-1])
            slopes_zero = all(s == (0.0, 0.0) for s, m in zip(want["slopes"], want["mode"], strict=True) if m == 2)
            assert got.flat == (len(set(want["values"])) == 1 and slopes_zero)


def test_raw_fbx_curve_arrays_equal_the_checked_reads_and_fail_as_they_do(monkeypatch) -> None:
    """read_curves takes binary curves' arrays as they are and converts / checks them concatenated
    (``_raw_curve_arrays``); the per-array ``array_of`` reads (the reference) give the same curves, mixed dtypes
    (float32 / float64 values, int32 / int64 ticks and flags) and curves the raw path leaves to the reference
    (ASCII ``a:`` children, scalars) included, and a non-finite value anywhere raises the reference's error."""
    from animkit.io.fbx import animation

    rng = np.random.default_rng(12)
    doc = Document(7400, True, Where("x.fbx", True), FBXNode(""))

    def curve(i: int, k: int) -> Obj:
        ticks = np.sort(rng.integers(0, 10**12, k)).astype(rng.choice([np.int64, np.int32]))
        values = rng.standard_normal(k).astype(rng.choice([np.float32, np.float64]))
        kids = [FBXNode("KeyTime", [ticks]), FBXNode("KeyValueFloat" if rng.random() < 0.8 else "KeyValueDouble", [values]),
                FBXNode("KeyAttrFlags", [np.array([8, 4], rng.choice([np.int32, np.int64]))]),
                FBXNode("KeyAttrRefCount", [np.array([1, k], np.int32)]),
                FBXNode("KeyAttrDataFloat", [rng.standard_normal(8).astype(np.float32)])]
        if rng.random() < 0.05:
            kids[0] = FBXNode("KeyTime", [], [FBXNode("a", [ticks.astype(np.int64)])])  # ASCII 7.x
        return Obj(i, "AnimationCurve", f"c{i}", "", FBXNode("AnimationCurve", [], kids, 100 + i), {})

    batches = [[curve(i, int(rng.integers(0, 6))) for i in range(int(rng.integers(1, 12)))] for _ in range(60)]
    fast = [read_curves(doc, objs) for objs in batches]
    monkeypatch.setattr(animation, "_raw_curve_arrays", lambda objs: None)
    slow = [read_curves(doc, objs) for objs in batches]
    for a, b in zip((c for batch in fast for c in batch), (c for batch in slow for c in batch), strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            for name in ("times", "values", "mode", "next_value", "slopes"):
                x, y = getattr(a, name), getattr(b, name)
                assert x.dtype == y.dtype and np.array_equal(x, y)
            assert (a.all_linear, a.flat) == (b.all_linear, b.flat)
    monkeypatch.undo()
    objs = [curve(i, 4) for i in range(5)]
    objs[3].node.children[4].props[0][2] = np.nan
    with pytest.raises(FormatError) as raw:
        read_curves(doc, objs)
    monkeypatch.setattr(animation, "_raw_curve_arrays", lambda objs: None)
    with pytest.raises(FormatError) as checked:
        read_curves(doc, objs)
    assert str(raw.value) == str(checked.value) and "KeyAttrDataFloat[2]" in str(raw.value)


def _same_tree(a: FBXNode, b: FBXNode) -> None:
    assert (a.name, a.where, len(a.props), len(a.children)) == (b.name, b.where, len(b.props), len(b.children))
    for x, y in zip(a.props, b.props, strict=True):
        assert type(x) is type(y)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y)
        else:
            assert x == y or (x != x and y != y)
    for x, y in zip(a.children, b.children, strict=True):
        _same_tree(x, y)


def _outcome(data: bytes, compiled: bool) -> FBXNode | str:
    try:
        return binary.parse_binary(data, "d.fbx", compiled=compiled)[0]
    except FormatError as exc:
        return str(exc)


def _binary_corpus() -> list:
    root = corpus_dir() / "assimp" / "FBX"
    return sorted(p for p in root.rglob("*") if p.suffix.lower() == ".fbx" and binary.is_binary(p.read_bytes()[:32]))


@needs_fbxbin
def test_compiled_fbx_walk_gives_the_python_tree_on_the_corpus() -> None:
    files = _binary_corpus()
    assert files
    for path in files:
        data = path.read_bytes()
        _same_tree(_outcome(data, True), _outcome(data, False))


@needs_fbxbin
def test_compiled_fbx_walk_on_damaged_files_matches_the_python_walk() -> None:
    rng = np.random.default_rng(3)
    data = min(_binary_corpus(), key=lambda p: p.stat().st_size).read_bytes()
    cases = [data[:int(n)] for n in rng.integers(27, len(data), 120)]
    for _ in range(240):
        damaged = bytearray(data)
        at = int(rng.integers(27, len(data)))
        damaged[at] = int(rng.integers(0, 256)) if rng.random() < 0.7 else damaged[at] ^ 0x80
        cases.append(bytes(damaged))
    errors = 0
    for case in cases:
        fast, slow = _outcome(case, True), _outcome(case, False)
        if isinstance(slow, str):
            errors += 1
            assert fast == slow
        else:
            _same_tree(fast, slow)
    assert errors > 50  # the damage reached the checks


@pytest.mark.parametrize("compiled", [pytest.param(True, marks=needs_fbxbin), False], ids=["compiled", "python"])
def test_both_fbx_walks_keep_a_c_property_holding_a_letter_as_that_letter(compiled: bool) -> None:
    """The rule both walks state on their own (6.x Key modes): a ``C`` byte that is an ASCII letter is that
    one-letter string, any other byte a bool (0 False, else True)."""
    import string
    import struct

    props = b"".join(b"C" + bytes([c]) for c in range(256))
    name = b"Key"
    end = 27 + 13 + len(name) + len(props)
    data = (binary.MAGIC + b"\x1a\x00" + struct.pack("<I", 7400) + struct.pack("<IIIB", end, 256, len(props), len(name))
            + name + props + bytes(13))
    (key,) = binary.parse_binary(data, "k.fbx", compiled=compiled)[0].children
    expected = [chr(c) if chr(c) in string.ascii_letters else c != 0 for c in range(256)]
    assert key.props == expected and [type(p) for p in key.props] == [type(e) for e in expected]
    assert key.props[ord("C")] == "C" and key.props[0] is False and key.props[ord("@")] is True  # '@' | 32 is '`'


class _Wobble:
    """A node whose local matrix turns about two axes at once and moves: keys at ``keys``, truth analytic."""

    def __init__(self, keys: np.ndarray, rates: np.ndarray) -> None:
        self.keys, self.rates = keys, rates

    def samplers(self) -> list:
        return [SimpleNamespace(input=self.keys, interpolation=["LINEAR"] * self.keys.shape[0])]

    def single_matrix(self) -> bool:
        return False

    def local(self, t: np.ndarray) -> np.ndarray:
        from animkit.io.fbx.transform import euler_matrices

        m = np.zeros((t.shape[0], 4, 4))
        m[:, :3, :3] = euler_matrices(np.stack([self.rates[0] * t, self.rates[1] * t ** 2, 0 * t], axis=1))
        m[:, :3, 3] = np.stack([np.sin(t), 3 * t, t ** 3], axis=1) * self.rates[2]
        m[:, 3, 3] = 1.0
        return m


def _bake_every_round(stack, tolerance: float):
    """bake_node's refinement as its docstring states it: every round rebuilds every key and probes every segment."""
    from animkit.io.collada.animation import MAX_KEYS, MAX_REFINE, MIN_SEGMENT, _interpolate, continuous
    from animkit.scene.transforms import decompose

    times = np.unique(np.concatenate([s.input for s in stack.samplers()]))
    start = times.shape[0]
    for _ in range(MAX_REFINE):
        t, r, s = decompose(stack.local(times))
        r = continuous(r)
        span = np.diff(times)
        probes = (times[:-1, None] + span[:, None] * np.array([0.25, 0.5, 0.75])).reshape(-1)
        truth, approx = stack.local(probes), _interpolate(times, t, r, s, probes)
        scale = max(1.0, float(np.abs(t).max(initial=0.0)))
        err = np.maximum(np.abs(truth[:, :3, :3] - approx[:, :3, :3]).max(axis=(1, 2)),
                         np.abs(truth[:, :3, 3] - approx[:, :3, 3]).max(axis=1) / scale).reshape(-1, 3)
        bad = (err.max(axis=1) > tolerance) & (span > MIN_SEGMENT)
        if not bad.any() or times.shape[0] + 3 * int(bad.sum()) > max(MAX_KEYS, 16 * start):
            return times, t, r, s
        times = np.unique(np.concatenate([times, probes.reshape(-1, 3)[bad].reshape(-1)]))
    t, r, s = decompose(stack.local(times))
    return times, t, continuous(r), s


@pytest.mark.parametrize("max_keys", [4096, 40])  # 40: the key cap stops the refinement
def test_incremental_refinement_equals_probing_every_segment_every_round(max_keys: int, monkeypatch) -> None:
    from animkit.io.collada import animation
    from animkit.io.collada.animation import bake_node

    monkeypatch.setattr(animation, "MAX_KEYS", max_keys)
    rng = np.random.default_rng(11)
    for trial in range(40):
        keys = np.unique(rng.uniform(0, 4, int(rng.integers(2, 9))))
        stack = _Wobble(keys, rng.uniform(-3, 3, 3) * (10.0 if trial % 4 == 0 else 1.0))
        tolerance = float(rng.choice([1e-2, 1e-4, 1e-5]))
        times, t, r, s, interp, added = bake_node(stack, tolerance)
        want = _bake_every_round(stack, tolerance)
        assert interp == "LINEAR" and added == times.shape[0] - keys.shape[0]
        for got, ref in zip((times, t, r, s), want, strict=True):
            assert np.array_equal(got, ref)


def _reference_value(times, values, mode, next_value, slopes, x: float) -> float:
    """One curve at one time, segment by segment (plain Python)."""
    if len(times) == 1 or x <= times[0]:
        return values[0]
    if x >= times[-1]:
        return values[-1]
    j = max(i for i in range(len(times) - 1) if times[i] <= x)
    h = times[j + 1] - times[j]
    u = (x - times[j]) / h
    if mode[j] == 0:
        return values[j + 1] if next_value[j] and u > 0 else values[j]
    if mode[j] == 1:
        return values[j] + (values[j + 1] - values[j]) * u
    m0, m1 = slopes[j][0] * h, slopes[j][1] * h
    return ((2 * u**3 - 3 * u**2 + 1) * values[j] + (u**3 - 2 * u**2 + u) * m0 + (-2 * u**3 + 3 * u**2) * values[j + 1]
            + (u**3 - u**2) * m1)


def test_grouped_curve_evaluation_matches_the_per_time_reference() -> None:
    from animkit.io.fbx.animation import Curve, evaluate

    rng = np.random.default_rng(5)
    for _ in range(60):
        k = int(rng.integers(1, 7))
        times = np.unique(rng.uniform(0, 3, k))
        k = times.shape[0]
        mode = rng.choice([0, 1, 2], k) if rng.random() < 0.6 else np.full(k, int(rng.integers(0, 3)))
        next_value = rng.random(k) < 0.5
        curves = [Curve(times, rng.standard_normal(k), mode, next_value, rng.standard_normal((k, 2)))
                  for _ in range(int(rng.integers(1, 4)))]
        t = np.concatenate([rng.uniform(-0.5, 3.5, 50), times])
        got = evaluate(curves, t)
        for c, row in zip(curves, got, strict=True):
            want = [_reference_value(times.tolist(), c.values.tolist(), mode.tolist(), next_value.tolist(),
                                     c.slopes.tolist(), float(x)) for x in t]
            np.testing.assert_allclose(row, want, rtol=1e-12, atol=1e-12)
            np.testing.assert_array_equal(c(t), row)


needs_numtext = pytest.mark.skipif(__import__("animkit.io.numtext", fromlist=["COMPILED"]).COMPILED is False,
                                   reason="animkit.io._numtext is not built (or ANIMKIT_NO_NATIVE is set)")


@needs_numtext
def test_compiled_decimals_equal_numpys_parser_and_leave_every_other_form_to_it() -> None:
    from animkit.io.numtext import decimals

    rng = np.random.default_rng(9)
    x = rng.standard_normal(5000) * 10.0 ** rng.integers(-40, 40, 5000)
    for form in ("{:.6f}", "{:.17g}", "{:.3e}", "{!r}", "{:+.0f}"):
        words = [form.format(float(v)) for v in x]
        text = " \n\t".join(words)
        np.testing.assert_array_equal(decimals(text), np.fromstring(text, sep=" "))
        commas = " , ".join(words)
        np.testing.assert_array_equal(decimals(commas, comma=True), np.array([float(w) for w in words]))
    ints = rng.integers(-(10**18) + 1, 10**18, 3000)
    got = decimals("  ".join(str(v) for v in ints.tolist()) + "\n", np.int64)
    assert got.dtype == np.int64 and got.tolist() == ints.tolist()
    assert decimals(" -0 +.5 1. 3e+2 ").tolist() == [-0.0, 0.5, 1.0, 300.0]
    assert np.signbit(decimals("-0")[0])
    for other in ["", " ", "1 nan", "inf", "0x10", "1,2", "1e", "1 .", "abc", "1 2 x", "1_0", "1 ,", '1 "2"']:
        assert decimals(other) is None, other
    for other in ["1.5", "1e3", "1234567890123456789", "1 2.0"]:
        assert decimals(other, np.int64) is None, other
    for other in ["1,,2", "1 2", ",1", "1,"]:
        assert decimals(other, comma=True) is None, other
    arr = decimals("1 2 3")
    arr[0] = 5.0  # writable, like np.fromstring's arrays


@needs_numtext
def test_compiled_base64_equals_the_reference_decoder_and_leaves_every_other_form_to_it() -> None:
    """``_numtext.base64`` decodes the strict form as ``base64.b64decode`` does, in both of its modes (glTF data
    URIs use validate=True, FBX Content validate=False), and returns None for everything else, never other
    bytes: random encodings of every length mod 3 (so every padding), then each one damaged in one character."""
    import base64
    import binascii

    from animkit.io.numtext import base64_strict

    rng = np.random.default_rng(64)
    alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/"
    odd = b"= \n\r\t-_.,*\x00\x7f\x80\xff\xe9"
    decoded = declined = 0
    for k in range(3000):
        raw = rng.bytes(int(rng.integers(0, 40)) if k % 10 else int(rng.integers(0, 5000)))
        text = base64.b64encode(raw)
        assert base64_strict(text) == raw and base64_strict(text.decode()) == raw  # the strict form: always read
        bad = bytearray(text)
        if bad:
            at = int(rng.integers(0, len(bad)))
            bad[at] = (odd + alphabet)[int(rng.integers(0, len(odd) + len(alphabet)))]
        if rng.random() < 0.2:  # a cut, or a character more
            bad = bad[:-1] if rng.random() < 0.5 else bad + bytes([alphabet[int(rng.integers(0, 64))]])
        fast = base64_strict(bytes(bad))
        for validate in (True, False):
            try:
                want: bytes | None = base64.b64decode(bytes(bad), validate=validate)
            except (binascii.Error, ValueError):
                want = None
            if fast is not None:
                assert fast == want, (bytes(bad), validate)
        decoded += fast is not None
        declined += fast is None
    assert decoded > 1000 and declined > 300  # both sides of the rule were met
    assert base64_strict("QUJD\u00e9===") is None and base64_strict(memoryview(b"QUJD")) == b"ABC"


@needs_numtext
def test_compiled_base64_leaves_a_lone_surrogate_to_the_reference(tmp_path) -> None:
    """A str with a lone surrogate (JSON's ``\\ud800`` in a glTF data URI) is not ASCII: None, so the reference
    decoder names it and the load's FormatError is the Python path's (not a UnicodeEncodeError of the C call)."""
    import json

    import animkit
    from animkit.io.numtext import base64_strict

    for text in ("\ud800AAA", "QUJD\udfff===", "\udc80" * 4):
        assert base64_strict(text) is None
    path = tmp_path / "surrogate.gltf"
    uri = "data:application/octet-stream;base64,\ud800AAA"
    path.write_text(json.dumps({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 3, "uri": uri}]}))
    with pytest.raises(FormatError, match="buffer 0: invalid base64 data URI"):
        animkit.load(path)


@needs_numtext
def test_compiled_base64_leaves_bytes_likes_of_no_one_piece_to_the_reference() -> None:
    """A bytes-like that is not one C-contiguous piece (a strided memoryview) or an object that is no buffer: None,
    so ``base64.b64decode`` reads it (or names what it is), not a BufferError / TypeError of the C call."""
    import array
    import base64

    from animkit.io.numtext import base64_strict

    strided = memoryview(b"Q?U?J?D?")[::2]
    assert base64_strict(strided) is None and base64.b64decode(strided) == b"ABC"  # type: ignore[arg-type]
    for other in (None, 1, 2.5, [], object()):
        assert base64_strict(other) is None  # type: ignore[arg-type]
    for ok in (bytearray(b"QUJD"), memoryview(b"QUJD"), array.array("B", b"QUJD"), array.array("H", b"QUJD")):
        assert base64_strict(ok) == b"ABC"  # type: ignore[arg-type]


def test_cubic_bakes_of_all_stacks_at_once_equal_the_bakes_one_by_one(monkeypatch) -> None:
    """multiple_animations_test's three clips are baked in one ``bake_cubic_many`` refinement loop (one
    ``TrackBatch.local`` call a round for every stack's samples); with two more tracks of other Models (another
    rotation order, pivots, a one-key window): every track's times, values, tangents and keys added are those of
    ``bake_cubic`` of that track alone with its own ``ModelTrack.local``, bit for bit, and ``CurveBatch`` gives
    ``evaluate``'s values."""
    import dataclasses
    import warnings

    import animkit
    from animkit.io.fbx import animation, cubic

    calls = []
    real = animation.bake_cubic_many
    monkeypatch.setattr(animation, "bake_cubic_many", lambda local, starts, tol: calls.append((local, starts, tol))
                        or real(local, starts, tol))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        animkit.load(corpus_dir() / "assimp" / "FBX" / "nonbsd" / "2013_BINARY" / "multiple_animations_test.fbx")
    (local, starts, tol), = calls  # one loop for the three stacks
    tracks = local.__self__.tracks
    assert len(tracks) == len(starts) == 3
    other = dataclasses.replace(tracks[2].mt, order=4, rotation_pivot=np.array([1.0, -2.0, 0.5]),
                                scaling=np.array([1.0, 2.0, 1.0]))
    tracks = [*tracks, animation.ModelTrack(other, tracks[2].curves, tracks[2].statics), tracks[0]]
    starts = [*starts, starts[2] + 0.01, starts[0][:1]]
    together = cubic.bake_cubic_many(animation.TrackBatch(tracks).local, starts, tol)
    assert [b[0].shape[0] for b in together][:3] == [6, 7, 20] and together[4][2] == 0  # weighted tangents: 3, 4, 20 without
    for track, start, got in zip(tracks, starts, together, strict=True):
        alone = cubic.bake_cubic(track.local, start, tol)
        assert np.array_equal(got[0], alone[0]) and got[2] == alone[2]
        for a, b in zip(got[1], alone[1], strict=True):
            assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    curves = [c for track in tracks[:3] for c in track.curves.values()]
    batch = animation.CurveBatch(curves)
    t = np.linspace(-0.5, 2.5, 301)
    got = batch.at(np.repeat(np.arange(len(curves)), t.size), np.tile(t, len(curves))).reshape(len(curves), -1)
    assert np.array_equal(got, np.concatenate([animation.evaluate([c], t) for c in curves]))


def test_held_models_batched_equal_bake_node_on_the_corpus(monkeypatch) -> None:
    """Models whose curves hold one value (13 of animation_with_skeleton's 15) are posed in one batch a file, for
    all its stacks (``transform.held_poses``), instead of one ``bake_node`` each: every sampler of every corpus FBX with
    animation comes out as ``bake_node`` gives it (times equal, float32 values within one rounding)."""
    import warnings

    import animkit
    from animkit.io.fbx import animation

    names = ["animation_with_skeleton.fbx", "nonbsd/2013_BINARY/multiple_animations_test.fbx"]
    real = animation.held_poses
    batched = []
    monkeypatch.setattr(animation, "held_poses", lambda held, table: batched.append(sum(h is not None for h in held))
                        or real(held, table))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = [animkit.load(corpus_dir() / "assimp" / "FBX" / n) for n in names]
        monkeypatch.setattr(animation, "held_poses", lambda held, table: [None] * len(held))
        slow = [animkit.load(corpus_dir() / "assimp" / "FBX" / n) for n in names]
    assert batched == [13, 0]  # one batch a file: every stack's Models together (multiple_animations_test's 3 stacks)
    for a, b in zip(fast, slow, strict=True):
        pairs = [(x, y) for p, q in zip(a.animations, b.animations, strict=True)
                 for x, y in zip(p.samplers, q.samplers, strict=True)]
        assert len(pairs) == sum(len(p.samplers) for p in b.animations) > 0
        for x, y in pairs:
            assert x.interpolation == y.interpolation and np.array_equal(x.times, y.times)
            np.testing.assert_allclose(x.values, y.values, rtol=0, atol=1e-6)


def _random_track(rng: np.random.Generator, mt):
    """A ModelTrack of random curves: 1 to 9 components, shared or own key times, linear / constant / cubic keys,
    values from nearly equal to large angles."""
    from animkit.io.fbx import animation

    shared = np.sort(rng.choice(np.arange(1, 500), size=int(rng.integers(1, 12)), replace=False)) / rng.choice(
        [30.0, 24.0, 1000.0, 1e5])
    curves = {}
    for path in range(3):
        for comp in range(3):
            if rng.random() < 0.5 or (path, comp) == (1, 2) and not curves:
                times = shared if rng.random() < 0.7 else np.sort(
                    rng.choice(np.arange(500), size=int(rng.integers(1, 8)), replace=False)) / 30.0
                k = times.shape[0]
                mode = [np.ones(k, np.int64), np.zeros(k, np.int64), rng.choice([0, 1, 1, 2], size=k)][
                    int(rng.integers(3))]
                values = rng.normal(size=k) * rng.choice([1.0, 30.0, 180.0, 1e-6])
                if rng.random() < 0.2:
                    values = values[0] + rng.normal(size=k) * 1e-7
                curves[(path, comp)] = animation.Curve(times, values, mode.astype(np.int64), rng.random(k) < 0.3,
                                                       rng.normal(size=(k, 2)) * 10)
    return animation.ModelTrack(mt, curves, {p: (mt.translation, mt.rotation, mt.scaling)[p] for p in range(3)})


def test_linear_bakes_of_many_models_at_once_equal_bake_node() -> None:
    """``linear.bake_linear_many`` (every LINEAR / STEP Model of a file refined together, one ``TrackBatch.local``
    a round) gives each Model's times, T, R, S, interpolation and keys added as ``bake_node`` of that Model alone
    gives them, bit for bit: 30 random batches of 1 to 5 Models sharing 1 to 3 ModelTransforms (every rotation order,
    pivots, offsets, pre / post rotations), three tolerances, many refinement rounds."""
    from animkit.io.collada.animation import bake_node, union_times
    from animkit.io.fbx import animation
    from animkit.io.fbx.linear import bake_linear_many
    from animkit.io.fbx.transform import ModelTransform

    rng = np.random.default_rng(7)

    def vec(scale: float) -> np.ndarray:
        return rng.normal(size=3) * scale if rng.random() < 0.5 else np.zeros(3)

    added = rounds = 0
    for _ in range(30):
        mts = [ModelTransform(vec(5), vec(90), np.abs(rng.normal(size=3)) + 0.5, vec(60), vec(60), vec(2), vec(2),
                              vec(2), vec(2), int(rng.integers(0, 7)), 1, np.zeros(3), np.zeros(3), np.ones(3))
               for _ in range(int(rng.integers(1, 4)))]
        tracks = [_random_track(rng, mts[int(rng.integers(len(mts)))]) for _ in range(int(rng.integers(1, 6)))]
        tol = float(rng.choice([1e-3, 1e-4, 1e-5]))
        together = bake_linear_many(animation.TrackBatch(tracks).local,
                                    [union_times([c.times for c in t.curves.values()]) for t in tracks],
                                    [all(c.all_step for c in t.curves.values()) for t in tracks], tol)
        assert len(together) == len(tracks)
        for track, got in zip(tracks, together, strict=True):
            alone = bake_node(track, tol)
            assert got[4:] == alone[4:]
            assert all(a.shape == b.shape and np.array_equal(a, b) for a, b in zip(got[:4], alone[:4], strict=True))
            added += alone[5]
            rounds += alone[5] > 0
    assert added > 1000 and rounds > 20, (added, rounds)


def test_influence_slots_equal_the_lexsort_order() -> None:
    """``meshes.influence_slots`` places each skin influence where sorting by ``np.lexsort((-weight, cp))`` puts it
    in its control point's row (the largest weight first, the earlier of equal weights first), on 2,000 random sets
    (ties, subnormal and infinite weights, up to ``FEW_INFLUENCES`` a control point); None past that."""
    from animkit.io.fbx.meshes import FEW_INFLUENCES, influence_slots

    rng = np.random.default_rng(3)
    ranked = 0
    for trial in range(2000):
        n, points = int(rng.integers(0, 300)), int(rng.integers(1, 120))
        cp = rng.integers(0, points, n)
        weight = [rng.random(n), np.round(rng.random(n), 1) + 0.1, np.full(n, 0.5), rng.random(n) * 1e-300 + 1e-310][
            trial % 4]
        if n and trial % 10 == 0:
            weight[0] = np.inf
        counts = np.bincount(cp, minlength=points)
        most = int(counts.max(initial=0))
        got = influence_slots(cp, weight, most)
        if most > FEW_INFLUENCES:
            assert got is None
            continue
        order = np.lexsort((-weight, cp))
        want = np.empty(n, np.int64)
        want[order] = np.arange(n) - (np.cumsum(counts) - counts)[cp[order]]
        assert got is not None and np.array_equal(got, want)
        ranked += 1
    assert ranked > 800


def _trees_equal(a: FBXNode, b: FBXNode) -> bool:
    if (a.name, a.where, len(a.props), len(a.children)) != (b.name, b.where, len(b.props), len(b.children)):
        return False
    for x, y in zip(a.props, b.props, strict=True):
        if isinstance(x, np.ndarray) != isinstance(y, np.ndarray) or type(x) is not type(y):
            return False
        if isinstance(x, np.ndarray) and not (x.dtype == y.dtype and np.array_equal(x, y)) or (
                not isinstance(x, np.ndarray) and x != y):
            return False
    return all(_trees_equal(c, d) for c, d in zip(a.children, b.children, strict=True))


def _parse_or_error(data: bytes, compiled: bool = False):
    from animkit.io.fbx.text import parse_text

    try:
        return parse_text(data, "model.fbx", compiled=compiled)
    except FormatError as exc:
        return str(exc)


def test_ascii_number_runs_read_at_once_equal_the_token_path(monkeypatch) -> None:
    """ASCII FBX: a number run found by one charset scan and read by the compiled scan (``text.RUN``) gives the
    tree of TOKEN's ``num`` match on every ASCII corpus FBX, and on 3,000 random texts of number pieces, signs,
    exponents, commas, blanks, words and comments the same tree or the same FormatError."""
    from animkit.io.fbx import text

    files = [p for p in sorted((corpus_dir() / "assimp" / "FBX").rglob("*")) if p.suffix.lower() == ".fbx"
             and text.is_ascii_fbx(p.read_bytes()[:4096])]
    assert len(files) >= 8
    rng = np.random.default_rng(8)
    pieces = ["1", "-2.5", ".5", "1e", "e5", "E-3", ",", ", ", " ", "\n", "+", "x", "1.", "7" * 19, ";c\n", "}", "K:"]
    texts = [b"A: {\n" + "".join(rng.choice(pieces, int(rng.integers(1, 12)))).encode() + b"\n}\n" for _ in range(3000)]
    fast = [_parse_or_error(p.read_bytes()) for p in files] + [_parse_or_error(t) for t in texts]
    monkeypatch.setattr(text, "NUMBER_START", frozenset())  # every run through TOKEN, the reference
    slow = [_parse_or_error(p.read_bytes()) for p in files] + [_parse_or_error(t) for t in texts]
    for got, want in zip(fast, slow, strict=True):
        if isinstance(want, str):
            assert got == want
        else:
            assert not isinstance(got, str) and got[1] == want[1] and _trees_equal(got[0], want[0])
    assert sum(isinstance(w, str) for w in slow) > 100 and sum(not isinstance(w, str) for w in slow) > 100


needs_fbxtext = pytest.mark.skipif(not __import__("animkit.io.fbx.text", fromlist=["COMPILED"]).COMPILED,
                                   reason="animkit.io.fbx._fbxbin / _numtext not built (or ANIMKIT_NO_NATIVE is set)")


def _ascii_corpus() -> list:
    from animkit.io.fbx import text

    return [p for p in sorted((corpus_dir() / "assimp" / "FBX").rglob("*")) if p.suffix.lower() == ".fbx"
            and text.is_ascii_fbx(p.read_bytes()[:4096])]


@needs_fbxtext
def test_compiled_fbx_tokenizer_gives_the_python_tree_on_the_corpus() -> None:
    """Every ASCII corpus FBX: ``_fbxbin.text`` reads it through (no fallback) into the Python tokenizer's tree."""
    from animkit.io.fbx import text

    files = _ascii_corpus()
    assert len(files) >= 8
    for path in files:
        data = path.read_bytes()
        root = FBXNode("", [], [], 0)
        assert text._fbxbin.text(data, FBXNode, root, text._compiled_run, text._numbers) is not None, path
        fast, slow = _parse_or_error(data, True), _parse_or_error(data, False)
        assert not isinstance(slow, str) and not isinstance(fast, str) and fast[1] == slow[1] > 0
        _same_tree(fast[0], slow[0])
        _same_tree(root, slow[0])


_RANDOM_PIECES = [b"1", b"-2.5", b".5", b"1e", b"e5", b"E-3", b",", b", ", b" ", b"\n", b"\r\n", b"+", b"x", b"1.",
                  b"7" * 19, b";c\n", b"; \xc3\xa9\n", b"{", b"}", b"K:", b"Ab|c.d-e :", b"a: ", b"T", b'"s"', b'""',
                  b'"\xc3\xa9\xff"', b'"a\nb"', b"*2", b"*3 ", b"*" + b"9" * 20, b"\x00", b"\t", b"\xd9\xa3", b"\xc3\xa9",
                  b"_w", b"-", b".", b"a: *2 {\na: 1,2\n}\n", b"a: *2 {\na: 1\n}\n", b"\x0c", b'"open']
_MORE_PIECES = [*_RANDOM_PIECES, b"1e+", b"e", b"E", b"2.e-", b"inf", b"1e400", b".e1", b"+."]


def _random_texts(rng: np.random.Generator, count: int, pieces: list[bytes]) -> list[bytes]:
    """``count`` random texts of ``pieces`` (see the comparison test below)."""
    return [(b"\xef\xbb\xbf" if rng.random() < 0.1 else b"") + b"A: {\n" + b"".join(
        rng.choice(pieces, int(rng.integers(1, 16)))) + (b"\n}\n" if rng.random() < 0.9 else b"")
        for _ in range(count)]


def _compare_tokenizers(cases: list[bytes]) -> tuple[int, int, int]:
    """(errors, trees, read through by the compiled tokenizer itself) of ``cases``, asserting that the compiled
    tokenizer gives the Python one's tree or its FormatError on each."""
    from animkit.io.fbx import text

    errors = trees = read_through = 0
    for case in cases:
        read_through += text._fbxbin.text(case, FBXNode, FBXNode("", [], [], 0), text._compiled_run, text._numbers) is not None
        fast, slow = _parse_or_error(case, True), _parse_or_error(case, False)
        if isinstance(slow, str):
            errors += 1
            assert fast == slow, case
        else:
            trees += 1
            assert not isinstance(fast, str) and fast[1] == slow[1], (case, fast)
            _same_tree(fast[0], slow[0])
    return errors, trees, read_through


SEEDS = int(os.environ.get("ANIMKIT_FUZZ_SEEDS", "8"))


@needs_fbxtext
def test_compiled_fbx_tokenizer_on_number_edges_matches_the_python_one() -> None:
    """Number runs cut where a sign, exponent or fraction is half written (``1,2,+1e``, ``1e+``, ``-``, ``.e1``), at
    the end of a value list, of a node and of the file, beside words that look like numbers (``inf``, ``nan``,
    ``1e400``): the compiled tokenizer gives the Python one's tree or error, and the trees hold what the grammar
    says (``1e`` is the number 1 then the word ``e``; an exponent needs a digit; 1e400 overflows to inf).  On
    CPython 3.11.0 - 3.11.4 the possessive groups TOKEN had then matched ``1e`` whole (python/cpython#106052),
    which is the fresh-install failure of issue 17."""
    from animkit.io.fbx import text

    runs = [b"1,2,+1e", b"1e+", b"1e-", b"-", b"+", b".", b".e1", b"1e", b"1E", b"+1e", b"1.e", b".5e", b"1.5e+",
            b"inf", b"-inf", b"nan", b"1e400", b"-1e400", b"1e-400", b"1,2,", b"1 , 2 ,\n3e", b"7" * 19 + b"e",
            b"1e5e", b"1e+5", b"0x1F", b"1,e", b"1,+", b"2.5,-.5e-1,+.5E+1", b"1e ", b"1,2,+1e:"]
    cases = []
    for run in runs:
        cases += [b"A: {\nK: " + run + b"\n}\n", b"A: {\nK: " + run + b"}", b"K: " + run, b"K: 1," + run,
                  b"A: {\nK: " + run + b"\nL: 3\n}\n", b"K: " + run + b" ; c"]
    errors, trees, _ = _compare_tokenizers(cases)
    assert errors > 20 and trees > 20
    root, _ = text.parse_text(b"K: 1,2,+1e\nL: 1E, 2\nM: 1e400, -2.5e-1\nN: inf", "e.fbx", compiled=False)
    k, lkey, m, n = root.children
    assert np.array_equal(k.props[0], [1, 2, 1]) and k.props[0].dtype == np.int64 and k.props[1:] == ["e"]
    assert lkey.props[1] == "E" and np.array_equal(lkey.props[0], [1]) and np.array_equal(lkey.props[2], [2])
    assert m.props[0].dtype == np.float64 and np.array_equal(m.props[0], [np.inf, -0.25])
    assert n.props == ["inf"]
    with pytest.raises(FormatError, match="line 2: stray character"):
        text.parse_text(b"K: 1\nL: 1e+\n+\n", "e.fbx", compiled=False)  # '+' alone after the word 'e'
    tokens = [(m.lastgroup, m.group()) for m in text.TOKEN.finditer("1,2,+1e 1.5e\n.5E-2, 1e5,2e")]
    assert tokens == [("num", "1,2,+1"), ("word", "e"), ("skip", " "), ("num", "1.5"), ("word", "e"), ("skip", "\n"),
                      ("num", ".5E-2, 1e5,2"), ("word", "e")]


@needs_fbxtext
def test_compiled_fbx_tokenizer_on_random_and_damaged_texts_matches_the_python_one() -> None:
    """Random texts of every token kind (keys, words, strings with UTF-8 and broken bytes, number pieces, ``*N``
    counts right and wrong, braces, comments, NUL, a BOM, bytes over 0x7f where tokens go), well-formed nodes,
    and truncated and damaged copies of the smallest ASCII corpus file, from 1 + ``SEEDS`` seeds (env
    ANIMKIT_FUZZ_SEEDS, default 8): the compiled tokenizer gives the Python one's tree or its FormatError."""
    rng = np.random.default_rng(11)
    cases = _random_texts(rng, 4000, _RANDOM_PIECES)  # seed 11 holds the input of issue 17 (see above)
    for seed in range(SEEDS):
        cases += _random_texts(np.random.default_rng(1000 + seed), 1000, _MORE_PIECES)
    values = [b"1", b"-2.5", b".5", b"1e5", b"+3", b"2.", b'"s"', b'"\xc3\xa9\xff"', b'""', b"T", b"7" * 19, b"1,\n 2"]
    for _ in range(1500):  # well-formed nodes of random values, some nested, some with a comment
        lines = [b"A: {"]
        for _ in range(int(rng.integers(1, 6))):
            vals = b", ".join(rng.choice(values, int(rng.integers(1, 5))))
            note = b" ; note" if rng.random() < 0.3 else b""
            kids = b" {\n}" if rng.random() < 0.3 else b""
            lines.append(b"K" + str(int(rng.integers(0, 9))).encode() + b": " + vals + note + kids)
        cases.append(b"\n".join(lines) + b"\n}\n")
    data = min(_ascii_corpus(), key=lambda p: p.stat().st_size).read_bytes()
    cases += [data[:int(n)] for n in rng.integers(1, len(data), 100)]
    for _ in range(200):
        damaged = bytearray(data)
        at = int(rng.integers(0, len(data)))
        damaged[at] = int(rng.choice(list(b'{}",;*:.-+e 0a\n\x80\xff')))
        cases.append(bytes(damaged))
    errors, trees, read_through = _compare_tokenizers(cases)
    assert errors > 5000 and trees > 1500 and read_through > 1500  # the compiled tokenizer read most trees itself


def test_fbx_clusters_read_at_once_equal_the_one_by_one_reads_and_fail_as_they_do() -> None:
    """A skin's clusters, checked together (index range, one stacked inverse, finiteness), give the bones,
    inverse binds and rows of reading them one by one, bit for bit (animation_with_skeleton.fbx); a broken
    cluster (an index past the control points, a singular TransformLink, unequal arrays, a NaN weight) after
    the first ones gives the one-by-one read's error, naming that cluster."""
    import copy

    from animkit.io.fbx import meshes, parse

    doc = parse((corpus_dir() / "assimp" / "FBX" / "animation_with_skeleton.fbx").read_bytes(), "s.fbx")
    geo = next(o for o in doc.objects.values() if o.cls == "Geometry" and doc.kids(o.id, "Deformer", "Skin"))
    clusters = [(c, doc.kids(c.id, "Model")[0][0].id) for skin, _ in doc.kids(geo.id, "Deformer", "Skin")
                for c, _ in doc.kids(skin.id, "Deformer", "Cluster") if doc.kids(c.id, "Model")]
    assert len(clusters) > 5
    points = int(meshes.array_of(geo.node.child("Vertices"), np.float64, doc.where, "Vertices").shape[0] // 3)
    mesh_global = np.diag([2.0, 1.0, 0.5, 1.0])
    fast = meshes._clusters_at_once(doc, clusters, points, mesh_global)
    slow = meshes._clusters_one_by_one(doc, clusters, points, mesh_global)
    assert fast is not None and fast[0] == slow[0]
    assert all(np.array_equal(a, b) for a, b in zip(fast[1], slow[1], strict=True))
    assert all(all(np.array_equal(x, y) and x.dtype == y.dtype for x, y in zip(a, b, strict=True))
               for a, b in zip(fast[2], slow[2], strict=True))

    def broken(k: int, name: str, value) -> list:
        out = [(copy.deepcopy(c), m) if i == k else (c, m) for i, (c, m) in enumerate(clusters)]
        node = out[k][0].node.child(name)
        node.props = [value(np.array(node.props[0]))]
        return out

    cases = [broken(3, "Indexes", lambda a: np.append(a[:-1], points)),
             broken(4, "TransformLink", lambda a: np.zeros(16)),
             broken(2, "Weights", lambda a: a[:-1]),
             broken(5, "Weights", lambda a: np.append(a[:-1], np.nan))]
    for case in cases:
        assert meshes._clusters_at_once(doc, case, points, mesh_global) is None
        with pytest.raises(FormatError) as want:
            meshes._clusters_one_by_one(doc, case, points, mesh_global)
        assert "cluster" in str(want.value) or "Weights" in str(want.value)


@needs_fbxbin
def test_compiled_fbx_properties_equal_the_python_ones_on_the_corpus() -> None:
    """``_fbxbin.properties`` (the P records of a node's first Properties70, then its first Properties60) gives
    ``tree.python_properties`` for every node of every corpus FBX, binary and ASCII (number runs flattened by
    ``flat``), and for nodes built here: both blocks, repeated blocks, tuples for props, records without a name."""
    from animkit.io.fbx import tree
    from animkit.io.fbx.text import is_ascii_fbx, parse_text

    files = sorted(p for p in (corpus_dir() / "assimp" / "FBX").rglob("*") if p.suffix.lower() == ".fbx")
    nodes = 0
    for path in files:
        data = path.read_bytes()
        root = binary.parse_binary(data)[0] if binary.is_binary(data[:32]) else parse_text(data)[0] if is_ascii_fbx(
            data[:4096]) else None
        stack = [root] if root is not None else []
        while stack:
            node = stack.pop()
            stack.extend(node.children)
            got, want = tree._fbxbin_properties(node), tree.python_properties(node)
            assert list(got.items()) == list(want.items())
            nodes += bool(want)
    assert nodes > 300
    p70 = FBXNode("Properties70", [], [FBXNode("P", ["a", "t", "", "", 1.0]), FBXNode("P", [3, "x"]),
                                       FBXNode("P", ("b", "t", "", "A", np.array([1.0, 2.0]), "z")), FBXNode("P", [])])
    p60 = FBXNode("Properties60", [], [FBXNode("Property", ["a", "t", "", 7]), FBXNode("Property", ["c", "t", ""])])
    made = FBXNode("Model", [], [p60, FBXNode("Properties70", [], [FBXNode("P", ["q", "", "", "", 0])]), p70, p60])
    assert list(tree._fbxbin_properties(made).items()) == list(tree.python_properties(made).items())
    assert tree._fbxbin_properties(made)["a"] == [7] and tree._fbxbin_properties(made)["q"] == [0]
