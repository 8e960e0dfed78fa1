"""FBX animation: ``AnimationStack`` -> ``AnimationLayer`` -> ``AnimationCurveNode`` ->
``AnimationCurve`` [A-FBXANIM, B-EXP, ADSK-CURVE], baked into glTF channels.

Curves: ``KeyTime`` (int64 ticks; 46186158000 a second, 141120000 from FBX 8000 or with
``TCDefinition`` 0), ``KeyValueFloat`` (rotations in degrees), ``KeyAttrFlags`` /
``KeyAttrDataFloat`` (4 floats an attribute: right slope, next-left slope, weights, velocity) /
``KeyAttrRefCount`` (how many consecutive keys share an attribute).  Interpolation per key:
0x2 constant (0x100 with it: the next key's value), 0x8 cubic (Hermite with the right and next-left
slopes as values per second), else linear.  Weighted tangents [ADSK-CURVE]: with 0x01000000 (weighted right) /
0x02000000 (weighted next-left) a key's attribute carries its right weight and the next key's left weight, two
int16 over 9999 (the SDK's divider, 1/3 = 3333) packed in the float of the 3rd slot (low half: right); a
segment with a weight other than 1/3 is the cubic Bezier in (time, value) whose inner control points sit at
``(t0 + w_r h, v0 + w_r h s_r)`` and ``(t1 - w_l h, v1 - w_l h s_l)`` (weights clipped to the SDK's [1/9999, 0.99]),
solved for the curve parameter at each time (``bezier``); weight 1/3 is the Hermite case.  Velocities are not
applied.  Before the
first key and after the last the end values hold.  Keys out of order are sorted (a repeated time
keeps its last value), as Blender repairs such curves.

Channels: a curve node OP-linked to a Model's ``Lcl Translation`` / ``Lcl Rotation`` /
``Lcl Scaling`` animates its ``d|X|Y|Z`` components (a component without a curve keeps the curve
node's value, else the Model's).  The Model's full local matrix (pivots, offsets, pre / post
rotation, rotation order: ``transform``) is rebuilt at the union of its key times and decomposed
into T R S; the COLLADA reader's ``bake_node`` then probes every segment at its quarter points and
adds keys where the rebuilt matrix is more than ``tolerance`` away from what glTF's lerp / slerp
of the keys plays (rotation / scale entries; translation relative to the largest translation), up
to 8 rounds.  So Euler curves in any rotation order become quaternion tracks within
``tolerance`` (default 1e-5); a Model whose every key is constant gets STEP keys (exact); a
constant key among linear ones becomes a ramp no longer than 1e-4 s.  A Model of one layer with cubic
curves and no constant segment is baked by ``cubic`` instead (glTF CUBICSPLINE T R S keys with the
truth's derivatives as tangents, in the clip's window: O(h^4), far fewer keys); Models whose curves
hold one value are posed together (``transform.held_poses``) without probing.  A curve node linked to a
``BlendShapeChannel``'s ``DeformPercent`` animates that channel's morph weights (/ 100, or through
the in-between response of ``inbetweens``, with keys added where the percent crosses a full weight).

Clips: one per stack with channels, named after it; every layer is read and later layers blend into
the first by BlendMode, Weight and the accumulation modes, as ufbx evaluates them (``layers``);
keys kept in ``[LocalStart, LocalStop]`` (the keys' own range when both are 0) and the start
shifted to time 0, as Assimp does (``extras["fbx_start_seconds"]`` keeps it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError
from animkit.io.collada.animation import bake_node, union_times
from animkit.io.collada.clips import TRS, window_keys
from animkit.io.fbx.cubic import Baked, bake_cubic_many, eligible, window_times
from animkit.io.fbx.document import Document, Obj
from animkit.io.fbx.inbetweens import crossings, respond
from animkit.io.fbx.layers import MAX_LAYERS, BlendedScalar, LayeredTrack, LayerInfo, layer_info
from animkit.io.fbx.linear import Bake, bake_linear_many
from animkit.io.fbx.transform import ModelTransform, TransformTable, held_poses
from animkit.io.fbx.tree import FLOAT32_MAX, FBXNode, array_of
from animkit.scene.model import Animation, Channel, Sampler

_COMPILED_FIELDS: Callable[..., list[list[Any]] | None] | None
_COMPILED_ARRAYS: Callable[..., tuple[bytearray, ...] | None] | None
_COMPILED_BEZIER: Callable[..., None] | None
try:  # the compiled field search and concatenation of the curves, beside the binary record walk
    from animkit.io.fbx._fbxbin import bezier as _compiled_bezier
    from animkit.io.fbx._fbxbin import curve_arrays as _compiled_curve_arrays
    from animkit.io.fbx._fbxbin import curve_fields as _compiled_fields
    _COMPILED_FIELDS = None if native_disabled() else _compiled_fields
    _COMPILED_ARRAYS = None if native_disabled() else _compiled_curve_arrays
    _COMPILED_BEZIER = None if native_disabled() else _compiled_bezier
except ImportError:  # pragma: no cover - depends on the build
    _COMPILED_FIELDS = _COMPILED_ARRAYS = _COMPILED_BEZIER = None

PATHS = {"Lcl Translation": 0, "Lcl Rotation": 1, "Lcl Scaling": 2}
COMPONENTS = {"d|X": 0, "d|Y": 1, "d|Z": 2, "X": 0, "Y": 1, "Z": 2}
MODE_NAMES = np.array(["STEP", "LINEAR", "BEZIER"])
_CLIP: Any = getattr(np, "_core", None) or np.core  # np.clip's ufunc (below), without its wrapper
_CLIP = _CLIP.umath.clip


@dataclass
class Curve:
    """One AnimationCurve: key times (s), values, per-key mode (constant / linear / cubic) and slopes."""

    times: np.ndarray  # (K,) seconds
    values: np.ndarray  # (K,)
    mode: np.ndarray  # (K,) 0 constant, 1 linear, 2 cubic
    next_value: np.ndarray  # (K,) bool: constant keys that hold the next key's value
    slopes: np.ndarray  # (K, 2) right slope, next-left slope (values per second)

    all_linear: bool | None = None  # every segment linear (the last key's mode unused); computed when not given
    flat: bool | None = None  # one value at all times (equal values, cubic keys with zero slopes); likewise
    cubic_segments: bool | None = None  # every segment cubic; found by the first ``evaluate``
    all_step: bool | None = None  # every segment constant (the last key's mode unused); computed when not given
    weights: np.ndarray | None = None  # (K, 2) right, next-left tangent weights of cubic keys; None: all 1/3

    def __post_init__(self) -> None:
        if self.all_linear is None:
            self.all_linear = bool((self.mode[:-1] == 1).all())
        if self.all_step is None:
            self.all_step = bool((self.mode[:-1] == 0).all())
        if self.flat is None:
            self.flat = bool((self.values == self.values[0]).all() and (self.slopes[self.mode == 2] == 0).all())

    def input_names(self) -> list[str]:
        names: list[str] = MODE_NAMES[self.mode].tolist()
        return names

    def __call__(self, t: np.ndarray) -> np.ndarray:
        value: np.ndarray = evaluate([self], t)[0]
        return value


def evaluate(curves: list[Curve], t: np.ndarray, stacked: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
             ) -> np.ndarray:
    """(C, T) values of curves that share their key times, modes and next-value flags, at times ``t``: one
    interval search and one pass for all of them (hold before the first key and after the last; constant,
    linear and cubic Hermite or weighted Bezier segments).  ``stacked``: their (C, K) values, (C, K, 2) slopes and
    (C, K, 2) weights (None: all 1/3), if at hand."""
    first = curves[0]
    times = first.times
    k = times.shape[0]
    values, slopes, weights = stacked if stacked is not None else _stacked(curves)
    if k == 1:
        return np.repeat(values, t.shape[0], axis=1)
    if first.all_linear:
        return np.stack([np.interp(t, times, c.values) for c in curves])
    i = _CLIP(np.searchsorted(times, t, side="right") - 1, 0, k - 2)
    i1 = i + 1
    t0 = times[i]
    h = times[i1] - t0
    u = _CLIP((t - t0) / h, 0.0, 1.0)
    v0, v1 = values[:, i], values[:, i1]
    inner = first.mode[:-1]
    if first.cubic_segments is None:
        first.cubic_segments = bool((inner == 2).all())
    if first.cubic_segments:  # every segment cubic, whichever are sampled
        segment_mode, cubic, every_cubic, const = None, None, True, None
    else:
        segment_mode = first.mode[i]
        cubic = segment_mode == 2
        every_cubic = bool(cubic.all())
        const = segment_mode == 0
    out = np.empty_like(v0) if every_cubic else v0 + (v1 - v0) * u
    if const is not None and const.any():
        uc = u[const]
        out[:, const] = np.where(first.next_value[i[const]] & (uc > 0), v1[:, const], v0[:, const])
    if every_cubic or (cubic is not None and cubic.any()):
        ic = i if every_cubic else i[cubic]
        uu, hh = (u, h) if every_cubic else (u[cubic], h[cubic])
        a0, a1 = (v0, v1) if every_cubic else (v0[:, cubic], v1[:, cubic])
        m0, m1 = slopes[:, ic, 0] * hh, slopes[:, ic, 1] * hh
        cubic_out = _cubic(a0, a1, m0, m1, uu, None if weights is None else weights[:, ic])
        if every_cubic:
            out = cubic_out
        else:
            out[:, cubic] = cubic_out
    out[:, t <= times[0]] = values[:, :1]
    out[:, t >= times[-1]] = values[:, -1:]
    return out


def hermite(v0: np.ndarray, v1: np.ndarray, m0: np.ndarray, m1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The cubic Hermite segment from ``v0`` to ``v1`` with end tangents ``m0``, ``m1`` (value per segment) at ``u``."""
    u2, u3 = u * u, u * u * u
    out: np.ndarray = (2 * u3 - 3 * u2 + 1) * v0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * v1 + (u3 - u2) * m1
    return out


THIRD = 1.0 / 3.0  # the tangent weight of a Hermite segment
WEIGHT_DIVIDER = 9999.0  # a packed weight's unit (FBX SDK: 1/3 is 3333 exactly)
WEIGHT_RANGE = (1.0 / 9999.0, 0.99)  # the FBX SDK's smallest and largest tangent weight
WEIGHTED = (0x01000000, 0x02000000)  # KeyAttrFlags: weighted right, weighted next-left
BEZIER_STEPS = 60  # safeguarded Newton steps at most (bisection where Newton leaves the bracket)


def bezier(v0: np.ndarray, v1: np.ndarray, m0: np.ndarray, m1: np.ndarray, right: np.ndarray, left: np.ndarray,
           s: np.ndarray) -> np.ndarray:
    """Weighted FBX segments at fraction ``s`` of their time span: the cubic Bezier in (time, value) through
    ``(0, v0)``, ``(right, v0 + right m0)``, ``(1 - left, v1 - left m1)``, ``(1, v1)`` (times as fractions of the
    segment, ``m0`` / ``m1`` the tangents in value per segment), its parameter found for each ``s`` by Newton's
    method kept inside a bisection bracket (x(u) is increasing for weights in (0, 1) with right + left <= 1; past
    that a root in [0, 1] is still found), all samples stepping together (``_fbxbin.bezier`` where built: the same
    steps in C)."""
    if _COMPILED_BEZIER is not None:
        solved = np.empty(s.shape)
        _COMPILED_BEZIER(*(np.ascontiguousarray(x, np.float64).reshape(-1) for x in (v0, v1, m0, m1, right, left, s)),
                         solved.reshape(-1), BEZIER_STEPS)
        return solved
    a, b = right, 1.0 - left
    u, lo, hi = s.copy(), np.zeros_like(s), np.ones_like(s)
    for _ in range(BEZIER_STEPS):
        w = 1.0 - u
        f = 3 * w * w * u * a + 3 * w * u * u * b + u * u * u - s
        lo = np.where(f <= 0, u, lo)
        hi = np.where(f >= 0, u, hi)
        d = 3 * w * w * a + 6 * w * u * (b - a) + 3 * u * u * (1 - b)
        step = u - f / np.where(d > 0, d, 1.0)
        nxt = np.where(f == 0, u, np.where((d > 0) & (step > lo) & (step < hi), step, 0.5 * (lo + hi)))
        moved = float(np.abs(nxt - u).max(initial=0.0))
        u = nxt
        if moved <= 1e-15:
            break
    w = 1.0 - u
    out: np.ndarray = w * w * w * v0 + 3 * w * w * u * (v0 + right * m0) + 3 * w * u * u * (v1 - left * m1) + u * u * u * v1
    return out


def _cubic(v0: np.ndarray, v1: np.ndarray, m0: np.ndarray, m1: np.ndarray, u: np.ndarray,
           weights: np.ndarray | None) -> np.ndarray:
    """Cubic segments at ``u`` (broadcast against ``v0``): ``hermite``, and ``bezier`` where ``weights`` (the
    segments' (..., 2) right, next-left weights; None: all 1/3) are not 1/3."""
    out = hermite(v0, v1, m0, m1, u)
    if weights is not None:
        wr, wl = weights[..., 0], weights[..., 1]
        bent = (wr != THIRD) | (wl != THIRD)
        if bent.any():
            out[bent] = bezier(v0[bent], v1[bent], m0[bent], m1[bent], wr[bent], wl[bent],
                               np.broadcast_to(u, v0.shape)[bent])
    return out


def _key_weights(curve: Curve) -> np.ndarray:
    """The curve's (K, 2) tangent weights, 1/3 where it keeps none."""
    return curve.weights if curve.weights is not None else np.full((curve.times.shape[0], 2), THIRD)


class CurveBatch:
    """Many curves, each evaluated at its own times in one pass: ``at(curve, t)`` is curve ``curve[i]`` at
    ``t[i]``, as ``evaluate`` gives it (the interval found by a binary search over each curve's own keys, all
    searches stepping together: about log2(keys) NumPy steps whatever the number of curves)."""

    def __init__(self, curves: list[Curve]) -> None:
        k = np.array([c.times.shape[0] for c in curves], np.int64)
        self.count, self.start = k, np.cumsum(k) - k
        cat = (lambda name: np.concatenate([getattr(c, name) for c in curves])) if curves else (lambda name: np.zeros(0))
        self.times, self.values, self.mode = cat("times"), cat("values"), cat("mode").astype(np.int64)
        self.next_value = cat("next_value").astype(bool)
        self.slopes = np.concatenate([c.slopes for c in curves]) if curves else np.zeros((0, 2))
        self.linear = np.array([bool(c.all_linear) for c in curves], bool)
        bent = any(c.weights is not None for c in curves)
        self.weights = np.concatenate([_key_weights(c) for c in curves]) if bent else None
        self.depth = int(k.max(initial=1)).bit_length()

    def at(self, curve: np.ndarray, t: np.ndarray) -> np.ndarray:
        a, k = self.start[curve], self.count[curve]
        times, last = self.times, self.times.shape[0] - 1
        lo, hi = a.copy(), a + k  # the first key after t lies in [lo, hi]
        for _ in range(self.depth):
            mid = (lo + hi) >> 1
            go = times[np.minimum(mid, last)] <= t
            live = lo < hi
            lo = np.where(live & go, mid + 1, lo)
            hi = np.where(live & ~go, mid, hi)
        i = np.clip(lo - 1, a, np.maximum(a + k - 2, a))
        i1 = np.minimum(i + 1, a + k - 1)
        t0, v0, v1 = times[i], self.values[i], self.values[i1]
        h = times[i1] - t0
        safe = np.where(h > 0, h, 1.0)
        u = _CLIP((t - t0) / safe, 0.0, 1.0)
        out = v0 + (v1 - v0) * u
        mode = self.mode[i]
        lin = self.linear[curve]
        if lin.any():  # np.interp's formula, as evaluate uses it for an all-linear curve
            out = np.where(lin, (v1 - v0) / safe * (t - t0) + v0, out)
        cubic = (mode == 2) & ~lin
        if cubic.any():
            ic, hc = i[cubic], h[cubic]
            a0, a1, m0, m1 = v0[cubic], v1[cubic], self.slopes[ic, 0] * hc, self.slopes[ic, 1] * hc
            out[cubic] = _cubic(a0, a1, m0, m1, u[cubic], None if self.weights is None else self.weights[ic])
        const = (mode == 0) & ~lin
        if const.any():
            out[const] = np.where(self.next_value[i[const]] & (u[const] > 0), v1[const], v0[const])
        out = np.where(t <= times[a], self.values[a], out)
        result: np.ndarray = np.where(t >= times[a + k - 1], self.values[a + k - 1], out)
        return result


def _stacked(curves: list[Curve]) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(C, K) values, (C, K, 2) slopes and (C, K, 2) weights (None when every curve's are 1/3) of curves alike."""
    weights = None
    if any(c.weights is not None for c in curves):
        weights = np.stack([_key_weights(c) for c in curves])
    if len(curves) == 1:
        return curves[0].values[None, :], curves[0].slopes[None], weights
    return np.stack([c.values for c in curves]), np.stack([c.slopes for c in curves]), weights


def read_curve(doc: Document, obj: Obj) -> Curve | None:
    return read_curves(doc, [obj])[0]


def _curve_arrays(doc: Document, obj: Obj) -> tuple[np.ndarray, ...] | None:
    """(ticks, values, flags, refs, data) of one curve, checked; None without keys."""
    where, node = doc.where, obj.node
    ticks = array_of(node.child("KeyTime"), np.int64, where, "KeyTime")
    values = array_of(node.child("KeyValueFloat") or node.child("KeyValueDouble"), np.float64, where, "KeyValueFloat")
    if ticks.shape != values.shape:
        raise where.error(f"curve {obj.name!r}: {ticks.shape[0]} key times, {values.shape[0]} values", node.where)
    k = ticks.shape[0]
    if k == 0:
        return None
    flags = array_of(node.child("KeyAttrFlags"), np.int64, where, "KeyAttrFlags")
    refs = array_of(node.child("KeyAttrRefCount"), np.int64, where, "KeyAttrRefCount")
    data = array_of(node.child("KeyAttrDataFloat"), np.float64, where, "KeyAttrDataFloat")
    if flags.size == 0:
        flags = _DEFAULT_FLAGS
    if refs.shape != flags.shape:
        refs = np.full(flags.shape, k, np.int64)
    return ticks, values, flags, refs, data


_DEFAULT_FLAGS = np.full(1, 4, np.int64)


def read_curves(doc: Document, objs: list[Obj]) -> list[Curve | None]:
    """The Curves of many AnimationCurve objects (None for one without keys), decoded together: the
    arrays of all curves are concatenated and every step below runs once over all their keys.

    Per curve: key ``j`` takes attribute ``a`` where the running sum of ``KeyAttrRefCount`` (each
    clipped to ``[0, K]``) first exceeds ``j`` (the last attribute past the end); its flags give the
    mode and its data row the slopes (no data: cubic keys are linear); keys are sorted by time
    (stable) and of a repeated time the last is kept."""
    flat = _compiled_arrays(objs)
    if flat is None:
        arrays = _raw_curve_arrays(objs)
        if arrays is None:  # a curve the reference reads (ASCII, another type, an error: it names the place)
            arrays = [_curve_arrays(doc, o) for o in objs]
        flat = _concatenated(arrays)
    alive, ks, ticks, values, flags, nflags, refs, data, ndata = flat
    if not ks.shape[0]:
        return [None] * len(objs)
    if not (_finite32(values) and _finite32(data)):  # the reference names the curve and the value
        for o in objs:
            _curve_arrays(doc, o)
    rows = ndata // 4
    n = ks.shape[0]
    key_start = np.cumsum(ks) - ks
    curve_of_key = np.repeat(np.arange(n), ks)
    local_key = np.arange(ticks.shape[0]) - key_start[curve_of_key]
    flag_start = np.cumsum(nflags) - nflags
    curve_of_ref = np.repeat(np.arange(n), nflags)
    # running sums of the clipped ref counts, per curve, lifted into disjoint increasing ranges
    clipped = np.clip(refs, 0, ks[curve_of_ref])
    cum = np.cumsum(clipped)
    before = np.concatenate([[0], cum])[flag_start]  # sum of the earlier curves' refs
    total = cum[flag_start + nflags - 1] - before
    lift = np.cumsum(total + ks + 1) - (total + ks + 1)
    lifted = cum - before[curve_of_ref] + lift[curve_of_ref]
    found = np.searchsorted(lifted, local_key + lift[curve_of_key], side="right") - flag_start[curve_of_key]
    attr = np.minimum(found, nflags[curve_of_key] - 1)
    f = flags[flag_start[curve_of_key] + attr]
    mode = np.where(f & 0x2, 0, np.where(f & 0x8, 2, 1)).astype(np.int64)
    key_rows = rows[curve_of_key]
    has_rows = key_rows > 0
    data_offset = np.cumsum(ndata) - ndata
    at = data_offset[curve_of_key] + 4 * np.minimum(attr, np.maximum(key_rows - 1, 0))
    slopes = np.zeros((ticks.shape[0], 2))
    if data.size:
        pick = np.flatnonzero(has_rows)
        slopes[pick, 0] = data[at[pick]]
        slopes[pick, 1] = data[at[pick] + 1]
    mode[(mode == 2) & ~has_rows] = 1
    weights = _weights(f, data, at, has_rows & (mode == 2))
    inner = local_key > 0
    if (ticks[1:] < ticks[:-1])[inner[1:]].any():
        order = np.lexsort((ticks, curve_of_key))
        ticks, values, mode, f, slopes = ticks[order], values[order], mode[order], f[order], slopes[order]
        weights = None if weights is None else weights[order]
    last = np.zeros(ticks.shape[0], bool)
    last[key_start + ks - 1] = True
    keep = np.append(ticks[1:] != ticks[:-1], True) | last
    kept = np.add.reduceat(keep.astype(np.int64), key_start)
    times = ticks[keep] / doc.ticks_per_second
    values, mode, next_value, slopes = values[keep], mode[keep], (f[keep] & 0x100) != 0, slopes[keep]
    weights = None if weights is None else weights[keep]
    bounds = np.cumsum(kept).tolist()
    starts = [0, *bounds[:-1]]
    first = np.asarray(starts, np.int64)
    curve_of = np.repeat(np.arange(n), kept)
    last_key = np.zeros(times.shape[0], bool)
    last_key[np.asarray(bounds, np.int64) - 1] = True
    # per curve, over its keys at once: every segment linear; one value at all times (cubic slopes zero)
    linear = np.logical_and.reduceat((mode == 1) | last_key, first).tolist()
    step = np.logical_and.reduceat((mode == 0) | last_key, first).tolist()
    flat = np.logical_and.reduceat((values == values[first][curve_of]) & ((mode != 2) | (slopes == 0).all(axis=1)),
                                   first).tolist()
    bent = ([False] * len(starts) if weights is None else
            np.logical_or.reduceat((weights != THIRD).any(axis=1) & (mode == 2) & ~last_key, first).tolist())
    done = iter([Curve(times[a:b], values[a:b], mode[a:b], next_value[a:b], slopes[a:b], lin, fl, all_step=st,
                       weights=weights[a:b] if bw and weights is not None else None)
                 for a, b, lin, fl, st, bw in zip(starts, bounds, linear, flat, step, bent, strict=True)])
    return [next(done) if a else None for a in alive.tolist()]


def _weights(flags: np.ndarray, data: np.ndarray, at: np.ndarray, cubic: np.ndarray) -> np.ndarray | None:
    """(K, 2) right and next-left tangent weights of every key (1/3 where its flags do not say weighted, or it is
    not a cubic key with a data row), or None when no key is weighted.  The 3rd float of a data row holds the two
    as int16 / 9999 (low half: right): its float32 bits in binary files, or (ASCII writers that print the
    bits) an integer of 65536 or more."""
    weighted = cubic & ((flags & (WEIGHTED[0] | WEIGHTED[1])) != 0)
    if not weighted.any():
        return None
    pick = np.flatnonzero(weighted)
    raw = data[at[pick] + 2]
    printed = (np.abs(raw) >= 65536) & (raw == np.round(raw)) & (np.abs(raw) < 2.0**32)
    bits = np.where(printed, np.where(printed, raw, 0).astype(np.int64) & 0xFFFFFFFF,
                    raw.astype(np.float32).view(np.uint32).astype(np.int64))
    out = np.full((flags.shape[0], 2), THIRD)
    for side, (flag, half) in enumerate(zip(WEIGHTED, (bits & 0xFFFF, bits >> 16), strict=True)):
        w = np.clip(half / WEIGHT_DIVIDER, *WEIGHT_RANGE)
        out[pick, side] = np.where(flags[pick] & flag, np.where(half == 3333, THIRD, w), THIRD)
    return out


CurveArrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                    np.ndarray]
"""(live, ks, ticks, values, flags, nflags, refs, data, ndata): which curves have keys (bool, one a curve), and of
those, concatenated: int64 ticks, float64 values, int64 flags and refs, float64 data, with the int64 key, flag and
data counts of each."""


def _concatenated(arrays: list[tuple[np.ndarray, ...] | None]) -> CurveArrays:
    """The (ticks, values, flags, refs, data) of each curve (None: no keys) as ``CurveArrays``."""
    live = [a for a in arrays if a is not None]
    counts = np.array([[a[0].shape[0], a[2].shape[0], a[4].shape[0]] for a in live], np.int64).reshape(-1, 3)
    cat = [np.concatenate([a[f] for a in live]) if live else np.zeros(0) for f in range(5)]
    return (np.array([a is not None for a in arrays], bool), counts[:, 0], cat[0].astype(np.int64, copy=False),
            cat[1].astype(np.float64, copy=False), cat[2].astype(np.int64, copy=False), counts[:, 1],
            cat[3].astype(np.int64, copy=False), cat[4].astype(np.float64, copy=False), counts[:, 2])


def _compiled_arrays(objs: list[Obj], compiled: bool | None = None) -> CurveArrays | None:
    """``_concatenated(_raw_curve_arrays(objs))`` from ``_fbxbin.curve_arrays`` (``compiled`` None: where built), or
    None where it is not built or leaves the curves to that reference."""
    if not (_COMPILED_ARRAYS is not None if compiled is None else compiled):
        return None
    if _COMPILED_ARRAYS is None:
        raise ImportError("animkit.io.fbx._fbxbin is not built (it is compiled when animkit is installed)")
    got = _COMPILED_ARRAYS([o.node for o in objs], _KEY_FIELDS, _FAST_DTYPES, np.ndarray)
    if got is None:
        return None
    a = [np.frombuffer(b, bool if f == 0 else np.float64 if f in (3, 7) else np.int64) for f, b in enumerate(got)]
    return a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]


_KEY_FIELDS = {"KeyTime": 0, "KeyValueFloat": 1, "KeyValueDouble": 5, "KeyAttrFlags": 2, "KeyAttrRefCount": 3,
               "KeyAttrDataFloat": 4}
_FIELD_KINDS = ("iu", "f", "iu", "iu", "f", "f")  # KeyTime, values, flags, refs, data, KeyValueDouble


def _raw_curve_arrays(objs: list[Obj], compiled: bool | None = None) -> list[tuple[np.ndarray, ...] | None] | None:
    """``_curve_arrays`` of binary curves, unconverted and unchecked (read_curves converts and checks them
    concatenated): each field the one 1-D array of its record; None where any curve holds other data (ASCII
    ``a:`` children, scalars, other types) or does not hold together, for the reference to read.  The fields are
    found by ``_fbxbin.curve_fields`` (``compiled`` None: where built) where it decides, else by ``_raw_fields``."""
    found: list[list[Any]] | list[list[Any] | None] | None = None
    if _COMPILED_FIELDS is not None if compiled is None else compiled:
        if _COMPILED_FIELDS is None:
            raise ImportError("animkit.io.fbx._fbxbin is not built (it is compiled when animkit is installed)")
        found = _COMPILED_FIELDS([o.node for o in objs], _KEY_FIELDS, _FAST_DTYPES, np.ndarray)
    if found is None:
        found = [_raw_fields(o.node) for o in objs]
    out: list[tuple[np.ndarray, ...] | None] = []
    for got in found:
        if got is None:
            return None
        ticks, values = got[0], got[1] if got[1] is not None else got[5]
        k = 0 if ticks is None else ticks.shape[0]
        if k != (0 if values is None else values.shape[0]):
            return None  # the reference's error
        if k == 0:
            out.append(None)
            continue
        flags = got[2] if got[2] is not None and got[2].shape[0] else _DEFAULT_FLAGS
        refs = got[3] if got[3] is not None and got[3].shape == flags.shape else np.full(flags.shape, k, np.int64)
        out.append((ticks, values, flags, refs, got[4] if got[4] is not None else _NO_DATA))
    return out


def _raw_fields(node: FBXNode) -> list[Any] | None:
    """The 6 ``_KEY_FIELDS`` arrays of one curve node (None where absent): the first record of each name, which
    must hold one 1-D array of its kinds (``_FIELD_KINDS``, at most 8 bytes an element, no uint64); None where
    one does not."""
    got: list[Any] = [None] * 6
    for c in node.children:
        slot = _KEY_FIELDS.get(c.name)
        if slot is None or got[slot] is not None:
            continue
        props = c.props
        if c.children or len(props) != 1:
            return None
        a = props[0]
        if type(a) is not np.ndarray or a.ndim != 1 or a.dtype.kind not in _FIELD_KINDS[slot] or a.dtype.itemsize > 8 or (
                a.dtype.kind == "u" and a.dtype.itemsize == 8):
            return None
        got[slot] = a
    return got


_INT_DTYPES = tuple(np.dtype(t) for t in ("i1", "i2", "i4", "i8", "u1", "u2", "u4"))
_FLOAT_DTYPES = tuple(np.dtype(t) for t in ("f2", "f4", "f8"))
_FAST_DTYPES = tuple(_INT_DTYPES if kinds == "iu" else _FLOAT_DTYPES for kinds in _FIELD_KINDS)
"""The native dtypes of each field ``_fbxbin.curve_fields`` takes (as ``_raw_fields`` does); others it leaves to
``_raw_fields``."""


_NO_DATA = np.zeros(0)


def _finite32(a: np.ndarray) -> bool:
    """Whether every value is finite within float32's range (array_of's check)."""
    return not a.size or bool(np.abs(a).max() <= FLOAT32_MAX)


def distinct_f32(times: np.ndarray, tracks: list[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Keys whose times stay strictly increasing in float32 (glTF's time type): of keys closer than that
    (a window end a tick's rounding away from a key), the later is kept."""
    t32 = times.astype(np.float32)
    keep = np.append(t32[1:] > t32[:-1], True)
    return times[keep], [v[keep] for v in tracks]


class ModelTrack:
    """One Model's curves, in the shape ``bake_node`` reads: ``samplers()``, ``single_matrix()``, ``local(t)``."""

    def __init__(self, mt: ModelTransform, curves: dict[tuple[int, int], Curve], statics: dict[int, np.ndarray]) -> None:
        self.mt, self.curves, self.statics = mt, curves, statics

    def samplers(self) -> list[SimpleNamespace]:
        return [SimpleNamespace(input=c.times, interpolation=c.input_names()) for c in self.curves.values()]

    def single_matrix(self) -> bool:
        return False

    def local(self, t: np.ndarray) -> np.ndarray:
        parts = [np.repeat(self.statics[path][None, :], t.shape[0], axis=0) for path in range(3)]
        for keys, curves, stacked in self.groups():
            for (path, comp), values in zip(keys, evaluate(curves, t, stacked), strict=True):
                parts[path][:, comp] = values
        return self.mt.local(*parts)

    def held(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(T, R, S) Lcl vectors when every curve holds one value at all times (equal values; cubic keys with
        zero slopes), else None."""
        parts = [self.statics[path].copy() for path in range(3)]
        for (path, comp), c in self.curves.items():
            if not c.flat:
                return None
            parts[path][comp] = c.values[0]
        return parts[0], parts[1], parts[2]

    def groups(self) -> list[tuple[list[tuple[int, int]], list[Curve], tuple[np.ndarray, np.ndarray, np.ndarray | None]]]:
        """The curves by shared key times, modes and next-value flags (each group evaluated in one pass),
        with their stacked values, slopes and weights."""
        cached = self.__dict__.get("_groups")
        if cached is None:
            by: dict[tuple[bytes, bytes, bytes], tuple[list[Any], list[Any]]] = {}
            for key, c in self.curves.items():
                group = by.setdefault((c.times.tobytes(), c.mode.tobytes(), c.next_value.tobytes()), ([], []))
                group[0].append(key)
                group[1].append(c)
            cached = self.__dict__["_groups"] = [(keys, curves, _stacked(curves)) for keys, curves in by.values()]
        return cached


class TrackBatch:
    """Many ModelTracks as one ``local(job, t)``: track ``job[i]``'s local matrix at ``t[i]``, every curve of every
    track evaluated in one ``CurveBatch`` pass and every Model's matrices by one ``TransformTable``."""

    def __init__(self, tracks: list[ModelTrack], table: TransformTable | None = None) -> None:
        self.tracks = tracks
        self.statics = np.array([[t.statics[path] for path in range(3)] for t in tracks], np.float64).reshape(-1, 3, 3)
        slots = [(j, path, comp, c) for j, t in enumerate(tracks) for (path, comp), c in t.curves.items()]
        self.curve_job = np.array([x[0] for x in slots], np.int64)
        self.curve_slot = np.array([3 * x[1] + x[2] for x in slots], np.int64)
        self.curves = CurveBatch([x[3] for x in slots])
        self.table = _table([t.mt for t in tracks]) if table is None else table  # (it holds every track's Model)
        self.model_of = np.array([self.table.index[id(t.mt)] for t in tracks], np.int64)

    def local(self, job: np.ndarray, t: np.ndarray) -> np.ndarray:
        n, jobs = t.shape[0], self.statics.shape[0]
        parts = self.statics[job].reshape(n, 9)
        if self.curve_job.size:
            order = np.argsort(job, kind="stable")
            per = np.bincount(job, minlength=jobs)
            first = np.cumsum(per) - per
            length = per[self.curve_job]  # each curve is read at every sample of its track
            curve = np.repeat(np.arange(length.shape[0]), length)
            within = np.arange(curve.shape[0]) - np.repeat(np.cumsum(length) - length, length)
            sample = order[np.repeat(first[self.curve_job], length) + within]
            parts[sample, self.curve_slot[curve]] = self.curves.at(curve, t[sample])
        parts = parts.reshape(n, 3, 3)
        return self.table.local(self.model_of[job], parts[:, 0], parts[:, 1], parts[:, 2])


def _table(mts: list[ModelTransform]) -> TransformTable:
    """The TransformTable of the distinct ``mts`` (one row each)."""
    return TransformTable(list({id(mt): mt for mt in mts}.values()))


def _window(stack: Obj, doc: Document, curves: list[Curve]) -> tuple[float, float]:
    start, stop = stack.prop("LocalStart", 0), stack.prop("LocalStop", 0)
    if isinstance(start, (int, float)) and isinstance(stop, (int, float)) and (start or stop) and stop >= start:
        return start / doc.ticks_per_second, stop / doc.ticks_per_second
    lo = min(float(c.times[0]) for c in curves)
    hi = max(float(c.times[-1]) for c in curves)
    return lo, hi


@dataclass
class Targets:
    """What curve nodes can drive: Model id -> node index; BlendShapeChannel id -> (mesh nodes, target, defaults)."""

    nodes: dict[Any, int]
    transforms: dict[Any, ModelTransform]
    morphs: dict[Any, list[tuple[int, int, np.ndarray]]]
    # (mesh node, target) -> (the channel's DeformPercent, knots, values): the target's weight of the percent
    responses: dict[tuple[int, int], tuple[float, np.ndarray, np.ndarray]] = field(default_factory=dict)


def _static(cn: Obj, mt: ModelTransform, path: int, neutral: bool = False) -> np.ndarray:
    """The curve node's d|X d|Y d|Z values, else the Model's (``neutral``: 0, or 1 for multiplied scale)."""
    if neutral:
        rest = np.ones(3) if path == 2 else np.zeros(3)
    else:
        rest = (mt.translation, mt.rotation, mt.scaling)[path].copy()
    for name, comp in (("d|X", 0), ("d|Y", 1), ("d|Z", 2)):
        v = cn.prop(name)
        if isinstance(v, (int, float)):
            rest[comp] = float(v)
    return rest


def _layer_curves(doc: Document, layer: Obj, targets: Targets, info: LayerInfo | None = None,
                  dropped: list[str] | None = None) -> tuple[dict[Any, Any], dict[Any, Any]]:
    """The layer's curves by Model ((path, component) -> Curve, and the static values) and by morph channel;
    curve nodes with a curve on any other property are named in ``dropped`` as ``Owner.Property``."""
    models: dict[Any, tuple[dict[Any, Any], dict[Any, Any]]] = {}
    morphs: dict[Any, Curve] = {}
    nodes = [(cn, doc.kids(cn.id, "AnimationCurve")) for cn, _ in doc.kids(layer.id, "AnimationCurveNode")]
    decoded = iter(_decoded(doc, [c for _, kids in nodes for c, _ in kids]))  # all the layer's curves at once
    for cn, kids in nodes:
        curves = {COMPONENTS.get(p or "", -1): next(decoded) for _, p in kids}
        for owner, prop in doc.owners(cn.id):
            if prop in PATHS and owner in targets.nodes:
                path = PATHS[prop]
                found, statics = models.setdefault(owner, ({}, {}))
                neutral = info is not None and info.additive and (path != 2 or info.compose_scale)
                statics[path] = _static(cn, targets.transforms[owner], path, neutral)
                for comp, c in curves.items():
                    if c is not None and comp >= 0:
                        found[(path, comp)] = c
            elif prop == "DeformPercent" and owner in targets.morphs:
                c = next((c for c in curves.values() if c is not None), None)
                if c is not None:
                    morphs[owner] = c
            elif prop is not None and dropped is not None and any(c is not None for c in curves.values()):
                obj = doc.objects.get(owner)
                if obj is None or obj.cls != "AnimationLayer":  # a layer's Weight is read by layers.layer_info
                    dropped.append(f"{obj.name if obj is not None else owner}.{prop}")
    return models, morphs


@dataclass
class _Plan:
    """One stack's clip before its Models are baked: its tracks (owner, track, curves) and what its morphs need."""

    anim: Animation
    window: tuple[float, float]
    tracks: list[tuple[Any, ModelTrack | LayeredTrack, dict[tuple[int, int], Curve]]]
    infos: list[LayerInfo | None]
    per_layer: list[tuple[dict[Any, Any], dict[Any, Any]]]


def _plan(doc: Document, stack: Obj, targets: Targets, dropped: list[str] | None) -> _Plan | None:
    layers = doc.kids(stack.id, "AnimationLayer")
    if not layers:
        return None
    if len(layers) > MAX_LAYERS:
        raise doc.where.error(f"stack {stack.name!r} has {len(layers)} layers, more than {MAX_LAYERS}", stack.node.where)
    infos = [None] + [layer_info(doc, layer, read_curve) for layer, _ in layers[1:]]
    per_layer = [_layer_curves(doc, layer, targets, info, dropped)
                 for (layer, _), info in zip(layers, infos, strict=True)]
    every = [c for models, morphs in per_layer for c in [*(c for f, _ in models.values() for c in f.values()),
                                                          *morphs.values()]]
    if not every:
        return None
    window = _window(stack, doc, every)
    model_layers: dict[Any, list[tuple[LayerInfo | None, dict[Any, Any], dict[Any, Any]]]] = {}
    for info, (models, _) in zip(infos, per_layer, strict=True):
        for owner, (found, statics) in models.items():
            model_layers.setdefault(owner, []).append((info, found, statics))
    tracks = []
    for owner, entries in model_layers.items():
        found = {key: c for _, f, _ in entries for key, c in f.items()}
        if not found:
            continue
        mt = targets.transforms[owner]
        if len(entries) == 1 and entries[0][0] is None:
            statics = entries[0][2]
            for slot in range(3):
                statics.setdefault(slot, (mt.translation, mt.rotation, mt.scaling)[slot])
            track: ModelTrack | LayeredTrack = ModelTrack(mt, found, statics)
        else:
            track = LayeredTrack(mt, entries)
        tracks.append((owner, track, found))
    return _Plan(Animation(stack.name, extras={"fbx_start_seconds": window[0]}), window, tracks, infos, per_layer)


def build_stacks(doc: Document, stacks: list[Obj], targets: Targets, tolerance: float, report: dict[str, int],
                 dropped: list[str] | None = None) -> list[Animation | None]:
    """The clip of each stack (None: no channels).  The Models of every stack are baked together: the poses of
    those whose curves hold one value in one ``held_poses`` batch, and the cubic ones (``cubic.eligible``) in one
    ``bake_cubic_many`` refinement loop over all their samples, the other one-layer ones in one ``bake_linear_many``
    loop (``bake_node``'s keys); those of several layers by ``bake_node`` one by one.  One ``TransformTable`` of
    their Models serves all three."""
    plans = [_plan(doc, stack, targets, dropped) for stack in stacks]
    rows = [(plan, row) for plan in plans if plan is not None for row in plan.tracks]
    table = _table([track.mt for _, (_, track, _) in rows])
    poses = held_poses([_held(track) for _, (_, track, _) in rows], table)
    cubic = [i for i, ((_, (_, track, found)), pose) in enumerate(zip(rows, poses, strict=True))
             if pose is None and isinstance(track, ModelTrack) and eligible([c.mode for c in found.values()])]
    starts = [window_times(np.unique(np.concatenate([c.times for c in rows[i][1][2].values()])), rows[i][0].window)
              for i in cubic]
    jobs = [track for i in cubic if isinstance(track := rows[i][1][1], ModelTrack)]
    baked = dict(zip(cubic, bake_cubic_many(TrackBatch(jobs, table).local, starts, tolerance), strict=True)) if cubic else {}
    linear = [i for i, ((_, (_, track, _)), pose) in enumerate(zip(rows, poses, strict=True))
              if pose is None and i not in baked and isinstance(track, ModelTrack)]
    curves = [list(rows[i][1][2].values()) for i in linear]
    lined = bake_linear_many(TrackBatch([t for i in linear if isinstance(t := rows[i][1][1], ModelTrack)], table).local,
                             [union_times([c.times for c in cs]) for cs in curves],
                             [all(c.all_step for c in cs) for cs in curves], tolerance) if linear else []
    linear_bakes = dict(zip(linear, lined, strict=True))
    held_keys: dict[int, dict[Any, tuple[np.ndarray, bool]]] = {}
    for i, ((plan, (owner, track, found)), pose) in enumerate(zip(rows, poses, strict=True)):
        if pose is not None:
            samplers = _held_samplers(list(found.values()), plan.window, pose, held_keys.setdefault(id(plan), {}))
        elif i in baked:
            report["keys_added_by_resampling"] += baked[i][2]
            samplers = _cubic_samplers(track, plan.window, baked[i])
        else:
            samplers = _bake(track, plan.window, tolerance, report, linear_bakes.get(i))
        for index, sampler in enumerate(samplers):  # (a held pose's repeated values span 0, or NaN: not over 1e-9)
            animated = any(p == index for p, _ in found) or (
                pose is None and np.ptp(sampler.values, axis=0).max(initial=0) > 1e-9)
            if animated:
                plan.anim.samplers.append(sampler)
                plan.anim.channels.append(Channel(len(plan.anim.samplers) - 1, targets.nodes[owner], TRS[index]))
    out: list[Animation | None] = []
    for planned in plans:
        if planned is not None:
            _morph_channels(planned.anim, _blend_morphs(planned.infos, planned.per_layer, targets, tolerance), targets,
                            planned.window)
        out.append(planned.anim if planned is not None and planned.anim.channels else None)
    return out


def _cubic_samplers(track: ModelTrack | LayeredTrack, window: tuple[float, float], baked: Baked) -> list[Sampler]:
    """The CUBICSPLINE T, R, S samplers of one Model's ``bake_cubic_many`` result, times from the window's start."""
    times, flat = distinct_f32(baked[0] - window[0], [x for triple in baked[1] for x in triple])
    return [Sampler(times, flat[3 * k], "CUBICSPLINE", flat[3 * k + 1], flat[3 * k + 2]) for k in range(3)]


def _held(track: ModelTrack | LayeredTrack) -> tuple[ModelTransform, tuple[np.ndarray, ...]] | None:
    parts = track.held() if isinstance(track, ModelTrack) else None
    return None if parts is None else (track.mt, parts)


def _bake(track: ModelTrack | LayeredTrack, window: tuple[float, float], tolerance: float,
          report: dict[str, int], baked: Bake | None = None) -> list[Sampler]:
    """The T, R, S samplers of one Model in the clip's window by ``bake_node``'s LINEAR / STEP keys (``baked``:
    them as ``linear.bake_linear_many`` found them; ``build_stacks`` poses the Models whose curves hold one value
    and bakes the cubic ones to CUBICSPLINE keys)."""
    times, t, r, s, interp, added = bake_node(track, tolerance) if baked is None else baked
    report["keys_added_by_resampling"] += added
    times, trs = distinct_f32(*window_keys(times, [(t, False), (r, True), (s, False)], interp == "STEP", window))
    return [Sampler(times, values, interp) for values in trs]


def _held_samplers(curves: list[Curve], window: tuple[float, float], pose: tuple[np.ndarray, ...],
                   held_keys: dict[Any, tuple[np.ndarray, bool]]) -> list[Sampler]:
    """The T, R, S samplers of a Model whose curves hold one value: ``pose`` at the keys window_keys keeps (the
    window's ends and the keys inside); ``held_keys``: those keys by the curves' key times, for the Models of a
    clip keyed alike (most of a rig), each found once."""
    key = (tuple(c.times.tobytes() for c in curves), all(c.all_step for c in curves))
    known = held_keys.get(key)
    if known is None:
        times = np.unique(np.concatenate([c.times for c in curves]))
        step = times.shape[0] > 1 and key[1]
        known = (distinct_f32(window_times(times, window) - window[0], [])[0], step)
        held_keys[key] = known
    times, step = known[0].copy(), known[1]  # distinct_f32's times (the pose repeated: its values at each)
    return [Sampler(times, np.repeat(v[None, :], times.shape[0], axis=0), "STEP" if step else "LINEAR") for v in pose]


def _blend_morphs(infos: list[LayerInfo | None], per_layer: list[tuple[dict[Any, Any], dict[Any, Any]]], targets: Targets,
                  tolerance: float) -> dict[Any, Curve | BlendedScalar]:
    """Each morph channel's DeformPercent: its curve when only the first layer has it, else the layers' blend."""
    by_channel: dict[Any, list[tuple[LayerInfo | None, Curve]]] = {}
    for info, (_, morphs) in zip(infos, per_layer, strict=True):
        for channel, curve in morphs.items():
            by_channel.setdefault(channel, []).append((info, curve))
    out: dict[Any, Curve | BlendedScalar] = {}
    for channel, entries in by_channel.items():
        if len(entries) == 1 and entries[0][0] is None:
            out[channel] = entries[0][1]
        else:
            node, target, defaults = targets.morphs[channel][0]
            rest = targets.responses.get((node, target), (float(defaults[target]) * 100.0,))[0]
            out[channel] = BlendedScalar(rest, entries, tolerance)
    return out


def _morph_channels(anim: Animation, morphs: dict[Any, Curve | BlendedScalar], targets: Targets,
                    window: tuple[float, float]) -> None:
    by_node: dict[int, tuple[np.ndarray, dict[int, Curve | BlendedScalar]]] = {}
    for channel, curve in morphs.items():
        for node, target, defaults in targets.morphs[channel]:
            by_node.setdefault(node, (defaults, {}))[1][target] = curve
    for node, (defaults, curves) in by_node.items():
        times = np.unique(np.concatenate([c.times for c in curves.values()]))
        step = all(c.all_step if isinstance(c, Curve) else (c.mode[:-1] == 0).all() for c in curves.values())
        shaped = {target: targets.responses[(node, target)][1:] for target in curves
                  if (node, target) in targets.responses}
        if not step and shaped:  # in-betweens: add the times a linear percent passes a full weight
            extra = [crossings(times, curves[target](times), knots) for target, (knots, _) in shaped.items()]
            times = np.unique(np.concatenate([times, *extra]))
        values = np.repeat(defaults[None, :], times.shape[0], axis=0)
        for target, c in curves.items():
            values[:, target] = respond(c(times), *shaped[target]) if target in shaped else c(times) / 100.0
        times, (values,) = distinct_f32(*window_keys(times, [(values, False)], step, window))
        anim.samplers.append(Sampler(times, values, "STEP" if step and times.shape[0] > 1 else "LINEAR"))
        anim.channels.append(Channel(len(anim.samplers) - 1, node, "weights"))


def _stack_curves(doc: Document) -> list[Obj]:
    """The AnimationCurves the stacks' layers read (``_layer_curves``), stack by stack, layer by layer."""
    return [c for sid in doc.order if doc.objects[sid].cls == "AnimationStack"
            for layer, _ in doc.kids(sid, "AnimationLayer") for cn, _ in doc.kids(layer.id, "AnimationCurveNode")
            for c, _ in doc.kids(cn.id, "AnimationCurve")]


def _decoded(doc: Document, objs: list[Obj]) -> list[Curve | None]:
    """``read_curves(doc, objs)``: from the curves ``build_animations`` decoded at once when it holds them all (each
    a Curve of its own, as read_curves makes one a call: the decoded one at its first use, a copy at a later one,
    the cache then holding it as a 1-tuple), else decoded now."""
    cache = doc.curves
    if not objs or any(o.id not in cache for o in objs):
        return read_curves(doc, objs)
    out: list[Curve | None] = []
    for o in objs:
        c = cache[o.id]
        if c is None or type(c) is tuple:
            out.append(None if c is None else _copy(c[0]))
        else:
            out.append(c)
            cache[o.id] = (c,)
    return out


def _copy(c: Curve) -> Curve:
    """``dataclasses.replace(c)``: every field passed to a new Curve (its ``__post_init__`` finds them all set)."""
    return Curve(c.times, c.values, c.mode, c.next_value, c.slopes, c.all_linear, c.flat, c.cubic_segments, c.all_step,
                 c.weights)


def build_animations(doc: Document, targets: Targets, tolerance: float,
                     dropped: list[str] | None = None) -> tuple[list[Animation], dict[str, Any]]:
    """Every stack with a curve as a clip; the counters, and ``channels_dropped``: the distinct names in ``dropped``
    (6.x Takes channels) and of every curve node on a property with no glTF target.  The curves of all stacks are
    decoded in one ``read_curves`` first (where that fails, each layer decodes its own, raising in their order)."""
    report: dict[str, Any] = {"keys_added_by_resampling": 0, "empty_stacks": 0}
    dropped = [] if dropped is None else dropped
    objs = list({o.id: o for o in _stack_curves(doc)}.values())
    try:
        doc.curves = dict(zip((o.id for o in objs), read_curves(doc, objs), strict=True))
    except FormatError:
        doc.curves = {}
    stacks = [doc.objects[sid] for sid in doc.order if doc.objects[sid].cls == "AnimationStack"]
    out = []
    for anim in build_stacks(doc, stacks, targets, tolerance, report, dropped):
        if anim is None:
            report["empty_stacks"] += 1
        else:
            out.append(anim)
    report["channels_dropped"] = list(dict.fromkeys(dropped))
    return out, report
