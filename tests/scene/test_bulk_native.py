"""Scene objects made in bulk (``model.instances``: Sampler.stored_many / from_blocks, Channel.many,
Node.from_blocks) and validate's owner check (``_native.owners_finite``): the C calls give what the Python
loops give.

``instances`` makes dataclass objects without ``__init__`` (``cls.__new__`` and ``__dict__`` updates); its C
call must leave the same class, the same field values (the very objects) in the same ``__dict__`` order, and
the same equality as ``__init__``'s objects.  ``finite_arrays`` asks ``owners_finite`` first (the owners of the
arrays' memory, found in C); its verdict must equal the NumPy path's on random views with NaN and infinity.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest

from animkit.scene.model import INTERPOLATIONS, Channel, Interpolation, Node, Sampler, instances

model: Any = importlib.import_module("animkit.scene.model")
validate: Any = importlib.import_module("animkit.scene.validate")
NATIVE = pytest.mark.skipif(model._NATIVE is None or not validate._OWNERS,
                            reason="animkit._native is not built (or ANIMKIT_NO_NATIVE is set)")


def _items(objects: Sequence[object]) -> list[list[tuple[str, int]]]:
    """Each object's fields in ``__dict__`` order, values by identity."""
    return [[(k, id(v)) for k, v in vars(o).items()] for o in objects]


@NATIVE
@pytest.mark.parametrize("count", [0, 1, 7, 300])
def test_instances_compiled_equals_the_python_loop(count: int) -> None:
    rng = np.random.default_rng(count)
    block = rng.standard_normal((max(count, 1) * 2, 4)).astype(np.float32)
    times = [np.arange(2, dtype=np.float64) + k for k in range(count)]
    values = [block[2 * k:2 * k + 2] for k in range(count)]
    modes: list[Interpolation] = [INTERPOLATIONS[k % 3] for k in range(count)]
    for compiled in (True, False):
        made = instances(Sampler, model._STORED, model._STORED_NAMES, (times, values, modes), compiled=compiled)
        assert all(type(s) is Sampler for s in made)
        assert _items(made) == _items([Sampler.stored(t, v, m) for t, v, m in zip(times, values, modes, strict=True)])
    chans = Channel.many(list(range(count)), [k * 3 for k in range(count)], ["rotation"] * count)
    assert chans == [Channel(k, k * 3, "rotation") for k in range(count)]
    assert [list(vars(c)) for c in chans] == [["sampler", "node", "path"]] * count
    assert _items(Sampler.from_blocks(times, values, "STEP")) == _items(
        [Sampler.stored(t, v, "STEP") for t, v in zip(times, values, strict=True)])


@NATIVE
def test_node_blocks_compiled_equal_the_python_loop_and_init() -> None:
    n = 5
    t, r, s = np.arange(3.0 * n).reshape(n, 3), np.tile([0.0, 0, 0, 1], (n, 1)), np.ones((n, 3))
    names, parents, extras = [f"n{i}" for i in range(n)], [-1, 0, 1, 1, 0], [{"k": i} for i in range(n)]
    made = {}
    for compiled in (True, False):
        model_native = model._NATIVE
        try:
            if not compiled:
                model._NATIVE = None
            made[compiled] = Node.from_blocks(names, parents, t, r, s, extras)
        finally:
            model._NATIVE = model_native
    assert [list(vars(x).items())[:2] for x in made[True]] == [list(vars(x).items())[:2] for x in made[False]]
    assert list(vars(made[True][0])) == ["name", "parent", "translation", "rotation", "scale", "mesh", "skin", "extras"]
    for a, b, i in zip(made[True], made[False], range(n), strict=True):
        assert a.extras is b.extras is extras[i] and a.mesh is None and a.skin is None
        assert a.translation.base is t.base and np.array_equal(a.translation, t[i]) and np.array_equal(b.rotation, r[i])
        built = Node(names[i], parents[i], t[i], r[i], s[i], extras=extras[i])
        assert a.name == built.name and a.parent == built.parent
        assert all(np.array_equal(getattr(a, f), getattr(built, f)) for f in ("translation", "rotation", "scale"))


@NATIVE
def test_instances_refuses_what_zip_strict_refuses() -> None:
    for compiled in (True, False):
        with pytest.raises(ValueError):
            instances(Channel, {}, ("sampler", "node"), ([1, 2], [3]), compiled=compiled)
    with pytest.raises(TypeError):
        instances(Channel, {}, ("sampler",), ((1, 2),), compiled=True)  # type: ignore[arg-type]  # a tuple, not a list
    with pytest.raises(TypeError):
        instances(Channel, {}, ("sampler", "node"), ([1],), compiled=True)


@NATIVE
def test_owners_finite_verdicts_equal_the_numpy_path() -> None:
    rng = np.random.default_rng(11)
    verdicts = set()
    for trial in range(1500):
        blocks = [rng.standard_normal((int(rng.integers(1, 30)), int(rng.integers(1, 5))))
                  .astype(np.float32 if rng.random() < 0.5 else np.float64) for _ in range(int(rng.integers(1, 4)))]
        if trial % 3 == 0:
            b = blocks[int(rng.integers(len(blocks)))]
            b.flat[int(rng.integers(b.size))] = rng.choice([np.nan, np.inf, -np.inf])
        arrays: list[np.ndarray] = []
        for b in blocks:
            for _ in range(int(rng.integers(1, 6))):
                lo = int(rng.integers(b.shape[0]))
                arrays.append(b[lo:lo + int(rng.integers(1, 4))])  # views: their owner is the block
            if rng.random() < 0.3:
                arrays.append(b.copy())
            if rng.random() < 0.2:
                arrays.append(b.view(np.int32 if b.dtype == np.float32 else np.int64))  # a view of another dtype
            if rng.random() < 0.2:
                arrays.append(b[::2][:1])  # a view of a view: its base is the block
        got = validate.finite_arrays(arrays, compiled=True)
        assert got == validate.finite_arrays(arrays, compiled=False)
        owners = validate._native.owners_finite(arrays, np.ndarray)
        assert owners in (1, -1) and (got or owners == -1)  # 1 only when finite; -1 leaves it to the NumPy path
        verdicts.add((got, owners))
    assert verdicts == {(True, 1), (True, -1), (False, -1)}
    block = np.zeros((4, 3))
    block[3, 0] = np.nan
    part = [block[:3]]  # finite itself, its owner is not: the owner check declines, the arrays decide
    assert validate._native.owners_finite(part, np.ndarray) == -1
    assert validate.finite_arrays(part, compiled=True) is validate.finite_arrays(part, compiled=False) is True
    assert validate._native.owners_finite([[1.0]], np.ndarray) == -1  # no .base: declined
    strided = np.lib.stride_tricks.as_strided(np.zeros(4), (2,), (16,))  # its own owner, not contiguous: declined
    assert validate._native.owners_finite([strided], np.ndarray) == -1
    assert validate.finite_arrays([strided], compiled=True) is True


@NATIVE
def test_plain_weights_is_the_numpy_checks_verdict() -> None:
    """``plain_weights`` (C) is True exactly when the NumPy checks of _check_meshes and normalise_weights find
    nothing: no weight below 0, no row sum 0 or off 1 by more than WEIGHT_TOL (sums at the very edge, NaN)."""
    rng = np.random.default_rng(12)
    verdicts = set()
    tol = validate.WEIGHT_TOL
    for trial in range(3000):
        v, k = int(rng.integers(0, 20)), int(rng.integers(1, 8))
        w = rng.random((v, k))
        w /= np.where(w.sum(axis=1, keepdims=True) > 0, w.sum(axis=1, keepdims=True), 1)
        w *= 1 + rng.choice([0.0, tol, -tol, 0.999 * tol, 1.001 * tol], size=(v, 1), p=[0.8, 0.05, 0.05, 0.05, 0.05])
        w = w.astype(np.float32)
        if v and trial % 7 == 0:
            w[int(rng.integers(v)), int(rng.integers(k))] = rng.choice([-0.0, -1e-9, 0.0, np.nan])
        if v and trial % 11 == 0:
            w[int(rng.integers(v))] = 0.0
        sums = validate.row_sums(w)
        fine = not ((w < 0).any() or (sums == 0).any() or (np.abs(sums - 1.0) > tol).any())
        got = validate.plain_weights(w)
        assert got == fine
        assert validate.plain_weights(w, compiled=False) is False
        verdicts.add(got)
    assert verdicts == {True, False}
    good = np.full((3, 4), 0.25, np.float32)
    for declined in (good.astype(np.float64), np.full((3, 8), 0.125, np.float32), good.T.copy().T, good.reshape(-1)):
        assert validate._native.weights_ok(declined, tol) == -1 and not validate.plain_weights(declined)
    assert validate._native.weights_ok(good, tol) == 1
