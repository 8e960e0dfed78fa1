"""Retargeting: play one skeleton's clip on another skeleton (mocap onto a game character).

``retarget(source_scene, source_animation, target_scene)`` returns a new ``Animation`` for
the target.  For each mapped joint pair (target joint j, source joint i):

1. Rest frames.  R_s, R_t are the world rotations of i and j in their scenes' rest poses
   (the node TRS).  Rest poses need not match (T-pose vs A-pose, legs apart, other bone
   axes): a world rotation C_j turns the target's rest bone direction onto the source's, so
   that "the target in the source's rest pose" is C_j R_t.  The bone direction is from the joint
   to its next mapped joint below (the most upward one when there are several, so the hips and
   chest aim along the spine: side chains' offsets are proportions, not pose), else to its own
   first child or ``extras["bone_tail"]``; a joint with neither inherits the correction of its
   nearest mapped ancestor.
2. Each frame, the source's world rotation Q_s is its rest rotation times a world delta D =
   Q_s R_s^-1; the target gets the same delta on its aligned rest: Q_t = D C_j R_t.
3. Q_t becomes a local rotation under the target's parent (whose world rotation is known,
   parents first); unmapped target joints keep their rest local transform.
4. Foot contacts (``foot_lock``, animkit.ops.footlock): while a source foot is planted, the
   target's thigh and shin are turned so that its ankle moves as the scaled source ankle does,
   which the target's other leg proportions would otherwise turn into sliding.

Only rotations transfer, plus the root (hips) translation: target hips world position =
``scale`` x (source hips position - source floor) + target floor, with ``scale`` the ratio of
leg lengths (drop from the hips to the upper leg + thigh + shin, mean of both sides; the ratio
of skeleton heights when a skeleton has no legs).  Every other joint keeps the target's own bone
lengths.  Floors: the lowest point of the scene's meshes at rest, 0 for a scene without meshes
(mocap's floor).  Both skeletons must share the world frame: +Y up, facing the same way.

Keys: the source's key times (those of the channels that move the mapped joints), or ``fps``
frames per second over the clip; every track is a LINEAR sampler (slerp for rotations), with
quaternion signs made continuous.  Vectorised over keys: one pass over the target's depth
levels, no Python loop per key.  What is dropped: scale and morph-weight channels, the
translation channels of joints other than the root, and every joint the map leaves out.
"""

from __future__ import annotations

import numpy as np

from animkit.anim.frame import resolve_animation
from animkit.anim.hierarchy import depth_levels
from animkit.anim.pose import PosePlan
from animkit.ops.footlock import arc, contact_phases, phase_weights, planted_goals, two_bone
from animkit.ops.humanoid import LEG, SIDES, ancestors, auto_joint_map, humanoid_roles
from animkit.scene.model import Animation, Channel, Sampler, Scene
from animkit.scene.transforms import IDENTITY_QUAT, quat_conjugate, quat_mul, quat_rotate

COINCIDENT = 1e-6  # of the skeleton's size: closer joints give no bone direction


# -- rest frames --------------------------------------------------------------------------------


def world_rotations(local: np.ndarray, parents: np.ndarray, levels: list[np.ndarray] | None = None) -> np.ndarray:
    """World rotations from local ones along the hierarchy (rotation parts only; scale is ignored).

    local : (..., N, 4) xyzw; parents : (N,) with parent[i] < i.  Returns (..., N, 4).
    """
    world = np.array(local, dtype=np.float64, copy=True)
    for idx in depth_levels(parents) if levels is None else levels:
        child = idx[parents[idx] >= 0]
        if child.size:
            world[..., child, :] = quat_mul(world[..., parents[child], :], world[..., child, :])
    return world


def rest_world(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) world positions and (N, 4) world rotations of the rest pose (node TRS)."""
    plan = PosePlan(scene, None)
    positions = plan.world(plan.sample(0.0))[:, :3, 3]
    return positions, world_rotations(plan.rest_r, plan.parents, plan.levels)


def floor_height(scene: Scene) -> float:
    """Lowest y of the scene's meshes at rest (skinned meshes in bind space); 0.0 without meshes."""
    plan = PosePlan(scene, None)
    world = plan.world(plan.sample(0.0))
    lows = []
    for i, node in enumerate(scene.nodes):
        if node.mesh is None or not scene.meshes[node.mesh].num_vertices:
            continue
        p = scene.meshes[node.mesh].positions.astype(np.float64)
        if node.skin is None:
            p = p @ world[i, :3, :3].T + world[i, :3, 3]
        lows.append(p[:, 1].min())
    return float(min(lows)) if lows else 0.0


def _bone_tail(scene: Scene, positions: np.ndarray, rotations: np.ndarray, i: int, eps: float) -> np.ndarray | None:
    """World direction of joint i's own bone: ``extras["bone_tail"]``, else its first child apart from it."""
    tail = scene.nodes[i].extras.get("bone_tail")
    if tail is not None:
        return quat_rotate(rotations[i], np.asarray(tail, np.float64))
    parents = scene.parents
    level = [i]
    while level:
        level = [int(c) for c in np.flatnonzero(np.isin(parents, level))]
        for c in level:
            if np.linalg.norm(positions[c] - positions[i]) > eps:
                result: np.ndarray | None = positions[c] - positions[i]
                return result
    return None


class _Rests:
    """Both skeletons' rest frames and the mapped pairs, for the per-joint rest corrections."""

    def __init__(self, source: Scene, target: Scene, tgt: np.ndarray, src: np.ndarray) -> None:
        self.source, self.target, self.tgt, self.src = source, target, tgt, src
        self.ps, self.rs = rest_world(source)
        self.pt, self.rt = rest_world(target)
        self.size_s = max(float(np.ptp(self.ps, axis=0).max(initial=0.0)), 1e-12)
        self.size_t = max(float(np.ptp(self.pt, axis=0).max(initial=0.0)), 1e-12)
        self.eps_s, self.eps_t = COINCIDENT * self.size_s, COINCIDENT * self.size_t
        pair_of = {int(j): k for k, j in enumerate(tgt)}
        parents_t = target.parents
        self.mapped_parent = np.full(len(tgt), -1)  # pair index of the nearest mapped target ancestor
        for k, j in enumerate(tgt):
            a = int(parents_t[j])
            while a >= 0 and a not in pair_of:
                a = int(parents_t[a])
            self.mapped_parent[k] = pair_of.get(a, -1)
        self.source_above = [set(ancestors(source.parents, int(i))[1:]) for i in src]

    def _aims(self, k: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """(target, source) rest directions from pair k to its nearest mapped pairs below, apart from it."""
        out, todo = [], [c for c in np.flatnonzero(self.mapped_parent == k)]
        while todo:
            c = int(todo.pop(0))
            if int(self.src[k]) not in self.source_above[c]:
                continue  # the source joint is not below: no direction to share
            vt = self.pt[self.tgt[c]] - self.pt[self.tgt[k]]
            vs = self.ps[self.src[c]] - self.ps[self.src[k]]
            if np.linalg.norm(vt) > self.eps_t and np.linalg.norm(vs) > self.eps_s:
                out.append((vt, vs))
            else:
                todo.extend(np.flatnonzero(self.mapped_parent == c))
        return out

    def corrections(self) -> np.ndarray:
        """(M, 4) world rotation C per pair: target rest bone direction -> source rest bone direction."""
        out = np.tile(IDENTITY_QUAT, (len(self.tgt), 1))
        for k in range(len(self.tgt)):  # once per joint pair, not per key
            aims = self._aims(k)
            vt: np.ndarray | None
            vs: np.ndarray | None
            if aims:
                vt, vs = max(aims, key=lambda a: a[0][1] / np.linalg.norm(a[0]))
            else:
                vt = _bone_tail(self.target, self.pt, self.rt, int(self.tgt[k]), self.eps_t)
                vs = _bone_tail(self.source, self.ps, self.rs, int(self.src[k]), self.eps_s)
            if vt is not None and vs is not None:
                out[k] = arc(vt, vs)
            elif self.mapped_parent[k] >= 0:
                out[k] = out[self.mapped_parent[k]]
        return out

    def offsets(self) -> np.ndarray:
        """(M, 4) R_s^-1 C R_t per pair: Q_t = Q_s @ offset."""
        return quat_mul(quat_conjugate(self.rs[self.src]), quat_mul(self.corrections(), self.rt[self.tgt]))


# -- the joint map and the root -----------------------------------------------------------------


def resolve_joint_map(source: Scene, target: Scene, joint_map: dict[str, str | None] | None = None,
                      auto_map: bool = True) -> dict[str, str]:
    """{target name: source name}: ``auto_joint_map`` (when ``auto_map``) updated by ``joint_map``.

    A ``None`` value in ``joint_map`` removes that target joint from the map.
    """
    pairs = auto_joint_map(source, target) if auto_map else {}
    for t, s in (joint_map or {}).items():
        if s is None:
            pairs.pop(t, None)
        else:
            pairs[t] = s
    names_t, names_s = {n.name for n in target.nodes}, {n.name for n in source.nodes}
    for t, s in pairs.items():
        if t not in names_t:
            raise KeyError(f"joint map: the target has no joint named {t!r}")
        if s not in names_s:
            raise KeyError(f"joint map: the source has no joint named {s!r} (for target {t!r})")
    if not pairs:
        raise ValueError("retarget: no joint of the target is mapped to the source (give joint_map)")
    return pairs


def leg_length(scene: Scene, roles: dict[str, int] | None = None) -> float | None:
    """Straight-leg hip height: drop from the hips to the upper leg + thigh + shin (mean of the sides).

    Scene units; None when no side has hips, upper leg, lower leg and foot.
    """
    roles = humanoid_roles(scene) if roles is None else roles
    p, _ = rest_world(scene)
    sides = []
    for side in SIDES:
        chain = [roles.get("Hips")] + [roles.get(side + part) for part in LEG[:3]]
        if None not in chain:
            hips, upper, lower, foot = (p[i] for i in chain)
            sides.append(abs(hips[1] - upper[1]) + np.linalg.norm(lower - upper) + np.linalg.norm(foot - lower))
    return float(np.mean(sides)) if sides else None


def _height(scene: Scene) -> float:
    p, _ = rest_world(scene)
    return float(np.ptp(p[:, 1])) if len(p) else 0.0


def root_scale(source: Scene, target: Scene) -> float:
    """Target / source leg length (skeleton height when either has no legs; 1 when that is zero too)."""
    ls, lt = leg_length(source), leg_length(target)
    if ls is None or lt is None or ls <= 0:
        ls, lt = _height(source), _height(target)
    return lt / ls if ls > 0 and lt > 0 else 1.0


def _root_pair(source: Scene, target: Scene, pairs: dict[str, str]) -> tuple[int, int]:
    """(target, source) node of the root motion: the target's hips when mapped, else its shallowest mapped joint."""
    hips = humanoid_roles(target).get("Hips")
    names = [n.name for n in target.nodes]
    if hips is not None and names[hips] in pairs:
        return hips, source.node_index(pairs[names[hips]])
    depth = {t: len(ancestors(target.parents, target.node_index(t))) for t in pairs}
    t = min(pairs, key=lambda name: (depth[name], target.node_index(name)))
    return target.node_index(t), source.node_index(pairs[t])


# -- the clip -----------------------------------------------------------------------------------


def key_times(scene: Scene, animation: Animation, nodes: np.ndarray, fps: float | None = None) -> np.ndarray:
    """(K,) seconds: the keys of the channels that move ``nodes`` or their ancestors, or a uniform ``fps`` grid."""
    if fps is not None:
        if not fps > 0:
            raise ValueError(f"retarget: fps must be positive, got {fps}")
        start, end = animation.start, animation.duration
        count = max(int(np.floor((end - start) * fps + 1e-9)) + 1, 1)
        times = start + np.arange(count) / fps
        return times if times[-1] >= end - 1e-9 else np.append(times, end)
    moving = {a for i in nodes for a in ancestors(scene.parents, int(i))}
    keys = [animation.samplers[c.sampler].times for c in animation.channels
            if c.node in moving and c.path in ("translation", "rotation")]
    return np.unique(np.concatenate(keys)) if keys else np.array([animation.start])


def continuous(q: np.ndarray) -> np.ndarray:
    """(K, ..., 4) quaternion tracks with each key's sign chosen next to the key before it."""
    flip = np.sum(q[1:] * q[:-1], axis=-1) < 0
    sign = np.concatenate([np.ones((1,) + flip.shape[1:]), np.cumprod(np.where(flip, -1.0, 1.0), axis=0)])
    result: np.ndarray = q * sign[..., None]
    return result


def target_local_rotations(target: Scene, nodes: np.ndarray, world: np.ndarray) -> np.ndarray:
    """(K, N, 4) local rotations that give target ``nodes`` (M,) the world rotations ``world`` (K, M, 4).

    Other nodes keep their rest local rotation.  One batched step per depth level, parents first.
    """
    parents = target.parents
    rest = target.rest_trs()[1]
    local = np.broadcast_to(rest, (world.shape[0],) + rest.shape).copy()
    wanted = np.zeros_like(local)
    wanted[:, nodes] = world
    mapped = np.zeros(len(parents), bool)
    mapped[nodes] = True
    glob = local.copy()
    for idx in depth_levels(parents):
        p = parents[idx]
        above = np.where((p >= 0)[:, None], glob[:, np.maximum(p, 0)], IDENTITY_QUAT)
        m = mapped[idx]
        local[:, idx[m]] = quat_mul(quat_conjugate(above[:, m]), wanted[:, idx[m]])
        glob[:, idx[m]] = wanted[:, idx[m]]
        glob[:, idx[~m]] = quat_mul(above[:, ~m], local[:, idx[~m]])
    return local


def target_world(target: Scene, local_rot: np.ndarray, root: int, root_local: np.ndarray | None = None) -> np.ndarray:
    """(K, N, 4, 4) world matrices of the target with local rotations (K, N, 4) and the root's translation (K, 3)."""
    plan = PosePlan(target, None)
    pose = plan.sample(np.zeros(local_rot.shape[0]))
    pose.rotation[:] = local_rot
    if root_local is not None:
        pose.translation[:, root] = root_local
    return plan.world(pose)


def _root_translation(target: Scene, local_rot: np.ndarray, root: int, world_pos: np.ndarray) -> np.ndarray:
    """(K, 3) local translation of ``root`` that puts it at ``world_pos`` (K, 3) under its posed parent."""
    parent = int(target.parents[root])
    if parent < 0:
        return world_pos
    above = target_world(target, local_rot, root)[:, parent]
    result: np.ndarray = np.einsum("kij,kj->ki", np.linalg.inv(above)[:, :3, :3], world_pos - above[:, :3, 3])
    return result


class _Transfer:
    """One retarget's resolved inputs: the pairs, the key times, the sampled source, the scale and floors."""

    def __init__(self, source: Scene, anim: Animation, target: Scene, pairs: dict[str, str], fps: float | None,
                 scale: float | None, floors: tuple[float | None, float | None]) -> None:
        self.source, self.target = source, target
        tgt = np.array([target.node_index(t) for t in pairs], np.int64)
        src = np.array([source.node_index(s) for s in pairs.values()], np.int64)
        order = np.argsort(tgt, kind="stable")
        self.tgt, self.src = tgt[order], src[order]
        self.root_t, self.root_s = _root_pair(source, target, pairs)
        self.times = key_times(source, anim, np.append(self.src, self.root_s), fps)
        plan = PosePlan(source, anim)
        pose = plan.sample(self.times)
        self.q_src = world_rotations(pose.rotation, plan.parents, plan.levels)[:, self.src]
        self.p_src = plan.world(pose)[..., :3, 3]  # (K, Ns, 3)
        self.ratio = root_scale(source, target) if scale is None else float(scale)
        self.floor_s = floor_height(source) if floors[0] is None else float(floors[0])
        self.floor_t = floor_height(target) if floors[1] is None else float(floors[1])
        self.rests = _Rests(source, target, self.tgt, self.src)

    def scaled(self, source_node: int) -> np.ndarray:
        """(K, 3) a source joint's world positions moved onto the target's scale and floor."""
        up = np.array([0.0, 1.0, 0.0])
        return self.ratio * (self.p_src[:, source_node] - self.floor_s * up) + self.floor_t * up

    def lock_feet(self, wanted: np.ndarray, local: np.ndarray, root_local: np.ndarray, ramp: float) -> dict[str, int]:
        """Keep each mapped foot's source contacts (animkit.ops.footlock): edits ``wanted`` (K, M, 4) in place.

        Returns {foot role: number of contact phases}; legs not mapped as roles are left alone.
        """
        roles = humanoid_roles(self.target)
        pair = {int(j): k for k, j in enumerate(self.tgt)}
        leg_s = leg_length(self.source)
        world = target_world(self.target, local, self.root_t, root_local)
        report = {}
        for side in SIDES:
            found = [roles.get(side + part) for part in LEG[:3]]
            joints = [j for j in found if j is not None and j in pair]
            if leg_s is None or len(joints) < 3:
                continue
            k_thigh, k_shin, k_foot = (pair[j] for j in joints)
            ankle_s = self.p_src[:, self.src[k_foot]]
            phases = contact_phases(self.times, ankle_s, self.floor_s, leg_s)
            report[side + "Foot"] = len(phases)
            if not phases:
                continue
            weights = phase_weights(self.times, phases, ramp)
            ankle = world[:, joints[2], :3, 3]
            goal = planted_goals(ankle, self.scaled(self.src[k_foot]), phases, weights)
            sel = np.linalg.norm(goal - ankle, axis=1) > 1e-9 * self.rests.size_t  # only where the ankle must move
            goal = goal[sel]
            hip, knee, ankle = (world[sel, j, :3, 3] for j in joints)
            turn = quat_mul(wanted[sel, k_thigh], quat_conjugate(self.rests.rt[joints[0]]))
            d1, d2 = two_bone(hip, knee, ankle, goal, quat_rotate(turn, np.array([0.0, 0.0, 1.0])))
            wanted[sel, k_thigh] = quat_mul(d1, wanted[sel, k_thigh])
            wanted[sel, k_shin] = quat_mul(d2, quat_mul(d1, wanted[sel, k_shin]))
        return report


def retarget(source_scene: Scene, source_animation: Animation | str | int | None, target_scene: Scene,
             joint_map: dict[str, str | None] | None = None, *, auto_map: bool = True, fps: float | None = None,
             scale: float | None = None, source_floor: float | None = None, target_floor: float | None = None,
             foot_lock: bool = True, lock_ramp: float = 0.15, name: str | None = None) -> Animation:
    """The source clip as an Animation for ``target_scene`` (see the module docstring).

    joint_map : {target joint name: source joint name}, applied over the automatic humanoid map
        (``auto_map=False``: only this map); a None value unmaps that target joint.
    fps : resample at this rate (keys per second) instead of at the source's key times.
    scale : root translation factor; default target / source leg length (``root_scale``).
    source_floor, target_floor : floor heights (y, scene units); default ``floor_height``.
    foot_lock : keep the source's foot contacts on the target (``animkit.ops.footlock``), blended
        in and out over ``lock_ramp`` seconds.
    Returns a LINEAR Animation: a rotation channel per mapped target joint and a translation
    channel for the root; ``extras["retarget"]`` holds the joint map, the scale, the floors and
    the contact phases found per foot.
    """
    anim = resolve_animation(source_scene, source_animation)
    if anim is None:
        raise ValueError("retarget: the source scene has no animation")
    pairs = resolve_joint_map(source_scene, target_scene, joint_map, auto_map)
    job = _Transfer(source_scene, anim, target_scene, pairs, fps, scale, (source_floor, target_floor))
    wanted = quat_mul(job.q_src, job.rests.offsets())
    local = target_local_rotations(target_scene, job.tgt, wanted)
    root_local = _root_translation(target_scene, local, job.root_t, job.scaled(job.root_s))
    contacts = job.lock_feet(wanted, local, root_local, lock_ramp) if foot_lock else {}
    if contacts:
        local = target_local_rotations(target_scene, job.tgt, wanted)
    out = Animation(name=name or f"{anim.name or 'clip'} retargeted", extras={"retarget": {
        "joint_map": dict(pairs), "root": target_scene.nodes[job.root_t].name, "scale": job.ratio,
        "source_floor": job.floor_s, "target_floor": job.floor_t, "contact_phases": contacts}})
    tracks = continuous(local[:, job.tgt])
    for k, j in enumerate(job.tgt):
        out.samplers.append(Sampler(job.times, tracks[:, k], "LINEAR"))
        out.channels.append(Channel(len(out.samplers) - 1, int(j), "rotation"))
    out.samplers.append(Sampler(job.times, root_local, "LINEAR"))
    out.channels.append(Channel(len(out.samplers) - 1, job.root_t, "translation"))
    return out


def read_joint_map(path: str) -> dict[str, str | None]:
    """A joint map from a JSON file: one object {target joint name: source joint name or null}."""
    import json

    with open(path, encoding="utf-8") as f:
        try:
            data = json.load(f)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(data, dict) or not all(isinstance(k, str) and (v is None or isinstance(v, str))
                                             for k, v in data.items()):
        raise ValueError(f"{path}: a joint map is one JSON object of target joint name -> source joint name (or null)")
    return data
