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


def _alpha(times: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(K,) position of every key inside its kept segment [times[left], times[right]] (0 when empty)."""
    span = times[right] - times[left]
    return np.where(span > 0, (times - times[left]) / np.where(span > 0, span, 1.0), 0.0)


def _errors(times: np.ndarray, values: np.ndarray, left: np.ndarray, right: np.ndarray, rotation: bool,
            step: bool, componentwise: bool = False) -> np.ndarray:
    """Error at every key when rebuilt from the kept keys left[k] .. right[k] around it."""
    if step:
        approx = values[left]
    else:
        alpha = _alpha(times, left, right)
        if rotation:
            approx = slerp(values[left], values[right], alpha)
        else:
            approx = values[left] + (values[right] - values[left]) * alpha[:, None]
    if rotation:
        dot = np.abs(np.sum(approx * values, axis=1))
        return np.degrees(2.0 * np.arccos(np.clip(dot, -1.0, 1.0)))
    return np.abs(approx - values).max(axis=1) if componentwise else np.linalg.norm(approx - values, axis=1)


def _one_hot_errors(times: np.ndarray, frames: np.ndarray, left: np.ndarray, right: np.ndarray, step: bool,
                    componentwise: bool) -> np.ndarray:
    """``_errors`` of one-hot weights (key k = 1 at target frames[k]) without the (K, M) matrix.

    The difference approx - value is zero except at the targets of the two kept
    keys and of the key itself; each of those three is computed with the same
    arithmetic as the dense form (v_l + (v_r - v_l) a - v_k), so the numbers match.
    """
    fl, fr, fk = frames[left], frames[right], frames
    a = np.zeros(times.shape[0]) if step else _alpha(times, left, right)

    def diff(p: np.ndarray) -> np.ndarray:
        vl, vr, vk = (fl == p).astype(np.float64), (fr == p).astype(np.float64), (fk == p).astype(np.float64)
        return vl + (vr - vl) * a - vk

    dl, dr, dk = diff(fl), diff(fr), diff(fk)
    if componentwise:
        return np.maximum(np.maximum(np.abs(dl), np.abs(dr)), np.abs(dk))
    return np.sqrt(dl * dl + np.where(fr != fl, dr * dr, 0.0) + np.where((fk != fl) & (fk != fr), dk * dk, 0.0))


ErrorFn = Callable[[np.ndarray, np.ndarray, bool], np.ndarray]  # (left, right, step) -> (K,) errors


def keep_mask(times: np.ndarray, values: np.ndarray, tolerance: float, rotation: bool = False,
              step: bool = False, componentwise: bool = False) -> np.ndarray:
    """(K,) bool: the keys to keep so that every key is reproduced within ``tolerance``.

    The error is the rotation angle in degrees (``rotation``), the largest component
    difference (``componentwise``, for morph weights) or the Euclidean distance.
    """
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    return _keep(times.shape[0], lambda lo, hi, st: _errors(times, values, lo, hi, rotation, st, componentwise),
                 tolerance, step)


def one_hot_keep_mask(times: np.ndarray, frames: np.ndarray, tolerance: float, step: bool = False,
                      componentwise: bool = True) -> np.ndarray:
    """``keep_mask`` of one-hot weights given as the (K,) target of each key (``Sampler.frames``)."""
    times = np.asarray(times, dtype=np.float64)
    frames = np.asarray(frames)
    return _keep(times.shape[0], lambda lo, hi, st: _one_hot_errors(times, frames, lo, hi, st, componentwise),
                 tolerance, step)


def _keep(k: int, errors: ErrorFn, tolerance: float, step: bool) -> np.ndarray:
    """The reduction loop over K keys, given the error of every key for kept neighbours (left, right)."""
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
        seg = np.clip(np.searchsorted(kept, np.arange(k), side="right") - 1, 0, len(kept) - 2) if len(kept) > 1 else None
        if seg is None:
            return keep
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
