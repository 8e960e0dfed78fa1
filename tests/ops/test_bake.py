"""Skeletal -> explicit baking (animkit.ops.bake): frame times, raw frames, the morph-target Scene."""

from __future__ import annotations

import numpy as np
import pytest

import animkit
from animkit.ops.bake import BakedFrames, bake, bake_frames, frame_times
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import quat_from_axis_angle


def turning_scene() -> Scene:
    """One joint turning 0 -> 90 degrees about +Y in 1 s; vertex 0 at (1, 0, 0) is bound to it only."""
    q0 = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), 0.0)
    q1 = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), np.pi / 2)
    mesh = Mesh(name="bar", positions=[[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 0.0]], indices=[[0, 1, 2]],
                normals=[[0.0, 0.0, 1.0]] * 3, uvs=[[0, 0], [1, 0], [0, 1]],
                joints=[[0], [0], [0]], weights=[[1.0], [1.0], [1.0]])
    anim = Animation("turn", [Sampler([0.0, 1.0], [q0, q1], "LINEAR")], [Channel(0, 0, "rotation")])
    return Scene(nodes=[Node("joint"), Node("body", mesh=0, skin=0)], meshes=[mesh],
                 skins=[Skin([0], np.eye(4)[None])], animations=[anim])


def test_frame_times() -> None:
    t = frame_times(0.0, 1.0, 30.0)
    assert t.shape == (31,) and t[0] == 0.0 and t[-1] == 1.0
    np.testing.assert_allclose(np.diff(t), 1 / 30, atol=1e-12)
    t = frame_times(0.0, 1.05, 10.0)  # not a whole number of frames: the end is added
    np.testing.assert_allclose(t, [0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.05], atol=1e-12)
    assert frame_times(2.0, 0.0, 30.0).tolist() == [2.0]
    with pytest.raises(ValueError, match="fps"):
        frame_times(0.0, 1.0, 0.0)


def test_bake_frames_are_skinned_positions() -> None:
    scene = turning_scene()
    frames = bake_frames(scene, "turn", fps=4.0)
    assert isinstance(frames, BakedFrames)
    assert frames.positions.shape == (5, 3, 3) and frames.positions.dtype == np.float32
    assert frames.normals is not None and frames.normals.shape == (5, 3, 3)
    np.testing.assert_allclose(frames.times, [0, 0.25, 0.5, 0.75, 1.0])
    # vertex 0 at 45 degrees (t = 0.5): rotation about +Y takes +X to (cos, 0, -sin)
    np.testing.assert_allclose(frames.positions[2, 0], [np.sqrt(0.5), 0.0, -np.sqrt(0.5)], atol=1e-6)
    np.testing.assert_allclose(frames.positions[4, 1], [0.0, 0.0, -2.0], atol=1e-6)
    np.testing.assert_allclose(frames.normals[4, 0], [1.0, 0.0, 0.0], atol=1e-6)


def test_frame_lerp_between_frames_vs_slerp_hand_computed() -> None:
    frames = bake_frames(turning_scene(), "turn", fps=1.0)  # frames at 0 s and 1 s only
    mid = frames.at(0.5)
    np.testing.assert_allclose(mid[0], [0.5, 0.0, -0.5], atol=1e-6)  # lerp of (1,0,0) and (0,0,-1)
    skeletal = animkit.evaluate(turning_scene(), "turn", 0.5).meshes[0].positions[0]
    # the skeleton keeps the radius (|p| = 1), the lerp cuts the chord (|p| = sqrt(1/2)): gap 1 - sqrt(1/2)
    assert np.linalg.norm(skeletal - mid[0]) == pytest.approx(1.0 - np.sqrt(0.5), abs=1e-6)
    np.testing.assert_allclose(frames.at(-1.0), frames.positions[0])  # clamped
    np.testing.assert_allclose(frames.at(9.0), frames.positions[-1])


def test_baked_scene_structure() -> None:
    scene = turning_scene()
    baked = bake(scene, "turn", fps=4.0)
    assert animkit.validate(baked, raise_errors=False) == []
    assert baked.source_format == "baked" and len(baked.skins) == 0
    mesh = baked.meshes[0]
    assert mesh.num_morph_targets == 5 and mesh.morph_targets.dtype == np.float32
    assert mesh.morph_targets.nbytes == 5 * 3 * 3 * 4
    assert mesh.target_names[:2] == ["turn_000", "turn_001"]
    np.testing.assert_allclose(mesh.morph_targets[0], 0.0)  # base = frame 0
    assert mesh.uvs is not None and mesh.indices.tolist() == [[0, 1, 2]]
    (anim,) = baked.animations
    (sampler,) = anim.samplers
    assert anim.name == "turn" and sampler.interpolation == "LINEAR"
    assert sampler.frames.tolist() == [0, 1, 2, 3, 4] and sampler.num_targets == 5  # one-hot, compact
    assert sampler.values.shape == (5, 0) and sampler.width == 5
    np.testing.assert_array_equal(sampler.dense_values(), np.eye(5))
    assert [(c.node, c.path) for c in anim.channels] == [(0, "weights")]


def test_baked_scene_reproduces_frames_and_frame_lerp() -> None:
    scene = turning_scene()
    frames = bake_frames(scene, "turn", fps=4.0)
    baked = bake(scene, "turn", fps=4.0)
    for f, t in enumerate(frames.times):
        got = animkit.evaluate(baked, "turn", t).meshes[0]
        np.testing.assert_allclose(got.positions, frames.positions[f], atol=1e-6)
        np.testing.assert_allclose(got.normals, frames.normals[f], atol=1e-6)
    for t in (0.1, 0.375, 0.9):
        got = animkit.evaluate(baked, "turn", t).meshes[0].positions
        np.testing.assert_allclose(got, frames.at(t), atol=1e-6)


def test_bake_rigid_animated_mesh() -> None:
    """A mesh without a skin follows its node: baking takes the node's world transform."""
    mesh = Mesh(positions=[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], indices=[[0, 1, 2]])
    anim = Animation("slide", [Sampler([0.0, 2.0], [[0, 0, 0], [4, 0, 0]], "LINEAR")], [Channel(0, 0, "translation")])
    scene = Scene(nodes=[Node("box", mesh=0)], meshes=[mesh], animations=[anim])
    frames = bake_frames(scene, fps=2.0, normals=False)
    assert frames.normals is None and frames.num_frames == 5
    np.testing.assert_allclose(frames.positions[:, 1, 0], [1, 2, 3, 4, 5], atol=1e-6)


def test_bake_frames_bad_instance() -> None:
    with pytest.raises(ValueError, match="instance"):
        bake_frames(turning_scene(), "turn", fps=4.0, instance=3)
