"""The readers' batched and compiled paths against plain per-element references written here.

FBX: ``read_curves`` decodes every curve of a layer in one pass over the concatenated arrays; each
curve must come out as the per-key rules of ``animation.read_curve`` give it alone (a key's attribute
from the running sum of the clipped ref counts, its mode from the flags, its slopes from the data row,
sorted by time, the last of a repeated time kept), with curves of every shape mixed in one batch.

FBX binary: the compiled record walk (``_fbxbin``) gives the Python walk's tree on every binary corpus
file, and on damaged copies (truncated, bytes changed) the same tree or the same FormatError.
"""

from __future__ import annotations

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
