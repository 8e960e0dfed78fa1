"""animkit.anim.ik: two-bone IK, aim and FABRIK against hand-computed cases, batched == one by one."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.anim.hierarchy import world_matrices
from animkit.anim.ik import (
    aim,
    apply_corrections,
    chain_corrections,
    fabrik,
    frame_rotation,
    joint_angle,
    scale_rotation,
    shortest_arc,
    two_bone_ik,
)
from animkit.anim.pose import PosePlan
from animkit.demo.character import build_character
from animkit.scene.transforms import compose, quat_from_axis_angle, quat_rotate
from helpers import assert_quat_close

X, Y, Z = np.eye(3)


def limb(points: np.ndarray, rotations: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A chain of nodes through ``points`` (K, 3) with local ``rotations`` (K, 4): (local (K,4,4), parents)."""
    k = len(points)
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (k, 1)) if rotations is None else rotations
    local_t = np.diff(np.vstack([np.zeros(3), points]), axis=0)
    return compose(local_t, rot, np.ones((k, 3))), np.arange(k) - 1


def chain_through(points: np.ndarray, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local translations (K, 3) putting joint k at points[k] under parents with local ``rotations``, and the world."""
    k = len(points)
    local_t = np.zeros((k, 3))
    world = np.tile(np.eye(4), (k, 1, 1))
    for i in range(k):  # one joint at a time: each needs its parent's world rotation
        parent = np.eye(3) if i == 0 else world[i - 1, :3, :3]
        local_t[i] = parent.T @ (points[i] - (points[i - 1] if i else 0.0))
        world = world_matrices(compose(local_t, rotations, np.ones((k, 3))), np.arange(k) - 1)
    return local_t, world


def leg(upper: float = 3.0, lower: float = 4.0) -> np.ndarray:
    """World matrices (3, 4, 4) of a straight limb hanging down from the origin (identity rotations)."""
    local, parents = limb(np.array([[0.0, 0.0, 0.0], [0.0, -upper, 0.0], [0.0, -upper - lower, 0.0]]))
    return world_matrices(local, parents)


def solved_world(world: np.ndarray, result) -> np.ndarray:
    """World matrices of the 3-joint limb after applying the corrections through the hierarchy."""
    from animkit.scene.transforms import decompose

    t, r, s = decompose(np.linalg.inv(np.concatenate([np.eye(4)[None], world[:-1]])) @ world)
    r = apply_corrections(r, [0, 1], np.stack([result.start_correction, result.mid_correction]))
    return world_matrices(compose(t, r, s), np.arange(3) - 1)


# -- helpers --------------------------------------------------------------------------------------


def test_shortest_arc_and_frame_rotation():
    assert_quat_close(shortest_arc(Z, X), [0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)])  # +90 about +Y
    half = shortest_arc(Z, -Z)
    np.testing.assert_allclose(quat_rotate(half, Z), -Z, atol=1e-12)
    q = frame_rotation(Z, Y, X, -Z)  # z -> x, y -> -z: R = [x | ... ]
    np.testing.assert_allclose(quat_rotate(q, Z), X, atol=1e-12)
    np.testing.assert_allclose(quat_rotate(q, Y), -Z, atol=1e-12)
    q90 = quat_from_axis_angle(Y, np.pi / 2)
    assert_quat_close(scale_rotation(q90, 0.5), quat_from_axis_angle(Y, np.pi / 4))
    assert_quat_close(scale_rotation(q90, 0.0), [0.0, 0.0, 0.0, 1.0])


def test_joint_angle_signed_by_hinge():
    assert joint_angle([0, 0, 0], [0, -1, 0], [0, -2, 0]) == pytest.approx(np.pi)
    assert joint_angle([0, 0, 0], [0, -1, 0], [0, -1, -1], X) == pytest.approx(np.pi / 2)  # bent forward
    assert joint_angle([0, 0, 0], [0, -1, 0], [0, -1, 1], X) == pytest.approx(1.5 * np.pi)  # bent backwards
    assert joint_angle([0, 0, 0], [0, -1, 0], [0, -2, -1e-17], X) == np.pi  # straight to rounding: pi exactly


# -- two-bone IK ----------------------------------------------------------------------------------


def test_right_angle_triangle():
    """3-4-5: the target 5 below the hip puts the knee at 3 * (cos a, sin a) with cos a = 0.6."""
    w = leg()
    res = two_bone_ik(w[0], w[1], w[2], [0.0, -5.0, 0.0], pole=Z)
    np.testing.assert_allclose(res.mid, [0.0, -1.8, 2.4], atol=1e-12)
    np.testing.assert_allclose(res.end, [0.0, -5.0, 0.0], atol=1e-12)
    assert res.reached
    solved = solved_world(w, res)
    np.testing.assert_allclose(solved[:, :3, 3], [[0, 0, 0], [0, -1.8, 2.4], [0, -5, 0]], atol=1e-12)
    assert joint_angle(*solved[:, :3, 3]) == pytest.approx(np.pi / 2)
    # the hip turned 53.13 degrees about -X (knee forward), the knee 90 about +X
    assert_quat_close(res.start_correction, quat_from_axis_angle(-X, np.arctan2(4, 3)))
    assert_quat_close(res.mid_correction, quat_from_axis_angle(X, np.pi / 2))


def test_pole_sets_the_bend_plane():
    w = leg()
    for pole, knee in ((X, [2.4, -1.8, 0.0]), (-Z, [0.0, -1.8, -2.4]), ([1.0, 0.0, 1.0], [2.4 / 2**0.5, -1.8, 2.4 / 2**0.5])):
        res = two_bone_ik(w[0], w[1], w[2], [0.0, -5.0, 0.0], pole=pole)
        np.testing.assert_allclose(res.mid, knee, atol=1e-12)
        np.testing.assert_allclose(solved_world(w, res)[2, :3, 3], [0.0, -5.0, 0.0], atol=1e-12)
    # a pole with a part along the target line: only its perpendicular part counts
    res = two_bone_ik(w[0], w[1], w[2], [0.0, -5.0, 0.0], pole=[0.0, -7.0, 1.0])
    np.testing.assert_allclose(res.mid, [0.0, -1.8, 2.4], atol=1e-12)


def test_mid_axis_bends_a_straight_limb_forward():
    """No pole: the hinge (+X, a positive turn bends the knee back) puts the knee in front (+Z)."""
    w = leg()
    res = two_bone_ik(w[0], w[1], w[2], [0.0, -5.0, 0.0], mid_axis=X)
    np.testing.assert_allclose(res.mid, [0.0, -1.8, 2.4], atol=1e-12)


def test_out_of_reach_gives_the_straight_limb_pointing_at_the_target():
    w = leg()
    for target, mid, end in (([0.0, -10.0, 0.0], [0, -3, 0], [0, -7, 0]), ([10.0, 0.0, 0.0], [3, 0, 0], [7, 0, 0]),
                             ([0.0, 0.0, 70.0], [0, 0, 3], [0, 0, 7])):
        res = two_bone_ik(w[0], w[1], w[2], target, pole=Z)
        assert not res.reached
        np.testing.assert_allclose(res.mid, mid, atol=1e-9)
        np.testing.assert_allclose(solved_world(w, res)[2, :3, 3], end, atol=1e-9)
        assert joint_angle(res.mid * 0, res.mid, res.end) == pytest.approx(np.pi)
    # closer than |upper - lower| = 1: folded shut (cos a = (9 + 1 - 16) / 6 = -1: the thigh points away),
    # the end 1 away along the target direction
    res = two_bone_ik(w[0], w[1], w[2], [0.0, -0.5, 0.0], pole=Z)
    assert not res.reached
    np.testing.assert_allclose(res.end, [0.0, -1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(res.mid, [0.0, 3.0, 0.0], atol=1e-9)


def random_limbs(count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(count, 3, 4, 4) bent limbs with random rotations and lengths, targets (count, 3), poles (count, 3)."""
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(count, 3, 3))
    rot = quat_from_axis_angle(axes, rng.uniform(-2.0, 2.0, (count, 3)))
    lengths = rng.uniform(0.2, 1.0, (count, 2))
    local_t = np.zeros((count, 3, 3))
    local_t[:, 0] = rng.normal(size=(count, 3))
    local_t[:, 1, 1] = -lengths[:, 0]
    local_t[:, 2, 1] = -lengths[:, 1]
    world = world_matrices(compose(local_t, rot, np.ones((count, 3, 3))), np.arange(3) - 1)
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    low, high = np.abs(lengths[:, 0] - lengths[:, 1]), lengths.sum(1)
    reach = low + rng.uniform(0.001, 0.999, count) * (high - low)
    return world, world[:, 0, :3, 3] + direction * reach[:, None], rng.normal(size=(count, 3))


def test_reachable_targets_are_reached_and_the_knee_never_bends_backwards():
    world, target, pole = random_limbs(400)
    res = two_bone_ik(world[:, 0], world[:, 1], world[:, 2], target, pole)
    assert res.reached.all()
    chain = np.linalg.norm(world[:, 1, :3, 3] - world[:, 0, :3, 3], axis=1) + np.linalg.norm(
        world[:, 2, :3, 3] - world[:, 1, :3, 3], axis=1)
    solved = np.stack([solved_world(world[i], type(res)(*(getattr(res, f)[i] for f in res.__dataclass_fields__)))
                       for i in range(0, 400, 40)])
    np.testing.assert_allclose(solved[:, 2, :3, 3], target[::40], atol=1e-9)
    assert np.max(np.linalg.norm(res.end - target, axis=1) / chain) < 1e-6
    # lengths kept; the knee on the pole's side, interior angle in [0, 180]
    np.testing.assert_allclose(np.linalg.norm(res.mid - world[:, 0, :3, 3], axis=1),
                               np.linalg.norm(world[:, 1, :3, 3] - world[:, 0, :3, 3], axis=1), atol=1e-9)
    hinge = np.cross(pole, target - world[:, 0, :3, 3])  # the solved bend axis: the knee toward the pole
    angle = joint_angle(world[:, 0, :3, 3], res.mid, res.end, hinge)
    assert np.all(angle <= np.pi + 1e-9) and np.all(angle >= 0.0)


def test_batch_equals_one_by_one():
    world, target, pole = random_limbs(64, seed=3)
    weight = np.linspace(0.0, 1.0, 64)
    batch = two_bone_ik(world[:, 0], world[:, 1], world[:, 2], target, pole, weight=weight)
    for i in range(0, 64, 7):
        one = two_bone_ik(world[i, 0], world[i, 1], world[i, 2], target[i], pole[i], weight=weight[i])
        for name in ("start_correction", "mid_correction", "mid", "end"):
            np.testing.assert_allclose(getattr(batch, name)[i], getattr(one, name), atol=1e-12)
    grid = two_bone_ik(world.reshape(8, 8, 3, 4, 4)[:, :, 0], world.reshape(8, 8, 3, 4, 4)[:, :, 1],
                       world.reshape(8, 8, 3, 4, 4)[:, :, 2], target.reshape(8, 8, 3), pole.reshape(8, 8, 3))
    full = two_bone_ik(world[:, 0], world[:, 1], world[:, 2], target, pole)
    np.testing.assert_allclose(grid.end.reshape(64, 3), full.end, atol=1e-12)


def test_weight_blends_along_the_arc():
    w = leg()
    half = two_bone_ik(w[0], w[1], w[2], [0.0, -5.0, 0.0], pole=Z, weight=0.5)
    assert_quat_close(half.mid_correction, quat_from_axis_angle(X, np.pi / 4))
    assert_quat_close(half.start_correction, quat_from_axis_angle(-X, np.arctan2(4, 3) / 2))
    none = two_bone_ik(w[0], w[1], w[2], [0.0, -5.0, 0.0], pole=Z, weight=0.0)
    np.testing.assert_allclose(none.end, [0.0, -7.0, 0.0], atol=1e-12)


def test_demo_leg_through_the_pose():
    """The demo's left leg at a walk frame: corrections written into the Pose reach the target exactly."""
    scene = build_character()
    plan = PosePlan(scene, scene.animation("walk"))
    pose = plan.sample(np.array([0.1, 0.6]))
    world = plan.world(pose)
    hip, knee, ankle = (scene.node_index(n) for n in ("thigh_l", "shin_l", "foot_l"))
    target = world[:, ankle, :3, 3] + [[0.0, 0.12, 0.05], [0.02, 0.05, -0.03]]
    res = two_bone_ik(world[:, hip], world[:, knee], world[:, ankle], target, mid_axis=X)
    assert res.reached.all()
    pose.rotation = apply_corrections(pose.rotation, [hip, knee], np.stack([res.start_correction, res.mid_correction], 1))
    after = plan.world(pose)
    np.testing.assert_allclose(after[:, ankle, :3, 3], target, atol=1e-9)
    np.testing.assert_allclose(after[:, knee, :3, 3], res.mid, atol=1e-9)
    hinge = np.einsum("cij,j->ci", after[:, knee, :3, :3], X)
    assert np.all(joint_angle(after[:, hip, :3, 3], after[:, knee, :3, 3], after[:, ankle, :3, 3], hinge) < np.pi)


# -- aim ------------------------------------------------------------------------------------------


def test_aim_turns_forward_onto_the_target():
    joint = np.eye(4)
    res = aim(joint, [5.0, 0.0, 0.0], forward=Z, up=Y, pole=Y)
    assert_quat_close(res.correction, [0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)])  # +90 about +Y
    # looking up 45 degrees with up leaning to the pole (+Y): a turn of -45 about +X
    res = aim(joint, [0.0, 1.0, 1.0], forward=Z, up=Y, pole=Y)
    assert_quat_close(res.correction, quat_from_axis_angle(X, -np.pi / 4))
    # half weight, and a target on the joint itself: nothing to aim at
    assert_quat_close(aim(joint, [5.0, 0.0, 0.0], weight=0.5).correction, quat_from_axis_angle(Y, np.pi / 4))
    assert not aim(joint, [0.0, 0.0, 0.0]).reached


def test_demo_head_looks_at_a_point():
    scene = build_character()
    plan = PosePlan(scene, scene.animation("walk"))
    times = np.array([0.0, 0.3, 0.7])
    pose = plan.sample(times)
    world = plan.world(pose)
    head = scene.node_index("head")
    target = np.array([[1.0, 1.7, 2.0], [-2.0, 1.0, 1.0], [0.0, 2.5, 1.0]])
    res = aim(world[:, head], target, forward=Z, up=Y, pole=Y)
    pose.rotation = apply_corrections(pose.rotation, [head], res.correction[:, None])
    after = plan.world(pose)
    look = np.einsum("cij,j->ci", after[:, head, :3, :3], Z)
    want = target - after[:, head, :3, 3]
    np.testing.assert_allclose(look / np.linalg.norm(look, axis=1, keepdims=True),
                               want / np.linalg.norm(want, axis=1, keepdims=True), atol=1e-9)
    up = np.einsum("cij,j->ci", after[:, head, :3, :3], Y)
    assert np.all(up[:, 1] > 0) and np.allclose(np.sum(up * look, 1), 0.0, atol=1e-9)


# -- FABRIK ---------------------------------------------------------------------------------------


def test_fabrik_reaches_keeps_lengths_and_straightens_out_of_reach():
    chain = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    res = fabrik(chain, [2.0, 1.0, 0.5], tolerance=1e-10)
    assert res.reached and res.error < 1e-10 and res.iterations < 32
    np.testing.assert_allclose(np.linalg.norm(np.diff(res.positions, axis=0), axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(res.positions[0], 0.0)
    far = fabrik(chain, [0.0, 5.0, 0.0])
    assert not far.reached and far.error == pytest.approx(2.0)
    np.testing.assert_allclose(far.positions, [[0, 0, 0], [0, 1, 0], [0, 2, 0], [0, 3, 0]], atol=1e-12)


def test_fabrik_batch_and_corrections_through_the_hierarchy():
    rng = np.random.default_rng(7)
    points = np.cumsum(rng.normal(size=(20, 5, 3)) * 0.3, axis=1)
    parents = np.arange(5) - 1
    targets = points[:, 0] + rng.normal(size=(20, 3)) * 0.4
    batch = fabrik(points, targets, iterations=200, tolerance=1e-10)
    for i in range(0, 20, 5):
        one = fabrik(points[i], targets[i], iterations=batch.iterations, tolerance=0.0)
        np.testing.assert_allclose(batch.positions[i], one.positions, atol=1e-9)
    # rotations: a 5-joint chain whose joints carry random local rotations
    rot = quat_from_axis_angle(rng.normal(size=(5, 3)), rng.uniform(-1, 1, 5))
    local_t, world = chain_through(points[0], rot)
    np.testing.assert_allclose(world[:, :3, 3], points[0], atol=1e-12)
    solved = fabrik(points[0], targets[0], iterations=200, tolerance=1e-12)
    corr = chain_corrections(world, solved.positions)
    after = world_matrices(compose(local_t, apply_corrections(rot, np.arange(5), corr), np.ones((5, 3))), parents)
    np.testing.assert_allclose(after[:, :3, 3], solved.positions, atol=1e-9)
    assert_quat_close(corr[-1], [0.0, 0.0, 0.0, 1.0])
