"""Hand-computed cases for the animation core (the study's worked example and friends)."""

from __future__ import annotations

import numpy as np
import pytest

import animkit
from animkit import Animation, Channel, Mesh, Node, Sampler, Scene, Skin
from animkit.anim.playback import clip_time
from animkit.anim.sampling import sample, segments, slerp
from animkit.scene.transforms import quat_from_axis_angle, quat_to_matrix3
from helpers import assert_quat_close


def bone_scene(move_to: float) -> Scene:
    """The study's example: a bone at (0,50,0) influencing one vertex at (0,51,0)."""
    nodes = [Node("root"), Node("bone", parent=0, translation=[0, 50, 0]), Node("mesh", mesh=0, skin=0)]
    mesh = Mesh("m", positions=[[0, 51, 0]], indices=np.zeros((0, 3)), joints=[[0]], weights=[[1.0]])
    offset = np.eye(4)
    offset[1, 3] = -50.0  # the bone offset matrix: inverse of the bone's bind world matrix
    anim = Animation("move", [Sampler([0.0, 1.0], [[0, 50, 0], [0, move_to, 0]])], [Channel(0, 1, "translation")])
    return Scene(nodes, [mesh], [Skin([1], [offset])], [anim])


def test_study_worked_example_uses_bone_offset_matrix():
    scene = bone_scene(51.0)
    animkit.validate(scene)
    frame = animkit.evaluate(scene, "move", 1.0)
    np.testing.assert_allclose(frame.meshes[0].positions[0], [0, 52, 0], atol=1e-5)
    # multiplying by the bone's world matrix alone (no offset) would give (0, 102, 0)
    wrong = frame.node_world[1] @ np.array([0, 51, 0, 1.0])
    np.testing.assert_allclose(wrong[:3], [0, 102, 0])
    # in the bind pose the vertex stays where it was modelled
    np.testing.assert_allclose(animkit.evaluate(scene, "move", 0.0).meshes[0].positions[0], [0, 51, 0], atol=1e-5)


def test_slerp_halfway_is_45_degrees_about_y():
    q0 = quat_from_axis_angle([0, 1, 0], 0.0)
    q1 = quat_from_axis_angle([0, 1, 0], np.pi / 2)
    mid = slerp(q0, q1, 0.5)
    assert_quat_close(mid, quat_from_axis_angle([0, 1, 0], np.pi / 4))
    np.testing.assert_allclose(np.linalg.norm(mid), 1.0)
    # a quarter of the way: 22.5 degrees, not the nlerp angle
    quarter = slerp(q0, q1, 0.25)
    angle = 2 * np.degrees(np.arctan2(np.linalg.norm(quarter[:3]), quarter[3]))
    assert angle == pytest.approx(22.5, abs=1e-9)


def test_rotation_key_stored_as_minus_q_takes_short_way():
    q0 = quat_from_axis_angle([0, 0, 1], np.radians(10))
    q1 = -quat_from_axis_angle([0, 0, 1], np.radians(30))  # same rotation as +q1
    smp = Sampler([0.0, 1.0], [q0, q1])
    mid = sample(smp, 0.5, rotation=True)[0]
    assert_quat_close(mid, quat_from_axis_angle([0, 0, 1], np.radians(20)))


def test_three_joint_chain_world_positions():
    """Each joint is 1 unit along its parent's +X and turns 90 degrees about Z."""
    rz = quat_from_axis_angle([0, 0, 1], np.pi / 2)
    nodes = [Node("j0", rotation=rz), Node("j1", parent=0, translation=[1, 0, 0], rotation=rz),
             Node("j2", parent=1, translation=[1, 0, 0], rotation=rz), Node("tip", parent=2, translation=[1, 0, 0])]
    frame = animkit.evaluate(Scene(nodes), None, 0.0)
    positions = frame.node_world[:, :3, 3]
    # j0 at origin facing +Y; j1 at (0,1,0) facing -X; j2 at (-1,1,0) facing -Y; tip at (-1,0,0)
    np.testing.assert_allclose(positions, [[0, 0, 0], [0, 1, 0], [-1, 1, 0], [-1, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(frame.node_world[3, :3, :3], quat_to_matrix3(rz) @ quat_to_matrix3(rz) @ quat_to_matrix3(rz),
                               atol=1e-12)


def test_step_holds_until_next_key():
    smp = Sampler([0.0, 1.0, 2.0], [[0.0], [10.0], [20.0]], "STEP")
    np.testing.assert_array_equal(sample(smp, [0.0, 0.5, 0.999, 1.0, 1.5, 2.0, 5.0])[:, 0], [0, 0, 0, 10, 10, 20, 20])


def test_linear_and_clamping():
    smp = Sampler([1.0, 3.0], [[0.0, 2.0, 4.0], [10.0, 0.0, 4.0]])
    out = sample(smp, [-1.0, 1.0, 1.5, 3.0, 10.0])
    np.testing.assert_allclose(out, [[0, 2, 4], [0, 2, 4], [2.5, 1.5, 4], [10, 0, 4], [10, 0, 4]])


def test_cubicspline_equals_hand_computed_hermite():
    times = [0.0, 2.0]
    values = [[1.0], [3.0]]
    in_t = [[0.0], [-1.0]]
    out_t = [[0.5], [0.0]]
    smp = Sampler(times, values, "CUBICSPLINE", in_tangents=in_t, out_tangents=out_t)
    t = 0.5  # s = 0.25, segment length 2
    s = 0.25
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    expected = h00 * 1.0 + h10 * 2.0 * 0.5 + h01 * 3.0 + h11 * 2.0 * (-1.0)
    assert sample(smp, t)[0, 0] == pytest.approx(expected, abs=1e-12)
    assert sample(smp, [0.0, 2.0, 3.0])[:, 0].tolist() == [1.0, 3.0, 3.0]


def test_segments_single_key():
    i0, i1, alpha, dt = segments(np.array([0.5]), np.array([0.0, 0.5, 9.0]))
    assert i0.tolist() == [0, 0, 0] and i1.tolist() == [0, 0, 0]
    assert alpha.tolist() == [0, 0, 0] and dt.tolist() == [0, 0, 0]


def test_clip_time_modes():
    t = np.array([0.0, 0.5, 1.0, 1.25, 2.5, 3.5])
    np.testing.assert_allclose(clip_time(t, 1.0, "once"), [0, 0.5, 1, 1, 1, 1])
    np.testing.assert_allclose(clip_time(t, 1.0, "loop"), [0, 0.5, 0, 0.25, 0.5, 0.5])
    np.testing.assert_allclose(clip_time(t, 1.0, "pingpong"), [0, 0.5, 1, 0.75, 0.5, 0.5])
    np.testing.assert_allclose(clip_time(t, 1.0, "loop", speed=2.0), [0, 0, 0, 0.5, 0, 0])
    np.testing.assert_allclose(clip_time([0.25], 1.0, "once", speed=-1.0), [0.75])
    with pytest.raises(ValueError, match="mode"):
        clip_time(t, 1.0, "bounce")


def test_batched_pose_equals_per_time_pose():
    scene = bone_scene(60.0)
    scene.animations[0].samplers.append(Sampler([0.0, 2.0], [quat_from_axis_angle([1, 0, 0], 0.0),
                                                             quat_from_axis_angle([1, 0, 0], 1.0)]))
    scene.animations[0].channels.append(Channel(1, 1, "rotation"))
    plan = animkit.anim.PosePlan(scene, scene.animations[0])
    times = np.linspace(-0.5, 2.5, 13)
    batch = plan.sample(times)
    assert batch.translation.shape == (13, 3, 3) and batch.rotation.shape == (13, 3, 4)
    world = plan.world(batch)
    for k, t in enumerate(times):
        single = plan.sample(t)
        np.testing.assert_allclose(batch.translation[k], single.translation)
        np.testing.assert_allclose(world[k], plan.world(single), atol=1e-12)


def test_rigid_mesh_takes_node_world_and_skinned_ignores_own_node():
    mesh = Mesh("tri", positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], indices=[[0, 1, 2]],
                normals=[[0, 0, 1]] * 3)
    nodes = [Node("parent", translation=[5, 0, 0], scale=[2, 2, 2]), Node("rigid", parent=0, mesh=0)]
    frame = animkit.evaluate(Scene(nodes, [mesh]), None, 0.0)
    np.testing.assert_allclose(frame.meshes[0].positions, [[5, 0, 0], [7, 0, 0], [5, 2, 0]])
    np.testing.assert_allclose(frame.meshes[0].normals, [[0, 0, 1]] * 3, atol=1e-6)
    # skinned: the mesh node sits far away, but only the palette counts
    scene = bone_scene(50.0)
    scene.nodes[2].translation = np.array([100.0, 0, 0])
    np.testing.assert_allclose(animkit.evaluate(scene, "move", 0.0).meshes[0].positions[0], [0, 51, 0], atol=1e-5)


def test_two_influences_blend_linearly():
    nodes = [Node("a"), Node("b", translation=[0, 0, 0]), Node("m", mesh=0, skin=0)]
    mesh = Mesh("m", positions=[[1, 0, 0]], indices=np.zeros((0, 3)), joints=[[0, 1]], weights=[[0.25, 0.75]])
    anim = Animation("lift", [Sampler([0.0, 1.0], [[0, 0, 0], [0, 4, 0]])], [Channel(0, 1, "translation")])
    scene = Scene(nodes, [mesh], [Skin([0, 1], [np.eye(4), np.eye(4)])], [anim])
    np.testing.assert_allclose(animkit.evaluate(scene, "lift", 1.0).meshes[0].positions[0], [1, 3, 0], atol=1e-6)


def test_morph_frame_and_keyframe_animation():
    base = np.zeros((2, 3), np.float32)
    frames = np.array([[[0, 0, 0], [1, 0, 0]], [[0, 2, 0], [1, 2, 0]], [[0, 4, 0], [1, 4, 0]]], np.float32)
    mesh = Mesh("m", positions=base, indices=np.zeros((0, 3)), morph_targets=frames - base)
    one_hot = np.eye(3)
    for mode, expected in (("STEP", [0, 2, 0]), ("LINEAR", [0, 3, 0])):
        anim = Animation(mode, [Sampler([0.0, 0.1, 0.2], one_hot, mode)], [Channel(0, 0, "weights")])
        scene = Scene([Node("n", mesh=0)], [mesh], animations=[anim])
        animkit.validate(scene)
        np.testing.assert_allclose(animkit.evaluate(scene, mode, 0.15).meshes[0].positions[0], expected, atol=1e-6)
