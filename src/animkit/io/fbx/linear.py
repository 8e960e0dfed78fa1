"""``collada.animation.bake_node`` for many FBX Models at once: the same LINEAR / STEP keys, each round's
truths of every Model from one ``local`` call.

Per Model (a job): the union of its curves' key times; all STEP or one key: the local matrices there, decomposed
(STEP keys when more than one).  Else up to ``MAX_REFINE`` rounds: every segment not probed yet is probed at
its quarter points and compared (``matrix_error``, translation over the Model's largest translation) with the
lerp / slerp of its keys; a job stops when none is more than ``tolerance`` away (or its keys would pass
``max(MAX_KEYS, 16 x its own)``), else the probes of its bad segments become keys.  The segment of each probe
is the one it was made in (or the next, where it rounds onto the segment's end: the interval search
``anim.sampling.segments`` makes), so that no search over keys is needed; every number is computed by the
operations ``bake_node`` applies, element by element.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from animkit.io.collada.animation import MAX_KEYS, MAX_REFINE, MIN_SEGMENT, continuous, continuous_runs, matrix_error
from animkit.scene.model import Interpolation
from animkit.scene.transforms import compose, decompose

Bake = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Interpolation, int]
"""(times, translations, rotations xyzw, scales, interpolation, keys added), as ``bake_node`` returns them."""

_QUARTERS = np.array([0.25, 0.5, 0.75])


def bake_linear_many(local: Callable[[np.ndarray, np.ndarray], np.ndarray], starts: list[np.ndarray],
                     steps: list[bool], tolerance: float) -> list[Bake]:
    """``bake_node`` of each job: ``starts[j]`` its union key times (strictly increasing), ``steps[j]`` whether
    every curve is STEP; ``local(job, t)`` the (n, 4, 4) local matrix of job ``job[i]`` at ``t[i]``."""
    n = len(starts)
    if n == 0:
        return []
    counts = [x.shape[0] for x in starts]
    job = np.repeat(np.arange(n), counts)
    t0, r0, s0 = decompose(local(job, np.concatenate(starts)))
    bounds = np.cumsum([0, *counts]).tolist()
    out: list[Bake | None] = [None] * n
    live: list[int] = []
    for j in range(n):
        a, b = bounds[j], bounds[j + 1]
        if steps[j] or counts[j] < 2:
            out[j] = (starts[j], t0[a:b], continuous(r0[a:b]), s0[a:b], "STEP" if counts[j] > 1 else "LINEAR", 0)
        else:
            live.append(j)
    state: dict[int, tuple[np.ndarray, ...]] = {}
    for j in live:
        a, b = bounds[j], bounds[j + 1]
        state[j] = (starts[j], t0[a:b], r0[a:b], s0[a:b], np.ones(counts[j] - 1, bool))
    for _ in range(MAX_REFINE):
        if not live:
            break
        stopped, merged = _round(local, live, state, counts, tolerance)
        for j, r in stopped.items():
            times, t, _, s, _ = state[j]
            out[j] = (times, t, r, s, "LINEAR", times.shape[0] - counts[j])
        state.update(merged)
        live = [j for j in live if j not in stopped]
    for j in live:  # every round added keys
        times, t, r_raw, s, _ = state[j]
        out[j] = (times, t, continuous(r_raw), s, "LINEAR", times.shape[0] - counts[j])
    return [b for b in out if b is not None]


def _round(local: Callable[[np.ndarray, np.ndarray], np.ndarray], live: list[int],
           state: dict[int, tuple[np.ndarray, ...]], counts: list[int], tolerance: float
           ) -> tuple[dict[int, np.ndarray], dict[int, tuple[np.ndarray, ...]]]:
    """One refinement round of the ``live`` jobs: (the continuous rotations of those that stop, by job; the new
    (times, T, R raw, S, fresh) of the others)."""
    from animkit.anim.sampling import slerp  # lazy: loading a file does not load the runtime
    rows = [state[j] for j in live]
    sizes = [x[0].shape[0] for x in rows]
    times = np.concatenate([x[0] for x in rows])
    t = np.concatenate([x[1] for x in rows])
    r = continuous_runs(np.concatenate([x[2] for x in rows]), sizes)
    s = np.concatenate([x[3] for x in rows])
    first = np.cumsum(sizes) - np.asarray(sizes)
    last = first + np.asarray(sizes) - 1
    fresh = np.zeros(times.shape[0], bool)  # by a segment's first key; a job's last key starts none
    for x, a in zip(rows, first.tolist(), strict=True):
        fresh[a:a + x[4].shape[0]] = x[4]
    seg = np.flatnonzero(fresh)
    seg_job = np.repeat(np.arange(len(live)), np.add.reduceat(fresh.astype(np.int64), first)) if seg.size else seg
    span = times[seg + 1] - times[seg]
    probes = (times[seg, None] + span[:, None] * _QUARTERS).reshape(-1)
    probe_job = np.repeat(seg_job, 3)
    truth = local(np.asarray(live, np.int64)[probe_job], probes)
    # anim.sampling.segments over each job's keys: a probe lies in its segment, or on its end key
    i0 = np.repeat(seg, 3)
    i0 = i0 + (probes >= times[i0 + 1])
    i1 = np.minimum(i0 + 1, last[probe_job])
    dt = times[i1] - times[i0]
    safe = np.where(dt > 0, dt, 1.0)
    alpha = np.clip((probes - times[i0]) / safe, 0.0, 1.0)
    alpha = np.where(dt > 0, alpha, 0.0)
    w = alpha[:, None]
    approx = compose(t[i0] * (1 - w) + t[i1] * w, slerp(r[i0], r[i1], alpha), s[i0] * (1 - w) + s[i1] * w)
    top = np.maximum.reduceat(np.abs(t).max(axis=1), first)  # each job's largest translation (NaN stays)
    scale = np.where(top > 1.0, top, 1.0)  # max(1.0, top), as Python's max picks it
    err = matrix_error(truth, approx, scale[probe_job]).reshape(-1, 3)
    bad = (err.max(axis=1, initial=0.0) > tolerance) & (span > MIN_SEGMENT)
    nbad = np.bincount(seg_job[bad], minlength=len(live)).tolist() if seg.size else [0] * len(live)
    stopped: dict[int, np.ndarray] = {}
    merged: dict[int, tuple[np.ndarray, ...]] = {}
    go = []
    for k, j in enumerate(live):
        if not nbad[k] or sizes[k] + 3 * nbad[k] > max(MAX_KEYS, 16 * counts[j]):
            stopped[j] = r[first[k]:last[k] + 1]
        else:
            go.append(k)
    if go:
        pick = np.repeat(bad, 3) & np.isin(probe_job, go)
        nt, nr, ns = decompose(truth[pick])
        picked_job = probe_job[pick]
        new_probes = probes[pick]
        for k in go:
            mine = np.flatnonzero(picked_job == k)
            known = sizes[k]
            old = rows[k]
            keys, at = np.unique(np.concatenate([old[0], new_probes[mine]]), return_index=True)
            tt, rr, ss = (np.concatenate([o, x[mine]])[at] for o, x in ((old[1], nt), (old[2], nr), (old[3], ns)))
            added = at >= known
            merged[live[k]] = (keys, tt, rr, ss, added[:-1] | added[1:])
    return stopped, merged
