"""Inverse kinematics: analytic two-bone IK, aim (look-at) and a FABRIK chain, batched over leading axes.

The solvers read world-space joint matrices (..., 4, 4) as ``plan.world(pose)`` or ``Player.pose``
gives them (column vectors, a rotation times a uniform scale) and return **local corrections**:
unit quaternions (..., 4) xyzw to multiply onto each joint's local rotation,
``rotation[..., j] = quat_mul(rotation[..., j], correction)`` (``apply_corrections``), after which
``plan.world(pose)`` gives the solved pose.  So IK composes with sampling and blending, as in
ozz-animation's IKTwoBoneJob / IKAimJob (docs: techniques.md, section 3).  Every leading axis is a
batch axis (characters, legs, times); nothing loops in Python over it.

- ``two_bone_ik``: hip-knee-ankle or shoulder-elbow-wrist.  The mid joint is placed by the law of
  cosines on the side the ``pole`` points to, so its interior angle stays in [0, pi]: the limb is
  never bent backwards (a knee never hyperextends) and a target out of reach gives the straight
  limb pointing at it.  The three joints need only be ancestors of one another.
- ``aim``: turn one joint so a local axis points at a target, a local up axis toward a pole.
- ``fabrik``: positions of a chain of any length (Aristidou and Lasenby's forward and backward
  passes), then ``chain_corrections`` turns them into local rotations.

``weight`` in [0, 1] scales every correction from the identity along the short arc (slerp), so a
solver fades in and out smoothly.  Corrections assume the joints' world scale is uniform.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from animkit.scene.transforms import cross3, matrix3_to_quat, quat_conjugate, quat_mul, quat_normalize, quat_rotate

EPS = 1e-12


# -- vectors and rotations ------------------------------------------------------------------------


def normalize(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit vectors, lengths) of (..., 3) vectors; a zero vector stays zero."""
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1)
    return v / np.where(n > EPS, n, 1.0)[..., None], n


def perpendicular(v: np.ndarray) -> np.ndarray:
    """(..., 3) unit vectors perpendicular to ``v``: v crossed with its smallest coordinate axis."""
    v = np.asarray(v, dtype=np.float64)
    axis = np.eye(3)[np.argmin(np.abs(v), axis=-1)]
    return normalize(cross3(v, axis))[0]


def _reject(v: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The part of ``v`` perpendicular to the unit ``axis``, normalised, and its length."""
    return normalize(v - np.sum(v * axis, axis=-1, keepdims=True) * axis)


def shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4) rotation taking direction ``a`` onto direction ``b`` (..., 3) along the short arc.

    Antiparallel directions give a half turn about an axis perpendicular to ``a``.
    """
    a, _ = normalize(a)
    b, _ = normalize(b)
    c = np.sum(a * b, axis=-1, keepdims=True)
    q = np.concatenate([cross3(a, b), 1.0 + c], axis=-1)
    flip = c[..., 0] < -1.0 + 1e-12
    if np.any(flip):
        q = np.where(flip[..., None], np.concatenate([perpendicular(a), np.zeros_like(c)], -1), q)
    return quat_normalize(q)


def frame_rotation(a1: np.ndarray, a2: np.ndarray, b1: np.ndarray, b2: np.ndarray) -> np.ndarray:
    """(..., 4) rotation taking direction ``a1`` exactly onto ``b1`` and ``a2`` as near ``b2`` as it can.

    The frames (a1, a2 made perpendicular to a1) and (b1, b2 likewise) are mapped onto each other;
    where a2 or b2 is parallel to its first axis the result is ``shortest_arc(a1, b1)``.
    """
    a1, _ = normalize(a1)
    b1, _ = normalize(b1)
    arc = shortest_arc(a1, b1)
    a2, na = _reject(np.broadcast_to(a2, a1.shape), a1)
    b2, nb = _reject(np.broadcast_to(b2, b1.shape), b1)
    bad = (na < 1e-9) | (nb < 1e-9)
    a2 = np.where(bad[..., None], perpendicular(a1), a2)
    b2 = np.where(bad[..., None], quat_rotate(arc, a2), b2)
    fa = np.stack([a1, a2, cross3(a1, a2)], axis=-1)  # columns
    fb = np.stack([b1, b2, cross3(b1, b2)], axis=-1)
    return matrix3_to_quat(fb @ np.swapaxes(fa, -1, -2))


def scale_rotation(q: np.ndarray, weight: np.ndarray | float) -> np.ndarray:
    """(..., 4) ``q`` to the power ``weight``: the identity at 0, ``q`` at 1, along the short arc."""
    q = np.asarray(q, dtype=np.float64)
    q = np.where(q[..., 3:4] < 0, -q, q)
    w = np.asarray(weight, dtype=np.float64)[..., None]
    s = np.linalg.norm(q[..., :3], axis=-1, keepdims=True)
    half = np.arctan2(s, q[..., 3:4])
    axis = q[..., :3] / np.where(s > EPS, s, 1.0)
    return np.concatenate([axis * np.sin(w * half), np.cos(w * half)], axis=-1)


def world_rotations(world: np.ndarray) -> np.ndarray:
    """(..., 4) rotation part of (..., 4, 4) world matrices (columns normalised: uniform scale removed)."""
    m = np.asarray(world, dtype=np.float64)[..., :3, :3]
    return matrix3_to_quat(m / np.linalg.norm(m, axis=-2, keepdims=True))


def local_correction(rotation: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """(..., 4) correction in a joint's own frame equal to the world-space turn ``delta`` (r^-1 d r).

    rotation : (..., 4) the joint's world rotation; ``quat_mul(local, correction)`` then turns
    the joint and its children by ``delta`` about the joint.
    """
    return quat_mul(quat_conjugate(rotation), quat_mul(delta, rotation))


def apply_corrections(rotation: np.ndarray, joints: np.ndarray, corrections: np.ndarray) -> np.ndarray:
    """A copy of local ``rotation`` (..., N, 4) with ``corrections`` (..., J, 4) multiplied onto ``joints`` (J,)."""
    out = np.array(rotation, dtype=np.float64, copy=True)
    joints = np.asarray(joints, dtype=np.int64)
    out[..., joints, :] = quat_normalize(quat_mul(out[..., joints, :], corrections))
    return out


def joint_angle(start: np.ndarray, mid: np.ndarray, end: np.ndarray, axis: np.ndarray | None = None) -> np.ndarray:
    """Interior angle at ``mid`` (radians) of the limb start-mid-end, points (..., 3).

    pi is a straight limb.  With the joint's hinge ``axis`` (..., 3, world space; a positive turn
    about it bends the joint) the angle is signed: above pi means bent backwards (hyperextended).
    """
    u = np.asarray(mid, np.float64) - np.asarray(start, np.float64)
    v = np.asarray(end, np.float64) - np.asarray(mid, np.float64)
    cross = cross3(u, v)
    sin = np.linalg.norm(cross, axis=-1)
    if axis is not None:
        sin = np.sum(cross * normalize(axis)[0], axis=-1)
        scale = np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1)
        sin = np.where(np.abs(sin) <= 1e-12 * scale, 0.0, sin)  # straight to rounding: exactly pi, not pi + 4e-16
    result: np.ndarray = np.pi - np.arctan2(sin, np.sum(u * v, axis=-1))
    return result


# -- two-bone IK ----------------------------------------------------------------------------------


@dataclass
class TwoBoneIK:
    """Result of ``two_bone_ik``; every array has the batch shape (...) of the inputs.

    start_correction, mid_correction : (..., 4) local corrections of the start and mid joints;
    start_delta : (..., 4) world-space turn of the start joint (about it); mid_delta : (..., 4) the
    whole world-space turn of the mid joint and its children (their world rotation becomes
    ``quat_mul(mid_delta, rotation)``); mid, end : (..., 3) where those joints end up; reached : (...)
    bool, the target was within [|upper - lower|, upper + lower] of the start joint.
    """

    start_correction: np.ndarray
    mid_correction: np.ndarray
    start_delta: np.ndarray
    mid_delta: np.ndarray
    mid: np.ndarray
    end: np.ndarray
    reached: np.ndarray


def _bend_plane(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, to_target: np.ndarray, pole: np.ndarray | None,
                hinge: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(unit direction to the target, unit bend direction perpendicular to it, old hinge) for two_bone_ik."""
    t_hat, dist = normalize(to_target)
    current, _ = normalize(p2 - p0)
    t_hat = np.where((dist > EPS)[..., None], t_hat, current)
    u, v = p1 - p0, p2 - p1
    if hinge is None:
        hinge = normalize(cross3(u, v))[0]  # the current bend; zero for a straight limb
    if pole is None:
        pole = cross3(u, hinge)  # the side the joint bends to about its hinge; zero when unknown
    p_hat, plen = _reject(np.broadcast_to(pole, t_hat.shape), t_hat)
    own, olen = _reject(u, t_hat)  # the current mid offset, where the pole is along the target line
    p_hat = np.where((plen > 1e-9)[..., None], p_hat, np.where((olen > 1e-9)[..., None], own, perpendicular(t_hat)))
    hinge_old = np.where((np.linalg.norm(hinge, axis=-1) > 1e-9)[..., None], hinge, cross3(p_hat, t_hat))
    return t_hat, p_hat, hinge_old


def two_bone_ik(
    start: np.ndarray, mid: np.ndarray, end: np.ndarray, target: np.ndarray, pole: np.ndarray | None = None,
    *, mid_axis: np.ndarray | None = None, weight: np.ndarray | float = 1.0,
) -> TwoBoneIK:
    """Turn start and mid joints (..., 4, 4 world matrices) so the end joint reaches ``target`` (..., 3).

    pole : (..., 3) world direction the mid joint bends toward (a knee's "forward"); None keeps
    the limb's current bend plane.  mid_axis : (3,) or (..., 3), the mid joint's hinge in its own
    frame (a positive turn about it bends the joint, e.g. the demo knee's +X); it keeps the bend
    plane of a straight limb and says which way the start joint twists, else the current bend is used.
    weight : (...) or scalar in [0, 1].  The end joint's own rotation is left to the caller (it
    turns with the limb: see ``aim`` for a foot or hand).  Returns ``TwoBoneIK``.
    """
    start, mid, end = (np.asarray(m, dtype=np.float64) for m in (start, mid, end))
    if start.shape[-2:] != (4, 4) or mid.shape != start.shape or end.shape != start.shape:
        raise ValueError(f"two_bone_ik: start, mid, end must be (..., 4, 4) of one shape, got "
                         f"{start.shape}, {mid.shape}, {end.shape}")
    p0, p1, p2 = start[..., :3, 3], mid[..., :3, 3], end[..., :3, 3]
    target = np.broadcast_to(np.asarray(target, dtype=np.float64), p0.shape)
    r0, r1 = world_rotations(start), world_rotations(mid)
    hinge = None if mid_axis is None else quat_rotate(r1, np.broadcast_to(mid_axis, p1.shape))
    if pole is not None:
        pole = np.asarray(pole, dtype=np.float64)
    upper = np.linalg.norm(p1 - p0, axis=-1)
    lower = np.linalg.norm(p2 - p1, axis=-1)
    to_target = target - p0
    reach = np.linalg.norm(to_target, axis=-1)
    tol = 1e-9 * (upper + lower)
    reached = (reach >= np.abs(upper - lower) - tol) & (reach <= upper + lower + tol)
    t_hat, p_hat, hinge_old = _bend_plane(p0, p1, p2, to_target, pole, hinge)
    d = np.clip(reach, np.abs(upper - lower), upper + lower)
    cos_a = np.clip((upper**2 + d**2 - lower**2) / np.maximum(2.0 * upper * d, EPS), -1.0, 1.0)
    u_new = cos_a[..., None] * t_hat + np.sqrt(1.0 - cos_a**2)[..., None] * p_hat
    knee = p0 + upper[..., None] * u_new
    d1 = frame_rotation(p1 - p0, hinge_old, u_new, cross3(p_hat, t_hat))
    d2 = shortest_arc(quat_rotate(d1, p2 - p1), p0 + d[..., None] * t_hat - knee)
    c0 = scale_rotation(local_correction(r0, d1), weight)
    c1 = scale_rotation(local_correction(r1, quat_mul(quat_conjugate(d1), quat_mul(d2, d1))), weight)
    delta0 = quat_mul(r0, quat_mul(c0, quat_conjugate(r0)))
    delta1 = quat_mul(delta0, quat_mul(r1, quat_mul(c1, quat_conjugate(r1))))
    mid_new = p0 + quat_rotate(delta0, p1 - p0)
    return TwoBoneIK(c0, c1, delta0, delta1, mid_new, mid_new + quat_rotate(delta1, p2 - p1), reached)


# -- aim ------------------------------------------------------------------------------------------


@dataclass
class Aim:
    """Result of ``aim``: correction (..., 4) local, delta (..., 4) world-space turn about the joint,
    reached (...) bool (False where the target is on the joint itself: nothing to aim at)."""

    correction: np.ndarray
    delta: np.ndarray
    reached: np.ndarray


def aim(
    joint: np.ndarray, target: np.ndarray, forward: ArrayLike = (0.0, 0.0, 1.0), up: ArrayLike = (0.0, 1.0, 0.0),
    pole: ArrayLike = (0.0, 1.0, 0.0), *, weight: np.ndarray | float = 1.0,
) -> Aim:
    """Turn a joint (..., 4, 4 world) so its local ``forward`` axis points at ``target`` (..., 3).

    forward, up : (3,) or (..., 3) axes in the joint's own frame (the demo head looks along +Z
    with +Y up); pole : (..., 3) world direction the up axis leans toward (kept perpendicular to
    the aim; where it is parallel to the aim, the joint's current up is kept).  weight as in
    ``two_bone_ik``.  A foot is aligned to the ground by aiming its up axis along the normal.
    """
    joint = np.asarray(joint, dtype=np.float64)
    if joint.shape[-2:] != (4, 4):
        raise ValueError(f"aim: joint must be (..., 4, 4) world matrices, got {joint.shape}")
    rot = world_rotations(joint)
    shape = joint.shape[:-2] + (3,)
    forward, up = np.broadcast_to(forward, shape), np.broadcast_to(up, shape)
    f, dist = normalize(np.asarray(target, dtype=np.float64) - joint[..., :3, 3])
    reached = dist > EPS
    f = np.where(reached[..., None], f, quat_rotate(rot, forward))
    u, ulen = _reject(np.broadcast_to(np.asarray(pole, dtype=np.float64), shape), f)
    u = np.where((ulen > 1e-9)[..., None], u, quat_rotate(rot, up))
    wanted = frame_rotation(forward, up, f, u)
    correction = scale_rotation(quat_mul(quat_conjugate(rot), wanted), weight)
    return Aim(correction, quat_mul(rot, quat_mul(correction, quat_conjugate(rot))), reached)


# -- FABRIK ---------------------------------------------------------------------------------------


@dataclass
class Fabrik:
    """Result of ``fabrik``: positions (..., K, 3) of the solved chain, reached (...) bool (the end
    is within ``tolerance`` of the target), error (...) metres from end to target, iterations run."""

    positions: np.ndarray
    reached: np.ndarray
    error: np.ndarray
    iterations: int


def _place(anchor: np.ndarray, toward: np.ndarray, length: np.ndarray) -> np.ndarray:
    """The point ``length`` from ``anchor`` on the line to ``toward`` (..., 3)."""
    result: np.ndarray = anchor + normalize(toward - anchor)[0] * length[..., None]
    return result


def fabrik(positions: np.ndarray, target: np.ndarray, *, iterations: int = 32, tolerance: float = 1e-9) -> Fabrik:
    """Move a chain's joints, positions (..., K, 3) root first, so its last joint reaches ``target`` (..., 3).

    Bone lengths are kept and the root stays.  Each iteration is a forward pass from the end
    (placed on the target) to the root and a backward pass re-anchoring the root; the loop stops
    when every chain of the batch is within ``tolerance`` (metres) or after ``iterations``.  A target
    out of reach gives the straight chain pointing at it.
    """
    pos = np.array(positions, dtype=np.float64, copy=True)
    if pos.ndim < 2 or pos.shape[-1] != 3 or pos.shape[-2] < 2:
        raise ValueError(f"fabrik: positions must be (..., K, 3) with K >= 2, got {pos.shape}")
    target = np.broadcast_to(np.asarray(target, dtype=np.float64), pos.shape[:-2] + (3,))
    lengths = np.linalg.norm(np.diff(pos, axis=-2), axis=-1)  # (..., K - 1)
    root = pos[..., 0, :].copy()
    k = pos.shape[-2]
    far = np.linalg.norm(target - root, axis=-1) >= lengths.sum(axis=-1)
    done = 0
    while done < iterations:  # few passes; each is vectorised over the batch
        done += 1
        pos[..., -1, :] = target
        for i in range(k - 2, -1, -1):
            pos[..., i, :] = _place(pos[..., i + 1, :], pos[..., i, :], lengths[..., i])
        pos[..., 0, :] = root
        for i in range(1, k):
            aim_at = np.where(far[..., None], target, pos[..., i, :])
            pos[..., i, :] = _place(pos[..., i - 1, :], aim_at, lengths[..., i - 1])
        if np.all(far | (np.linalg.norm(pos[..., -1, :] - target, axis=-1) <= tolerance)):
            break
    error = np.linalg.norm(pos[..., -1, :] - target, axis=-1)
    return Fabrik(pos, error <= tolerance, error, done)


def chain_corrections(world: np.ndarray, positions: np.ndarray, *, weight: np.ndarray | float = 1.0) -> np.ndarray:
    """(..., K, 4) local corrections turning a chain's joints, world (..., K, 4, 4) root first, onto
    solved ``positions`` (..., K, 3) (from ``fabrik``): each bone turns along the short arc from its
    direction to the solved one, so no twist is added.  The last joint's correction is the identity
    (it turns with its bone).  The joints need only be ancestors of one another, in order.
    """
    world = np.asarray(world, dtype=np.float64)
    positions = np.asarray(positions, dtype=np.float64)
    if world.shape[-2:] != (4, 4) or positions.shape != world.shape[:-2] + (3,):
        raise ValueError(f"chain_corrections: world (..., K, 4, 4) and positions (..., K, 3) must match, got "
                         f"{world.shape} and {positions.shape}")
    old = world[..., :3, 3]
    turns = shortest_arc(np.diff(old, axis=-2), np.diff(positions, axis=-2))  # (..., K - 1, 4) world
    turns = np.concatenate([turns, turns[..., -1:, :]], axis=-2)  # the end joint turns with its bone
    inherited = np.concatenate([np.broadcast_to([0.0, 0.0, 0.0, 1.0], turns[..., :1, :].shape), turns[..., :-1, :]],
                               axis=-2)
    own = quat_mul(quat_conjugate(inherited), turns)  # S_(i-1)^-1 S_i: what joint i adds to its parent's turn
    return scale_rotation(local_correction(world_rotations(world), own), weight)
