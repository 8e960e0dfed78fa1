"""A Model's cubic / linear FBX curves baked into glTF CUBICSPLINE T R S keys within a tolerance.

The FBX local matrix of Euler curves (``transform``) is not a polynomial in time, so some
resampling is needed; LINEAR keys converge as O(h^2) and need hundreds of keys a second for a
spin.  Here every key carries the truth's value *and* its time derivative (glTF in- / out-tangents),
and a Hermite segment whose ends match value and slope converges as O(h^4): far fewer keys for the
same tolerance.  What is checked is what a player does: component-wise Hermite of the translation,
the scale and the xyzw quaternion, the quaternion then normalised (glTF's rule; three.js and
Blender play it so, as does ``animkit.anim.sampling``).

Used for a Model with one layer whose curves have a cubic segment and no constant one (``eligible``).
Keys: the window's ends and the curves' key times inside it (the truth is smooth between those).  Derivatives: second-order
one-sided differences inside the segment on each side of a key, with a step of 1/1024 of that
segment (truncation ~ (h / 1024)^2 f''' / 3, far below the tolerance; a key where the curves'
slopes jump gets its left and right derivatives as in- and out-tangents).  Refinement: every new
segment is probed at its quarter points; where the played matrix is more than ``tolerance`` from the
truth (rotation / scale entries; translation relative to the largest translation, as
``collada.animation.bake_node`` measures it) the segment is cut into ``(err / tolerance)^(1/4)``
equal pieces (Hermite's error falls as h^4; 20 % more, 2 to ``MAX_PIECES``), so that one or two
rounds mostly suffice, up to ``MAX_ROUNDS`` rounds and ``MAX_KEYS`` keys (16 times the starting keys
if more); segments shorter than ``MIN_SEGMENT`` are not cut.  One ``local`` call a round: the new
keys with their difference stencils and the probes of the segments beside them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from animkit.io.collada.animation import MAX_KEYS, MIN_SEGMENT, matrix_error
from animkit.scene.transforms import compose, decompose, norm

MAX_ROUNDS = 8
MAX_PIECES = 64  # a bad segment is cut into at most this many pieces a round
STEP = 1.0 / 1024.0  # difference step, as a fraction of the segment beside the key
QUARTERS = np.array([0.25, 0.5, 0.75])
_OFFSETS = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])  # stencil points, in steps


def eligible(modes: list[np.ndarray]) -> bool:
    """Whether some segment is cubic and every segment of every curve linear or cubic (mode 2 or 1; the last
    key's mode is unused).  Linear curves alone keep ``bake_node``'s LINEAR keys (exact for a translation)."""
    inner = np.concatenate([m[:-1] for m in modes]) if modes else np.zeros(0, np.int64)
    return bool((inner == 2).any()) and bool(((inner == 1) | (inner == 2)).all())


def window_times(times: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    """The window's ends and the key times strictly inside it (one key when the window is empty)."""
    start, end = window[0], max(window[1], window[0])
    inside = times[(times > start) & (times < end)]
    return np.concatenate([[start], inside, [end]]) if end > start else np.array([start])


def _steps(times: np.ndarray, job: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K,) difference steps left and right of each key: ``STEP`` of the segment on that side (of its own job's
    keys; the segment on the other side at a job's first and last key; 1 for a job of one key)."""
    n = times.shape[0]
    span = np.diff(times)
    inside = job[1:] == job[:-1]
    left, right = np.ones(n), np.ones(n)
    left[1:] = np.where(inside, span, np.nan)
    right[:-1] = np.where(inside, span, np.nan)
    left[0] = right[-1] = np.nan
    left = np.where(np.isnan(left), right, left)
    right = np.where(np.isnan(right), left, right)
    alone = np.isnan(left)
    return np.where(alone, 1.0, left * STEP), np.where(alone, 1.0, right * STEP)


def _stencils(at: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(K, 5) times t - 2dl, t - dl, t, t + dr, t + 2dr."""
    points: np.ndarray = at[:, None] + _OFFSETS * np.where(_OFFSETS < 0, left[:, None], right[:, None])
    return points


def _keys(local: np.ndarray, left_step: np.ndarray, right_step: np.ndarray) -> tuple[np.ndarray, ...]:
    """(value, left derivative, right derivative) of T, R, S in turn, from (K, 5, 4, 4) stencil matrices;
    the stencil's quaternions are aligned to the key's sign first."""
    t, r, s = decompose(local)
    r = r * np.where(np.einsum("kpi,ki->kp", r, r[:, 2]) < 0, -1.0, 1.0)[..., None]
    dl, dr = left_step[:, None], right_step[:, None]
    out: list[np.ndarray] = []
    for f in (t, r, s):
        out += [f[:, 2], (3 * f[:, 2] - 4 * f[:, 1] + f[:, 0]) / (2 * dl), (-3 * f[:, 2] + 4 * f[:, 3] - f[:, 4]) / (2 * dr)]
    return tuple(out)


def _played(times: np.ndarray, keys: tuple[np.ndarray, ...], seg: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(P, 4, 4) what a glTF player plays at fraction ``u`` of segments ``seg`` (normalised quaternion)."""
    h = (times[seg + 1] - times[seg])[:, None]
    uu = u[:, None]
    u2, u3 = uu * uu, uu * uu * uu
    b = (2 * u3 - 3 * u2 + 1, (u3 - 2 * u2 + uu) * h, -2 * u3 + 3 * u2, (u3 - u2) * h)
    parts = []
    for v, left, right in (keys[0:3], keys[3:6], keys[6:9]):
        parts.append(b[0] * v[seg] + b[1] * right[seg] + b[2] * v[seg + 1] + b[3] * left[seg + 1])
    q = parts[1] / norm(parts[1], axis=1, keepdims=True)
    return compose(parts[0], q, parts[2])


Baked = tuple[np.ndarray, list[tuple[np.ndarray, ...]], int]
"""(times, [(values, in_tangents, out_tangents) of T, R, S], keys added) of one baked track."""


def bake_cubic(local: Callable[[np.ndarray], np.ndarray], times: np.ndarray, tolerance: float) -> Baked:
    """``bake_cubic_many`` of one track ``local(t) -> (n, 4, 4)``."""
    return bake_cubic_many(lambda job, t: local(t), [times], tolerance)[0]


def bake_cubic_many(local: Callable[[np.ndarray, np.ndarray], np.ndarray], starts: list[np.ndarray],
                    tolerance: float) -> list[Baked]:
    """The bakes of many tracks at once from their key ``starts`` (each strictly increasing; the truth smooth
    between them): ``local(job, t) -> (n, 4, 4)`` is track ``job[i]``'s matrix at ``t[i]``.  One refinement loop for
    all: each round probes every track's new segments in one ``local`` call; a track stops (as it would alone)
    when none of its segments is over ``tolerance`` or its cuts would pass its key budget."""
    count = np.array([s.shape[0] for s in starts], np.int64)
    job = np.repeat(np.arange(count.shape[0]), count)
    times = np.concatenate(starts).astype(np.float64, copy=False)
    budget = np.maximum(MAX_KEYS, 16 * count)
    done = count <= 1
    fresh = job[1:] == job[:-1]
    keys, truth = _evaluate(local, times, job, *_steps(times, job), times, job, fresh)
    for _ in range(MAX_ROUNDS):
        if done.all():
            break
        seg = np.flatnonzero(fresh)
        seg_job = job[seg]
        span = times[seg + 1] - times[seg]
        first = np.concatenate([[0], np.cumsum(count)[:-1]])
        big = np.maximum.reduceat(np.abs(keys[0]).max(axis=1, initial=0.0), first) if times.size else np.zeros(0)
        scale = np.maximum(1.0, big)[np.repeat(seg_job, 3)]
        played = _played(times, keys, np.repeat(seg, 3), np.tile(QUARTERS, seg.size))
        err = matrix_error(truth, played, scale).reshape(-1, 3).max(axis=1, initial=0.0)
        bad = (err > tolerance) & (span > MIN_SEGMENT)
        pieces = _pieces(err, tolerance)
        extra = np.bincount(seg_job[bad], weights=(pieces - 1)[bad], minlength=count.shape[0])
        done |= (np.bincount(seg_job[bad], minlength=count.shape[0]) == 0) | (count + extra > budget)
        bad &= ~done[seg_job]
        if not bad.any():
            break
        pieces = pieces[bad]
        at = np.repeat(times[seg[bad]], pieces - 1) + np.repeat(span[bad] / pieces, pieces - 1) * _ranks(pieces)
        at_job = np.repeat(seg_job[bad], pieces - 1)
        step = np.repeat(span[bad] / pieces * STEP, pieces - 1)
        order = np.lexsort((np.concatenate([times, at]), np.concatenate([job, at_job])))
        known = times.shape[0]
        times, job = np.concatenate([times, at])[order], np.concatenate([job, at_job])[order]
        count = np.bincount(job, minlength=count.shape[0])
        added = order >= known
        fresh = (added[:-1] | added[1:]) & (job[1:] == job[:-1])
        new, truth = _evaluate(local, at, at_job, step, step, times, job, fresh)
        keys = tuple(np.concatenate([old, add])[order] for old, add in zip(keys, new, strict=True))
        keys = _continuous(keys, job)
    bounds = np.concatenate([[0], np.cumsum(count)]).tolist()
    out: list[Baked] = []
    for j, start in enumerate(starts):
        a, b = bounds[j], bounds[j + 1]
        mine = [k[a:b] for k in keys]
        out.append((times[a:b], [tuple(mine[0:3]), tuple(mine[3:6]), tuple(mine[6:9])], int(b - a - start.shape[0])))
    return out


def _evaluate(local: Callable[[np.ndarray, np.ndarray], np.ndarray], at: np.ndarray, at_job: np.ndarray,
              left: np.ndarray, right: np.ndarray, times: np.ndarray, job: np.ndarray, fresh: np.ndarray
              ) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """(the keys at ``at`` (of tracks ``at_job``) with their derivatives, the truth at the quarter points of the
    ``fresh`` segments of ``times``): one ``local`` call for both."""
    seg = np.flatnonzero(fresh)
    probes = (times[seg, None] + (times[seg + 1] - times[seg])[:, None] * QUARTERS).reshape(-1)
    both = local(np.concatenate([np.repeat(at_job, 5), np.repeat(job[seg], 3)]),
                 np.concatenate([_stencils(at, left, right).reshape(-1), probes]))
    cut = 5 * at.shape[0]
    return _continuous(_keys(both[:cut].reshape(-1, 5, 4, 4), left, right), at_job), both[cut:]


def _pieces(err: np.ndarray, tolerance: float) -> np.ndarray:
    """Into how many equal pieces to cut a segment whose Hermite error is ``err``: the error falls as h^4,
    so (err / tolerance)^(1/4) pieces, 20 % more for safety, at least 2 and at most ``MAX_PIECES``."""
    want = np.ceil(1.2 * (np.maximum(err, tolerance) / tolerance) ** 0.25)
    want = np.where(np.isnan(want), 2.0, want)  # an infinite error is clipped to MAX_PIECES below
    pieces: np.ndarray = np.clip(want, 2, MAX_PIECES).astype(np.int64)
    return pieces


def _ranks(pieces: np.ndarray) -> np.ndarray:
    """1 .. n - 1 for each n of ``pieces``, concatenated."""
    total = int((pieces - 1).sum())
    first = np.repeat(np.cumsum(pieces - 1) - (pieces - 1), pieces - 1)
    ranks: np.ndarray = (np.arange(total) - first + 1).astype(np.float64)
    return ranks


def _continuous(keys: tuple[np.ndarray, ...], job: np.ndarray) -> tuple[np.ndarray, ...]:
    """The keys with quaternions (and their derivatives) flipped so that neighbours of one job share a hemisphere
    (each job's first key keeps its sign, as ``continuous`` keeps the first)."""
    r = keys[3]
    flip = np.zeros(r.shape[0], np.int64)
    if r.shape[0] > 1:
        flip[1:] = (np.einsum("ij,ij->i", r[1:], r[:-1]) < 0) & (job[1:] == job[:-1])
    flips = np.cumsum(flip)
    first = np.searchsorted(job, job)  # the first key of each key's job (job sorted)
    sign = np.where((flips - flips[first]) % 2 == 1, -1.0, 1.0)[:, None]
    return (*keys[:3], r * sign, keys[4] * sign, keys[5] * sign, *keys[6:])
