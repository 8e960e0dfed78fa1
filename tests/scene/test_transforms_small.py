"""The Python-float paths of ``transforms`` (at most ``SMALL`` rows) give NumPy's results bit for bit.

Each function is called on one row (the scalar path) and on that row inside a batch of more than
``SMALL`` rows (the NumPy path); the two must be equal exactly, over random quaternions and matrices of
every kind the readers meet: rotations, T R S with mirrors and tiny or zero scales, sheared and
degenerate matrices, exact ties of Shepperd's candidates, and non-finite entries (left to NumPy).
"""

from __future__ import annotations

import numpy as np
import pytest

from animkit.scene import transforms as tf


def _batched(fn, x: np.ndarray):
    """``fn`` of the rows of ``x`` computed as one batch bigger than SMALL (the NumPy path)."""
    pad = np.repeat(x[:1], tf.SMALL + 1, axis=0)
    out = fn(np.concatenate([x, pad]))
    if isinstance(out, tuple):
        return tuple(o[:x.shape[0]] for o in out)
    return out[:x.shape[0]]


def _quats(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[: n // 4] = rng.choice([0.0, 1.0, -1.0, 0.5], (n // 4, 4))  # exact values, ties, zero rows
    return q


def _matrices(rng: np.random.Generator, n: int) -> np.ndarray:
    t = rng.standard_normal((n, 3)) * rng.choice([1e-3, 1.0, 1e3], (n, 1))
    s = rng.uniform(0.01, 10.0, (n, 3)) * rng.choice([1.0, -1.0], (n, 3))
    s[: n // 8] = rng.choice([0.0, 1e-320, 1.0, -1.0], (n // 8, 3))
    m = tf.compose(t, _quats(rng, n), s)
    sheared = rng.random(n) < 0.2
    m[sheared, :3, :3] += rng.standard_normal((int(sheared.sum()), 3, 3)) * 0.3
    exact = rng.random(n) < 0.1  # axis permutations and identities: Shepperd ties
    m[exact, :3, :3] = rng.choice([0.0, 1.0, -1.0], (int(exact.sum()), 3, 3))
    singular = rng.random(n) < 0.05
    m[singular, :3, 2] = m[singular, :3, 0] * 2.0
    return m


pytestmark = pytest.mark.filterwarnings("ignore:divide by zero encountered in det:RuntimeWarning",
                                        "ignore:invalid value encountered:RuntimeWarning")


@pytest.mark.parametrize("rows", [1, 2, tf.SMALL])
def test_quat_to_matrix3_and_compose_small_equal_numpy(rows: int) -> None:
    rng = np.random.default_rng(rows)
    for _ in range(300):
        q = _quats(rng, rows) * rng.choice([1.0, 3.0], (rows, 1))
        assert np.array_equal(tf.quat_to_matrix3(q), _batched(tf.quat_to_matrix3, q))
        t, s = rng.standard_normal((rows, 3)), rng.standard_normal((rows, 3))
        small = tf.compose(t, q, s)
        big = _batched(lambda x: tf.compose(x[:, :3], x[:, 3:7], x[:, 7:]), np.concatenate([t, q, s], axis=1))
        assert np.array_equal(small, big)
    assert tf.quat_to_matrix3(q[0]).shape == (3, 3) and tf.compose(t[0], q[0], s[0]).shape == (4, 4)


@pytest.mark.parametrize("rows", [1, 3, tf.SMALL])
def test_matrix3_to_quat_and_decompose_small_equal_numpy(rows: int) -> None:
    rng = np.random.default_rng(10 + rows)
    for _ in range(400):  # (LAPACK's det warns of singular matrices: those rows are NumPy's in both)
        m = _matrices(rng, rows)
        assert np.array_equal(tf.matrix3_to_quat(m[:, :3, :3]), _batched(tf.matrix3_to_quat, m[:, :3, :3]))
        for a, b in zip(tf.decompose(m), _batched(tf.decompose, m), strict=True):
            assert np.array_equal(a, b)
    t, r, s = tf.decompose(m[0])
    assert t.shape == (3,) and r.shape == (4,) and s.shape == (3,)


def test_non_finite_rows_are_left_to_numpy() -> None:
    m = np.eye(4)
    for bad in (np.nan, np.inf, -np.inf):
        for k in (0, 5, 3):
            x = m.copy()
            x.flat[k] = bad
            for a, b in zip(tf.decompose(x[None]), _batched(tf.decompose, x[None]), strict=True):
                assert np.array_equal(a, b, equal_nan=True)
            r = x[None, :3, :3]
            assert np.array_equal(tf.matrix3_to_quat(r), _batched(tf.matrix3_to_quat, r), equal_nan=True)


def test_quat_from_axis_angle_and_identities_are_unchanged() -> None:
    """``quat_from_axis_angle`` normalises with ``norm`` (what ``np.linalg.norm`` computes): the same bits as the
    formula with ``np.linalg.norm``; ``identities`` is ``np.eye(4)`` broadcast."""
    rng = np.random.default_rng(4)
    axis = rng.standard_normal((500, 3)) * rng.choice([0.0, 1e-3, 1.0, 1e3], (500, 1))
    angle = rng.uniform(-10, 10, 500)
    n = np.linalg.norm(axis, axis=-1, keepdims=True)
    unit = axis / np.where(n > 0, n, 1.0)
    want = np.concatenate([unit * np.sin(0.5 * angle[:, None]), np.cos(0.5 * angle[:, None])], axis=-1)
    assert np.array_equal(tf.quat_from_axis_angle(axis, angle), want)
    for shape in ((), (3,), (2, 5)):
        assert np.array_equal(tf.identities(shape), np.broadcast_to(np.eye(4), shape + (4, 4)))
