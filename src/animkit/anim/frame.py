"""What the runtime returns: ``Frame`` (a scene at one time) and ``MeshFrame`` (one mesh instance in it)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from animkit.anim.pose import Pose, PosePlan
from animkit.scene.model import Animation, Scene


@dataclass
class MeshFrame:
    """One mesh instance (a node that has a mesh) at one time, in world space.

    positions : (V, 3) float32; normals : (V, 3) float32 unit vectors or None.
    """

    node: int
    mesh: int
    positions: np.ndarray
    normals: np.ndarray | None


@dataclass
class Frame:
    """The evaluated scene at ``time`` seconds.

    node_world : (N, 4, 4) float64; meshes : one MeshFrame per mesh instance,
    in node order; weights : node -> (M,) morph weights in play.  ``pose`` (the
    local TRS of every node) is sampled on first access from ``plan``.
    """

    time: float
    node_world: np.ndarray
    meshes: list[MeshFrame] = field(default_factory=list)
    weights: dict[int, np.ndarray] = field(default_factory=dict)
    plan: PosePlan | None = field(default=None, repr=False)
    _pose: tuple[float, Pose] | None = field(default=None, repr=False)

    @property
    def pose(self) -> Pose | None:
        """Local TRS of all nodes at ``time`` (None for a Frame made without a plan)."""
        if self._pose is not None and self._pose[0] == self.time:
            return self._pose[1]
        if self.plan is None:
            return None
        if self._pose is None or self._pose[0] != self.time:
            self._pose = (self.time, self.plan.sample(self.time))
        return self._pose[1]

    @classmethod
    def of_pose(cls, time: float, node_world: np.ndarray, meshes: list[MeshFrame], pose: Pose) -> Frame:
        """A Frame of a pose already sampled (a Mixer's blend): ``pose`` and its weights are the Frame's."""
        return cls(time, node_world, meshes, pose.weights, None, (time, pose))

    def copy(self) -> Frame:
        """A Frame with arrays of its own (a Player's Frame is overwritten by its next evaluate)."""
        meshes = [MeshFrame(m.node, m.mesh, m.positions.copy(), None if m.normals is None else m.normals.copy())
                  for m in self.meshes]
        weights = {k: np.array(w, copy=True) for k, w in self.weights.items()}
        return Frame(self.time, self.node_world.copy(), meshes, weights, self.plan)


def resolve_animation(scene: Scene, animation: Animation | str | int | None) -> Animation | None:
    """An Animation from an Animation, a name, an index or None (the first, if any)."""
    return animation if isinstance(animation, Animation) else scene.animation(animation)
