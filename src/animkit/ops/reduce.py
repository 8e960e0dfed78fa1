"""Keyframe reduction under an error bound.

``reduce_animation(anim, translation_tol, rotation_tol_deg, scale_tol, weights_tol)``
drops the keys of LINEAR and STEP samplers that interpolation of the remaining
keys reproduces within the bound, measured at every original key time:
Euclidean distance for translation and scale, the rotation angle between the
original and the slerped quaternion for rotations, the largest absolute
difference for morph weights (one-hot weights, ``Sampler.frames``, are reduced
from their frames, never as a (K, M) matrix, and stay one-hot).  CUBICSPLINE and
TCB samplers are kept as they are (their tangents would change meaning).  The first and last keys always stay.

Method: Ramer-Douglas-Peucker on key indices, vectorised over all segments at
once: each pass interpolates every interior key from its segment's end keys,
and splits every segment whose worst key is out of bounds at that key.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from animkit.anim.sampling import slerp
from animkit.scene.model import Animation, Sampler


@dataclass
class ReductionReport:
    """Keys before and after, per path and in total."""

    keys_before: int
    keys_after: int
    by_path: dict[str, tuple[int, int]]

    @property
    def ratio(self) -> float:
        return self.keys_after / self.keys_before if self.keys_before else 1.0


def segment_alpha(times: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(K,) position of every key inside its kept segment [times[left], times[right]] (0 when empty)."""
    span = times[right] - times[left]
    return np.where(span > 0, (times - times[left]) / np.where(span > 0, span, 1.0), 0.0)


def quat_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(...,) rotation angle in degrees between quaternions (any length, either sign).

    4 atan2(|a - b|, |a + b|) of the unit quaternions on one hemisphere: exact
    down to 1e-14 degrees, where 2 acos(a . b) loses everything below about
    0.05 degrees to float32 values whose length is 1 +- 1e-7 (and below 1 degree
    to 16-bit quantised ones).
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    a = a / np.sqrt(np.einsum("...i,...i->...", a, a))[..., None]
    b = b / np.sqrt(np.einsum("...i,...i->...", b, b))[..., None]
    b = b * np.where(np.einsum("...i,...i->...", a, b) < 0, -1.0, 1.0)[..., None]
    d, s = a - b, a + b
    angle: np.ndarray = np.degrees(4.0 * np.arctan2(np.sqrt(np.einsum("...i,...i->...", d, d)),
                                                    np.sqrt(np.einsum("...i,...i->...", s, s))))
    return angle


def _errors(times: np.ndarray, values: np.ndarray, left: np.ndarray, right: np.ndarray, rotation: bool,
            step: bool, componentwise: bool = False) -> np.ndarray:
    """Error at every key when rebuilt from the kept keys left[k] .. right[k] around it."""
    if step:
        approx = values[left]
    else:
        alpha = segment_alpha(times, left, right)
        if rotation:
            approx = slerp(values[left], values[right], alpha)
        else:
            approx = values[left] + (values[right] - values[left]) * alpha[:, None]
    if rotation:
        return quat_angle_deg(approx, values)
    result: np.ndarray = np.abs(approx - values).max(axis=1) if componentwise else np.linalg.norm(approx - values, axis=1)
    return result


def _one_hot_errors(times: np.ndarray, frames: np.ndarray, left: np.ndarray, right: np.ndarray, step: bool,
                    componentwise: bool) -> np.ndarray:
    """``_errors`` of one-hot weights (key k = 1 at target frames[k]) without the (K, M) matrix.

    The difference approx - value is zero except at the targets of the two kept
    keys and of the key itself; each of those three is computed with the same
    arithmetic as the dense form (v_l + (v_r - v_l) a - v_k), so the numbers match.
    """
    fl, fr, fk = frames[left], frames[right], frames
    a = np.zeros(times.shape[0]) if step else segment_alpha(times, left, right)

    def diff(p: np.ndarray) -> np.ndarray:
        vl, vr, vk = (fl == p).astype(np.float64), (fr == p).astype(np.float64), (fk == p).astype(np.float64)
        result: np.ndarray = vl + (vr - vl) * a - vk
        return result

    dl, dr, dk = diff(fl), diff(fr), diff(fk)
    if componentwise:
        result: np.ndarray = np.maximum(np.maximum(np.abs(dl), np.abs(dr)), np.abs(dk))
        return result
    result = np.sqrt(dl * dl + np.where(fr != fl, dr * dr, 0.0) + np.where((fk != fl) & (fk != fr), dk * dk, 0.0))
    return result


ErrorFn = Callable[[np.ndarray, np.ndarray, bool], np.ndarray]  # (left, right, step) -> (K,) errors


def keep_mask(times: np.ndarray, values: np.ndarray, tolerance: float, rotation: bool = False,
              step: bool = False, componentwise: bool = False) -> np.ndarray:
    """(K,) bool: the keys to keep so that every key is reproduced within ``tolerance``.

    The error is the rotation angle in degrees (``rotation``), the largest component
    difference (``componentwise``, for morph weights) or the Euclidean distance.
    """
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    return keep_by_error(times.shape[0], lambda lo, hi, st: _errors(times, values, lo, hi, rotation, st, componentwise),
                 tolerance, step)


def one_hot_keep_mask(times: np.ndarray, frames: np.ndarray, tolerance: float, step: bool = False,
                      componentwise: bool = True) -> np.ndarray:
    """``keep_mask`` of one-hot weights given as the (K,) target of each key (``Sampler.frames``)."""
    times = np.asarray(times, dtype=np.float64)
    frames = np.asarray(frames)
    return keep_by_error(times.shape[0], lambda lo, hi, st: _one_hot_errors(times, frames, lo, hi, st, componentwise),
                 tolerance, step)


def joint_keep_mask(times: np.ndarray, tracks: list[tuple[np.ndarray, float, bool]], step: bool = False) -> np.ndarray:
    """(K,) bool: one set of keys for several tracks on the same key times, each within its own tolerance.

    tracks : (values (K, C), tolerance, rotation) each; the RDP loop runs on the
    largest of the tracks' errors over their tolerances, so every track is
    reproduced within its tolerance at every key (a key kept for one is kept for
    all: the tracks can share one time accessor).
    """
    times = np.asarray(times, dtype=np.float64)
    prepared = [(np.asarray(v, dtype=np.float64), max(float(tol), 1e-300), rot) for v, tol, rot in tracks]

    def errors(lo: np.ndarray, hi: np.ndarray, st: bool) -> np.ndarray:
        result: np.ndarray = np.max([_errors(times, v, lo, hi, rot, st) / tol for v, tol, rot in prepared], axis=0)
        return result

    return keep_by_error(times.shape[0], errors, 1.0, step)


def keep_by_error(k: int, errors: ErrorFn, tolerance: float, step: bool) -> np.ndarray:
    """(K,) bool: the RDP loop over K keys (STEP: a new key where the held value is off), any error measure.

    ``errors(left, right, step)`` gives the (K,) error of every key rebuilt from the
    kept keys left[k] .. right[k] around it (``ops.frames`` passes vertex distances).
    """
    keep = np.zeros(k, dtype=bool)
    if k == 0:
        return keep
    keep[[0, k - 1]] = True
    if step:  # a STEP key is needed exactly where the value changes by more than the tolerance
        left = np.arange(k)
        while True:
            kept = np.flatnonzero(keep)
            left = kept[np.searchsorted(kept, np.arange(k), side="right") - 1]
            err = errors(left, left, True)
            bad = err > tolerance
            if not bad.any():
                return keep
            # the first bad key after each kept key starts a new hold
            seg = np.searchsorted(kept, np.flatnonzero(bad), side="right") - 1
            _, first = np.unique(seg, return_index=True)
            keep[np.flatnonzero(bad)[first]] = True
    while True:
        kept = np.flatnonzero(keep)
        if len(kept) <= 1:
            return keep
        seg = np.clip(np.searchsorted(kept, np.arange(k), side="right") - 1, 0, len(kept) - 2)
        left, right = kept[seg], kept[seg + 1]
        err = errors(left, right, False)
        err[keep] = 0.0
        if not np.any(err > tolerance):
            return keep
        # worst key of each segment that is out of bounds
        order = np.lexsort((-err, seg))
        first = np.ones(k, dtype=bool)
        first[1:] = seg[order][1:] != seg[order][:-1]
        worst = order[first]
        keep[worst[err[worst] > tolerance]] = True


def reduce_sampler(sampler: Sampler, tolerance: float, rotation: bool = False, componentwise: bool = False) -> Sampler:
    """A new sampler with only the keys needed within ``tolerance`` (CUBICSPLINE unchanged).

    A one-hot sampler stays one-hot (the kept keys are a subset of its keys).
    """
    if sampler.interpolation not in ("LINEAR", "STEP") or sampler.num_keys <= 2:
        return sampler  # spline keys (CUBICSPLINE, TCB) carry tangents that would change meaning
    step = sampler.interpolation == "STEP"
    if sampler.frames is not None:
        mask = one_hot_keep_mask(sampler.times, sampler.frames, tolerance, step, componentwise)
        return Sampler.one_hot(sampler.times[mask], sampler.frames[mask], sampler.num_targets, sampler.interpolation)
    mask = keep_mask(sampler.times, sampler.values, tolerance, rotation, step, componentwise)
    return Sampler(sampler.times[mask], sampler.values[mask], sampler.interpolation)


def reduce_animation(
    animation: Animation,
    translation_tol: float = 1e-3,
    rotation_tol_deg: float = 0.1,
    scale_tol: float = 1e-4,
    weights_tol: float = 1e-4,
) -> tuple[Animation, ReductionReport]:
    """A reduced copy of ``animation`` and a report of the key counts."""
    tol = {"translation": translation_tol, "rotation": rotation_tol_deg, "scale": scale_tol, "weights": weights_tol}
    paths = {c.sampler: c.path for c in animation.channels}
    samplers = []
    by_path: dict[str, tuple[int, int]] = {}
    for i, smp in enumerate(animation.samplers):
        path = paths.get(i, "translation")
        new = reduce_sampler(smp, tol[path], rotation=path == "rotation", componentwise=path == "weights")
        samplers.append(new)
        before, after = by_path.get(path, (0, 0))
        by_path[path] = (before + smp.num_keys, after + new.num_keys)
    reduced = Animation(animation.name, samplers, list(animation.channels), dict(animation.extras))
    report = ReductionReport(animation.num_keys, reduced.num_keys, by_path)
    return reduced, report


# -- any tolerance at once, and the optimum to compare with ---------------------------------------


def rdp_thresholds(times: np.ndarray, values: np.ndarray, rotation: bool = False,
                   componentwise: bool = False) -> np.ndarray:
    """(K,) float64 ``h``: the LINEAR ``keep_mask`` at any tolerance ``tol`` is ``h > tol``.

    Ramer-Douglas-Peucker splits a segment at its worst key whatever the
    tolerance; only whether it splits depends on it.  So the full split tree is
    built once (every pass splits every segment whose worst key is off by more
    than 0; only the keys inside segments split last time are looked at again)
    and each key records the smallest error met on its way down from the root:
    the key is kept exactly when every split above it, and its own, is out of
    bounds.  The end keys get +inf; keys that never split get 0.
    """
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    k = times.shape[0]
    level = np.zeros(k)
    if k == 0:
        return level
    level[[0, k - 1]] = np.inf
    left, right = np.array([0]), np.array([k - 1])
    while left.size:
        size = right - left - 1
        left, right, size = left[size > 0], right[size > 0], size[size > 0]
        if not left.size:
            break
        seg = np.repeat(np.arange(left.size), size)
        inner = np.arange(seg.size) - np.repeat(np.cumsum(size) - size, size) + left[seg] + 1
        err = _segment_errors(times, values, inner, left[seg], right[seg], rotation, componentwise)
        starts = np.cumsum(size) - size
        worst_err = np.maximum.reduceat(err, starts)
        first = np.flatnonzero(err == worst_err[seg])
        first = first[np.searchsorted(seg[first], np.arange(left.size))]
        split = worst_err > 0
        mid, lo, hi = inner[first][split], left[split], right[split]
        level[mid] = np.minimum(worst_err[split], np.minimum(level[lo], level[hi]))
        left, right = np.concatenate([lo, mid]), np.concatenate([mid, hi])
    return level


def _segment_errors(times: np.ndarray, values: np.ndarray, keys: np.ndarray, left: np.ndarray, right: np.ndarray,
                    rotation: bool, componentwise: bool) -> np.ndarray:
    """Error of each key in ``keys`` rebuilt by LINEAR interpolation of its segment's ends (left, right)."""
    alpha = (times[keys] - times[left]) / (times[right] - times[left])
    if rotation:
        return quat_angle_deg(slerp(values[left], values[right], alpha), values[keys])
    diff = values[left] + (values[right] - values[left]) * alpha[:, None] - values[keys]
    result: np.ndarray = np.abs(diff).max(axis=1) if componentwise else np.linalg.norm(diff, axis=1)
    return result


def constant_within(values: np.ndarray, tolerance: float, rotation: bool = False, componentwise: bool = False) -> bool:
    """True when holding the first key's value reproduces every key within ``tolerance`` (one key is enough)."""
    values = np.asarray(values, dtype=np.float64)
    k = values.shape[0]
    if k == 0:
        return True
    zeros = np.zeros(k, dtype=np.int64)
    return bool(_errors(np.zeros(k), values, zeros, zeros, rotation, True, componentwise).max() <= tolerance)


#: element budget of ``optimal_keep`` per track (interior key checks); past it the optimum is not computed
OPTIMAL_WORK = 20_000_000
#: interior checks spent trying every start at once before the search goes layer by layer instead
ALL_STARTS_WORK = 8_000_000
#: with a known solution of at most this many keys, the search goes layer by layer from the start
FEW_KEYS = 32


def _slope_bounds(times: np.ndarray, values: np.ndarray, starts: np.ndarray, k: np.ndarray, tolerance: float,
                  rotation: bool) -> tuple[np.ndarray, np.ndarray]:
    """Necessary bounds that key ``k`` puts on the slope of any segment from ``starts`` that passes over it.

    Vectors: per component, |v_k - v_i - u tau| <= tol (no norm is smaller than a
    component); rotations: the slerped key lies alpha * angle(q_i, q_j) from q_i,
    so |angle(q_i, q_k) - omega tau| <= tol (triangle inequality), omega the
    angular speed in degrees per second.  Returns (lo, hi) of shape (S, C) / (S, 1).
    """
    tau = (times[k] - times[starts])[:, None]
    reach = quat_angle_deg(values[k], values[starts])[:, None] if rotation else values[k] - values[starts]
    slack = tolerance * (1.0 + 1e-9) + 1e-12  # a necessary condition: never stricter than the exact test
    return (reach - slack) / tau, (reach + slack) / tau


def _segment_ok(times: np.ndarray, values: np.ndarray, starts: np.ndarray, offset: int, tolerance: float,
                rotation: bool, componentwise: bool) -> np.ndarray:
    """(S,) bool: LINEAR segments (start, start + offset) reproduce every key between within ``tolerance``."""
    if offset < 2:
        return np.ones(starts.shape[0], dtype=bool)
    inner = starts[:, None] + np.arange(1, offset)[None, :]
    left = np.broadcast_to(starts[:, None], inner.shape).ravel()
    right = left + offset
    err = _segment_errors(times, values, inner.ravel(), left, right, rotation, componentwise)
    return np.asarray((err <= tolerance).reshape(inner.shape).all(axis=1))


def optimal_keep(times: np.ndarray, values: np.ndarray, tolerance: float, rotation: bool = False,
                 step: bool = False, componentwise: bool = False, max_work: int = OPTIMAL_WORK,
                 known: int | None = None) -> np.ndarray | None:
    """(K,) bool: the fewest keys (first and last kept) that reproduce every key within ``tolerance``.

    The same error as ``keep_mask`` (angle in degrees, Euclidean distance, or the
    largest component), minimised exactly: a breadth-first search over the
    segments (i, j) that pass, one layer of key counts at a time.  Before a layer
    is expanded, its segments straight to the last key are tried (so a nearly
    straight track, whose segments reach far, stops after a layer or two).  When
    the segments are short (noisy keys) every start is expanded at once instead
    and one pass in key order finds the path; ``known``, the key count of a
    solution at hand (RDP's), of ``FEW_KEYS`` or fewer goes layer by layer at once.
    Segments from a start are tried with growing length until a necessary
    condition fails for every longer one (``_slope_bounds``; STEP: the first key
    off the held value), so the cost is about the sum of reach^2 / 2 interior
    checks over the keys expanded; None when that would pass ``max_work``.
    """
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    k = times.shape[0]
    if k <= 2:
        return np.ones(k, dtype=bool)
    work = 0
    if known is None or known > FEW_KEYS:
        starts, ends, work = _expand(times, values, np.arange(k - 1), tolerance, rotation, step, componentwise,
                                     ALL_STARTS_WORK)
        if work <= ALL_STARTS_WORK:  # short reaches (noisy keys): every segment is known, one pass in key order
            return _shortest_path(k, starts, ends)
    prev = np.full(k, -1)
    seen = np.zeros(k, dtype=bool)
    seen[0] = True
    layer = np.array([0])
    while True:
        done, cost = _reach_end(times, values, layer, tolerance, rotation, step, componentwise)
        work += cost
        if done.any():
            prev[k - 1] = layer[np.argmax(done)]
            break
        starts, ends, cost = _expand(times, values, layer, tolerance, rotation, step, componentwise, max_work - work)
        work += cost
        if work > max_work:
            return None
        fresh = ~seen[ends]
        ends, first = np.unique(ends[fresh], return_index=True)
        prev[ends], seen[ends] = starts[fresh][first], True
        layer = ends
    return _path(prev, k)


def _reach_end(times: np.ndarray, values: np.ndarray, starts: np.ndarray, tolerance: float, rotation: bool,
               step: bool, componentwise: bool) -> tuple[np.ndarray, int]:
    """(S,) bool: one segment from each start to the last key passes; and the keys checked.

    A few spread interior keys are checked first and only the starts they do not
    rule out get every key checked.
    """
    k = times.shape[0]
    ok = np.ones(starts.shape[0], dtype=bool)
    work = 0
    for probe in (8, None):
        idx = np.flatnonzero(ok)
        size = (k - 1 - starts[idx]) - (0 if step else 1)
        if probe is not None:
            size = np.minimum(size, probe)
        seg = np.repeat(np.arange(idx.size), size)
        rank = np.arange(seg.size) - np.repeat(np.cumsum(size) - size, size)
        span = (k - 1 - starts[idx]) - (0 if step else 1)
        off = rank if probe is None else (rank * span[seg]) // np.maximum(size[seg], 1)
        key = starts[idx][seg] + off + (0 if step else 1)
        work += int(seg.size)
        if step:
            err = _step_error(values, starts[idx][seg], key, rotation, componentwise)
        else:
            err = _segment_errors(times, values, key, starts[idx][seg], np.full(seg.size, k - 1), rotation,
                                  componentwise)
        bad = np.zeros(idx.size, dtype=bool)
        np.logical_or.at(bad, seg, err > tolerance)
        ok[idx[bad]] = False
    return ok, work


def _expand(times: np.ndarray, values: np.ndarray, starts: np.ndarray, tolerance: float, rotation: bool,
            step: bool, componentwise: bool, max_work: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Every passing segment from ``starts``: (starts, ends) of the same length, and the interior checks made."""
    k = times.shape[0]
    found_s, found_e = [], []
    alive = starts.copy()
    lo = np.full((alive.size, 1 if rotation else values.shape[1]), -np.inf)
    hi = np.full_like(lo, np.inf)
    work, offset = 0, 1
    while alive.size and work <= max_work:
        ends = alive + offset
        ok = np.ones(alive.size, dtype=bool) if step else \
            _segment_ok(times, values, alive, offset, tolerance, rotation, componentwise)
        work += alive.size * max(offset - 1, 0)
        found_s.append(alive[ok])
        found_e.append(ends[ok])
        # the end key becomes an interior key of every longer segment: tighten, drop the starts that cannot go on
        if step:
            go_on = _step_error(values, alive, ends, rotation, componentwise) <= tolerance
        else:
            a, b = _slope_bounds(times, values, alive, ends, tolerance, rotation)
            lo, hi = np.maximum(lo, a), np.minimum(hi, b)
            go_on = np.all(lo <= hi, axis=1)
        go_on &= ends + 1 < k
        alive, lo, hi = alive[go_on], lo[go_on], hi[go_on]
        offset += 1
    return np.concatenate(found_s), np.concatenate(found_e), work


def _step_error(values: np.ndarray, starts: np.ndarray, keys: np.ndarray, rotation: bool, componentwise: bool) -> np.ndarray:
    """(S,) error of holding the value of key ``starts`` at key ``keys`` (STEP)."""
    if rotation:
        return quat_angle_deg(values[starts], values[keys])
    diff = values[starts] - values[keys]
    result: np.ndarray = np.abs(diff).max(axis=1) if componentwise else np.linalg.norm(diff, axis=1)
    return result


def _shortest_path(k: int, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The fewest keys from 0 to k - 1 over the passing segments (starts[i], ends[i])."""
    order = np.lexsort((starts, ends))
    into = np.split(starts[order], np.searchsorted(ends[order], np.arange(1, k)))
    big = 1 << 62
    count = [1] + [big] * (k - 1)
    prev = [-1] * k
    for j in range(1, k):  # key order: every segment into j starts at a key already settled (plain ints: fast)
        best = min(into[j].tolist(), key=count.__getitem__, default=-1)
        if best >= 0:
            count[j], prev[j] = count[best] + 1, best
    return _path(np.array(prev), k)


def _path(prev: np.ndarray, k: int) -> np.ndarray:
    """(K,) bool keys on the path that ends at k - 1, following ``prev``."""
    keep = np.zeros(k, dtype=bool)
    j = k - 1
    while j >= 0:
        keep[j] = True
        j = prev[j]
    return keep
