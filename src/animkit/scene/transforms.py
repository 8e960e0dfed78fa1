"""Vectorised quaternion, TRS and matrix maths.

Quaternions are ``(..., 4)`` arrays ``(x, y, z, w)``; matrices are ``(..., 4, 4)``
acting on column vectors (``M @ p``); a local transform is ``T @ R @ S``.
Every function broadcasts over leading axes and never loops in Python.
"""

from __future__ import annotations

from typing import Any

import numpy as np

IDENTITY_QUAT = np.array([0.0, 0.0, 0.0, 1.0])
_ADD_REDUCE: Any = np.add.reduce


def norm(x: np.ndarray, axis: int = -1, keepdims: bool = False) -> np.ndarray:
    """``np.linalg.norm(x, axis=axis, keepdims=keepdims)`` of a real float array, as it computes it
    (the square root of ``np.add.reduce(x * x)``), without its argument handling: the same values."""
    out: np.ndarray = np.sqrt(_ADD_REDUCE(x * x, axis=axis, keepdims=keepdims))
    return out


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions; a zero quaternion becomes the identity."""
    q = np.asarray(q, dtype=np.float64)
    n = norm(q, axis=-1, keepdims=True)
    out = np.where(n > 1e-300, q / np.where(n > 1e-300, n, 1.0), IDENTITY_QUAT)
    return out


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (apply b first, then a)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]  # views: cheaper than moveaxis on small arrays
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of (..., 3) vectors (broadcast); ``np.cross`` without its per-call overhead."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    q = np.array(q, dtype=np.float64, copy=True)
    q[..., :3] *= -1.0
    return q


def quat_from_axis_angle(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Rotation of ``angle`` radians about ``axis`` (normalised here)."""
    axis = np.asarray(axis, dtype=np.float64)
    n = np.linalg.norm(axis, axis=-1, keepdims=True)
    axis = axis / np.where(n > 0, n, 1.0)
    half = 0.5 * np.asarray(angle, dtype=np.float64)[..., None]
    return np.concatenate([axis * np.sin(half), np.cos(half)], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    u = q[..., :3]
    w = q[..., 3:4]
    t = 2.0 * cross3(u, v)
    out: np.ndarray = v + w * t + cross3(u, t)
    return out


def quat_to_matrix3(q: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, dtype=np.float64)
    x, y, z, w = np.moveaxis(q, -1, 0)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (yy + zz)
    m[..., 0, 1] = 2 * (xy - wz)
    m[..., 0, 2] = 2 * (xz + wy)
    m[..., 1, 0] = 2 * (xy + wz)
    m[..., 1, 1] = 1 - 2 * (xx + zz)
    m[..., 1, 2] = 2 * (yz - wx)
    m[..., 2, 0] = 2 * (xz - wy)
    m[..., 2, 1] = 2 * (yz + wx)
    m[..., 2, 2] = 1 - 2 * (xx + yy)
    return m


_M2Q_LEFT = np.array([7, 2, 3, 1, 2, 5])  # m21 m02 m10 | m01 m02 m12 (flat 3x3 indices)
_M2Q_RIGHT = np.array([5, 6, 1, 3, 6, 7])  # m12 m20 m01 | m10 m20 m21
_M2Q_TERMS = np.array([[0, 1, 2, 6], [6, 3, 4, 0], [3, 6, 5, 1], [4, 5, 6, 2]])
"""Per candidate (w, x, y, z largest), the numerator of each xyzw component: the differences m21 - m12, m02 - m20,
m10 - m01 (0..2), the sums m01 + m10, m02 + m20, m12 + m21 (3..5), or 6: the component that is s / 4."""
_M2Q_QUARTER = np.array([3, 0, 1, 2])  # the s / 4 component of each candidate


def matrix3_to_quat(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 4) unit quaternions with w >= 0.

    Shepperd's method: take the largest of the four diagonal combinations so
    the square root never sees a tiny argument.  Only the chosen candidate is
    computed, each component by the one subtraction or addition and division it
    takes (s = 2 sqrt(max(1 + tr, 1e-300)) for w, 2 sqrt(max(1 + m00 - m11 - m22,
    1e-300)) for x, and so on).
    """
    m = np.asarray(m, dtype=np.float64)
    f = m.reshape(-1, 9)
    m00, m11, m22 = f[:, 0], f[:, 4], f[:, 8]
    tr = m00 + m11 + m22
    cand = np.stack([tr, m00, m11, m22], axis=1)
    k = np.argmax(cand, axis=1)
    # 1 + tr, 1 + m00 - m11 - m22, 1 + m11 - m00 - m22, 1 + m22 - m00 - m11 (in that order of operations)
    zero = np.zeros_like(tr)
    diag = 1.0 + cand - np.stack([zero, m11, m00, m00], axis=1) - np.stack([zero, m22, m22, m11], axis=1)
    rows = np.arange(f.shape[0])
    s = np.sqrt(np.maximum(diag[rows, k], 1e-300)) * 2
    left, right = f[:, _M2Q_LEFT], f[:, _M2Q_RIGHT]
    terms = np.concatenate([left[:, :3] - right[:, :3], left[:, 3:] + right[:, 3:], zero[:, None]], axis=1)
    q = terms[rows[:, None], _M2Q_TERMS[k]] / s[:, None]
    q[rows, _M2Q_QUARTER[k]] = 0.25 * s
    q = quat_normalize(q)
    return np.where(q[:, 3:4] < 0, -q, q).reshape(m.shape[:-2] + (4,))


def compose(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """T @ R @ S as (..., 4, 4) from (..., 3), (..., 4), (..., 3)."""
    t = np.asarray(translation, dtype=np.float64)
    s = np.asarray(scale, dtype=np.float64)
    r = quat_to_matrix3(rotation)
    shape = np.broadcast_shapes(t.shape[:-1], r.shape[:-2], s.shape[:-1])
    m = np.zeros(shape + (4, 4))
    m[..., :3, :3] = r * s[..., None, :]
    m[..., :3, 3] = t
    m[..., 3, 3] = 1.0
    return m


def decompose(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 4, 4) affine matrices -> translation, rotation (xyzw), scale.

    A negative determinant (a mirror) is folded into a negative X scale so that
    ``compose(*decompose(m)) == m`` for every T @ R @ S matrix.  Shear is dropped.
    """
    m = np.asarray(matrix, dtype=np.float64)
    t = m[..., :3, 3].copy()
    basis = m[..., :3, :3]
    s = norm(basis, axis=-2)
    det = np.linalg.det(basis)
    s[..., 0] = np.where(det < 0, -s[..., 0], s[..., 0])
    safe = np.where(np.abs(s) > 1e-300, s, 1.0)
    r = basis / safe[..., None, :]
    return t, matrix3_to_quat(r), s


def invert_affine(m: np.ndarray) -> np.ndarray:
    """Inverse of (..., 4, 4) affine matrices."""
    return np.linalg.inv(np.asarray(m, dtype=np.float64))


def translation_matrix(t: np.ndarray) -> np.ndarray:
    t = np.asarray(t, dtype=np.float64)
    m = np.broadcast_to(np.eye(4), t.shape[:-1] + (4, 4)).copy()
    m[..., :3, 3] = t
    return m


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply (..., 4, 4) matrices to (..., 3) points."""
    m = np.asarray(m)
    p = np.asarray(p)
    out: np.ndarray = np.einsum("...ij,...j->...i", m[..., :3, :3], p) + m[..., :3, 3]
    return out
