"""Vectorised quaternion, TRS and matrix maths.

Quaternions are ``(..., 4)`` arrays ``(x, y, z, w)``; matrices are ``(..., 4, 4)``
acting on column vectors (``M @ p``); a local transform is ``T @ R @ S``.
Every function broadcasts over leading axes.  For a few rows (at most ``SMALL``: a node's one matrix, a short
stack) ``quat_to_matrix3``, ``matrix3_to_quat``, ``compose`` and ``decompose`` compute each row with Python
floats instead: the same IEEE operations in the same order (so bit for bit the same results; see
tests/scene/test_transforms_small.py), without the fixed cost of twenty NumPy calls on tiny arrays.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

IDENTITY_QUAT = np.array([0.0, 0.0, 0.0, 1.0])
_ADD_REDUCE: Any = np.add.reduce
SMALL = 8
"""Rows (matrices, quaternions) up to which the functions above compute with Python floats."""
_ISFINITE = math.isfinite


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
    n = norm(axis, axis=-1, keepdims=True)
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
    if 0 < q.size <= 4 * SMALL and q.shape[-1] == 4:
        return np.array([quat_rows(*row) for row in q.reshape(-1, 4).tolist()]).reshape(q.shape[:-1] + (3, 3))
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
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


def quat_rows(x: float, y: float, z: float, w: float) -> list[list[float]]:
    """``quat_to_matrix3`` of one quaternion, in Python floats (the same operations)."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return [[1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)],
            [2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)],
            [2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)]]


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
    if 0 < f.shape[0] <= SMALL:
        quats = [_m2q_row(row) for row in f.tolist()]
        if None not in quats:
            return np.array(quats).reshape(m.shape[:-2] + (4,))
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


def _m2q_row(row: list[float]) -> list[float] | None:
    """``matrix3_to_quat`` of one flat 3x3 in Python floats (the same operations in the same order: Shepperd's
    candidate, the first largest as ``argmax`` picks it, then ``quat_normalize``); None when an entry is not
    finite (NumPy's NaN rules then decide)."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = row
    if not (_ISFINITE(m00) and _ISFINITE(m01) and _ISFINITE(m02) and _ISFINITE(m10) and _ISFINITE(m11)
            and _ISFINITE(m12) and _ISFINITE(m20) and _ISFINITE(m21) and _ISFINITE(m22)):
        return None
    tr = m00 + m11 + m22
    k, top = 0, tr
    if m00 > top:
        k, top = 1, m00
    if m11 > top:
        k, top = 2, m11
    if m22 > top:
        k = 3
    if k == 0:
        d = 1.0 + tr - 0.0 - 0.0
    elif k == 1:
        d = 1.0 + m00 - m11 - m22
    elif k == 2:
        d = 1.0 + m11 - m00 - m22
    else:
        d = 1.0 + m22 - m00 - m11
    s = math.sqrt(d if d > 1e-300 else 1e-300) * 2
    if k == 0:
        x, y, z, w = (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s
    elif k == 1:
        x, y, z, w = 0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s
    elif k == 2:
        x, y, z, w = (m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s
    else:
        x, y, z, w = (m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n > 1e-300:
        x, y, z, w = x / n, y / n, z / n, w / n
    else:
        x, y, z, w = 0.0, 0.0, 0.0, 1.0
    return [-x, -y, -z, -w] if w < 0 else [x, y, z, w]


def compose(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """T @ R @ S as (..., 4, 4) from (..., 3), (..., 4), (..., 3)."""
    t = np.asarray(translation, dtype=np.float64)
    s = np.asarray(scale, dtype=np.float64)
    q = np.asarray(rotation, dtype=np.float64)
    if t.shape == s.shape and t.shape[:-1] == q.shape[:-1] and 0 < t.size <= 3 * SMALL and t.shape[-1] == 3 \
            and q.shape[-1] == 4:
        rows = [_compose_row(*a, *b, *c) for a, b, c in zip(t.reshape(-1, 3).tolist(), q.reshape(-1, 4).tolist(),
                                                             s.reshape(-1, 3).tolist(), strict=True)]
        return np.array(rows).reshape(t.shape[:-1] + (4, 4))
    r = quat_to_matrix3(q)
    shape = np.broadcast_shapes(t.shape[:-1], r.shape[:-2], s.shape[:-1])
    m = np.zeros(shape + (4, 4))
    m[..., :3, :3] = r * s[..., None, :]
    m[..., :3, 3] = t
    m[..., 3, 3] = 1.0
    return m


def _compose_row(tx: float, ty: float, tz: float, x: float, y: float, z: float, w: float, sx: float, sy: float,
                 sz: float) -> list[list[float]]:
    """``compose`` of one T, R, S in Python floats (``quat_to_matrix3``, then each column times its scale)."""
    (a, b, c), (d, e, f), (g, h, i) = quat_rows(x, y, z, w)
    return [[a * sx, b * sy, c * sz, tx], [d * sx, e * sy, f * sz, ty], [g * sx, h * sy, i * sz, tz],
            [0.0, 0.0, 0.0, 1.0]]


def decompose(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 4, 4) affine matrices -> translation, rotation (xyzw), scale.

    A negative determinant (a mirror) is folded into a negative X scale so that
    ``compose(*decompose(m)) == m`` for every T @ R @ S matrix.  Shear is dropped.
    """
    m = np.asarray(matrix, dtype=np.float64)
    if 0 < m.size <= 16 * SMALL and m.shape[-2:] == (4, 4):
        found = [_decompose_row(row) for row in m.reshape(-1, 16).tolist()]
        rows = [r for r in found if r is not None]
        if len(rows) == len(found):
            lead = m.shape[:-2]
            return (np.array([r[0] for r in rows]).reshape(lead + (3,)), np.array([r[1] for r in rows]).reshape(
                lead + (4,)), np.array([r[2] for r in rows]).reshape(lead + (3,)))
    t = m[..., :3, 3].copy()
    basis = m[..., :3, :3]
    s = norm(basis, axis=-2)
    det = np.linalg.det(basis)
    s[..., 0] = np.where(det < 0, -s[..., 0], s[..., 0])
    safe = np.where(np.abs(s) > 1e-300, s, 1.0)
    r = basis / safe[..., None, :]
    return t, matrix3_to_quat(r), s


def _decompose_row(row: list[float]) -> tuple[list[float], list[float], list[float]] | None:
    """``decompose`` of one flat 4x4 in Python floats; None where NumPy must decide: an entry not finite, or a
    determinant too close to 0 (or columns too small or big) for the cofactor expansion to be sure of its sign as
    LAPACK's LU finds it."""
    a, b, c, tx, d, e, f, ty, g, h, i, tz = row[:12]
    sx = math.sqrt(a * a + d * d + g * g)
    sy = math.sqrt(b * b + e * e + h * h)
    sz = math.sqrt(c * c + f * f + i * i)
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    volume = sx * sy * sz  # |det| is at most this; the expansion's error a tiny part of it (none subnormal above 1e-250)
    if not (_ISFINITE(det) and 1e-250 < volume < 1e250 and abs(det) > 1e-9 * volume and _ISFINITE(tx)
            and _ISFINITE(ty) and _ISFINITE(tz)):
        return None
    if det < 0:
        sx = -sx
    ux = sx if abs(sx) > 1e-300 else 1.0
    uy = sy if abs(sy) > 1e-300 else 1.0
    uz = sz if abs(sz) > 1e-300 else 1.0
    q = _m2q_row([a / ux, b / uy, c / uz, d / ux, e / uy, f / uz, g / ux, h / uy, i / uz])
    return None if q is None else ([tx, ty, tz], q, [sx, sy, sz])


def invert_affine(m: np.ndarray) -> np.ndarray:
    """Inverse of (..., 4, 4) affine matrices."""
    return np.linalg.inv(np.asarray(m, dtype=np.float64))


def identities(shape: tuple[int, ...]) -> np.ndarray:
    """``shape + (4, 4)`` identity matrices (a new array): ``np.broadcast_to(np.eye(4), ...).copy()`` without
    ``broadcast_to``'s cost on few matrices."""
    m = np.zeros(shape + (16,))
    m[..., ::5] = 1.0
    return m.reshape(shape + (4, 4))


def translation_matrix(t: np.ndarray) -> np.ndarray:
    t = np.asarray(t, dtype=np.float64)
    m = identities(t.shape[:-1])
    m[..., :3, 3] = t
    return m


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply (..., 4, 4) matrices to (..., 3) points."""
    m = np.asarray(m)
    p = np.asarray(p)
    out: np.ndarray = np.einsum("...ij,...j->...i", m[..., :3, :3], p) + m[..., :3, 3]
    return out
