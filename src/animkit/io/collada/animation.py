"""COLLADA animation: sampler curves, channel targets, and node transform stacks baked to TRS keys.

Curves (``sample_curve``): per key interpolation LINEAR, STEP, BEZIER and HERMITE (anything
else, e.g. CARDINAL / BSPLINE, is evaluated as LINEAR and reported).  BEZIER tangents are
(time, value) control points per component (``IN_TANGENT`` / ``OUT_TANGENT`` with twice the
output's width; the curve's time is inverted by 40 bisection steps, control times clamped
into the segment so time never runs back); one-dimensional tangents are values with the
control times at 1/3 and 2/3 of the segment.  HERMITE tangents T are the Bezier handles
``P0 + T0 / 3`` and ``P1 - T1 / 3`` (in (time, value) when two-dimensional).  Times before the
first key or after the last hold the end values.

Targets (``parse_target``): ``node/sid`` (a whole transform element), ``node/sid.X|Y|Z|ANGLE``
(a component: ``rotate``'s angle is its 4th), ``node/sid(i)`` and ``node/sid(i)(j)`` (a matrix
element, flat index ``4 j + i`` as Assimp and three.js read it: the first index is the column);
``id(k)`` for morph weights.

Baking (``bake_node``): a node's local matrix is the product of its transform elements in
document order (``M = E1 E2 ...``), each element evaluated from its channels (a whole
``<matrix>`` channel of LINEAR keys is interpolated as decomposed translation / rotation
(slerp) / scale, which is what glTF and every engine can play).  The stack is evaluated at
the union of the channels' key times and decomposed to T, R, S; between keys it is checked
at the quarter points of every segment against lerp / slerp of the keys, and segments whose
rebuilt matrix differs by more than ``tolerance`` (rotation / scale entries; translation
entries relative to the node's largest translation, at least 1) get those points as keys,
up to ``MAX_REFINE`` rounds and ``MAX_KEYS`` keys a node (16 times its own keys if more).
A segment once within tolerance is not probed again (its ends, and so its error, cannot change; the
translation scale only grows), and new keys keep the values found at them as probes: each round
evaluates only the segments the last one made.
So LINEAR keys on one rotation axis or a translation come out as they are; several rotation
axes turning at once, whole-turn rotations (0 -> 360 degrees in one segment), BEZIER and
HERMITE curves on rotations or with handles that bend time come out resampled within
``tolerance``.  A node whose every key is STEP gets STEP keys at the key times (exact).  A node
whose only animated element is its first, a ``translate``, with LINEAR and cubic (BEZIER with
control times at 1/3 and 2/3, HERMITE) segments becomes one glTF CUBICSPLINE translation
track: exact (``exact_translation``).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from animkit.io.collada.animdefs import AnimSampler
from animkit.io.collada.document import NodeDef
from animkit.scene.model import Interpolation
from animkit.scene.transforms import (
    compose,
    cross3,
    decompose,
    identities,
    norm,
    quat_from_axis_angle,
    quat_rows,
    quat_to_matrix3,
)

TOLERANCE = 1e-5
MAX_REFINE = 8
MIN_SEGMENT = 1e-4  # seconds: shorter segments are not split further
MAX_KEYS = 4096  # refinement stops adding keys to a node beyond max(MAX_KEYS, 16 x its own keys)
MEMBERS = {"X": 0, "Y": 1, "Z": 2, "W": 3, "ANGLE": 3, "R": 0, "G": 1, "B": 2, "A": 3, "S": 0, "T": 1, "U": 0,
           "V": 1, "P": 2, "Q": 3}
CODES = {"LINEAR": 0, "STEP": 1, "BEZIER": 2, "HERMITE": 3}
TARGET = re.compile(r"^([^/]+)/([^/.(]+)(?:\.(\w+)|((?:\(\d+\)){1,2}))?$")
WEIGHT_TARGET = re.compile(r"^([^/.(]+)\((\d+)\)$")


@dataclass
class Target:
    """A resolved-later channel target: element ``sid`` of node ``node`` (or a morph weights id), and the
    component indices it drives (None: the whole element)."""

    node: str
    sid: str
    index: int | None


def parse_target(text: str) -> Target | None:
    """``Target`` of a channel's target string, or None for forms animkit does not animate."""
    text = text.strip()
    m = TARGET.match(text)
    if m:
        node, sid, member, parens = m.groups()
        if member is not None:
            index = MEMBERS.get(member.upper())
            return None if index is None else Target(node, sid, index)
        if parens:
            nums = [int(x) for x in re.findall(r"\d+", parens)]
            return Target(node, sid, nums[0] if len(nums) == 1 else 4 * nums[1] + nums[0])
        return Target(node, sid, None)
    m = WEIGHT_TARGET.match(text)
    if m:
        return Target(m.group(1), "", int(m.group(2)))
    return None


# -- curves -----------------------------------------------------------------------------------


def _bezier(p0: np.ndarray, c0: np.ndarray, c1: np.ndarray, p1: np.ndarray, s: np.ndarray) -> np.ndarray:
    r = 1.0 - s
    point: np.ndarray = r * r * r * p0 + 3 * r * r * s * c0 + 3 * r * s * s * c1 + s * s * s * p1
    return point


def _solve_time(x0: np.ndarray, x1: np.ndarray, x2: np.ndarray, x3: np.ndarray, t: np.ndarray) -> np.ndarray:
    """s in [0, 1] with bezier(x0..x3, s) = t, by bisection (x monotone: controls clamped into [x0, x3])."""
    lo, hi = np.zeros_like(t), np.ones_like(t)
    x1, x2 = np.clip(x1, x0, x3), np.clip(x2, x0, x3)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        below = _bezier(x0, x1, x2, x3, mid) < t
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    found: np.ndarray = 0.5 * (lo + hi)
    return found


def _handles(s: AnimSampler, i0: np.ndarray, i1: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Control points (time, value) of the segments i0 -> i1 for BEZIER / HERMITE keys: (cx0, cy0, cx1, cy1),
    each (T, n); missing tangents give the linear handles."""
    t0, t1 = s.input[i0][:, None], s.input[i1][:, None]
    v0, v1 = s.output[i0], s.output[i1]
    out_t = s.out_tangent[i0] if s.out_tangent is not None else None
    in_t = s.in_tangent[i1] if s.in_tangent is not None else None
    hermite = np.array([name == "HERMITE" for name in s.interpolation])[i0][:, None]

    def handle(tangent: np.ndarray | None, p_t: np.ndarray, p_v: np.ndarray, sign: float,
               third: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if tangent is None:
            return third, p_v + (v1 - v0) * (1 / 3 if sign > 0 else -1 / 3)
        if tangent.shape[1] == 2 * n:
            tx, ty = tangent[:, 0::2], tangent[:, 1::2]
            return (np.where(hermite, p_t + sign * tx / 3, tx), np.where(hermite, p_v + sign * ty / 3, ty))
        ty = tangent[:, :n]
        return third, np.where(hermite, p_v + sign * ty / 3, ty)

    cx0, cy0 = handle(out_t, t0, v0, 1.0, t0 + (t1 - t0) / 3)
    cx1, cy1 = handle(in_t, t1, v1, -1.0, t1 - (t1 - t0) / 3)
    return np.broadcast_to(cx0, v0.shape), cy0, np.broadcast_to(cx1, v0.shape), cy1


def sample_curve(s: AnimSampler, t: np.ndarray) -> np.ndarray:
    """(T, n) values of a COLLADA sampler at times ``t`` (seconds)."""
    from animkit.anim.sampling import segments  # lazy: loading a file does not load the runtime
    t = np.asarray(t, np.float64)
    values = s.output
    if values.shape[0] == 1:
        return np.repeat(values, t.shape[0], axis=0)
    i0, i1, alpha, _ = segments(s.input, t)
    codes = np.array([CODES.get(name, 0) for name in s.interpolation], np.int64)[i0]
    out = values[i0] * (1.0 - alpha)[:, None] + values[i1] * alpha[:, None]
    step = codes == 1
    out[step] = values[i0[step]]
    curved = np.flatnonzero(codes >= 2)
    if curved.size:
        n = values.shape[1]
        cx0, cy0, cx1, cy1 = _handles(s, i0[curved], i1[curved], n)
        t0, t1 = s.input[i0[curved]][:, None], s.input[i1[curved]][:, None]
        tt = np.broadcast_to(t[curved][:, None], cx0.shape)
        u = _solve_time(np.broadcast_to(t0, cx0.shape), cx0, cx1, np.broadcast_to(t1, cx0.shape), tt)
        out[curved] = _bezier(values[i0[curved]], cy0, cy1, values[i1[curved]], u)
    out[t >= s.input[-1]] = values[-1]
    sampled: np.ndarray = out
    return sampled


def all_step(samplers: Sequence[AnimSampler]) -> bool:
    return all(all(name == "STEP" for name in s.interpolation[:-1]) for s in samplers)


def _pieces(s: AnimSampler) -> bool:
    """Whether every segment is LINEAR or a cubic whose time runs linearly (control times at 1/3, 2/3)."""
    k = s.input.shape[0]
    if k < 2:
        return True
    i0 = np.arange(k - 1)
    codes = np.array([CODES.get(n, 0) for n in s.interpolation[:-1]])
    if (codes == 1).any():
        return False
    curved = np.flatnonzero(codes >= 2)
    if curved.size == 0:
        return True
    cx0, _, cx1, _ = _handles(s, i0[curved], i0[curved] + 1, s.output.shape[1])
    t0, t1 = s.input[curved][:, None], s.input[curved + 1][:, None]
    h = t1 - t0
    return bool(np.all(np.abs(cx0 - (t0 + h / 3)) <= 1e-9 * h) and np.all(np.abs(cx1 - (t1 - h / 3)) <= 1e-9 * h))


def cubic_values(s: AnimSampler, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(values, derivative from the left, derivative from the right) per second at times ``t``, for a sampler
    whose pieces are all cubic in time (``_pieces``); 0 outside the keys."""
    values = sample_curve(s, t)
    k = s.input.shape[0]
    out = []
    for side in ("left", "right"):
        d = np.zeros_like(values)
        seg = np.searchsorted(s.input, t, side=side) - 1
        ok = (seg >= 0) & (seg < k - 1)
        if k > 1 and ok.any():
            i0 = seg[ok]
            h = (s.input[i0 + 1] - s.input[i0])[:, None]
            u = ((t[ok][:, None] - s.input[i0][:, None]) / np.where(h > 0, h, 1.0)).clip(0, 1)
            p0, p1 = s.output[i0], s.output[i0 + 1]
            codes = np.array([CODES.get(n, 0) for n in s.interpolation])[i0][:, None]
            _, c0, _, c1 = _handles(s, i0, i0 + 1, values.shape[1])
            r = 1 - u
            cubic = 3 * (r * r * (c0 - p0) + 2 * r * u * (c1 - c0) + u * u * (p1 - c1))
            d[ok] = np.where(codes >= 2, cubic, p1 - p0) / np.where(h > 0, h, 1.0)
        out.append(d)
    return values, out[0], out[1]


def union_times(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """``np.unique(np.concatenate(arrays))`` of finite key times (sorted, each once) with fewer NumPy calls: one
    strictly increasing array is copied as it is, else one sort and one comparison of neighbours."""
    if len(arrays) == 1:
        x = np.asarray(arrays[0], np.float64)
        if x.ndim == 1 and (x.shape[0] < 2 or bool((x[1:] > x[:-1]).all())):
            return x.copy()
    c = np.sort(np.concatenate(arrays).astype(np.float64, copy=False))
    if c.shape[0] < 2:
        return c
    keep = np.empty(c.shape[0], bool)
    keep[0] = True
    np.not_equal(c[1:], c[:-1], out=keep[1:])
    out: np.ndarray = c[keep]
    return out


# -- transform stacks -------------------------------------------------------------------------


def element_matrices(kind: str, v: np.ndarray) -> np.ndarray:
    """(T, 4, 4) matrices of one transform element from its (T, size) values."""
    m = identities((v.shape[0],))
    if kind == "translate":
        m[:, :3, 3] = v[:, :3]
    elif kind == "scale":
        m[:, 0, 0], m[:, 1, 1], m[:, 2, 2] = v[:, 0], v[:, 1], v[:, 2]
    elif kind == "rotate":
        m[:, :3, :3] = _rotations(v)
    elif kind == "matrix":
        m = v.reshape(-1, 4, 4).copy()
    elif kind == "lookat":
        m = _lookat(v)
    return m  # skew: identity (reported by convert)


FEW_ROTATIONS = 64
"""``rotate`` elements up to which ``_rotations`` computes in Python floats (a node stack holds a few each)."""


def _rotations(v: np.ndarray) -> np.ndarray:
    """(T, 3, 3) of ``rotate`` elements' (T, 4) axis and degrees: ``quat_to_matrix3(quat_from_axis_angle(axis,
    np.radians(degrees)))``; up to ``FEW_ROTATIONS`` of them past the axis length and the sine and cosine in Python floats (the
    same operations, so the same bits, without the NumPy calls of each step)."""
    axis = v[:, :3]
    if not 0 < v.shape[0] <= FEW_ROTATIONS:
        return quat_to_matrix3(quat_from_axis_angle(axis, np.radians(v[:, 3])))
    half = 0.5 * np.radians(v[:, 3])[:, None]  # (as quat_from_axis_angle: the same arrays to norm, sin and cos)
    lengths, sines, cosines = norm(axis, axis=-1, keepdims=True), np.sin(half), np.cos(half)
    rows = []
    for (x, y, z), (n,), (sin,), (cos,) in zip(axis.tolist(), lengths.tolist(), sines.tolist(), cosines.tolist(),
                                                strict=True):
        n = n if n > 0 else 1.0
        rows.append(quat_rows(x / n * sin, y / n * sin, z / n * sin, cos))
    return np.array(rows)


def _lookat(v: np.ndarray) -> np.ndarray:
    """COLLADA <lookat> (eye, interest, up): the object sits at eye with -Z towards the interest point."""
    eye, target, up = v[:, 0:3], v[:, 3:6], v[:, 6:9]
    back = eye - target
    back /= np.maximum(norm(back, axis=1, keepdims=True), 1e-300)
    side = cross3(up, back)
    side /= np.maximum(norm(side, axis=1, keepdims=True), 1e-300)
    upward = cross3(back, side)
    m = identities((v.shape[0],))
    m[:, :3, 0], m[:, :3, 1], m[:, :3, 2], m[:, :3, 3] = side, upward, back, eye
    return m


def _matrix_track(s: AnimSampler, t: np.ndarray) -> np.ndarray:
    """(T, 16) of a whole-matrix LINEAR / STEP channel: its keys decomposed, T and S lerped, R slerped."""
    from animkit.anim.sampling import segments, slerp  # lazy: loading a file does not load the runtime
    keys = s.output.reshape(-1, 4, 4)
    kt, kr, ks = decompose(keys)
    kr = continuous(kr)
    i0, i1, alpha, _ = segments(s.input, t)
    step = np.array([CODES.get(n, 0) == 1 for n in s.interpolation])[i0] | (t >= s.input[-1])
    alpha = np.where(step, 0.0, alpha)
    a = alpha[:, None]
    m = compose(kt[i0] * (1 - a) + kt[i1] * a, slerp(kr[i0], kr[i1], alpha), ks[i0] * (1 - a) + ks[i1] * a)
    return m.reshape(-1, 16)


def continuous(q: np.ndarray) -> np.ndarray:
    """Quaternions with signs flipped so that neighbours are on the same hemisphere."""
    q = np.array(q, dtype=np.float64)
    if q.shape[0] > 1:
        flip = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0
        sign = np.cumprod(np.where(flip, -1.0, 1.0))
        q[1:] *= sign[:, None]
    return q


def continuous_runs(q: np.ndarray, counts: Sequence[int]) -> np.ndarray:
    """``continuous`` of each run of ``counts`` rows of ``q`` (the runs back to back), in one pass: the same signs,
    a run's first row never flipped by the run before it."""
    q = np.array(q, dtype=np.float64)
    if q.shape[0] > 1:
        flip = np.zeros(q.shape[0], np.int64)
        flip[1:] = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0
        starts = np.cumsum(counts) - np.asarray(counts, np.int64)
        flip[starts[starts < q.shape[0]]] = 0
        parity = np.cumsum(flip)
        parity -= np.repeat(parity[starts[starts < q.shape[0]]], np.asarray(counts)[starts < q.shape[0]])
        q *= np.where(parity % 2 == 1, -1.0, 1.0)[:, None]
    return q


class Stack:
    """One node's transform elements with the channels that drive them; ``local(t)`` -> (T, 4, 4)."""

    def __init__(self, node: NodeDef, channels: list[tuple[int, int | None, AnimSampler]]) -> None:
        self.node = node
        self.channels = channels  # (element, component or None, sampler)

    def values(self, e: int, t: np.ndarray) -> np.ndarray:
        el = self.node.transforms[e]
        out = np.repeat(el.values[None, :], t.shape[0], axis=0)
        for element, index, s in self.channels:
            if element != e:
                continue
            if index is None:
                whole = el.kind == "matrix" and all(CODES.get(n, 0) < 2 for n in s.interpolation)
                out[:] = _matrix_track(s, t) if whole else sample_curve(s, t)[:, :out.shape[1]]
            else:
                out[:, index] = sample_curve(s, t)[:, 0]
        return out

    def local(self, t: np.ndarray) -> np.ndarray:
        m = identities((t.shape[0],))
        for e, el in enumerate(self.node.transforms):
            m = m @ element_matrices(el.kind, self.values(e, t))
        return m

    def single_matrix(self) -> bool:
        """One ``<matrix>`` element driven whole by one LINEAR / STEP channel."""
        return (len(self.node.transforms) == 1 and self.node.transforms[0].kind == "matrix" and len(self.channels) == 1
                and self.channels[0][1] is None and all(CODES.get(n, 0) < 2 for n in self.channels[0][2].interpolation))

    def samplers(self) -> list[AnimSampler]:
        return [s for _, _, s in self.channels]


def exact_translation(stack: Stack, window: tuple[float, float | None] | None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(times, values, in_tangents, out_tangents) of a glTF CUBICSPLINE translation that plays the node
    exactly, or None.  Exact when the only animated element is the first, a ``translate``, and its channels are
    LINEAR or cubic in time: the local matrix is then T(v(t)) times a constant, whose translation is
    v(t) + the constant's and whose rotation and scale do not move; splitting a cubic at another channel's key
    (or at a clip's start / end) keeps it exact, the derivatives there being the tangents."""
    node = stack.node
    if not node.transforms or node.transforms[0].kind != "translate" or any(e != 0 for e, _, _ in stack.channels):
        return None
    samplers = stack.samplers()
    if all(all(CODES.get(n, 0) == 0 for n in s.interpolation[:-1]) for s in samplers) or not all(
            _pieces(s) for s in samplers):
        return None  # all LINEAR: the general path already keeps the keys as they are; STEP: not cubic
    times = union_times([s.input for s in samplers])
    if window is not None:
        end = float(times[-1]) if window[1] is None else max(window[1], window[0])
        times = np.unique(np.concatenate([times[(times > window[0]) & (times < end)], [window[0], end]]))
    rest = np.eye(4)
    for el in node.transforms[1:]:
        rest = rest @ element_matrices(el.kind, el.values[None, :])[0]
    value = np.repeat((node.transforms[0].values[:3] + rest[:3, 3])[None, :], times.shape[0], axis=0)
    left, right = np.zeros_like(value), np.zeros_like(value)
    for _, index, s in stack.channels:
        v, dl, dr = cubic_values(s, times)
        cols = [index] if index is not None else [0, 1, 2]
        value[:, cols] = v[:, :len(cols)] + rest[cols, 3]
        left[:, cols], right[:, cols] = dl[:, :len(cols)], dr[:, :len(cols)]
    shift = window[0] if window is not None else 0.0
    return times - shift, value, left, right


def _interpolate(times: np.ndarray, t: np.ndarray, r: np.ndarray, s: np.ndarray, q: np.ndarray) -> np.ndarray:
    from animkit.anim.sampling import segments, slerp  # lazy: loading a file does not load the runtime
    i0, i1, alpha, _ = segments(times, q)
    a = alpha[:, None]
    return compose(t[i0] * (1 - a) + t[i1] * a, slerp(r[i0], r[i1], alpha), s[i0] * (1 - a) + s[i1] * a)


def matrix_error(truth: np.ndarray, approx: np.ndarray, scale: float | np.ndarray) -> np.ndarray:
    """Per (4, 4) matrix: the largest rotation / scale entry difference, or translation difference over ``scale``
    (the node's largest translation, at least 1; or one per matrix, an (N,) array), whichever is larger: the error
    the bakes hold under tolerance."""
    err: np.ndarray = np.maximum(np.abs(truth[:, :3, :3] - approx[:, :3, :3]).max(axis=(1, 2), initial=0.0),
                                 np.abs(truth[:, :3, 3] - approx[:, :3, 3]).max(axis=1, initial=0.0) / scale)
    return err


class Track(Protocol):
    """What ``bake_node`` reads of a node: a ``Stack``, or FBX's ``animation.ModelTrack`` / ``layers.LayeredTrack``
    (samplers with ``input``, ``output`` and ``interpolation``)."""

    def samplers(self) -> Sequence[Any]: ...

    def single_matrix(self) -> bool: ...

    def local(self, t: np.ndarray) -> np.ndarray: ...


def bake_node(stack: Track, tolerance: float = TOLERANCE) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                                      Interpolation, int]:
    """(times, translations, rotations, scales, interpolation, keys added by refinement) of a node."""
    if stack.single_matrix():  # keys of a lone <matrix>, decomposed: exactly what the channel plays
        (sampler,) = stack.samplers()
        t, r, s = decompose(sampler.output.reshape(-1, 4, 4))
        return sampler.input, t, continuous(r), s, "STEP" if all_step([sampler]) else "LINEAR", 0
    times = union_times([s.input for s in stack.samplers()])
    if all_step(stack.samplers()) or times.shape[0] < 2:
        t, r, s = decompose(stack.local(times))
        return times, t, continuous(r), s, "STEP" if times.shape[0] > 1 else "LINEAR", 0
    start = times.shape[0]
    t, r_raw, s = decompose(stack.local(times))
    fresh = np.ones(times.shape[0] - 1, bool)  # segments not probed yet: every one at first
    for _ in range(MAX_REFINE):
        r = continuous(r_raw)
        # a segment found within tolerance stays so (its ends, and so its keys' lerp / slerp and the truth
        # between them, do not change; the translation scale only grows): only new segments are probed
        seg = np.flatnonzero(fresh)
        span = times[seg + 1] - times[seg]
        probes = (times[seg, None] + span[:, None] * np.array([0.25, 0.5, 0.75])).reshape(-1)
        truth = stack.local(probes)
        approx = _interpolate(times, t, r, s, probes)
        scale = max(1.0, float(np.abs(t).max(initial=0.0)))
        err = matrix_error(truth, approx, scale).reshape(-1, 3)
        bad = (err.max(axis=1, initial=0.0) > tolerance) & (span > MIN_SEGMENT)
        if not bad.any() or times.shape[0] + 3 * int(bad.sum()) > max(MAX_KEYS, 16 * start):
            break
        pick = np.repeat(bad, 3)
        nt, nr, ns = decompose(truth[pick])  # the new keys' values: the truth already found there
        known = times.shape[0]
        times, first = np.unique(np.concatenate([times, probes[pick]]), return_index=True)
        t, r_raw, s = (np.concatenate([old, new])[first] for old, new in ((t, nt), (r_raw, nr), (s, ns)))
        added = first >= known
        fresh = added[:-1] | added[1:]
    else:
        r = continuous(r_raw)
    return times, t, r, s, "LINEAR", int(times.shape[0] - start)
