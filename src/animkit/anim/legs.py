"""Legs of a humanoid skeleton: found once (by name, or given), measured from the rest pose and the clip.

``find_legs(scene, legs=None)`` resolves each leg to node indices (hip = upper leg, knee, ankle,
optional toe).  By default it takes the legs ``animkit.ops.humanoid.humanoid_roles`` finds by name
(the one humanoid name table of the house): the demo character's thigh_l/shin_l/foot_l, CMU BVH and
Mixamo LeftUpLeg/LeftLeg/LeftFoot/LeftToeBase (``mixamorig:`` taken off), Biovision
LeftHip/LeftKnee/LeftAnkle/LeftToes, Unreal thigh_l/calf_l/foot_l/ball_l, 3ds Max Biped
"Bip01 L Thigh", Blender thigh.L, .x skeletons' B_Hip_Left ...  Or the caller gives them.

``measure_legs`` then finds, per leg, the knee's hinge axis (the mean turn of the knee over the clip,
else from the rest pose: the knee bends toward the toes), the foot's up axis (world +Y at rest in the
ankle's frame), the foot height (ankle above the sole: from the skinned mesh's lowest foot vertex,
else from the low points of the ankles and toe joints over the clip) and the leg length.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from animkit.ops.humanoid import LEG, SIDES, ancestors, common_ancestor, humanoid_roles
from animkit.scene.model import Scene
from animkit.scene.transforms import compose, cross3, quat_conjugate, quat_mul, quat_rotate


@dataclass
class Leg:
    """One leg as node indices; the measured fields are filled by ``measure_legs``.

    knee_axis : (3,) the knee's hinge in its own frame (a positive turn about it bends the knee);
    foot_up : (3,) world +Y at rest in the ankle's frame; foot_height : metres from the ankle down to
    the sole at rest; length : metres, hip to knee plus knee to ankle.
    """

    name: str
    hip: int
    knee: int
    ankle: int
    toe: int | None = None
    knee_axis: np.ndarray | None = None
    foot_up: np.ndarray | None = None
    foot_height: float = 0.0
    length: float = 0.0

    def measured(self, name: str) -> np.ndarray:
        """``knee_axis`` or ``foot_up``, which ``measure_legs`` fills (a ValueError before it has)."""
        value: np.ndarray | None = getattr(self, name)
        if value is None:
            raise ValueError(f"leg {self.name!r}: {name} is not measured yet (see measure_legs)")
        return value


def _by_name(scene: Scene) -> list[Leg] | None:
    """Both legs from the humanoid roles found by name, or None when either is missing."""
    roles = humanoid_roles(scene)
    if not all(f"{side}{part}" in roles for side in SIDES for part in LEG[:3]):
        return None
    hip, knee, ankle = LEG[:3]
    return [Leg(side.lower(), roles[f"{side}{hip}"], roles[f"{side}{knee}"], roles[f"{side}{ankle}"],
                roles.get(f"{side}Toes")) for side in SIDES]


def _index(scene: Scene, ref: str | int) -> int:
    if isinstance(ref, int | np.integer):
        if not 0 <= int(ref) < len(scene.nodes):
            raise ValueError(f"legs: node index {ref} outside the scene's {len(scene.nodes)} nodes")
        return int(ref)
    return scene.node_index(ref)


def is_ancestor(parents: np.ndarray, ancestor: int, node: int) -> bool:
    """Whether ``ancestor`` is ``node`` or one of its ancestors (parents (N,), -1 for roots)."""
    return ancestor in ancestors(parents, node)


def find_legs(scene: Scene, legs: Sequence[Leg | Sequence[str | int]] | None = None) -> list[Leg]:
    """The legs of ``scene``: by name (see the module docstring) or as given.

    legs : Leg objects or (hip, knee, ankle[, toe]) tuples of node names or indices.  Each knee
    must descend from its hip and each ankle from its knee (ValueError names the leg otherwise).
    """
    if legs is None:
        found = _by_name(scene)
        if found is None:
            raise ValueError("find_legs: no legs found by name (animkit.ops.humanoid knows LeftUpLeg/LeftLeg/LeftFoot, "
                             "thigh_l/shin_l/foot_l, LeftHip/LeftKnee/LeftAnkle, Bip01 L Thigh ... and their right "
                             "sides); pass legs=[(hip, knee, ankle), ...]")
    else:
        found = []
        for k, leg in enumerate(legs):
            if isinstance(leg, Leg):
                found.append(leg)
                continue
            if len(leg) not in (3, 4):
                raise ValueError(f"find_legs: leg {k} must be (hip, knee, ankle[, toe]), got {leg!r}")
            idx = [_index(scene, r) for r in leg]
            found.append(Leg(f"leg{k}", idx[0], idx[1], idx[2], idx[3] if len(idx) == 4 else None))
    parents = scene.parents
    for leg in found:
        if not (is_ancestor(parents, leg.hip, leg.knee) and is_ancestor(parents, leg.knee, leg.ankle)
                and leg.hip != leg.knee != leg.ankle):
            raise ValueError(f"find_legs: leg {leg.name!r}: the knee must descend from the hip and the ankle "
                             "from the knee")
    return found


def pelvis_of(scene: Scene, legs: Sequence[Leg]) -> int:
    """The nearest common ancestor of the hips, above them (the joint lowered on uneven ground)."""
    parents = scene.parents
    above = [int(parents[leg.hip]) for leg in legs]
    common = common_ancestor(parents, above) if all(a >= 0 for a in above) else None
    if common is None:
        raise ValueError("pelvis_of: the hips have no common ancestor to move (a pelvis or root joint)")
    return common


def rest_world(scene: Scene) -> np.ndarray:
    """(N, 4, 4) world matrices of the rest pose (the nodes' own TRS)."""
    from animkit.anim.hierarchy import world_matrices

    t, r, s = scene.rest_trs()
    return world_matrices(compose(t, r, s), scene.parents)


def knee_axis(scene: Scene, leg: Leg, local_rotations: np.ndarray) -> np.ndarray:
    """(3,) unit hinge of the knee in its own frame: the mean rotation vector of its turn from rest over
    the clip's local rotations (T, 4), when the clip bends it by 2 degrees on average; else the axis
    about which the rest leg would bend toward the toes (or +Z, glTF's forward)."""
    _, rest_r, _ = scene.rest_trs()
    turn = quat_mul(quat_conjugate(rest_r[leg.knee]), local_rotations)
    turn = np.where(turn[..., 3:4] < 0, -turn, turn)
    s = np.linalg.norm(turn[..., :3], axis=-1, keepdims=True)
    vectors = turn[..., :3] / np.where(s > 1e-12, s, 1.0) * 2.0 * np.arctan2(s, turn[..., 3:4])
    mean = vectors.mean(axis=0) if vectors.size else np.zeros(3)
    if np.linalg.norm(mean) >= np.radians(2.0):
        return mean / np.linalg.norm(mean)
    world = rest_world(scene)
    ankle = world[leg.ankle, :3, 3]
    forward = (world[leg.toe, :3, 3] - ankle) if leg.toe is not None else np.array([0.0, 0.0, 1.0])
    forward = forward - forward[1] * np.array([0.0, 1.0, 0.0])
    thigh = world[leg.knee, :3, 3] - world[leg.hip, :3, 3]
    axis = cross3(forward, thigh)
    basis = world[leg.knee, :3, :3] / np.linalg.norm(world[leg.knee, :3, :3], axis=0)
    local = basis.T @ axis
    result: np.ndarray = local / max(float(np.linalg.norm(local)), 1e-12)
    return result


def mesh_foot_height(scene: Scene, leg: Leg) -> float | None:
    """Ankle height above the lowest bind-pose vertex that the ankle or its descendants mostly move, or None."""
    parents = scene.parents
    foot = {i for i in range(len(scene.nodes)) if is_ancestor(parents, leg.ankle, i)}
    for node in scene.nodes:
        if node.mesh is None or node.skin is None or not scene.meshes[node.mesh].skinned:
            continue
        mesh, skin = scene.meshes[node.mesh], scene.skins[node.skin]
        joints = np.asarray(skin.joints)
        if mesh.joints is None or mesh.weights is None:
            continue
        strongest = joints[mesh.joints[np.arange(mesh.num_vertices), np.argmax(mesh.weights, axis=1)]]
        mask = np.isin(strongest, list(foot))
        slot = np.flatnonzero(joints == leg.ankle)
        if mask.any() and slot.size:
            ankle_y = np.linalg.inv(skin.inverse_bind[slot[0]])[1, 3]
            return float(ankle_y - mesh.positions[mask, 1].min())
    return None


def measure_legs(scene: Scene, legs: Sequence[Leg], local_rotations: np.ndarray, world: np.ndarray,
                 foot_height: float | Sequence[float] | None = None) -> None:
    """Fill each Leg's knee_axis, foot_up, foot_height and length (in place).

    local_rotations : (T, N, 4) and world : (T, N, 4, 4), the clip sampled densely.  foot_height
    overrides the measured heights (one value, or one per leg); see ``clip_foot_heights`` for a
    skeleton without a skinned mesh.
    """
    rest = rest_world(scene)
    heights: list[float | None] = ([None] * len(legs) if foot_height is None
                                   else [float(h) for h in np.broadcast_to(foot_height, (len(legs),))])
    for k, leg in enumerate(legs):
        leg.knee_axis = knee_axis(scene, leg, local_rotations[:, leg.knee])
        up = np.linalg.inv(rest[leg.ankle, :3, :3]) @ np.array([0.0, 1.0, 0.0])
        leg.foot_up = up / np.linalg.norm(up)
        p = world[0][[leg.hip, leg.knee, leg.ankle]][:, :3, 3]
        leg.length = float(np.linalg.norm(p[1] - p[0]) + np.linalg.norm(p[2] - p[1]))
        if heights[k] is None:
            heights[k] = mesh_foot_height(scene, leg)
    if any(h is None for h in heights):
        guessed = clip_foot_heights(scene, legs, world)
        heights = [g if h is None else h for h, g in zip(heights, guessed, strict=True)]
    for leg, height in zip(legs, heights, strict=True):
        leg.foot_height = max(float(height or 0.0), 0.0)


def clip_foot_heights(scene: Scene, legs: Sequence[Leg], world: np.ndarray) -> list[float]:
    """Foot heights (metres, one per leg) of a skeleton without a mesh, from the clip world (T, N, 4, 4):
    each ankle's low height (5th percentile over the clip) above the floor, the 5th percentile of the
    lowest toe or end-site joint of any foot (no such joint: the lowest ankle)."""
    parents = scene.parents
    feet = [i for leg in legs for i in range(len(scene.nodes)) if i != leg.ankle and is_ancestor(parents, leg.ankle, i)]
    ankles = world[:, [leg.ankle for leg in legs], 1, 3]
    lowest = world[:, feet, 1, 3].min(axis=1) if feet else ankles.min(axis=1)
    floor = float(np.percentile(lowest, 5))
    return [float(np.percentile(ankles[:, k], 5) - floor) for k in range(len(legs))]


def foot_up_world(world_rotation: np.ndarray, legs: Sequence[Leg]) -> np.ndarray:
    """(..., F, 3) each foot's up axis in world space from ankle world rotations (..., F, 4)."""
    return quat_rotate(world_rotation, np.stack([leg.measured("foot_up") for leg in legs]))
