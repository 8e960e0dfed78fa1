"""``evaluate(scene, animation, time)``: the whole runtime pipeline for one time.

sample -> local TRS -> world matrices -> morph -> skin (or rigid) -> Frame.
A skinned mesh's vertices come out in world space through the skin palette
(its own node's transform is not applied on top, as in glTF); a rigid mesh
takes its node's world matrix.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from animkit.anim.morph import morph
from animkit.anim.pose import Pose, PosePlan
from animkit.anim.skinning import linear_blend, rigid, skin_palette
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
    _pose: Pose | None = field(default=None, repr=False)

    @property
    def pose(self) -> Pose | None:
        """Local TRS of all nodes at ``time`` (None for a Frame made without a plan)."""
        if self._pose is None and self.plan is not None:
            self._pose = self.plan.sample(self.time)
        return self._pose


def resolve_animation(scene: Scene, animation: Animation | str | int | None) -> Animation | None:
    """An Animation from an Animation, a name, an index or None (the first, if any)."""
    return animation if isinstance(animation, Animation) else scene.animation(animation)


def deform_meshes(scene: Scene, weights: Mapping[int, np.ndarray] | Pose, world: np.ndarray) -> list[MeshFrame]:
    """Morph, then skin or rigidly transform, every mesh instance.

    weights : node -> (M,) morph weights (a Pose's ``weights``; a Pose is accepted too);
    world : (N, 4, 4) world matrices.
    """
    if isinstance(weights, Pose):
        weights = weights.weights
    out: list[MeshFrame] = []
    for i, node in enumerate(scene.nodes):
        if node.mesh is None:
            continue
        mesh = scene.meshes[node.mesh]
        positions, normals = mesh.positions, mesh.normals
        w = weights.get(i)
        if w is not None and mesh.morph_targets is not None:
            positions = morph(positions, mesh.morph_targets, w)
            if normals is not None and mesh.morph_normals is not None:
                normals = morph(normals, mesh.morph_normals, w, renormalize=True)
        if node.skin is not None and mesh.skinned:
            skin = scene.skins[node.skin]
            palette = skin_palette(world, skin.joints, skin.inverse_bind)
            p, n = linear_blend(positions, mesh.joints, mesh.weights, palette, normals)
        else:
            p, n = rigid(world[i], positions, normals)
        out.append(MeshFrame(i, node.mesh, p, n))
    return out


def evaluate(
    scene: Scene,
    animation: Animation | str | int | None = None,
    time: float = 0.0,
    plan: PosePlan | None = None,
) -> Frame:
    """World matrices of all nodes and deformed meshes at clip time ``time`` (seconds).

    ``animation`` is an Animation, its name or index, or None for the first one
    (a scene without animations evaluates its rest pose).  Pass a ``PosePlan``
    to reuse the per-clip set-up across many calls.
    """
    anim = resolve_animation(scene, animation)
    if plan is None or plan.animation is not anim or plan.scene is not scene:
        plan = PosePlan(scene, anim)
    world = plan.world_batch(float(time))[0]  # the compiled kernel when available
    weights = plan.sample_weights(float(time))
    return Frame(float(time), world, deform_meshes(scene, weights, world), weights, plan)
