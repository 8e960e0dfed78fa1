"""``evaluate(scene, animation, time)``: the whole runtime pipeline for one time.

sample -> local TRS -> world matrices -> morph -> skin (or rigid) -> Frame.
A skinned mesh's vertices come out in world space through the skin palette
(its own node's transform is not applied on top, as in glTF); a rigid mesh
takes its node's world matrix.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from animkit.anim.frame import Frame, MeshFrame, resolve_animation
from animkit.anim.morph import morph
from animkit.anim.pose import Pose, PosePlan
from animkit.anim.skinning import dual_quaternion, linear_blend, rigid, skin_palette
from animkit.scene.model import Animation, Scene


def deform_meshes(scene: Scene, weights: Mapping[int, np.ndarray] | Pose, world: np.ndarray,
                  skinning: str = "lbs") -> list[MeshFrame]:
    """Morph, then skin or rigidly transform, every mesh instance.

    weights : node -> (M,) morph weights (a Pose's ``weights``; a Pose is accepted too);
    world : (N, 4, 4) world matrices; skinning : "lbs" (linear blend) or "dqs" (dual quaternions).
    """
    blend = dual_quaternion if skinning == "dqs" else linear_blend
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
        if node.skin is not None and mesh.joints is not None and mesh.weights is not None:
            skin = scene.skins[node.skin]
            palette = skin_palette(world, skin.joints, skin.inverse_bind)
            p, n = blend(positions, mesh.joints, mesh.weights, palette, normals)
        else:
            p, n = rigid(world[i], positions, normals)
        out.append(MeshFrame(i, node.mesh, p, n))
    return out


def evaluate(
    scene: Scene,
    animation: Animation | str | int | None = None,
    time: float = 0.0,
    plan: PosePlan | None = None,
    *,
    skinning: str = "lbs",
) -> Frame:
    """World matrices of all nodes and deformed meshes at clip time ``time`` (seconds).

    ``animation`` is an Animation, its name or index, or None for the first one
    (a scene without animations evaluates its rest pose).  The one-call form of
    ``animkit.Player``: a Player per (animation, skinning) is made on the first call
    and kept with the scene (``Scene.runtime_cache``), and the returned Frame is a
    copy the caller owns.  After editing a scene's arrays or keys in place, call
    ``scene.runtime_cache.clear()``.  ``plan`` is accepted for compatibility (a
    plan of another scene or clip is ignored).  skinning : "lbs" or "dqs".
    """
    from animkit.anim.player import Player

    anim = resolve_animation(scene, animation)
    key = (id(anim), skinning)
    cached = scene.runtime_cache.get(key)
    if cached is None or cached.animation is not anim or cached.stale():
        cached = Player(scene, anim, skinning=skinning)
        scene.runtime_cache[key] = cached
    return cached.evaluate(float(time)).copy()
