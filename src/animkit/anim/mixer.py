"""Playback state: several clips at once, with weights, crossfades, joint masks and additive layers.

Clips (Animations, through their PosePlans) are shared data; a ``Mixer`` holds the
state of one character: its ``Action``s, each with a clock, a playback mode, a
speed, a weight that fades towards a target, an optional per-node mask and an
additive flag.  ``Mixer.pose()`` blends them:

- normal actions are averaged per node, weighted by weight x mask: translation
  and scale linearly, rotations by the sign-aligned weighted sum, normalised
  (the usual engine blend; it equals slerp for two clips at equal weight and is
  within 0.4 degree of it elsewhere for clips less than 90 degrees apart);
  where the weights sum to less than 1 the rest pose fills the remainder;
- additive actions then add their motion relative to their clip's first
  frame: translation offsets, rotation deltas (slerped from identity by the
  weight) and scale ratios.

Everything is vectorised over nodes; the only loops are over the few actions.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from animkit.anim.evaluate import deform_meshes
from animkit.anim.frame import Frame
from animkit.anim.playback import clip_time
from animkit.anim.pose import Pose, PosePlan
from animkit.anim.sampling import slerp
from animkit.scene.model import Animation, Scene
from animkit.scene.transforms import quat_conjugate, quat_mul


@dataclass
class Action:
    """One clip playing on one character."""

    plan: PosePlan
    time: float = 0.0
    weight: float = 1.0
    target_weight: float = 1.0
    fade_rate: float = 0.0  # weight units per second towards target_weight (0: jump)
    mode: str = "loop"
    speed: float = 1.0
    mask: np.ndarray | None = None  # (N,) per-node factor in [0, 1]
    additive: bool = False

    @property
    def clip_time(self) -> float:
        anim = self.plan.animation
        duration = 0.0 if anim is None else anim.duration
        return float(clip_time(self.time, duration, self.mode, self.speed))

    def node_weights(self, num_nodes: int) -> np.ndarray:
        w = np.full(num_nodes, self.weight)
        return w if self.mask is None else w * self.mask


def blend(poses: list[Pose], weights: list[np.ndarray], rest: Pose) -> Pose:
    """Weighted per-node blend of local poses; ``weights[i]`` is (N,); the rest pose fills a total below 1."""
    w = np.stack(weights)  # (L, N)
    total = w.sum(axis=0)
    fill = np.clip(1.0 - total, 0.0, None)
    norm = np.maximum(total + fill, 1e-12)
    tr = (np.einsum("ln,lnk->nk", w, np.stack([p.translation for p in poses])) + fill[:, None] * rest.translation)
    sc = (np.einsum("ln,lnk->nk", w, np.stack([p.scale for p in poses])) + fill[:, None] * rest.scale)
    quats = np.stack([p.rotation for p in poses])  # (L, N, 4)
    ref = quats[int(np.argmax(w.sum(axis=1)))]
    aligned = np.where(np.sum(quats * ref, axis=-1, keepdims=True) < 0, -quats, quats)
    rest_r = np.where(np.sum(rest.rotation * ref, axis=-1, keepdims=True) < 0, -rest.rotation, rest.rotation)
    rot = np.einsum("ln,lnk->nk", w, aligned) + fill[:, None] * rest_r
    rot /= np.maximum(np.linalg.norm(rot, axis=-1, keepdims=True), 1e-12)
    weights_out: dict[int, np.ndarray] = {}
    for node in rest.weights:
        acc = fill[node] * rest.weights[node]
        for p, wi in zip(poses, w, strict=True):
            acc = acc + wi[node] * p.weights.get(node, rest.weights[node])
        weights_out[node] = acc / norm[node]
    return Pose(tr / norm[:, None], rot, sc / norm[:, None], weights_out)


def add(base: Pose, pose: Pose, reference: Pose, weight: np.ndarray) -> Pose:
    """``base`` plus ``weight`` (N,) times the motion of ``pose`` relative to ``reference``."""
    w = weight[:, None]
    tr = base.translation + w * (pose.translation - reference.translation)
    delta = quat_mul(pose.rotation, quat_conjugate(reference.rotation))
    identity = np.broadcast_to([0.0, 0.0, 0.0, 1.0], delta.shape)
    rot = quat_mul(slerp(identity, delta, weight), base.rotation)
    ratio = pose.scale / np.where(reference.scale != 0, reference.scale, 1.0)
    sc = base.scale * np.power(np.abs(ratio), w) * np.sign(ratio)
    return Pose(tr, rot, sc, dict(base.weights))


class Mixer:
    """The animation state of one character of ``scene``."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.actions: list[Action] = []
        self._plans: dict[int, PosePlan] = {}
        self._rest = PosePlan(scene, None)
        self._rest_pose = self._rest.sample(0.0)  # the rest pose does not change: sample it once

    def plan(self, animation: Animation) -> PosePlan:
        """The shared PosePlan of a clip (made once per Mixer)."""
        key = id(animation)
        if key not in self._plans:
            self._plans[key] = PosePlan(self.scene, animation)
        return self._plans[key]

    def play(self, animation: Animation | str | int, weight: float = 1.0, fade_in: float = 0.0, mode: str = "loop",
             speed: float = 1.0, mask: np.ndarray | None = None, additive: bool = False) -> Action:
        """Start a clip (fading its weight in over ``fade_in`` seconds); returns its Action."""
        anim = animation if isinstance(animation, Animation) else self.scene.animation(animation)
        if anim is None:
            raise ValueError("play: the scene has no animation to play")
        if mask is not None:
            mask = np.asarray(mask, dtype=np.float64).reshape(-1)
            if mask.shape[0] != len(self.scene.nodes):
                raise ValueError(f"play: mask has {mask.shape[0]} entries for {len(self.scene.nodes)} nodes")
        start = 0.0 if fade_in > 0 else weight
        action = Action(self.plan(anim), 0.0, start, weight, weight / fade_in if fade_in > 0 else 0.0, mode, speed,
                        mask, additive)
        self.actions.append(action)
        return action

    def fade_out(self, action: Action, duration: float) -> None:
        """Fade ``action`` to weight 0 over ``duration`` seconds (then it is dropped)."""
        action.target_weight = 0.0
        action.fade_rate = action.weight / duration if duration > 0 else 0.0
        if duration <= 0:
            action.weight = 0.0

    def crossfade(self, to: Animation | str | int, duration: float, **options: object) -> Action:
        """Fade every normal action out and ``to`` in over ``duration`` seconds."""
        for action in self.actions:
            if not action.additive:
                self.fade_out(action, duration)
        return self.play(to, fade_in=duration, **options)  # type: ignore[arg-type]

    def update(self, dt: float) -> None:
        """Advance every clock by ``dt`` seconds and move weights towards their targets."""
        for a in self.actions:
            a.time += dt
            if a.fade_rate > 0:
                step = a.fade_rate * dt
                a.weight = min(a.target_weight, a.weight + step) if a.target_weight > a.weight else \
                    max(a.target_weight, a.weight - step)
            else:
                a.weight = a.target_weight
        self.actions = [a for a in self.actions if a.weight > 0 or a.target_weight > 0]

    def pose(self) -> Pose:
        """The blended local pose of every node now."""
        n = len(self.scene.nodes)
        rest = self._rest_pose
        normal = [a for a in self.actions if not a.additive and a.weight > 0]
        pose = blend([a.plan.sample(a.clip_time) for a in normal], [a.node_weights(n) for a in normal], rest) \
            if normal else copy.deepcopy(rest)  # callers own what they get
        for a in self.actions:
            if a.additive and a.weight > 0:
                reference = a.plan.sample(a.plan.animation.start if a.plan.animation else 0.0)
                pose = add(pose, a.plan.sample(a.clip_time), reference, a.node_weights(n))
        return pose

    def evaluate(self) -> Frame:
        """World matrices and deformed meshes of the blended pose."""
        pose = self.pose()
        world = self._rest.world(pose)
        time = self.actions[0].time if self.actions else 0.0
        return Frame.of_pose(time, world, deform_meshes(self.scene, pose.weights, world), pose)
