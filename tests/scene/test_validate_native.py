"""validate's compiled key checks (``_native.unit_rows`` / ``increasing``) give the NumPy path's verdicts.

``surely_unit`` and ``strictly_increasing`` run in C when ``_native`` is built; the NumPy code stays the
reference (and the fallback for what the C call declines): both are run here on random tracks whose
rotations lie at the very edges of the float32 bounds and whose times repeat or fall, and on arrays the C
call must leave to NumPy.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

validate = importlib.import_module("animkit.scene.validate")  # the module (animkit.scene exports the function)
NATIVE = pytest.mark.skipif(not validate.COMPILED, reason="animkit._native is not built (or ANIMKIT_NO_NATIVE is set)")


@NATIVE
def test_unit_rows_equals_the_numpy_check() -> None:
    rng = np.random.default_rng(7)
    verdicts = set()
    for trial in range(2000):
        k = int(rng.integers(1, 40))
        q = rng.standard_normal((k, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        edge = 1 + rng.choice([-1, 1], size=(k, 1)) * rng.uniform(4.995e-4, 5.005e-4, size=(k, 1))
        q = (q * np.where(rng.random((k, 1)) < 0.9, 1.0, edge)).astype(np.float32)
        if trial % 50 == 0:
            q[int(rng.integers(k))] = np.nan
        tracks = np.array_split(q, int(rng.integers(1, k + 1)))
        got = validate.surely_unit(tracks, compiled=True)
        assert got == validate.surely_unit(tracks, compiled=False)
        verdicts.add(got)
    assert verdicts == {True, False}
    long = [np.tile(np.float32([0, 0, 0, 1]), (3000, 1))] * 2  # the NumPy path's per-array branch
    assert validate.surely_unit(long, compiled=True) is validate.surely_unit(long, compiled=False) is True
    for odd in ([np.zeros((3, 4))], [np.zeros((3, 3), np.float32)], [np.zeros((4, 4), np.float32)[:, ::2]]):
        assert validate.surely_unit(odd, compiled=True) is validate.surely_unit(odd, compiled=False) is False


@NATIVE
def test_increasing_equals_the_numpy_check() -> None:
    rng = np.random.default_rng(8)
    verdicts = set()
    for trial in range(2000):
        times = [np.cumsum(rng.choice([0.0, 1e-300, 0.5, 1.0], size=int(rng.integers(0, 6)), p=[0.02, 0.02, 0.48, 0.48]))
                 for _ in range(int(rng.integers(1, 6)))]
        if trial % 40 == 0 and times[0].size:
            times[0][-1] = np.nan if trial % 80 else -1.0
        got = validate.strictly_increasing(times, compiled=True)
        assert got == validate.strictly_increasing(times, compiled=False)
        verdicts.add(got)
    assert verdicts == {True, False}
    declined = [np.arange(4, dtype=np.float32)]  # not float64: NumPy answers
    assert validate.strictly_increasing(declined, compiled=True) is validate.strictly_increasing(declined, compiled=False)
