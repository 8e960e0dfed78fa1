"""animkit.anim.legs and animkit.anim.footplant: legs by name, feet on the ground, knees never backwards."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import animkit
from animkit.anim.footplant import FootPlanter
from animkit.anim.legs import find_legs, pelvis_of
from animkit.anim.terrain import Terrain
from animkit.demo.character import build_character
from animkit.scene.model import Node, Scene
from helpers import corpus_path

CMU_NAMES = {"pelvis": "Hips", "thigh_l": "LeftUpLeg", "shin_l": "LeftLeg", "foot_l": "LeftFoot",
             "thigh_r": "RightUpLeg", "shin_r": "RightLeg", "foot_r": "RightFoot"}


@pytest.fixture(scope="module")
def scene() -> Scene:
    return build_character()


def flat(height: float = 0.0) -> Terrain:
    return Terrain.from_function(lambda x, z: np.full(np.shape(x), height))


def hills() -> Terrain:
    """Rolling hills of +-20 cm (a grid, as files store it)."""
    return Terrain.from_function(lambda x, z: 0.2 * np.sin(2 * np.pi * z / 3.0) * np.cos(2 * np.pi * x / 4.0)).sample_grid(
        (133, 49), (-1.2, 1.2, -1.0, 5.6))


def walk_across(planter: FootPlanter, seconds: float = 3.0, rate: float = 120.0) -> tuple[np.ndarray, np.ndarray]:
    """(clip times, offsets) of one character walking across at the clip's ground speed."""
    clock = np.arange(int(seconds * rate)) / rate
    offsets = np.zeros((clock.size, 3))
    offsets[:, 2] = -0.25 + planter.velocity[2] * clock
    return np.mod(clock, planter.animation.duration), offsets


def renamed(scene: Scene, names: dict[str, str], prefix: str = "") -> Scene:
    out = copy.deepcopy(scene)
    for node in out.nodes:
        if node.name in names:
            node.name = prefix + names[node.name]
        elif node.name.endswith(("_l", "_r")) or node.name in ("spine", "chest", "neck", "head"):
            node.name = prefix + node.name.title()
    return out


# -- legs -----------------------------------------------------------------------------------------


def test_demo_legs_by_name(scene: Scene):
    legs = find_legs(scene)
    assert [(leg.name, leg.hip, leg.knee, leg.ankle, leg.toe) for leg in legs] == [
        ("left", 13, 14, 15, None), ("right", 16, 17, 18, None)]
    assert pelvis_of(scene, legs) == scene.node_index("pelvis")


@pytest.mark.parametrize("prefix, names", [
    ("", CMU_NAMES),
    ("mixamorig:", CMU_NAMES),
    ("", {"thigh_l": "LeftHip", "shin_l": "LeftKnee", "foot_l": "LeftAnkle", "thigh_r": "RightHip",
          "shin_r": "RightKnee", "foot_r": "RightAnkle"}),
    ("Bip01 ", {"thigh_l": "L Thigh", "shin_l": "L Calf", "foot_l": "L Foot", "thigh_r": "R Thigh",
                "shin_r": "R Calf", "foot_r": "R Foot"}),
    ("", {"thigh_l": "thigh.L", "shin_l": "shin.L", "foot_l": "foot.L", "thigh_r": "thigh.R", "shin_r": "shin.R",
          "foot_r": "foot.R"}),
])
def test_common_skeleton_names(scene: Scene, prefix: str, names: dict[str, str]):
    other = renamed(scene, names, prefix)
    legs = find_legs(other)
    assert [(leg.hip, leg.knee, leg.ankle) for leg in legs] == [(13, 14, 15), (16, 17, 18)]


def test_legs_given_or_missing(scene: Scene):
    legs = find_legs(scene, [("thigh_l", "shin_l", "foot_l"), (16, 17, 18)])
    assert [(leg.hip, leg.ankle) for leg in legs] == [(13, 15), (16, 18)]
    bare = Scene(nodes=[Node(name="root"), Node(name="a", parent=0), Node(name="b", parent=1)])
    with pytest.raises(ValueError, match="no legs found by name.*LeftUpLeg/LeftLeg/LeftFoot.*pass legs="):
        find_legs(bare)
    with pytest.raises(ValueError, match="the knee must descend from the hip"):
        find_legs(scene, [("thigh_l", "shin_r", "foot_r")])
    with pytest.raises(ValueError, match="must be \\(hip, knee, ankle"):
        find_legs(scene, [("thigh_l", "shin_l")])


def test_demo_legs_measured(scene: Scene):
    planter = FootPlanter(scene, "walk", flat())
    np.testing.assert_allclose(planter.knee_axes, [[1.0, 0.0, 0.0]] * 2, atol=1e-9)  # the knee bends about +X
    np.testing.assert_allclose([leg.foot_up for leg in planter.legs], [[0.0, 1.0, 0.0]] * 2, atol=1e-12)
    np.testing.assert_allclose(planter.foot_heights, 0.09, atol=1e-6)  # the ankle 9 cm above the shoe's sole
    assert planter.leg_length == pytest.approx(0.42 + 0.41)
    assert planter.track.period == pytest.approx(1.0)
    # the in-place walk's ground speed; the feet down half a cycle apart, for about half a cycle each
    assert planter.velocity[2] == pytest.approx(1.299, abs=0.005)
    down = planter.track.contact.mean(axis=0)
    np.testing.assert_allclose(down, 0.5, atol=0.05)
    assert np.sum(planter.track.contact[:, 0] & planter.track.contact[:, 1]) <= 2  # double support: a sample or two


# -- foot placement -------------------------------------------------------------------------------


def test_flat_raised_ground_is_a_translation(scene: Scene):
    low, high = FootPlanter(scene, "walk", flat(0.0)), FootPlanter(scene, "walk", flat(0.15))
    times, offsets = walk_across(low, 1.0, 60.0)
    a, b = low.apply(times, offsets), high.apply(times, offsets)
    np.testing.assert_allclose(b.world[:, :19, :3, 3] - a.world[:, :19, :3, 3], np.tile([0.0, 0.15, 0.0], (60, 19, 1)),
                               atol=1e-7)  # a nearly straight knee amplifies rounding (acos near 1)
    np.testing.assert_allclose(b.gap, a.gap, atol=1e-9)
    assert np.abs(a.gap[a.planted]).max() < 1e-9


def test_feet_on_a_slope(scene: Scene):
    """On the plane y = 0.2 z the planted soles are on it and the feet's up axes along its normal."""
    planter = FootPlanter(scene, "walk", Terrain.from_function(lambda x, z: 0.2 * z))
    times, offsets = walk_across(planter, 2.0, 60.0)
    res = planter.apply(times, offsets)
    assert res.planted.sum() > 100
    assert np.abs(res.gap[res.planted]).max() < 1e-9
    up = np.einsum("cfij,j->cfi", res.world[:, planter.ankles, :3, :3], [0.0, 1.0, 0.0])
    normal = np.array([0.0, 1.0, -0.2]) / np.sqrt(1.04)
    np.testing.assert_allclose(up[res.planted], np.broadcast_to(normal, up[res.planted].shape), atol=1e-9)
    # walking uphill the pelvis climbs with the slope: 0.2 x 1.3 m/s x 2 s = 52 cm over the walk
    assert res.pelvis_offset[-1] - res.pelvis_offset[0] == pytest.approx(0.2 * planter.velocity[2] * (119 / 60), abs=0.06)


def test_hills_gap_knees_pelvis_and_no_pop(scene: Scene):
    planter = FootPlanter(scene, "walk", hills())
    times, offsets = walk_across(planter, 4.0, 120.0)
    res = planter.apply(times, offsets)
    assert np.abs(res.gap[res.planted]).max() < 1e-9  # goal: 1 cm
    assert res.knee_angle.max() <= np.pi  # never past straight (a straight leg is pi exactly)
    assert np.degrees(res.knee_angle.min()) > 60.0
    # the pelvis never moves up or down faster than pelvis_speed leg lengths / s
    assert np.abs(np.diff(res.pelvis_offset)).max() * 120.0 <= planter.pelvis_speed * planter.leg_length + 1e-6
    assert res.pelvis_offset.min() < -0.15 and res.pelvis_offset.max() > 0.1
    # nothing pops: the correction of each ankle (adapted minus placed animation) is continuous in time,
    # its largest change per frame halves when the frame rate doubles (a jump would not shrink)
    steps = []
    for rate in (120.0, 240.0):
        times, offsets = walk_across(planter, 2.0, rate)
        plain = planter.plan.world(planter.plan.sample(times))[:, planter.ankles][..., :3, 3] + offsets[:, None]
        adapted = planter.apply(times, offsets).world[:, planter.ankles][..., :3, 3]
        steps.append(np.linalg.norm(np.diff(adapted - plain, axis=0), axis=-1).max())
    assert steps[0] < 0.02 and steps[1] < 0.55 * steps[0]


def test_batch_equals_one_by_one(scene: Scene):
    planter = FootPlanter(scene, "walk", hills())
    rng = np.random.default_rng(2)
    times = rng.uniform(0.0, 1.0, 12)
    offsets = np.stack([rng.uniform(-0.5, 0.5, 12), np.zeros(12), rng.uniform(0.0, 4.0, 12)], axis=1)
    batch = planter.apply(times, offsets)
    for i in range(12):
        one = planter.apply(times[i:i + 1], offsets[i])
        np.testing.assert_allclose(batch.world[i], one.world[0], atol=1e-12)
        np.testing.assert_allclose(batch.pose.rotation[i], one.pose.rotation[0], atol=1e-12)


def test_pose_feeds_the_hierarchy_and_skinning(scene: Scene):
    """The returned Pose is the world matrices' source: plan.world(pose) gives them back; skinning follows."""
    from animkit.anim.evaluate import deform_meshes

    planter = FootPlanter(scene, "walk", hills())
    res = planter.apply(np.array([0.5]), np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(planter.plan.world(res.pose), res.world, atol=1e-12)
    (mesh,) = deform_meshes(scene, res.pose.weights, res.world[0])
    sole = mesh.positions[:, 1].min()  # the lowest vertex of the body: a shoe on the ground
    under = planter.terrain.height(*mesh.positions[np.argmin(mesh.positions[:, 1])][[0, 2]])
    assert abs(sole - under) < 0.03


def test_mixamo_names_give_the_same_motion(scene: Scene):
    mixamo = renamed(scene, CMU_NAMES, "mixamorig:")
    times, offsets = np.array([0.1, 0.45, 0.8]), np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.2], [0.1, 0.0, 2.0]])
    a = FootPlanter(scene, "walk", hills()).apply(times, offsets)
    b = FootPlanter(mixamo, "walk", hills()).apply(times, offsets)
    np.testing.assert_allclose(a.world, b.world, atol=1e-12)


def test_planter_preconditions(scene: Scene):
    planter = FootPlanter(scene, "walk", flat())
    with pytest.raises(ValueError, match="pose must be batched"):
        planter.solve(planter.plan.sample(0.3), np.array([0.3]))
    with pytest.raises(ValueError, match="blend_time"):
        FootPlanter(scene, "walk", flat(), blend_time=-1.0)


def test_cmu_mocap_skeleton():
    """CMU 01_01 (BVH, no mesh): legs by name, foot heights from the toes, knees never backwards."""
    path = corpus_path() / "assimp" / "BVH" / "01_01.bvh"
    if not path.is_file():
        pytest.skip(f"{path} not found (set ANIMKIT_CORPUS)")
    mocap = animkit.load(path)
    planter = FootPlanter(mocap, None, flat(float(np.float64(0.0))))
    assert [mocap.nodes[leg.hip].name for leg in planter.legs] == ["LeftUpLeg", "RightUpLeg"]
    assert mocap.nodes[planter.pelvis].name == "Hips"
    assert 0.5 < planter.foot_heights.min() <= planter.foot_heights.max() < 5.0  # cgspeed units (~5.6 cm each)
    times = np.linspace(0.0, planter.animation.duration, 200)
    res = planter.apply(times)
    assert res.knee_angle.max() <= np.pi + 1e-9
    assert res.planted.any()
