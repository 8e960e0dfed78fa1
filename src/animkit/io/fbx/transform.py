"""The FBX model transform [B-IMP, T-FBX, A-FBXCONV], vectorised over sample times.

``L = T Roff Rp Rpre R Rpost^-1 Rp^-1 Soff Sp S Sp^-1`` (column vectors), R from ``Lcl Rotation``
(degrees) in the model's ``RotationOrder`` (``EulerXYZ``: X first, ``R = Rz Ry Rx``); Pre / Post
rotations in XYZ, as Blender (citing the Autodesk formula) applies them, and only when
``RotationActive`` is set, as Blender does; without it the order is XYZ and there is no pre / post
rotation.  The 3x3 part of L is ``Rpre R Rpost^-1 S``, so L always decomposes into T R S exactly.
The geometric transform ``G = Tgeo Rgeo Sgeo`` belongs to the geometry only (not inherited).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from animkit.io.fbx.document import Obj
from animkit.scene.transforms import decompose

ORDERS = ("XYZ", "XZY", "YZX", "YXZ", "ZXY", "ZYX", "XYZ")  # 6 = SphericXYZ: read as XYZ, as Blender does


def axis_rotations(angles: np.ndarray, axis: int, cos_sin: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """(n, 3, 3) rotations by ``angles`` (n,) radians about axis 0/1/2 (``cos_sin``: their cosines and sines, if at hand)."""
    c, s = (np.cos(angles), np.sin(angles)) if cos_sin is None else cos_sin
    m = np.zeros(angles.shape + (3, 3))
    a, b = [(1, 2), (2, 0), (0, 1)][axis]
    m[..., axis, axis] = 1.0
    m[..., a, a], m[..., a, b], m[..., b, a], m[..., b, b] = c, -s, s, c
    return m


def euler_matrices(degrees: np.ndarray, order: int = 0) -> np.ndarray:
    """(n, 3, 3) from (n, 3) Euler angles in degrees; ``order`` is the FBX RotationOrder enum."""
    rad = np.radians(np.asarray(degrees, dtype=np.float64).reshape(-1, 3))
    name = ORDERS[order] if 0 <= order < len(ORDERS) else "XYZ"
    m = np.broadcast_to(np.eye(3), (rad.shape[0], 3, 3)).copy()
    cos, sin = np.cos(rad), np.sin(rad)  # all three axes at once (elementwise: the same values)
    for letter in name:  # first axis applied first: M = R_last ... R_first
        axis = "XYZ".index(letter)
        m = axis_rotations(rad[:, axis], axis, (cos[:, axis], sin[:, axis])) @ m
    return m


def _translate(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """m @ translation(v), broadcast over m's leading axis."""
    out = m.copy()
    out[..., :3, 3] += m[..., :3, :3] @ v
    return out


def local_matrices(t: np.ndarray, r: np.ndarray, s: np.ndarray, pre: np.ndarray, post_inv: np.ndarray,
                   roff: np.ndarray, rp: np.ndarray, soff: np.ndarray, sp: np.ndarray, order: int,
                   rotation: np.ndarray | None = None) -> np.ndarray:
    """(n, 4, 4) ``T Roff Rp Rpre R Rpost^-1 Rp^-1 Soff Sp S Sp^-1``; (n, 3) or (3,) vectors, rotations in
    degrees, ``pre`` and ``post_inv`` (n, 3, 3) or (3, 3) matrices, one rotation order for all (``rotation``:
    ``euler_matrices(r, order)``, where found already)."""
    rot = pre @ (euler_matrices(r, order) if rotation is None else rotation) @ post_inv
    n = rot.shape[0]
    m = np.zeros((n, 4, 4))
    m[:, 3, 3] = 1.0
    # translation part = t + roff + rp + rot (soff + sp - S sp - rp); 3x3 part = rot S
    tail = soff + sp - s * sp - rp
    m[:, :3, 3] = t + roff + rp + np.einsum("nij,nj->ni", rot, _rows(tail, n))
    m[:, :3, :3] = rot * _rows(s, n)[:, None, :]
    return m


def _rows(v: np.ndarray, n: int) -> np.ndarray:
    """``v`` broadcast to (n, 3) (itself when it has that shape)."""
    return v if v.shape == (n, 3) else np.broadcast_to(v, (n, 3))


def rest_locals(mts: list[ModelTransform]) -> np.ndarray:
    """(N, 4, 4) rest local matrices of many Models at once (one batch per rotation order)."""
    return TransformTable(mts).rest()


def held_poses(held: list[tuple[ModelTransform, tuple[np.ndarray, ...]] | None],
               table: TransformTable) -> list[tuple[np.ndarray, ...] | None]:
    """(T, R xyzw, S) of the local matrix of each (Model, (Lcl T, R, S)) given (None stays None), all in one
    batch of ``table`` (one holding every Model given) and one decomposition."""
    given = [h for h in held if h is not None]
    if not given:
        return [None] * len(held)
    model = np.array([table.index[id(h[0])] for h in given], np.int64)
    trs = np.array([h[1] for h in given], np.float64).reshape(-1, 3, 3)
    poses = zip(*decompose(table.local(model, trs[:, 0], trs[:, 1], trs[:, 2])), strict=True)  # (T, R, S) a Model
    return [None if h is None else next(poses) for h in held]


class TransformTable:
    """Many ModelTransforms as one ``local(model, t, r, s)``: ``mts[model[i]].local(t[i], r[i], s[i])`` for every
    row, the same numbers from one ``local_matrices`` call per rotation order (each Model's pivots, offsets and
    pre / post matrices gathered row by row)."""

    def __init__(self, mts: list[ModelTransform]) -> None:
        self.index = {id(mt): i for i, mt in enumerate(mts)}  # a Model's row, by its ModelTransform
        self.orders = np.array([mt.order for mt in mts], np.int64)
        self.one_order = int(self.orders[0]) if mts and bool((self.orders == self.orders[0]).all()) else None
        # rest T, R, S; Rpre, Rpost Euler angles; rotation offset and pivot, scaling offset and pivot
        self.vectors = np.concatenate([v for mt in mts for v in (
            mt.translation, mt.rotation, mt.scaling, mt.pre, mt.post, mt.rotation_offset, mt.rotation_pivot,
            mt.scaling_offset, mt.scaling_pivot)], dtype=np.float64).reshape(-1, 9, 3) if mts else np.zeros((0, 9, 3))
        # Rpre and Rpost (each row ModelTransform.pre_post's) in one euler_matrices call (its rows are independent),
        # with the rest R where every Model has the XYZ order of the two (``rest``)
        self.rest_rotation: np.ndarray | None = None
        if not mts:
            self.pre = self.post = np.zeros((0, 3, 3))
            return
        picked = (1, 3, 4) if self.one_order == 0 else (3, 4)
        found = euler_matrices(self.vectors[:, picked].reshape(-1, 3))
        k = len(picked)
        self.pre, self.post = found[k - 2::k], found[k - 1::k].transpose(0, 2, 1)
        if k == 3:
            self.rest_rotation = found[0::3]

    def rest(self) -> np.ndarray:
        """(N, 4, 4) the rest local matrices of every row: ``local(arange(N), T, R, S)`` of their rest values."""
        v = self.vectors
        if self.rest_rotation is None:
            return self.local(np.arange(v.shape[0]), v[:, 0], v[:, 1], v[:, 2])
        return local_matrices(v[:, 0], v[:, 1], v[:, 2], self.pre, self.post, v[:, 5], v[:, 6], v[:, 7], v[:, 8], 0,
                              self.rest_rotation)

    def local(self, model: np.ndarray, t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
        """(n, 4, 4) local matrices of Models ``model`` (n,) for (n, 3) translations, rotations (degrees), scales."""
        if self.one_order is not None:
            return self._local(model, t, r, s, self.one_order)
        out = np.empty((model.shape[0], 4, 4))
        of = self.orders[model]
        for order in np.unique(of).tolist():
            pick = np.flatnonzero(of == order)
            out[pick] = self._local(model[pick], t[pick], r[pick], s[pick], order)
        return out

    def _local(self, model: np.ndarray, t: np.ndarray, r: np.ndarray, s: np.ndarray, order: int) -> np.ndarray:
        v = self.vectors[model]
        return local_matrices(t, r, s, self.pre[model], self.post[model], v[:, 5], v[:, 6], v[:, 7], v[:, 8], order)


_VECTORS = (("Lcl Translation", 0.0), ("Lcl Rotation", 0.0), ("Lcl Scaling", 1.0), ("PreRotation", 0.0),
            ("PostRotation", 0.0), ("RotationOffset", 0.0), ("RotationPivot", 0.0), ("ScalingOffset", 0.0),
            ("ScalingPivot", 0.0), ("GeometricTranslation", 0.0), ("GeometricRotation", 0.0), ("GeometricScaling", 1.0))
"""The vector properties of ``ModelTransform.of``, in its field order, with their defaults."""
_VECTORS_INACTIVE: tuple[tuple[str | None, float], ...] = tuple(
    (None, 0.0) if name in ("PreRotation", "PostRotation") else (name, default) for name, default in _VECTORS)
"""``_VECTORS`` where RotationActive is off: no Pre / Post rotation read (None is no property's name: zeros)."""


def _enum(value: Any) -> int:
    """An enum property as an int (a float's integer part): 0 where it is not a number, or not a finite one (a NaN
    or infinite RotationOrder / InheritType was a ValueError / OverflowError)."""
    if isinstance(value, int) or (isinstance(value, float) and math.isfinite(value)):
        return int(value)
    return 0


@dataclass
class ModelTransform:
    """The static transform properties of one Model (degrees for rotations)."""

    translation: np.ndarray
    rotation: np.ndarray
    scaling: np.ndarray
    pre: np.ndarray
    post: np.ndarray
    rotation_offset: np.ndarray
    rotation_pivot: np.ndarray
    scaling_offset: np.ndarray
    scaling_pivot: np.ndarray
    order: int
    inherit: int
    geo_translation: np.ndarray
    geo_rotation: np.ndarray
    geo_scaling: np.ndarray

    @classmethod
    def of(cls, model: Obj) -> ModelTransform:
        props: dict[Any, list[Any]] = model.props
        active = bool(model.prop("RotationActive", 0))
        flat: list[float] = []  # each vector's first 3 values, numbers as floats (else the default); absent: default
        for name, default in _VECTORS if active else _VECTORS_INACTIVE:
            vals = props.get(name)
            if vals is None or len(vals) < 3:
                flat += (default, default, default)
            elif type(vals[0]) is float and type(vals[1]) is float and type(vals[2]) is float:  # (most often)
                flat += vals[:3]
            else:
                flat += [float(v) if isinstance(v, (int, float)) else default for v in vals[:3]]
        rows = np.array(flat, np.float64).reshape(-1, 3)
        t, r, s, pre, post, ro, rp, so, sp, gt, gr, gs = rows  # (one array, its rows: one conversion, not twelve)
        order = _enum(model.prop("RotationOrder", 0)) if active else 0
        order = order if 0 <= order < len(ORDERS) else 0  # (one past the orders is read as XYZ everywhere)
        return cls(t, r, s, pre, post, ro, rp, so, sp, order, _enum(model.prop("InheritType", 0)), gt, gr, gs)

    def local(self, t: np.ndarray | None = None, r: np.ndarray | None = None, s: np.ndarray | None = None) -> np.ndarray:
        """(n, 4, 4) local matrices for (n, 3) translations, rotations (degrees), scales (defaults: the rest values)."""
        n = max(x.shape[0] for x in (t, r, s) if x is not None) if any(x is not None for x in (t, r, s)) else 1
        t = _rows(self.translation if t is None else t, n)
        r = _rows(self.rotation if r is None else r, n)
        s = _rows(self.scaling if s is None else s, n)
        pre, post = self.pre_post
        return local_matrices(t, r, s, pre, post, self.rotation_offset, self.rotation_pivot, self.scaling_offset,
                              self.scaling_pivot, self.order)

    @property
    def pre_post(self) -> tuple[np.ndarray, np.ndarray]:
        """(Rpre, Rpost^-1) as 3x3 matrices, computed once."""
        cached = self.__dict__.get("_pre_post")
        if cached is None:
            cached = self.__dict__["_pre_post"] = (euler_matrices(self.pre)[0], euler_matrices(self.post)[0].T)
        return cached

    def geometric(self) -> np.ndarray:
        """(4, 4) G = Tgeo Rgeo Sgeo."""
        g = np.eye(4)
        g[:3, :3] = euler_matrices(self.geo_rotation)[0] * self.geo_scaling[None, :]
        g[:3, 3] = self.geo_translation
        return g

    def has_geometric(self) -> bool:
        # (np.any's answer, NaN counted as set, in Python floats: the vectors are 3 numbers)
        return any(v != 0.0 for v in self.geo_translation.tolist() + self.geo_rotation.tolist()) or any(
            v != 1.0 for v in self.geo_scaling.tolist())
