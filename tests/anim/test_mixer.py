"""The mixer: weights, crossfades, masks and additive layers, against hand-computed poses."""

from __future__ import annotations

import numpy as np
import pytest

import animkit
from animkit import Animation, Channel, Node, Sampler, Scene
from animkit.anim.mixer import Mixer
from animkit.scene.transforms import quat_from_axis_angle
from helpers import assert_quat_close


def qz(deg: float) -> np.ndarray:
    return quat_from_axis_angle([0, 0, 1], np.radians(deg))


def two_joint_scene() -> Scene:
    nodes = [Node("hip"), Node("knee", parent=0, translation=[0, -1, 0])]
    turn = Animation("turn", [Sampler([0.0, 1.0], [qz(0), qz(90)]), Sampler([0.0, 1.0], [[0, 0, 0], [2, 0, 0]])],
                     [Channel(0, 0, "rotation"), Channel(1, 0, "translation")])
    hold = Animation("hold", [Sampler([0.0, 1.0], [qz(0), qz(0)])], [Channel(0, 0, "rotation")])
    bend = Animation("bend", [Sampler([0.0, 1.0], [qz(0), qz(20)])], [Channel(0, 1, "rotation")])
    nod = Animation("nod", [Sampler([0.0, 1.0], [qz(0), qz(20)])], [Channel(0, 0, "rotation")])
    return Scene(nodes, animations=[turn, hold, bend, nod])


def test_one_action_at_full_weight_is_the_clip():
    scene = two_joint_scene()
    mixer = Mixer(scene)
    mixer.play("turn", mode="once")
    mixer.update(0.5)
    pose = mixer.pose()
    assert_quat_close(pose.rotation[0], qz(45))
    np.testing.assert_allclose(pose.translation[0], [1, 0, 0])


def test_half_weight_blends_with_the_rest_pose():
    mixer = Mixer(two_joint_scene())
    mixer.play("turn", weight=0.5, mode="once")
    mixer.update(1.0)
    pose = mixer.pose()
    assert_quat_close(pose.rotation[0], qz(45))
    np.testing.assert_allclose(pose.translation[0], [1, 0, 0])


def test_crossfade_halfway_is_the_midpoint_and_then_the_old_clip_is_dropped():
    scene = two_joint_scene()
    mixer = Mixer(scene)
    mixer.play("turn", mode="once")
    mixer.update(1.0)  # turn holds 90 degrees from here on
    mixer.crossfade("hold", 1.0, mode="once")
    mixer.update(0.5)
    assert [round(a.weight, 6) for a in mixer.actions] == [0.5, 0.5]
    assert_quat_close(mixer.pose().rotation[0], qz(45))
    mixer.update(0.5)
    assert len(mixer.actions) == 1 and mixer.actions[0].weight == 1.0
    assert_quat_close(mixer.pose().rotation[0], qz(0))


def test_mask_limits_a_clip_to_some_nodes():
    scene = two_joint_scene()
    mixer = Mixer(scene)
    mixer.play("turn", mode="once", mask=[0.0, 1.0])  # the hip is masked out
    mixer.update(1.0)
    pose = mixer.pose()
    assert_quat_close(pose.rotation[0], qz(0))
    np.testing.assert_allclose(pose.translation[0], [0, 0, 0])
    with pytest.raises(ValueError, match="mask"):
        mixer.play("turn", mask=[1.0])


def test_additive_layer_adds_its_motion():
    mixer = Mixer(two_joint_scene())
    mixer.play("turn", mode="once")
    mixer.play("nod", mode="once", additive=True)
    mixer.play("bend", mode="once", weight=0.5, additive=True)
    mixer.update(0.5)
    pose = mixer.pose()
    assert_quat_close(pose.rotation[0], qz(45 + 10))  # turn at 45 plus nod at 10
    assert_quat_close(pose.rotation[1], qz(5))  # half of bend's 10 at t = 0.5
    world = mixer.evaluate().node_world
    # the knee hangs 1 below the hip, turned by the hip's 55 degrees
    np.testing.assert_allclose(world[1, :3, 3], [1 + np.sin(np.radians(55)), -np.cos(np.radians(55)), 0], atol=1e-9)


def test_mixer_matches_evaluate_on_the_demo_character():
    scene = animkit.demo_character()
    mixer = Mixer(scene)
    mixer.play("walk")
    mixer.update(0.37)
    ours = mixer.evaluate()
    ref = animkit.evaluate(scene, "walk", 0.37)
    np.testing.assert_allclose(ours.node_world, ref.node_world, atol=1e-6)  # the compiled pose: float32 slerp constants
    np.testing.assert_allclose(ours.meshes[0].positions, ref.meshes[0].positions, atol=1e-5)
    # a crossfade into the wave changes the arms but stays a valid, finite pose
    mixer.crossfade("wave", 0.3)
    mixer.update(0.15)
    mid = mixer.evaluate().meshes[0].positions
    assert np.all(np.isfinite(mid)) and np.abs(mid - ref.meshes[0].positions).max() > 0.01
