"""Keyframe reduction: the bound holds at every time, and it removes what is redundant."""

from __future__ import annotations

import numpy as np
import pytest

import animkit
from animkit.anim.sampling import sample
from animkit.ops.reduce import keep_mask, reduce_animation, reduce_sampler
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene
from animkit.scene.transforms import quat_from_axis_angle
from helpers import corpus_dir


def test_collinear_keys_collapse_to_the_ends():
    times = np.linspace(0, 1, 11)
    values = np.stack([times * 2, -times, np.ones_like(times)], axis=1)
    assert np.flatnonzero(keep_mask(times, values, 1e-9)).tolist() == [0, 10]


def test_a_corner_is_kept():
    times = np.arange(5.0)
    values = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [2, 2, 0]], float)
    assert np.flatnonzero(keep_mask(times, values, 1e-6)).tolist() == [0, 2, 4]


def test_constant_rotation_speed_is_one_segment():
    times = np.linspace(0, 1, 9)
    quats = quat_from_axis_angle([0, 1, 0], np.linspace(0, 2.0, 9))
    assert np.flatnonzero(keep_mask(times, quats, 1e-6, rotation=True)).tolist() == [0, 8]


def test_step_keeps_every_change():
    smp = Sampler(np.arange(6.0), [[0], [0], [1], [1], [1], [3]], "STEP")
    out = reduce_sampler(smp, 1e-6)
    assert out.times.tolist() == [0, 2, 5]
    t = np.linspace(0, 5, 101)
    np.testing.assert_array_equal(sample(out, t), sample(smp, t))


@pytest.mark.parametrize("tol", [1e-3, 1e-2, 0.1])
def test_bound_holds_between_keys_on_noisy_curve(tol):
    rng = np.random.default_rng(1)
    times = np.sort(rng.uniform(0, 10, 400))
    values = np.cumsum(rng.normal(scale=0.01, size=(400, 3)), axis=0)
    smp = Sampler(times, values)
    out = reduce_sampler(smp, tol)
    t = np.linspace(times[0], times[-1], 20000)
    err = np.linalg.norm(sample(out, t) - sample(smp, t), axis=1).max()
    assert err <= tol * (1 + 1e-6)
    # steps of ~0.017 each: at 1e-3 nearly every key is needed, at 0.1 most are not
    assert out.num_keys <= smp.num_keys
    if tol >= 0.1:
        assert out.num_keys < smp.num_keys / 2


def test_mocap_clip_reduces_within_bound():
    scene = animkit.load(corpus_dir() / "assimp" / "BVH" / "01_01.bvh")
    anim = scene.animations[0]
    reduced, report = reduce_animation(anim, translation_tol=1e-3, rotation_tol_deg=0.25)
    assert report.keys_before == anim.num_keys == 88064
    assert report.ratio < 0.6
    for i, (a, b) in enumerate(zip(anim.samplers, reduced.samplers, strict=True)):
        path = next(c.path for c in anim.channels if c.sampler == i)
        t = np.linspace(0, anim.duration, 3001)
        va, vb = sample(a, t, rotation=path == "rotation"), sample(b, t, rotation=path == "rotation")
        if path == "rotation":
            angle = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(va * vb, axis=1)), 0, 1)))
            assert angle.max() <= 0.25 + 1e-3
        else:
            assert np.linalg.norm(va - vb, axis=1).max() <= 1e-3 + 1e-6


def test_weights_are_bounded_per_component():
    # two morph weights each 6e-5 off a straight line: 8.5e-5 apart as a vector
    times = np.arange(3.0)
    values = np.array([[0.0, 0.0], [0.5 + 6e-5, 0.5 - 6e-5], [1.0, 1.0]])
    assert np.flatnonzero(keep_mask(times, values, 8e-5, componentwise=True)).tolist() == [0, 2]
    assert np.flatnonzero(keep_mask(times, values, 8e-5)).tolist() == [0, 1, 2]
    mesh = Mesh("m", positions=np.zeros((1, 3)), indices=np.zeros((0, 3)), morph_targets=np.zeros((2, 1, 3)))
    anim = Animation("w", [Sampler(times, values)], [Channel(0, 0, "weights")])
    animkit.validate(Scene([Node("n", mesh=0)], [mesh], animations=[anim]))
    reduced, report = reduce_animation(anim, weights_tol=8e-5)
    assert reduced.samplers[0].times.tolist() == [0.0, 2.0] and report.by_path == {"weights": (3, 2)}
