"""Foot contacts kept through a retarget: contact phases, planted goals, two-bone leg solve.

A retargeted leg has the target's proportions, so rotations alone let a planted foot slide
(a longer thigh, a hip joint further forward: the ankle lands elsewhere as the knee bends).
Here, during each contact phase of the source foot (low and slow: ``contact_phases``), the
target ankle is made to move exactly as the source ankle does, scaled: its goal is the
scaled source ankle plus the phase's mean horizontal target-minus-source offset, so a foot
that stands still in the mocap stands still on the target, at the source's (scaled) height
above the floor, and a retarget onto the same skeleton (zero offset) changes nothing.  The
goal is blended in and out over ``ramp`` seconds outside each phase (no pop), and an analytic
two-bone solve (hip - knee - ankle, the knee kept on its own side) moves the thigh and shin;
the foot keeps its world rotation.

Arrays are batched over keys K; positions are world space, scene units.  The leg solve here is
the minimal one a retarget needs; joint limits and pole targets belong to a full IK module.
"""

from __future__ import annotations

import numpy as np

from animkit.scene.transforms import quat_normalize, quat_rotate

MIN_PHASE_S = 0.1  # shorter low-and-slow runs are not contacts


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index ranges where ``flags`` (K,) bool is True."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flags.astype(np.int8), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def contact_phases(times: np.ndarray, positions: np.ndarray, floor: float, leg: float,
                   max_height: float = 0.06, max_speed: float = 0.15) -> list[tuple[int, int]]:
    """Key ranges [start, end) where a foot is planted: near its lowest height and nearly still.

    times : (K,) seconds; positions : (K, 3) ankle world positions; floor : floor y; leg : leg
    length (scene units).  A contact starts where the foot is low (height above its own low, the
    2nd percentile of its height above ``floor``, under ``max_height`` legs) and slow (under
    ``max_speed`` legs per second) for ``MIN_PHASE_S``, and lasts while it stays low and under
    twice that speed (hysteresis: mocap noise does not split a contact in two).
    """
    if positions.shape[0] < 3:
        return []
    height = positions[:, 1] - floor
    speed = np.linalg.norm(np.gradient(positions, times, axis=0), axis=1)
    low = (height - np.percentile(height, 2.0)) < max_height * leg
    cores = [(a, b) for a, b in _runs(low & (speed < max_speed * leg)) if times[b - 1] - times[a] >= MIN_PHASE_S]
    starts = np.array([a for a, _ in cores], np.int64)
    phases = []
    for a, b in _runs(low & (speed < 2.0 * max_speed * leg)):  # once per run, not per key
        if np.any((starts >= a) & (starts < b)):
            phases.append((a, b))
    return phases


def phase_weights(times: np.ndarray, phases: list[tuple[int, int]], ramp: float) -> np.ndarray:
    """(K, P) blend weight of each phase: 1 inside it, a smoothstep to 0 over ``ramp`` seconds outside.

    Where phases' ramps overlap the weights are scaled to sum to at most 1.
    """
    w = np.zeros((times.shape[0], len(phases)))
    for p, (a, b) in enumerate(phases):  # once per phase, vectorised over keys
        before = (times[a] - times) / max(ramp, 1e-12)
        after = (times - times[b - 1]) / max(ramp, 1e-12)
        u = np.clip(1.0 - np.maximum(before, after), 0.0, 1.0)
        w[:, p] = u * u * (3.0 - 2.0 * u)
    total = w.sum(axis=1, keepdims=True)
    result: np.ndarray = w / np.maximum(total, 1.0)
    return result


def planted_goals(unlocked: np.ndarray, reference: np.ndarray, phases: list[tuple[int, int]],
                  weights: np.ndarray) -> np.ndarray:
    """(K, 3) ankle goals: ``reference`` + an offset that is constant within each phase.

    unlocked : (K, 3) the retargeted ankle; reference : (K, 3) the scaled source ankle.  Inside a
    phase the offset is the phase's mean horizontal ``unlocked - reference`` and no vertical
    offset (a planted ankle stands at the scaled source height above the floor, whatever the
    target's leg proportions did to it); ``weights`` (K, P) blend it towards the unlocked offset
    outside.
    """
    error = unlocked - reference
    means = np.array([error[a:b].mean(axis=0) * (1.0, 0.0, 1.0) for a, b in phases]).reshape(len(phases), 3)
    held = weights.sum(axis=1, keepdims=True)
    result: np.ndarray = reference + (1.0 - held) * error + weights @ means
    return result


def arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4) smallest rotations taking directions ``a`` onto ``b`` (..., 3); half a turn when opposite."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    c = np.sum(a * b, axis=-1, keepdims=True)
    axis = np.cross(a, b)
    side = np.cross(a, np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    opposite = c < -1.0 + 1e-12
    q = np.where(opposite, np.concatenate([side, np.zeros_like(c)], axis=-1), np.concatenate([axis, 1.0 + c], axis=-1))
    return quat_normalize(q)


def two_bone(hip: np.ndarray, knee: np.ndarray, ankle: np.ndarray, goal: np.ndarray,
             pole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World rotation deltas (thigh, shin), each (K, 4), that put the ankle at ``goal``.

    hip, knee, ankle, goal : (K, 3); pole : (K, 3) the bend direction used where the leg is
    straight (else the knee stays on its own side of the hip-ankle line: a knee never flips).  Bone lengths are kept; a goal out
    of reach straightens the leg towards it.  Apply as thigh' = d1 thigh, shin' = d2 d1 shin.
    """
    upper, lower = knee - hip, ankle - knee
    a = np.linalg.norm(upper, axis=-1, keepdims=True)
    b = np.linalg.norm(lower, axis=-1, keepdims=True)
    reach = goal - hip
    u = reach / np.maximum(np.linalg.norm(reach, axis=-1, keepdims=True), 1e-300)
    d = np.clip(np.linalg.norm(reach, axis=-1, keepdims=True), np.abs(a - b), a + b)
    line = (ankle - hip) / np.maximum(np.linalg.norm(ankle - hip, axis=-1, keepdims=True), 1e-300)
    bend = upper - np.sum(upper * line, axis=-1, keepdims=True) * line  # the knee's side of its own leg line
    flat = np.linalg.norm(bend, axis=-1, keepdims=True) < 1e-6 * a
    bend = np.where(flat, pole, bend)
    bend = bend - np.sum(bend * u, axis=-1, keepdims=True) * u  # the same side, square to the new line
    p = bend / np.maximum(np.linalg.norm(bend, axis=-1, keepdims=True), 1e-300)
    cos = np.clip((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0)
    knee2 = hip + a * (cos * u + np.sqrt(1.0 - cos * cos) * p)
    d1 = arc(upper, knee2 - hip)
    d2 = arc(quat_rotate(d1, lower), hip + d * u - knee2)
    return d1, d2
