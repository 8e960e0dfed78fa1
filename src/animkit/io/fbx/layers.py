"""Animation layers of one FBX stack blended into one pose, as ufbx evaluates them (ufbx, github.com/ufbx/ufbx ``ufbx.c``).

Of the readers studied, only ufbx blends layers.  Its ``ufbxi_evaluate_props`` and
``ufbxi_combine_anim_layer`` are followed here, and Godot bakes its FBX clips the same way.  The
others read one layer: three.js and Blender's importers play the first; Assimp pools every
layer's curves and lets the last one win.

Layers are taken in the stack's connection order.  A property animated in a layer (the layer has
a curve node on it) gets that layer's value ``v``: its curves, else the curve node's ``d|X``
value.  A component with neither takes the Model's own value in an override layer and the
neutral value (0, or 1 for multiplied scale) in an additive one.  The first layer replaces the
Model's value; each later one is folded into the result ``r`` so far:

* ``BlendMode`` 0, additive (the SDK template's default): ``r + w v``.
* ``BlendMode`` 1, override: ``v``; the weight is not used, as in ufbx.
* ``BlendMode`` 2, override-passthrough: ``(1 - w) r + w v``.
* Any other mode: ``v``.
* ``RotationAccumulationMode`` 0 (by layer, the default) makes the rotation one quaternion in the
  Model's rotation order: additive ``q_r * slerp(1, q_v, w)``, passthrough ``slerp(q_r, q_v, w)``.
  Mode 1 (by channel) adds or lerps the three Euler angles.
* ``ScaleAccumulationMode`` 0 (multiply, the default) works on scales with the weight as an
  exponent: additive ``r * |v|^w``, passthrough ``|r|^(1-w) * |v|^w``, each with the sign of its
  value.  Mode 1 adds or lerps.

The weight ``w`` is ``Weight / 100``, clamped to [0, 1], and a value above 0.99999 counts as 1.
A ``Weight`` curve (a curve node OP-linked to the layer's ``Weight``) is used in the additive and
passthrough modes.  ``Mute``, ``Solo`` and ``BlendModeBypass`` are not read, as ufbx does not read
them.  A stack of more than ``MAX_LAYERS`` (256) layers is a FormatError: each layer is
evaluated at every sample time, so the work grows with layers x keys.  The blended local matrix
then goes through the same resampling as one layer does (``bake_node``, within ``tolerance``).
Morph weights (``DeformPercent``) blend by the same scalar rules; they are sampled at every key
time and refined where a linear segment misses the blend by more than ``tolerance`` (in weight units).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Protocol

import numpy as np

from animkit.io.collada.animation import MAX_KEYS, MAX_REFINE, MIN_SEGMENT
from animkit.io.fbx.document import Document, Obj
from animkit.io.fbx.transform import ORDERS, ModelTransform, euler_matrices
from animkit.scene.transforms import IDENTITY_QUAT, matrix3_to_quat, quat_mul, quat_to_matrix3


class Curve(Protocol):
    """What is used here of ``animation.Curve`` (that module imports this one)."""

    times: np.ndarray
    mode: np.ndarray

    def __call__(self, t: np.ndarray) -> np.ndarray: ...

    def input_names(self) -> list[str]: ...


ADDITIVE, OVERRIDE, PASSTHROUGH = 0, 1, 2
MAX_LAYERS = 256  # a stack's layers: each is evaluated at every sample time of the Models it animates


@dataclass
class LayerInfo:
    """How one AnimationLayer folds into the layers before it."""

    mode: int
    weight: float
    weight_curve: Curve | None
    compose_rotation: bool
    compose_scale: bool

    @property
    def additive(self) -> bool:
        return self.mode == ADDITIVE

    @property
    def blended(self) -> bool:
        return self.mode in (ADDITIVE, PASSTHROUGH)

    def weights(self, t: np.ndarray) -> np.ndarray:
        if self.weight_curve is None or not self.blended:
            return np.full(t.shape, self.weight)
        return clamp_weight(self.weight_curve(t) / 100.0)

    def curves(self) -> list[Curve]:
        return [self.weight_curve] if self.weight_curve is not None and self.blended else []


def clamp_weight(w: np.ndarray) -> np.ndarray:
    w = np.clip(w, 0.0, 1.0)
    return np.where(w > 0.99999, 1.0, w)


def _int_prop(obj: Obj, name: str, default: int) -> int:
    v = obj.prop(name, default)
    return int(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default


def layer_info(doc: Document, layer: Obj, read_curve: Any) -> LayerInfo:
    w = layer.prop("Weight", 100.0)
    weight = float(clamp_weight(np.array(float(w) / 100.0))) if isinstance(w, (int, float)) else 1.0
    curve = None
    for cn, prop in doc.kids(layer.id, "AnimationCurveNode"):
        if prop == "Weight":
            curve = next((c for c in (read_curve(doc, o) for o, _ in doc.kids(cn.id, "AnimationCurve"))
                          if c is not None), None)
    return LayerInfo(_int_prop(layer, "BlendMode", ADDITIVE), weight, curve,
                     _int_prop(layer, "RotationAccumulationMode", 0) == 0, _int_prop(layer, "ScaleAccumulationMode", 0) == 0)


def euler_from_matrices(m: np.ndarray, order: int) -> np.ndarray:
    """(n, 3) Euler degrees in FBX RotationOrder ``order`` of (n, 3, 3) rotations: ``euler_matrices``'s inverse.

    The order's axes (first applied first) are mapped onto X Y Z by a permutation P, so that
    ``P^T M P = Rz Ry Rx`` of the angles times det P; those are read with the XYZ formulas (at gimbal
    lock the last angle is 0)."""
    name = ORDERS[order] if 0 <= order < len(ORDERS) else "XYZ"
    idx = ["XYZ".index(c) for c in name]
    p = np.eye(3)[:, idx]
    d = float(np.linalg.det(p))
    mm = p.T @ m @ p
    sb = np.clip(-mm[:, 2, 0], -1.0, 1.0)
    b = np.arcsin(sb)
    lock = np.abs(sb) > 1.0 - 1e-12
    a = np.where(lock, np.arctan2(-mm[:, 1, 2], mm[:, 1, 1]), np.arctan2(mm[:, 2, 1], mm[:, 2, 2]))
    c = np.where(lock, 0.0, np.arctan2(mm[:, 1, 0], mm[:, 0, 0]))
    out = np.zeros((m.shape[0], 3))
    out[:, idx[0]], out[:, idx[1]], out[:, idx[2]] = d * a, d * b, d * c
    return np.degrees(out)


def pow_abs(v: np.ndarray, e: np.ndarray) -> np.ndarray:
    """ufbx's ``ufbxi_pow_abs``: 1 for e <= 0, v for e >= 1, else sign(v) |v|^e."""
    e = np.broadcast_to(e, v.shape)
    return np.where(e <= 0.0, 1.0, np.where(e >= 1.0, v, np.sign(v) * np.abs(v) ** np.clip(e, 0.0, 1.0)))


def combine(info: LayerInfo, w: np.ndarray, path: int, order: int, r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Fold a later layer's values ``v`` (n, k) into ``r`` (n, k); ``path`` 0 T, 1 R (Euler degrees), 2 S, -1 scalar."""
    wc = w[:, None]
    if info.compose_rotation and path == 1 and info.blended:
        from animkit.anim.sampling import slerp  # here: loading the format must not load the runtime
    if info.additive:
        if info.compose_scale and path == 2:
            scaled: np.ndarray = r * pow_abs(v, wc)
            return scaled
        if info.compose_rotation and path == 1:
            qa = matrix3_to_quat(euler_matrices(r, order))
            qb = slerp(np.broadcast_to(IDENTITY_QUAT, (w.shape[0], 4)), matrix3_to_quat(euler_matrices(v, order)), w)
            return euler_from_matrices(quat_to_matrix3(quat_mul(qa, qb)), order)
        added: np.ndarray = r + v * wc
        return added
    if info.blended:
        if info.compose_scale and path == 2:
            mixed: np.ndarray = pow_abs(r, 1.0 - wc) * pow_abs(v, wc)
            return mixed
        if info.compose_rotation and path == 1:
            q = slerp(matrix3_to_quat(euler_matrices(r, order)), matrix3_to_quat(euler_matrices(v, order)), w)
            return euler_from_matrices(quat_to_matrix3(q), order)
        blend: np.ndarray = r * (1.0 - wc) + v * wc
        return blend
    return v.copy()


class LayeredTrack:
    """A Model animated in several layers, in the shape ``bake_node`` reads (``samplers``, ``local``)."""

    def __init__(self, mt: ModelTransform, layers: list[tuple[LayerInfo | None, dict[Any, Any], dict[Any, Any]]]) -> None:
        self.mt, self.layers = mt, layers  # info None: the stack's first layer (replaces)

    def samplers(self) -> list[SimpleNamespace]:
        curves = [c for info, found, _ in self.layers
                  for c in [*found.values(), *(info.curves() if info is not None else [])]]
        return [SimpleNamespace(input=c.times, interpolation=c.input_names()) for c in curves]

    def single_matrix(self) -> bool:
        return False

    def local(self, t: np.ndarray) -> np.ndarray:
        n = t.shape[0]
        vals = [np.repeat(np.asarray(x, np.float64)[None, :], n, axis=0)
                for x in (self.mt.translation, self.mt.rotation, self.mt.scaling)]
        for info, found, statics in self.layers:
            w = info.weights(t) if info is not None else None
            for path, static in statics.items():
                v = np.repeat(static[None, :], n, axis=0)
                for comp in range(3):
                    c = found.get((path, comp))
                    if c is not None:
                        v[:, comp] = c(t)
                vals[path] = v if info is None or w is None else combine(info, w, path, self.mt.order, vals[path], v)
        return self.mt.local(*vals)


class BlendedScalar:
    """One morph channel's DeformPercent over several layers: ``times`` (refined), ``mode``, ``__call__``."""

    def __init__(self, rest: float, layers: Sequence[tuple[LayerInfo | None, Curve]], tolerance: float) -> None:
        self.rest, self.layers = rest, layers  # info None: the stack's first layer (replaces)
        curves = [c for _, c in layers] + [c for info, _ in layers if info is not None for c in info.curves()]
        times = np.unique(np.concatenate([c.times for c in curves]))
        self.mode = np.zeros(times.shape[0], np.int64) if all((c.mode[:-1] == 0).all() for c in curves) else \
            np.ones(times.shape[0], np.int64)
        if self.mode[0] == 1:
            times = refine(times, self, tolerance * 100.0)
            self.mode = np.ones(times.shape[0], np.int64)
        self.times = times

    def __call__(self, t: np.ndarray) -> np.ndarray:
        r = np.full((t.shape[0], 1), self.rest)
        for info, c in self.layers:
            v = c(t)[:, None]
            r = v if info is None else combine(info, info.weights(t), -1, 0, r, v)
        return r[:, 0]


def refine(times: np.ndarray, f: Any, tolerance: float) -> np.ndarray:
    """Key times where lerping ``f``'s samples stays within ``tolerance`` of ``f`` at every segment's quarter points,
    under the limits ``bake_node`` keeps for node tracks: segments of ``MIN_SEGMENT`` are not split, and refinement
    stops before a curve passes max(``MAX_KEYS``, 16 x its own keys)."""
    start = times.shape[0]
    for _ in range(MAX_REFINE):
        if times.shape[0] < 2:
            break
        vals = f(times)
        span = np.diff(times)
        probes = (times[:-1, None] + span[:, None] * np.array([0.25, 0.5, 0.75]))
        err = np.abs(f(probes.reshape(-1)) - np.interp(probes.reshape(-1), times, vals)).reshape(-1, 3)
        bad = (err.max(axis=1) > tolerance) & (span > MIN_SEGMENT)
        if not bad.any() or times.shape[0] + 3 * int(bad.sum()) > max(MAX_KEYS, 16 * start):
            break
        times = np.unique(np.concatenate([times, probes[bad].reshape(-1)]))
    return times
