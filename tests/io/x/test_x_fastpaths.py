"""The vectorised whole-file number paths of the .x reader give exactly what the per-object paths give.

decimals.plain_values (SWAR over all number runs) against Python's float();
binary key blocks (one regex match for many timed keys) against the
record-by-record walk; keys.batch_keys against templates.read_keys; the
text conversion cut into small blocks against one block.
"""

from __future__ import annotations

import random
import warnings

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io.x import bintokens, decimals, read_x
from animkit.io.x import tokens as tk
from animkit.io.x.transcode import text_to_binary
from helpers import corpus_dir, fuzz_examples, same_records


def _read(data: bytes) -> object:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_x(data)


def test_plain_values_match_float() -> None:
    rng = random.Random(5)
    words = []
    for _ in range(3000):
        digits = "".join(rng.choice("0123456789") for _ in range(rng.randint(1, 15)))
        cut = rng.randint(0, len(digits))
        word = digits if rng.random() < 0.3 else digits[:cut] + "." + digits[cut:]
        words.append(("-" if rng.random() < 0.5 else "") + word)
    chunk = b" " * decimals.PAD + "  ".join(words).encode() + b" "
    _, values, bad = decimals.plain_values(chunk)
    expected = np.array([float(w) for w in words])
    assert not bad.any()
    assert values.tobytes() == expected.tobytes()  # bit for bit, -0.0 included
    odd = b" " * decimals.PAD + b"1 1.2.3 - . 5-3 --1 1234567890123456 -.5 0. 2 "
    _, values, bad = decimals.plain_values(odd)
    assert bad.tolist() == [False, True, True, True, True, True, True, False, False, False]
    assert values[[0, 7, 8, 9]].tolist() == [1.0, -0.5, 0.0, 2.0]
    assert decimals.odd_bytes(b"   1e5 2 ").tolist() == [4]


@pytest.mark.parametrize("name", ["Testwuson.X", "test.x"])
def test_text_blocks_and_binary_key_blocks_change_nothing(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    data = (corpus_dir() / "assimp" / "X" / name).read_bytes()
    reference = _read(data)
    monkeypatch.setattr(decimals, "BLOCK", 97)  # many small blocks, long runs cut at separators
    assert same_records(_read(data), reference)
    for bits in (32, 64):
        binary = text_to_binary(data, bits)
        fast = _read(binary)
        monkeypatch.setattr(bintokens, "MAX_KEY_WIDTH", 0)  # record by record
        slow = _read(binary)
        monkeypatch.setattr(bintokens, "MAX_KEY_WIDTH", 64)
        assert same_records(fast, slow)
        if bits == 32:
            assert len(fast.animation_sets) == len(reference.animation_sets)


def test_binary_key_blocks_are_found() -> None:
    data = (corpus_dir() / "assimp" / "X" / "Testwuson.X").read_bytes()
    ts = bintokens.tokenize_binary(text_to_binary(data, 32)[16:], 32)
    parts = [p for k, v in zip(ts.kinds, ts.values, strict=True) if k == tk.NUMS for p in v]
    blocks = [p for p in parts if p[0] is None]
    assert blocks and sum(p[2] for p in blocks) > 1000  # timed keys read without a Python step each
    assert ts.every is not None and not ts.every.flags.writeable


def test_batch_keys_equal_read_keys() -> None:
    from animkit.io.x.keys import batch_keys
    from animkit.io.x.parser import parse_objects
    from animkit.io.x.templates import read_keys

    data = (corpus_dir() / "assimp" / "X" / "Testwuson.X").read_bytes()
    ts = tk.tokenize_text(data[16:])
    objects, _ = parse_objects(ts)
    stack, keys = list(objects), []
    while stack:
        obj = stack.pop()
        stack.extend(obj.children)
        if obj.template.lower() == "animationkey":
            keys.append(obj)
    arrays = [tk.numbers(ts, k.nums) for k in keys]
    broken = arrays[0].copy()
    broken[3] = 7.0  # nValues of the first key no longer its type's width: left to read_keys
    batch = batch_keys(arrays + [broken])
    assert batch[-1] is None and all(b is not None for b in batch[:-1])
    for key, values, fast in zip(keys, arrays, batch, strict=False):
        assert same_records(fast, read_keys(ts, key, values))


def test_skin_weights_batch_matches_the_per_object_reader() -> None:
    from animkit.io.x.parser import XMesh, XObject, parse_objects
    from animkit.io.x.templates import batch_skin_weights, read_skin_weights

    data = (corpus_dir() / "assimp" / "X" / "BCN_Epileptic.X").read_bytes()
    ts = tk.tokenize_text(data[16:])
    stack, weights = parse_objects(ts)[0], []
    while stack:
        obj = stack.pop()
        stack.extend(obj.children)
        weights += [c for c in obj.children if c.template.lower() == "skinweights"]
    nv = 4000
    mesh = XMesh("m", 0, np.zeros((nv, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64))
    batch = batch_skin_weights(ts, weights, nv)
    assert len(batch) == len(weights) == 54
    for obj in weights:
        read_skin_weights(ts, obj, mesh)
        assert same_records(batch[id(obj)], mesh.bones[-1])
    # left to the per-object reader: no name, a count that is no count, an index past the mesh, too few numbers
    nameless = XObject("SkinWeights", "", 0, nums=weights[0].nums)
    tiny = batch_skin_weights(ts, [nameless, weights[0]], 1)
    assert tiny == {}
    short = ts.values[ts.kinds.index(tk.NUMS)]
    assert batch_skin_weights(ts, [XObject("SkinWeights", "", 0, nums=[short], strings=["b"])], nv) == {}


def _x_variants() -> list[tuple[str, bytes]]:
    """Every corpus .x file as it is, and as binary (32- and 64-bit floats) and compressed binary / text."""
    out = []
    for path in sorted((corpus_dir() / "assimp" / "X").glob("*.[xX]")):
        data = path.read_bytes()
        out.append((path.name, data))
        if data[8:12] == b"txt ":
            out += [(f"{path.name} bin32", text_to_binary(data, 32)), (f"{path.name} bin64", text_to_binary(data, 64)),
                    (f"{path.name} bzip", text_to_binary(data, 32, compressed=True))]
    return out


def test_set_wide_animation_paths_equal_the_per_object_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    """The bulk AnimationKey / AnimationOptions reads and the whole-set conversion change no record or array."""
    import x_reference
    from animkit.io.x import templates
    from animkit.io.x.convert import convert_animation

    variants = _x_variants()
    assert len(variants) >= 12
    fast = [_read(data) for _, data in variants]
    monkeypatch.setattr(templates, "batch_keys_flat", lambda flat, lens, first=None: [None] * len(lens))
    monkeypatch.setattr(templates, "_bulk_options", lambda ts, objs: [None] * len(objs))
    sampled = 0
    for (name, data), xf in zip(variants, fast, strict=True):
        assert same_records(xf, _read(data)), name  # every key and option read object by object
        names: dict[str, int] = {}
        for i, f in enumerate(xf.frames):
            names.setdefault(f.name, i)
        for xs in xf.animation_sets:
            new = convert_animation(xs, names, 30.0, None)
            assert same_records(new, x_reference.convert_animation(xs, names, 30.0, None)), name
            sampled += len(new.samplers)
    assert sampled > 1000


def test_whole_set_conversion_of_merged_matrix_and_unsorted_keys() -> None:
    """Key lists off the usual path (matrix keys, two lists of one type, keys out of order) convert as before."""
    import x_reference
    from animkit.io.x.convert import convert_animation
    from animkit.io.x.parser import XAnimation, XAnimationSet, XKeys

    rng = np.random.default_rng(3)

    def keys(kind: int, times: list[float]) -> XKeys:
        width = {0: 4, 1: 3, 2: 3, 4: 16}[kind]
        values = rng.normal(size=(len(times), width))
        if kind == 4:
            values = np.tile(np.eye(4).reshape(1, 16), (len(times), 1)) + 0.1 * values
        return XKeys(kind, np.array(times), values)

    xs = XAnimationSet("s", [
        XAnimation("a", "A", [keys(2, [0, 10]), keys(0, [0, 5, 10]), keys(2, [20, 30]), keys(1, [3, 1, 2, 2])],
                   open_closed=1, position_quality=0),
        XAnimation("b", "B", [keys(4, [0, 4, 8]), keys(0, [0, 8])]),
        XAnimation("c", "nowhere", [keys(1, [0])]),
        XAnimation("d", "A", [keys(1, [7, 9]), keys(2, [2, 1]), keys(0, [4])]),
    ], 100.0)
    names = {"A": 0, "B": 1}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        new = convert_animation(xs, names, 100.0, None)
        old = x_reference.convert_animation(xs, names, 100.0, None)
    assert [c.path for c in new.channels] == ["translation", "rotation", "scale", "translation", "scale", "rotation",
                                              "scale", "translation", "rotation"]
    assert same_records(new, old)
    assert new.samplers[2].times.tolist() == [0.01, 0.02, 0.03]  # sorted, the last key at tick 2 kept


def test_sets_converted_together_equal_each_alone_and_warn_in_set_order() -> None:
    """``convert_animations`` of three sets (own rates, a frame missing, keys out of order, one set empty)
    gives what ``x_reference.convert_animation`` gives for each set alone, and each set's warnings in turn."""
    import x_reference
    from animkit.io.x.convert import convert_animations
    from animkit.io.x.parser import XAnimation, XAnimationSet, XKeys

    rng = np.random.default_rng(8)

    def anim(frame: str, n: int) -> XAnimation:
        ticks = np.sort(rng.uniform(0, 100, n))
        return XAnimation(frame, frame, [XKeys(0, ticks, rng.normal(size=(n, 4))),
                                         XKeys(2, ticks[::-1].copy(), rng.normal(size=(n, 3)))])

    sets = [XAnimationSet("one", [anim("A", 5), anim("gone", 3), anim("B", 4)], 30.0),
            XAnimationSet("none", [], None),
            XAnimationSet("two", [anim("B", 6), anim("lost", 2)], 4800.0)]
    names = {"A": 0, "B": 1}
    rates = [30.0, 100.0, 4800.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = [x_reference.convert_animation(xs, names, r, None) for xs, r in zip(sets, rates, strict=True)]
    done = convert_animations(sets, names, rates)
    assert [same_records(anim, want) for (anim, _), want in zip(done, expected, strict=True)] == [True] * 3
    assert [len(notes) for _, notes in done] == [2, 0, 2]
    assert "'gone'" in done[0][1][0] and "2 key lists were out of order" in done[0][1][1]
    assert "'lost'" in done[2][1][0] and "1 key lists were out of order" in done[2][1][1]


def test_samplers_from_blocks_are_what_init_makes() -> None:
    from animkit.scene.model import Sampler

    times = np.arange(6.0)
    values = np.arange(18, dtype=np.float32).reshape(6, 3)
    fast = Sampler.from_blocks([times[:2], times[2:]], [values[:2], values[2:]], "STEP")
    slow = [Sampler(times[:2], values[:2], "STEP"), Sampler(times[2:], values[2:], "STEP")]
    assert vars(fast[1]).keys() == vars(slow[1]).keys()
    assert all(same_records(a, b) for a, b in zip(fast, slow, strict=True))
    assert np.shares_memory(fast[1].values, values) and np.shares_memory(slow[1].values, values)  # views, not copies


def test_compiled_object_tree_equals_the_python_one() -> None:
    """``_xtext.objects`` builds parse_objects' tree (corpus files in every encoding), or leaves it to Python."""
    from animkit.errors import FormatError
    from animkit.io.x import mszip, parse_header
    from animkit.io.x.parser import MAX_DEPTH, XObject, _xtext, parse_objects, parse_objects_py

    if _xtext is None:
        pytest.skip("the compiled tokenizer is not built")
    for name, data in _x_variants():
        head = parse_header(data)
        body = mszip.decompress(data, None, None) if head["compressed"] else data[16:]
        ts = (bintokens.tokenize_binary(body, head["float_bits"], None, head["compressed"]) if head["binary"]
              else tk.tokenize_text(body))
        fast = _xtext.objects(ts.kinds, ts.values, ts.offsets, XObject, MAX_DEPTH)
        assert fast is not None, name
        assert same_records(list(fast), list(parse_objects_py(ts))), name
        assert same_records(list(parse_objects(ts, compiled=False)), list(fast)), name
    rng = random.Random(11)
    kinds = [tk.WORD] * 6 + [tk.OPEN] * 3 + [tk.CLOSE] * 3 + [tk.NUMS, tk.NUMS, tk.STRING, tk.GUID, tk.TEMPLATE,
                                                              tk.PUNCT]
    built = 0
    for _ in range(fuzz_examples(3000)):
        ts = tk.TokenStream(b"", False)
        for i in range(rng.randint(0, 40)):
            k = rng.choice(kinds)
            ts.kinds.append(k)
            ts.values.append({tk.WORD: rng.choice(["Frame", "Mesh", "a", "b"]), tk.STRING: "s", tk.GUID: "g-1",
                              tk.NUMS: (i, i + 1), tk.PUNCT: "["}.get(k))
            ts.offsets.append(i)
        fast = _xtext.objects(ts.kinds, ts.values, ts.offsets, XObject, 3)
        try:
            ref = parse_objects_py(ts)
        except FormatError:
            assert fast is None
            continue
        if fast is not None:
            built += 1
            assert same_records(list(fast), list(ref))
    assert built > 50


def _influences_by_loop(xm: object, frame_slot: int) -> list[list[tuple[int, float]]]:
    """Per vertex, its (joint, weight) pairs heaviest first: a plain loop over the bones (last weight per pair)."""
    per: list[dict[int, float]] = [{} for _ in range(xm.positions.shape[0])]  # type: ignore[attr-defined]
    for slot, bone in enumerate(xm.bones):  # type: ignore[attr-defined]
        for v, w in zip(bone.vertices.tolist(), bone.weights.tolist(), strict=True):
            per[v].pop(slot, None)
            if w > 0:
                per[v][slot] = w
    out = []
    for d in per:
        pairs = sorted(d.items(), key=lambda p: -p[1]) or [(frame_slot, 1.0)]
        total = sum(w for _, w in pairs)
        out.append([(j, w / total if abs(total - 1.0) > 1e-3 else w) for j, w in pairs])
    return out


@pytest.mark.parametrize("compiled", [False, True] if tk.COMPILED else [False])
@pytest.mark.parametrize("name", ["BCN_Epileptic.X", "Testwuson.X", "anim_test.x"])
def test_influences_equal_a_per_vertex_loop(name: str, compiled: bool) -> None:
    """convert.influences, NumPy's sort and the compiled placement, against a loop on every skinned corpus mesh;
    the two paths give identical arrays."""
    from animkit.io.x.convert import influences

    xf = _read((corpus_dir() / "assimp" / "X" / name).read_bytes())
    meshes = list(xf.meshes) + [m for frame in xf.frames for m in frame.meshes]  # type: ignore[attr-defined]
    skinned = [m for m in meshes if m.bones]
    assert skinned or name == "anim_test.x"
    for xm in skinned:
        nb = len(xm.bones)
        joints, weights, lonely = influences(xm, np.arange(nb), nb, None, compiled)
        reference = influences(xm, np.arange(nb), nb, None, False)
        np.testing.assert_array_equal(joints, reference[0])
        np.testing.assert_array_equal(weights, reference[1])
        expected = _influences_by_loop(xm, nb)
        assert lonely == any(pairs == [(nb, 1.0)] for pairs in expected)
        for v, pairs in enumerate(expected):
            k = len(pairs)
            np.testing.assert_allclose(weights[v, :k], [w for _, w in pairs], rtol=1e-12)
            assert not weights[v, k:].any() and not joints[v, k:].any()
            got = sorted(zip(weights[v, :k].tolist(), joints[v, :k].tolist(), strict=True))
            want = sorted((w, j) for j, w in pairs)  # ties in weight may come in either order
            assert [j for _, j in got] == [j for _, j in want], v


@pytest.mark.skipif(not tk.COMPILED, reason="compiled _xtext not built")
def test_compiled_influences_decline_what_they_cannot_place() -> None:
    """A vertex past the rows, more triples than a row holds, or arrays of another type: 0, and NumPy decides."""
    from animkit.io.x import _xtext

    v, j, w = np.array([0, 1, 1]), np.array([2, 0, 1]), np.array([0.5, 0.25, 0.75])
    joints, weights = np.zeros((2, 2), np.int64), np.zeros((2, 2))
    assert _xtext.influences(v, j, w, joints, weights) == 1
    np.testing.assert_array_equal(joints, [[2, 0], [1, 0]])
    np.testing.assert_array_equal(weights, [[0.5, 0], [0.75, 0.25]])
    assert _xtext.influences(np.array([0, 2, 0]), j, w, np.zeros((2, 2), np.int64), np.zeros((2, 2))) == 0
    assert _xtext.influences(np.array([1, 1, 1]), j, w, np.zeros((2, 2), np.int64), np.zeros((2, 2))) == 0
    assert _xtext.influences(v.astype(np.int32), j, w, np.zeros((2, 2), np.int64), np.zeros((2, 2))) == 0
    assert _xtext.influences(v, j, w, np.zeros((2, 2), np.int64), np.zeros((2, 3))) == 0
    # the same (vertex, joint) pair twice: the NumPy path keeps the last weight of it
    assert _xtext.influences(np.array([0, 0]), np.array([1, 1]), np.array([0.5, 0.25]),
                             np.zeros((1, 2), np.int64), np.zeros((1, 2))) == 0


@pytest.mark.parametrize("compiled", [False, True] if tk.COMPILED else [False])
def test_a_vertex_a_bone_lists_twice_keeps_its_last_weight(compiled: bool) -> None:
    """Bone 0 lists vertex 1 twice (0.25 then 0.75; assimp keeps the last): both paths give vertex 1 the
    weights 0.75 (bone 0) and 0.25 (bone 1); the compiled placement is given every triple and declines."""
    from animkit.io.x.convert import influences
    from animkit.io.x.parser import XBone, XMesh

    bones = [XBone("a", np.array([0, 1, 1]), np.array([1.0, 0.25, 0.75]), np.eye(4)),
             XBone("b", np.array([1]), np.array([0.25]), np.eye(4))]
    xm = XMesh("m", 0, np.zeros((2, 3)), np.array([3]), np.array([0, 1, 1]), bones=bones)
    joints, weights, lonely = influences(xm, np.arange(2), 2, None, compiled)
    np.testing.assert_array_equal(joints, [[0, 0], [0, 1]])
    np.testing.assert_array_equal(weights, [[1.0, 0.0], [0.75, 0.25]])
    assert not lonely


@pytest.mark.parametrize("name", ["Testwuson.X", "test_cube_binary.x", "test_cube_compressed.x", "test_cube_text.x"])
def test_body_read_apart_from_the_header_gives_the_same_file(name: str, tmp_path) -> None:
    """``x.load`` reads the 16-byte header and the body apart (no copy of the body out of the file's bytes):
    the same XFile as ``read_x`` of the whole bytes, for text, binary and MSZIP files, and the same errors for
    files shorter than the header (their bytes are then the header alone, no body)."""
    import animkit.io.x as xio

    path = corpus_dir() / "assimp" / "X" / name
    data = path.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        apart = read_x(data[:16], None, None, data[16:])
        assert same_records(apart, _read(data))
        assert same_records(xio.load(path), xio.from_bytes(data, path))
    for short in (b"", b"xof 0303txt 003"):
        (tmp_path / "short.x").write_bytes(short)
        with pytest.raises(FormatError) as got:
            xio.load(tmp_path / "short.x")
        with pytest.raises(FormatError) as want:
            xio.from_bytes(short, tmp_path / "short.x")
        assert str(got.value) == str(want.value)


def _all_objects(ts: tk.TokenStream) -> list:
    from animkit.io.x.parser import parse_objects

    stack, found = list(parse_objects(ts)[0]), []
    while stack:
        obj = stack.pop()
        stack.extend(obj.children)
        found.append(obj)
    return found


def _token_streams() -> list[tuple[str, tk.TokenStream]]:
    """Tokens of every corpus .x file variant (``_x_variants``): text, binary 32 / 64, compressed."""
    from animkit.io.x import _body, parse_header

    out = []
    for name, data in _x_variants():
        head = parse_header(data)
        if not head["binary"] and head["encoding"] == "text" and len(data) > 16:
            out.append((name, tk.tokenize_text(data[16:])))
        elif head["binary"]:
            body = _body(data, head, None, None, None)
            out.append((name, bintokens.tokenize_binary(body, head["float_bits"], None, head["compressed"])))
    return out


def test_numbers_spans_give_each_object_its_numbers() -> None:
    """numbers_spans: object i's slice is ``numbers`` of it, on every variant; ts.every itself when each object is one
    indexed token, else a copy back to back (two tokens, a token not indexed)."""
    streams = _token_streams()
    assert len(streams) >= 12
    for name, ts in streams:
        objs = _all_objects(ts)
        parts = [o.nums for o in objs]
        flat, first, lens = tk.numbers_spans(ts, parts)
        assert flat is ts.every, name
        for p, a, n in zip(parts, first.tolist(), lens.tolist(), strict=True):
            assert np.array_equal(flat[a:a + n], tk.numbers(ts, p)), name
        joined = [p for p in parts if p][:3]
        mixed = [joined[0] + joined[1], [], joined[2]]  # an object of two tokens: the fallback
        flat, first, lens = tk.numbers_spans(ts, mixed)
        assert flat is not ts.every and first.tolist() == [0, lens[0], lens[0]], name
        for p, a, n in zip(mixed, first.tolist(), lens.tolist(), strict=True):
            assert np.array_equal(flat[a:a + n], tk.numbers(ts, p)), name
    ts = tk.tokenize_text(b"A { 1.5e2; 2; } B { 3; }")  # an exponent: its token is not indexed
    flat, first, lens = tk.numbers_spans(ts, [o.nums for o in _all_objects(ts)])
    assert sorted(flat.tolist()) == [2.0, 3.0, 150.0] and sorted(lens.tolist()) == [1, 2]


def test_frame_matrices_batch_matches_matrix_values() -> None:
    from animkit.io.x.parser import XObject, matrix_values, numbers_of
    from animkit.io.x.templates import BATCH_MATRICES, batch_matrices

    batched = 0
    for name, ts in _token_streams():
        mats = [o for o in _all_objects(ts) if o.template.lower() == "frametransformmatrix"]
        batch = batch_matrices(ts, mats)
        assert len(batch) == (len(mats) if len(mats) >= BATCH_MATRICES else 0), name
        for obj in mats[:len(batch)]:
            assert np.array_equal(batch[id(obj)], matrix_values(numbers_of(ts, obj), 0, "frameMatrix")), name
        batched += len(batch)
    assert batched > 100
    ts = tk.tokenize_text(b"FrameTransformMatrix { 1; 2; 3; } FrameTransformMatrix { 1.#QNAN0 }")
    short, odd = _all_objects(ts)[::-1]
    assert batch_matrices(ts, [short] * BATCH_MATRICES) == {}  # too few numbers: left to matrix_values
    mixed = tk.tokenize_text((b"F { " + b"1; " * 16 + b"} ") * (BATCH_MATRICES - 1) + b"S { 1; 2; 3; }")
    objs = _all_objects(mixed)
    assert sorted(batch_matrices(mixed, objs)) == sorted(id(o) for o in objs if o.template == "F")
    with tk.strict_numbers():
        bad = XObject("FrameTransformMatrix", "", 0, nums=[(0, 1)])
        assert batch_matrices(ts, [odd] * BATCH_MATRICES + [bad]) == {}


def test_batch_keys_of_lists_apart_equal_back_to_back() -> None:
    from animkit.io.x.keys import batch_keys_flat

    data = (corpus_dir() / "assimp" / "X" / "Testwuson.X").read_bytes()
    ts = tk.tokenize_text(data[16:])
    keys = [o.nums for o in _all_objects(ts) if o.template.lower() == "animationkey"]
    flat, first, lens = tk.numbers_spans(ts, keys)
    apart = batch_keys_flat(flat, lens, first)
    together = batch_keys_flat(np.concatenate([flat[a:a + n] for a, n in zip(first, lens, strict=True)]), lens)
    assert len(apart) == 351 and all(k is not None for k in apart)
    for a, b in zip(apart, together, strict=True):
        assert same_records(a, b)
    short = np.array([0.0, 1.0, 0.0, 4.0])  # lists shorter than their header says, and of 0 and 1 numbers
    assert batch_keys_flat(short, np.array([4, 0, 1]), np.array([0, 4, 3])) == [None, None, None]
    assert batch_keys_flat(np.zeros(0), np.array([0])) == [None]


def test_unique_corners_equal_np_unique() -> None:
    """The sort-free corner keys (normals paired with vertices, the same indices, mixed, none) are np.unique's."""
    from animkit.io.x.convert import unique_corners

    rng = np.random.default_rng(3)
    for trial in range(60):
        nv, nn, c = int(rng.integers(1, 40)), int(rng.integers(1, 40)), int(rng.integers(0, 90))
        vertex = rng.integers(0, nv, c)
        cases = [rng.integers(0, nn, c), np.minimum(vertex, nn - 1), (vertex * 7) % nn]
        if nn >= nv:
            cases.append(vertex.copy())  # the normal index is the vertex index
        for normal in cases:
            unique, inverse = unique_corners(vertex, normal, nv, nn)
            want, want_inverse = np.unique(vertex * nn + normal, return_inverse=True)
            assert np.array_equal(unique, want) and np.array_equal(inverse.reshape(-1), want_inverse.reshape(-1)), trial
        unique, inverse = unique_corners(vertex, None, nv, nn)
        want, want_inverse = np.unique(vertex, return_inverse=True)
        assert np.array_equal(unique, want) and np.array_equal(inverse.reshape(-1), want_inverse.reshape(-1)), trial
