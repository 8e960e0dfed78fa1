"""Local TRS of every node at a time, batched over many times at once.

``PosePlan`` resolves a (scene, animation) pair once — parents, depth levels,
rest transforms, channels by path — so that one clip can drive any number of
characters: ``plan.sample(times)`` with ``times`` of shape (T,) returns arrays
of shape (T, N, ...) without a Python loop per character (the only loop is over
the clip's channels).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from animkit.anim.hierarchy import depth_levels, world_matrices
from animkit.anim.sampling import sample
from animkit.scene.model import Animation, Scene
from animkit.scene.transforms import compose


@dataclass
class Pose:
    """Local transforms of all N nodes, with optional leading batch axes.

    translation : (..., N, 3); rotation : (..., N, 4) xyzw; scale : (..., N, 3);
    weights : node index -> (..., M) morph weights of that node's mesh.
    """

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray
    weights: dict[int, np.ndarray] = field(default_factory=dict)

    def local_matrices(self) -> np.ndarray:
        """(..., N, 4, 4) T @ R @ S."""
        return compose(self.translation, self.rotation, self.scale)


class PosePlan:
    """Everything about (scene, animation) that does not change per frame."""

    def __init__(self, scene: Scene, animation: Animation | None) -> None:
        self.scene = scene
        self.animation = animation
        self.parents = scene.parents
        self.levels = depth_levels(self.parents)
        self.rest_t, self.rest_r, self.rest_s = scene.rest_trs()
        self.channels = [] if animation is None else [
            (animation.samplers[ch.sampler], ch.node, ch.path) for ch in animation.channels
        ]
        self.default_weights: dict[int, np.ndarray] = {}
        for i, node in enumerate(scene.nodes):
            if node.mesh is not None and scene.meshes[node.mesh].num_morph_targets:
                mesh = scene.meshes[node.mesh]
                default = mesh.extras.get("default_weights")
                w = np.zeros(mesh.num_morph_targets) if default is None else np.asarray(default, np.float64)
                self.default_weights[i] = w

    @property
    def num_nodes(self) -> int:
        return int(self.parents.shape[0])

    def sample(self, t: np.ndarray | float) -> Pose:
        """Local pose at clip time(s) ``t`` (seconds): scalar -> (N, ...), (T,) -> (T, N, ...)."""
        times = np.asarray(t, dtype=np.float64)
        scalar = times.ndim == 0
        times = times.reshape(-1)
        batch = times.shape[0]
        tr = np.broadcast_to(self.rest_t, (batch,) + self.rest_t.shape).copy()
        rot = np.broadcast_to(self.rest_r, (batch,) + self.rest_r.shape).copy()
        sc = np.broadcast_to(self.rest_s, (batch,) + self.rest_s.shape).copy()
        weights = {i: np.broadcast_to(w, (batch,) + w.shape).copy() for i, w in self.default_weights.items()}
        for smp, node, path in self.channels:
            if path == "translation":
                tr[:, node] = sample(smp, times)
            elif path == "rotation":
                rot[:, node] = sample(smp, times, rotation=True)
            elif path == "scale":
                sc[:, node] = sample(smp, times)
            elif path == "weights" and node in weights:
                weights[node] = sample(smp, times)
        if scalar:
            return Pose(tr[0], rot[0], sc[0], {i: w[0] for i, w in weights.items()})
        return Pose(tr, rot, sc, weights)

    def world(self, pose: Pose) -> np.ndarray:
        """(..., N, 4, 4) world matrices of a pose."""
        return world_matrices(pose.local_matrices(), self.parents, self.levels)


def sample_pose(scene: Scene, animation: Animation | None, t: np.ndarray | float) -> Pose:
    """Local pose of every node at clip time(s) ``t``; see ``PosePlan.sample``."""
    return PosePlan(scene, animation).sample(t)
