"""Foot placement on uneven ground: a post-process on sampled poses, batched over characters.

``FootPlanter(scene, animation, terrain, legs=None)`` studies the clip once: the legs
(``animkit.anim.legs``: found by name or given; knee hinges, foot up axes, foot heights), the clip's
floor (a low sole height over the clip: its 5th percentile) and each foot's stance (``animkit.anim.stance``:
slow and low, with hysteresis, eased in and out over ``blend_time``), with the ground speed of
an in-place clip (``velocity``, estimated when not given).

``planter.apply(times, offsets)`` (or ``solve(pose, ...)`` on a Pose already sampled) then, for C
characters at once (clip times (C,), each clip origin placed at offsets (C, 3) metres):

1. carries each ankle by the ground height under it (a swinging foot keeps its clearance over a
   rise) and, by its stance weight, moves it onto the ground: the sole on the surface under the
   ankle, the ankle ``foot_height`` up along the normal;
2. moves the pelvis (the hips' common ancestor) up or down: never higher than lets each planted
   leg reach its target without stretching past its animated hip-ankle distance, and, looking
   ``pelvis_window`` seconds ahead and back along the clip (the character moving at ``velocity``),
   never faster than ``pelvis_speed`` leg lengths per second, so it starts down before a foot lands
   in a dip instead of dropping when it does;
3. solves each leg with ``two_bone_ik`` (knee bent about its hinge, never backwards; a target out
   of reach gives the straight leg pointing at it) and turns each foot so its up axis lies along
   the ground normal, by the stance weight (in swing it keeps its animated world rotation).

It returns ``Planted``: the adjusted Pose (local TRS: feed it to ``plan.world`` and skin with
``skin_palette`` / ``linear_blend``, or ``animkit.anim.evaluate.deform_meshes``), the world matrices
and what was done (weights, pelvis offsets, sole points and their gap to the ground, knee angles).
No per-character or per-vertex Python loop: the loops run over legs and depth levels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from animkit.anim.frame import resolve_animation
from animkit.anim.ik import apply_corrections, joint_angle, shortest_arc, two_bone_ik, world_rotations
from animkit.anim.legs import Leg, find_legs, foot_up_world, is_ancestor, measure_legs, pelvis_of
from animkit.anim.pose import Pose, PosePlan
from animkit.anim.sampling import slerp
from animkit.anim.stance import Stance, detect_stance
from animkit.anim.terrain import Terrain
from animkit.scene.model import Animation, Scene
from animkit.scene.transforms import compose, quat_conjugate, quat_mul

UP = np.array([0.0, 1.0, 0.0])


@dataclass
class Planted:
    """The adjusted poses of C characters with F legs.

    pose : Pose (C, N, ...) local TRS; world : (C, N, 4, 4); weights : (C, F) stance weights;
    pelvis_offset : (C,) metres the pelvis moved up (negative: down); targets : (C, F, 3) ankle
    targets; sole : (C, F, 3) the sole point under each ankle (ankle - foot_height x foot up);
    gap : (C, F) metres from the ground up to the sole (negative: sunk in); knee_angle : (C, F)
    radians, interior angle at the knee signed by its hinge (pi is straight, above pi bent backwards);
    planted : (C, F) bool, the foot is down (stance weight 1: its sole is on the ground).
    """

    pose: Pose
    world: np.ndarray
    weights: np.ndarray
    pelvis_offset: np.ndarray
    targets: np.ndarray
    sole: np.ndarray
    gap: np.ndarray
    knee_angle: np.ndarray
    planted: np.ndarray


def soft_minimum(values: np.ndarray, softness: float) -> np.ndarray:
    """(...,) a smooth minimum over the last axis, never above the true minimum (-k log sum exp(-v / k))."""
    low: np.ndarray = values.min(axis=-1)
    if softness <= 0:
        return low
    result: np.ndarray = low - softness * np.log(np.sum(np.exp(-(values - low[..., None]) / softness), axis=-1))
    return result


class FootPlanter:
    """Adapts ``animation`` on ``scene`` to ``terrain``; see the module docstring.

    legs : None (found by name) or as ``animkit.anim.legs.find_legs`` takes them.  velocity : (3,)
    m/s the clip's origin moves over the ground (an in-place walk's speed; None: estimated, zero
    for a clip with root motion); it is used to tell stance from swing: place the characters with
    ``offsets`` that move the same way.  foot_height : metres (None: measured).  ground : the clip's
    floor height (None: the 5th percentile of the sole heights over the clip).  stance : thresholds
    (``animkit.anim.stance.Stance``); blend_time : seconds a foot eases onto and off the ground;
    rate : Hz of the stance analysis; pelvis_speed : leg lengths per second the pelvis may move up or
    down; pelvis_window : seconds looked ahead and back for it (0: follow the legs frame by frame).
    """

    def __init__(self, scene: Scene, animation: Animation | str | int | None, terrain: Terrain,
                 legs: Sequence[Leg | Sequence[str | int]] | None = None, *, velocity: np.ndarray | None = None,
                 foot_height: float | Sequence[float] | None = None, ground: float | None = None,
                 stance: Stance | None = None, blend_time: float = 0.08, rate: float = 120.0,
                 pelvis_speed: float = 1.0, pelvis_window: float = 0.35) -> None:
        if blend_time < 0 or rate <= 0 or pelvis_speed <= 0 or pelvis_window < 0:
            raise ValueError("FootPlanter: blend_time and pelvis_window must be >= 0, rate and pelvis_speed > 0; "
                             f"got {blend_time}, {pelvis_window}, {rate}, {pelvis_speed}")
        self.scene, self.terrain = scene, terrain
        self.animation = resolve_animation(scene, animation)
        self.plan = PosePlan(scene, self.animation)
        self.legs: list[Leg] = [replace(leg) for leg in find_legs(scene, legs)]
        self.pelvis = pelvis_of(scene, self.legs)
        self.pelvis_speed, self.pelvis_window = float(pelvis_speed), float(pelvis_window)
        idx = np.array([[leg.hip, leg.knee, leg.ankle] for leg in self.legs])
        self.hips, self.knees, self.ankles = idx[:, 0], idx[:, 1], idx[:, 2]
        parents = scene.parents
        self.roots = np.flatnonzero(parents < 0)
        self.moved = np.array([is_ancestor(parents, self.pelvis, i) for i in range(len(parents))])  # the pelvis subtree
        self._leg_levels()
        self._study(rate, velocity, foot_height, ground, stance or Stance(), float(blend_time))

    def _leg_levels(self) -> None:
        """The nodes at and below the hips (parents first) and, per depth level, (nodes, their rows in it)."""
        parents = self.scene.parents
        below = [i for i in range(len(parents)) if any(is_ancestor(parents, int(h), i) for h in self.hips)]
        self.leg_nodes = np.array(below, dtype=np.int64)
        row = {n: k for k, n in enumerate(below)}
        levels = [np.array([n for n in idx if n in row], dtype=np.int64) for idx in self.plan.levels]
        self.leg_levels = [(nodes, np.array([row[n] for n in nodes], dtype=np.int64)) for nodes in levels if nodes.size]

    def _study(self, rate: float, velocity: np.ndarray | None, foot_height: float | Sequence[float] | None,
               ground: float | None, stance: Stance, blend_time: float) -> None:
        """Legs, floor and stance from the clip sampled at ``rate`` Hz (once)."""
        anim = self.animation
        start, duration = (anim.start, anim.duration) if anim is not None else (0.0, 0.0)
        count = max(int(round(duration * rate)), 1)
        times = start + np.arange(count + 1) * (duration / count) if duration > 0 else np.array([start])
        pose = self.plan.sample(times)
        world = self.plan.world(pose)
        measure_legs(self.scene, self.legs, pose.rotation, world, foot_height)
        self.knee_axes = np.stack([leg.measured("knee_axis") for leg in self.legs])
        self.foot_heights = np.array([leg.foot_height for leg in self.legs])
        self.leg_length = float(np.mean([leg.length for leg in self.legs]))
        hip, ankle = world[:, self.hips][..., :3, 3], world[:, self.ankles][..., :3, 3]  # (T, F, 3)
        low = np.percentile(ankle[..., 1] - self.foot_heights, 5) if ground is None else ground  # the floor
        self.ground = float(low)
        loop = times.size > 2 and bool(np.max(np.abs(world[-1, :, :3, 3] - world[0, :, :3, 3])) < 1e-4 * self.leg_length)
        if loop:  # the last sample is the first again
            times, ankle, hip = times[:-1], ankle[:-1], hip[:-1]
        self.track = detect_stance(ankle, times, self.ground + self.foot_heights, self.leg_length, velocity=velocity,
                                   thresholds=stance, blend_time=blend_time, loop=loop)
        self.velocity = self.track.velocity
        self.leg_table = np.concatenate([hip, ankle], axis=1)  # (T, 2F, 3) for the pelvis envelope
        if loop:
            self.leg_table = np.concatenate([self.leg_table, self.leg_table[:1]])  # one period and its end

    def stance(self, times: np.ndarray | float) -> np.ndarray:
        """(..., F) stance weights in [0, 1] at clip times (...)."""
        return self.track.at(times)

    # -- per frame ------------------------------------------------------------------------------

    def apply(self, times: np.ndarray | float, offsets: np.ndarray | None = None) -> Planted:
        """Sample the clip at ``times`` (C,) seconds and adapt it; see ``solve``.

        The world matrices come from the float64 NumPy hierarchy of the sampled Pose (not the
        compiled crowd kernel, which keeps its keys in float32), so ``plan.world(result.pose)`` is
        ``result.world`` to rounding and a planted sole sits on the ground to ~1e-15 m.
        """
        t = np.atleast_1d(np.asarray(times, dtype=np.float64))
        return self.solve(self.plan.sample(t), t, offsets)

    def solve(self, pose: Pose, times: np.ndarray | float, offsets: np.ndarray | None = None) -> Planted:
        """Adapt sampled poses (C, N, ...) at clip ``times`` (C,) to the terrain; offsets (C, 3) or (3,)
        metres place each clip origin in the world (None: where the clip has it).  ``pose`` is not changed."""
        t = np.atleast_1d(np.asarray(times, dtype=np.float64))
        if pose.translation.ndim != 3 or pose.translation.shape[0] != t.shape[0]:
            raise ValueError(f"FootPlanter.solve: pose must be batched (C, N, 3) for C = {t.shape[0]} times, "
                             f"got {pose.translation.shape}")
        placed = self._offsets(offsets, t.shape[0])
        world = self.plan.world(pose)
        world[..., :3, 3] += placed[:, None]
        return self._solve(pose, t, placed, world)

    @staticmethod
    def _offsets(offsets: np.ndarray | None, count: int) -> np.ndarray:
        if offsets is None:
            return np.zeros((count, 3))
        return np.broadcast_to(np.asarray(offsets, dtype=np.float64), (count, 3))

    def _solve(self, pose: Pose, t: np.ndarray, placed: np.ndarray, world: np.ndarray) -> Planted:
        """The post-process on ``pose`` (not changed) with its placed world matrices ``world`` (changed)."""
        pose = Pose(pose.translation.copy(), pose.rotation.copy(), pose.scale.copy(), dict(pose.weights))
        pose.translation[:, self.roots] += placed[:, None]
        weights = self.stance(t)
        targets = self._targets(world[:, self.ankles][..., :3, 3], weights)
        lift = self._pelvis_lift(world, targets, weights, t, placed)
        self._lift(pose, world, lift)
        leg_world = world[:, np.stack([self.hips, self.knees, self.ankles], axis=-1)]  # (C, F, 3, 4, 4)
        ik = two_bone_ik(leg_world[:, :, 0], leg_world[:, :, 1], leg_world[:, :, 2], targets, mid_axis=self.knee_axes)
        rot = apply_corrections(pose.rotation, self.hips, ik.start_correction)
        rot = apply_corrections(rot, self.knees, ik.mid_correction)
        pose.rotation = apply_corrections(rot, self.ankles, self._foot_turns(leg_world[:, :, 2], ik.mid_delta, weights))
        self._legs_world(pose, world)
        return self._report(pose, world, weights, lift, targets)

    def _legs_world(self, pose: Pose, world: np.ndarray) -> None:
        """Recompute, in place, the world matrices of the legs' nodes (the hips and all below them) from
        ``pose``: the only ones the solve turned (the pelvis subtree was moved in ``world`` already)."""
        local = compose(pose.translation[:, self.leg_nodes], pose.rotation[:, self.leg_nodes],
                        pose.scale[:, self.leg_nodes])
        for nodes, slots in self.leg_levels:
            world[:, nodes] = world[:, self.scene.parents[nodes]] @ local[:, slots]

    def _targets(self, ankle: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """(..., F, 3) ankle targets for ankles (..., F, 3): carried by the ground height under them, and
        onto the ground (sole on it, ankle up the normal) by stance weight (..., F)."""
        ground, normal = self.terrain.under(ankle)
        carried = ankle + (ground[..., 1:2] - self.ground) * UP
        planted = ground + normal * self.foot_heights[:, None]
        result: np.ndarray = carried + weights[..., None] * (planted - carried)
        return result

    def _allowed(self, hip: np.ndarray, ankle: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """(..., F) the highest pelvis lift (metres) at which each leg reaches its target without
        stretching beyond its animated hip-ankle distance (hip, ankle, targets (..., F, 3))."""
        reach = np.linalg.norm(hip - ankle, axis=-1)
        d = targets - hip
        result: np.ndarray = d[..., 1] + np.sqrt(np.maximum(reach**2 - d[..., 0] ** 2 - d[..., 2] ** 2, 0.0))
        return result

    def _pelvis_lift(self, world: np.ndarray, targets: np.ndarray, weights: np.ndarray, times: np.ndarray,
                     offsets: np.ndarray) -> np.ndarray:
        """(C,) metres to move the pelvis up.

        What the legs allow, softly limited over the legs by stance weight (a leg in the air does not
        hold the pelvis down), is sampled on a fixed 10 Hz clock over +-``pelvis_window`` seconds; the
        lift is its lower envelope under a cone of slope ``pelvis_speed`` (leg lengths / s), so the
        pelvis starts down early and rises gently, and never above what a planted leg (weight 1) allows now.
        """
        hip, ankle = world[:, self.hips][..., :3, 3], world[:, self.ankles][..., :3, 3]
        bound = self._allowed(hip, ankle, targets)
        planted = np.min(np.where(weights >= 1.0 - 1e-9, bound, np.inf), axis=-1)
        soft = 0.01 * self.leg_length
        if self.pelvis_window <= 0 or self.track.times.size < 2:
            still: np.ndarray = np.minimum(soft_minimum(bound + (1.0 - weights) * self.leg_length, soft), planted)
            return still
        dt = 1.0 / 10.0  # the same samples serve every frame: the envelope is continuous in time
        first = np.floor((times - self.pelvis_window) / dt) * dt
        when = first[:, None] + np.arange(int(np.ceil(2.0 * self.pelvis_window / dt)) + 2) * dt  # (C, K) clip s
        edges = self.track.edges
        if edges.size:  # and the nearest touch-downs and lift-offs, where the allowance has corners
            k = np.searchsorted(edges, times)[:, None] + np.arange(-4, 4)
            when = np.concatenate([when, edges[np.clip(k, 0, edges.size - 1)]], axis=1)
        step = when - times[:, None]
        shift = offsets[:, None, None] + step[:, :, None, None] * self.velocity  # (C, K, 1, 3)
        both = self._legs_at(when) + shift  # (C, K, 2F, 3): hips, then ankles
        hip_s, ankle_s = both[..., : len(self.legs), :], both[..., len(self.legs):, :]
        w_s = self.stance(when.reshape(-1)).reshape(when.shape + (len(self.legs),))
        around = soft_minimum(self._allowed(hip_s, ankle_s, self._targets(ankle_s, w_s)) + (1.0 - w_s) * self.leg_length,
                              soft)
        result: np.ndarray = np.minimum(np.min(around + self.pelvis_speed * self.leg_length * np.abs(step), axis=1), planted)
        return result

    def _legs_at(self, when: np.ndarray) -> np.ndarray:
        """Hip then ankle positions (..., 2F, 3) in the clip's frame at clip times ``when`` (...), linear
        between the samples of the dense table (wrapping round a looping clip)."""
        grid, period, table = self.track.times, self.track.period, self.leg_table
        if period is not None:
            u = np.mod(when - grid[0], period) / (grid[1] - grid[0])
        else:
            u = np.clip((when - grid[0]) / (grid[1] - grid[0]), 0.0, grid.size - 1.0)
        i = np.minimum(np.floor(u).astype(np.int64), table.shape[0] - 2)
        f = (u - i)[..., None]
        rows = table.reshape(table.shape[0], -1)
        out = np.take(rows, i, axis=0) * (1.0 - f) + np.take(rows, i + 1, axis=0) * f
        result: np.ndarray = out.reshape(when.shape + table.shape[1:])
        return result

    def _lift(self, pose: Pose, world: np.ndarray, lift: np.ndarray) -> None:
        """Move the pelvis up by ``lift`` (C,) metres in the Pose and (its subtree) in ``world``, in place."""
        parent = int(self.scene.parents[self.pelvis])
        step = lift[:, None] * UP  # (C, 3) world
        if parent >= 0:
            step = np.einsum("cij,cj->ci", np.linalg.inv(world[:, parent, :3, :3]), step)
        pose.translation[:, self.pelvis] += step
        world[:, self.moved, 1, 3] += lift[:, None]

    def _foot_turns(self, ankle_world: np.ndarray, inherited: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """(C, F, 4) ankle corrections: keep the animated world rotation in swing; in stance turn the
        foot's up axis onto the ground normal, by the stance weight."""
        animated = world_rotations(ankle_world)
        _, normal = self.terrain.under(ankle_world[..., :3, 3])
        flat = quat_mul(shortest_arc(foot_up_world(animated, self.legs), normal), animated)
        wanted = slerp(animated, flat, weights)
        now = quat_mul(inherited, animated)  # where the leg's turn left the foot
        return quat_mul(quat_conjugate(now), wanted)

    def soles(self, world: np.ndarray) -> np.ndarray:
        """(C, F, 3) sole points (each ankle ``foot_height`` down its foot's up axis) of world matrices (C, N, 4, 4)."""
        ankle = world[:, self.ankles]
        result: np.ndarray = ankle[..., :3, 3] - self.foot_heights[:, None] * foot_up_world(world_rotations(ankle), self.legs)
        return result

    def sole_gap(self, world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sole points (C, F, 3) and their gap (C, F) metres above the terrain for any world matrices
        (C, N, 4, 4) of the scene, an unadapted pose too: how far each foot floats (+) or sinks (-)."""
        sole = self.soles(world)
        return sole, sole[..., 1] - self.terrain.height(sole[..., 0], sole[..., 2])

    def knee_angles(self, world: np.ndarray) -> np.ndarray:
        """(C, F) radians, each knee's interior angle signed by its hinge (pi straight, above pi bent
        backwards) in world matrices (C, N, 4, 4) of the scene."""
        hinge = np.einsum("cfij,fj->cfi", world[:, self.knees, :3, :3], self.knee_axes)
        hip, knee, ankle = (world[:, j][..., :3, 3] for j in (self.hips, self.knees, self.ankles))
        return joint_angle(hip, knee, ankle, hinge)

    def _report(self, pose: Pose, world: np.ndarray, weights: np.ndarray, lift: np.ndarray,
                targets: np.ndarray) -> Planted:
        sole, gap = self.sole_gap(world)
        return Planted(pose, world, weights, lift, targets, sole, gap, self.knee_angles(world), weights >= 1.0 - 1e-9)
