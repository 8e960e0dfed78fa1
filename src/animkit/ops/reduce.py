"""Keyframe reduction under an error bound.

``reduce_animation(anim, translation_tol, rotation_tol_deg, scale_tol, weights_tol)``
drops the keys of LINEAR and STEP samplers that interpolation of the remaining
keys reproduces within the bound, measured at every original key time:
Euclidean distance for translation and scale, the rotation angle between the
original and the slerped quaternion for rotations, the largest absolute
difference for morph weights.  CUBICSPLINE and TCB samplers are kept as they
are (their tangents would change meaning).  The first and last keys always stay.

Method: Ramer-Douglas-Peucker on key indices, vectorised over all segments at
once: each pass interpolates every interior key from its segment's end keys,
and splits every segment whose worst key is out of bounds at that key.
"""

from __future__ import annotations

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


def _errors(times: np.ndarray, values: np.ndarray, left: np.ndarray, right: np.ndarray, rotation: bool,
            step: bool, componentwise: bool = False) -> np.ndarray:
    """Error at every key when rebuilt from the kept keys left[k] .. right[k] around it."""
    if step:
        approx = values[left]
    else:
        span = times[right] - times[left]
        alpha = np.where(span > 0, (times - times[left]) / np.where(span > 0, span, 1.0), 0.0)
        if rotation:
            approx = slerp(values[left], values[right], alpha)
        else:
            approx = values[left] + (values[right] - values[left]) * alpha[:, None]
    if rotation:
        dot = np.abs(np.sum(approx * values, axis=1))
        return np.degrees(2.0 * np.arccos(np.clip(dot, -1.0, 1.0)))
    return np.abs(approx - values).max(axis=1) if componentwise else np.linalg.norm(approx - values, axis=1)


def keep_mask(times: np.ndarray, values: np.ndarray, tolerance: float, rotation: bool = False,
              step: bool = False, componentwise: bool = False) -> np.ndarray:
    """(K,) bool: the keys to keep so that every key is reproduced within ``tolerance``.

    The error is the rotation angle in degrees (``rotation``), the largest component
    difference (``componentwise``, for morph weights) or the Euclidean distance.
    """
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    k = times.shape[0]
    keep = np.zeros(k, dtype=bool)
    if k == 0:
        return keep
    keep[[0, k - 1]] = True
    if step:  # a STEP key is needed exactly where the value changes by more than the tolerance
        left = np.arange(k)
        while True:
            kept = np.flatnonzero(keep)
            left = kept[np.searchsorted(kept, np.arange(k), side="right") - 1]
            err = _errors(times, values, left, left, rotation, True, componentwise)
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
        err = _errors(times, values, left, right, rotation, False, componentwise)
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
    """A new sampler with only the keys needed within ``tolerance`` (CUBICSPLINE unchanged)."""
    if sampler.interpolation not in ("LINEAR", "STEP") or sampler.num_keys <= 2:
        return sampler  # spline keys (CUBICSPLINE, TCB) carry tangents that would change meaning
    mask = keep_mask(sampler.times, sampler.values, tolerance, rotation, sampler.interpolation == "STEP", componentwise)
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
