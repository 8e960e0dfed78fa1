"""Skeletal clip compression under one hierarchical error bound.

ops.pose_error (virtual vertices through the chain) against the slow loop and a
worked chord; ops.reduce's RDP ladder and exact optimum against brute force;
ops.compress on the CMU motion capture files, re-measured independently and
after a glTF round trip.  The wrong answer is named too: per-track tolerances,
each right for its own joint, break the bound once errors add up a chain.
"""

from __future__ import annotations

import itertools
import json
import math
import warnings

import numpy as np
import pytest

import animkit
import reference
from animkit.ops import reduce as keyops
from animkit.ops.compress import animation_bytes, compress_clip, raw_bytes
from animkit.ops.pose_error import ERROR_FRACTION, SHELL_FRACTION, ErrorMeter, skeleton_size
from animkit.ops.quantize import SHORT_MAX, dequantize_unit, quantization_angle_deg, quantize_unit
from animkit.ops.reduce import keep_mask, optimal_keep, rdp_thresholds, reduce_animation
from animkit.scene.model import Animation, Channel, Node, Sampler, Scene
from animkit.scene.transforms import quat_from_axis_angle, quat_mul
from helpers import corpus_dir


def chain(joints: int = 6, keys: int = 121, seed: int = 0, noise: float = 0.0) -> Scene:
    """A chain of ``joints`` along +Y (1 unit apart) and an end node; each joint turns smoothly about Z and X."""
    rng = np.random.default_rng(seed)
    nodes = [Node("j0")] + [Node(f"j{i}", i - 1, translation=[0, 1.0, 0]) for i in range(1, joints)]
    nodes.append(Node("end", joints - 1, translation=[0, 1.0, 0]))
    times = np.linspace(0.0, 2.0, keys)
    samplers, channels = [], []
    for j in range(joints):
        a = 0.6 * np.sin(2.1 * times + j) + noise * rng.normal(size=keys)
        b = 0.3 * np.cos(1.3 * times * (j + 1)) + noise * rng.normal(size=keys)
        q = quat_mul(quat_from_axis_angle([0, 0, 1], a), quat_from_axis_angle([1, 0, 0], b))
        samplers.append(Sampler(times, q))
        channels.append(Channel(j, j, "rotation"))
    samplers.append(Sampler(times, np.stack([np.sin(times), 0.1 * times, 0 * times], 1)))
    channels.append(Channel(joints, 0, "translation"))
    return Scene(nodes, animations=[Animation("bend", samplers, channels)])


def perturbed(anim: Animation, scale: float = 1e-3, seed: int = 1) -> Animation:
    rng = np.random.default_rng(seed)
    samplers = [Sampler(s.times, s.values + rng.normal(scale=scale, size=s.values.shape)) for s in anim.samplers]
    return Animation(anim.name, samplers, anim.channels)


# -- the error metric -----------------------------------------------------------------------------


def test_virtual_vertex_error_matches_the_slow_loop():
    scene = chain(4, keys=9)
    anim = scene.animations[0]
    other = perturbed(anim)
    meter = ErrorMeter(scene, anim, shell_distance=0.25)
    got = meter.measure(other)
    for i in (0, 3, 8):
        want = reference.shell_error(scene, anim, other, float(got.times[i]), 0.25)
        np.testing.assert_allclose(got.per_node[i], want, rtol=1e-9, atol=1e-12)
    assert got.max == pytest.approx(got.per_node.max()) and got.max > 0


def test_a_root_turn_moves_the_far_shell_point_by_the_chord():
    theta = 0.01
    nodes = [Node("root"), Node("child", 0, translation=[0, 1.0, 0])]
    times = np.array([0.0, 1.0])
    still = Animation("still", [Sampler(times, np.tile([0, 0, 0, 1.0], (2, 1)))], [Channel(0, 0, "rotation")])
    turned = Animation("turned", [Sampler(times, np.tile(quat_from_axis_angle([0, 0, 1], theta), (2, 1)))],
                       [Channel(0, 0, "rotation")])
    err = ErrorMeter(Scene(nodes), still, shell_distance=0.1).measure(turned)
    chord = 2.0 * math.sin(theta / 2)
    # the child's +Y shell point is 1.1 from the root: it moves on the longest chord
    np.testing.assert_allclose(err.per_node[0], [0.1 * chord, 1.1 * chord], rtol=1e-6)
    assert err.max == pytest.approx(0.0109999542, rel=1e-6)  # 2.2 sin(0.005); the keys are float32


def test_default_shell_and_bound_scale_with_the_skeleton():
    scene = animkit.load(corpus_dir() / "assimp" / "BVH" / "01_01.bvh")
    size = skeleton_size(scene, scene.animations[0])
    assert size == pytest.approx(26.06799, rel=1e-6)  # the T pose's arm span; standing height is 25.65
    meter = ErrorMeter(scene, scene.animations[0], times=np.zeros(1))
    assert meter.shell[0] == pytest.approx(size * SHELL_FRACTION) == pytest.approx(0.46002, rel=1e-4)
    assert ERROR_FRACTION * size == pytest.approx(0.00782, rel=1e-3)


# -- per-track keys: the RDP ladder and the exact optimum ------------------------------------------


def _random_track(rng: np.random.Generator, k: int, rotation: bool) -> tuple[np.ndarray, np.ndarray]:
    times = np.concatenate([[0.0], np.sort(rng.uniform(0.01, 1.0, k - 1))])
    if rotation:
        return times, quat_from_axis_angle([0.3, 0.9, 0.1], np.cumsum(rng.normal(0, 0.1, k)))
    return times, np.cumsum(rng.normal(0, 1, (k, 3)), axis=0)


def test_rdp_thresholds_give_keep_mask_at_every_tolerance():
    rng = np.random.default_rng(7)
    for trial in range(12):
        rotation = trial % 2 == 0
        times, values = _random_track(rng, 40, rotation)
        h = rdp_thresholds(times, values, rotation)
        for tol in np.concatenate([h[np.isfinite(h)][:6], h[np.isfinite(h)][:6] * (1 + 1e-9), [1e-3, 0.1, 1.0]]):
            np.testing.assert_array_equal(h > tol, keep_mask(times, values, float(tol), rotation))


def _brute_force(times: np.ndarray, values: np.ndarray, tol: float, rotation: bool, step: bool) -> int:
    k = len(times)
    for n in range(2, k + 1):
        for mid in itertools.combinations(range(1, k - 1), n - 2):
            kept = np.zeros(k, bool)
            kept[[0, *mid, k - 1]] = True
            left, right = _around(kept, step)
            if keyops._errors(times, values, left, right, rotation, step).max() <= tol:
                return n
    raise AssertionError("every key is always enough")


def _around(kept: np.ndarray, step: bool) -> tuple[np.ndarray, np.ndarray]:
    idx = np.flatnonzero(kept)
    k = kept.shape[0]
    if step:
        left = idx[np.searchsorted(idx, np.arange(k), side="right") - 1]
        return left, left
    seg = np.clip(np.searchsorted(idx, np.arange(k), side="right") - 1, 0, len(idx) - 2)
    return idx[seg], idx[seg + 1]


@pytest.mark.parametrize("layers", [False, True], ids=["all-starts", "layer-by-layer"])
def test_optimal_keep_is_the_fewest_keys_that_pass(monkeypatch: pytest.MonkeyPatch, layers: bool):
    if layers:
        monkeypatch.setattr(keyops, "ALL_STARTS_WORK", 0)
    rng = np.random.default_rng(11)
    for trial in range(60):
        rotation, step = trial % 3 == 0, trial % 4 == 1
        times, values = _random_track(rng, int(rng.integers(3, 10)), rotation)
        tol = 3.0 if rotation else 0.9
        best = optimal_keep(times, values, tol, rotation, step)
        assert best.sum() == _brute_force(times, values, tol, rotation, step), trial
        left, right = _around(best, step)
        assert keyops._errors(times, values, left, right, rotation, step).max() <= tol
        assert best.sum() <= keep_mask(times, values, tol, rotation, step).sum()


def test_optimal_keep_finds_two_keys_on_a_long_nearly_straight_track():
    times = np.linspace(0, 10, 3000)
    values = np.stack([times, 2 * times, np.zeros_like(times)], 1) + np.random.default_rng(0).normal(0, 1e-4, (3000, 3))
    best = optimal_keep(times, values, 1e-3, known=2)
    assert np.flatnonzero(best).tolist() == [0, 2999]


def test_rotation_errors_stay_exact_below_float32_resolution():
    # 2 acos(q . p) reads 0 for these (the float32 length error swamps a 0.001 degree turn)
    q = np.array([quat_from_axis_angle([0, 0, 1], 0.0), quat_from_axis_angle([0, 0, 1], np.radians(1e-3))], np.float32)
    assert keyops.quat_angle_deg(q[0], q[1]) == pytest.approx(1e-3, rel=1e-3)


# -- quantisation -----------------------------------------------------------------------------------


def test_short_codes_follow_the_gltf_formulas():
    q = np.array([[0.0, 0.0, 0.0, 1.0], [0.5, -0.5, 0.5, -0.5], [0.0, -1.0, 0.0, 0.0]])
    codes = quantize_unit(q)
    assert codes.dtype == np.int16 and codes.tolist() == [[0, 0, 0, 32767], [16384, -16384, 16384, -16384],
                                                         [0, -32767, 0, 0]]
    np.testing.assert_array_equal(dequantize_unit([[-32768, 32767, 0, 1]]), np.float32([[-1.0, 1.0, 0.0, 1 / SHORT_MAX]]))
    np.testing.assert_array_equal(quantize_unit(dequantize_unit(codes)), codes)  # no second rounding
    rng = np.random.default_rng(0)
    rand = rng.normal(size=(20000, 4))
    worst = quantization_angle_deg(rand / np.linalg.norm(rand, axis=1, keepdims=True))
    assert 0.001 < worst < 0.0036  # sqrt(4) * 0.5 / 32767 in half-angle radians is 0.0035 degrees


# -- compression ------------------------------------------------------------------------------------


def _per_track(anim: Animation, lever: np.ndarray, displacement: float) -> Animation:
    """Every track reduced alone: rotations within ``displacement / lever`` radians, translations within it."""
    samplers = []
    for s, c in zip(anim.samplers, anim.channels, strict=True):
        rotation = c.path == "rotation"
        tol = math.degrees(displacement / lever[c.node]) if rotation else displacement
        m = keep_mask(s.times, s.values, tol, rotation=rotation)
        samplers.append(Sampler(s.times[m], s.values[m]))
    return Animation("per track", samplers, anim.channels)


def test_per_track_tolerances_break_the_chain_bound_and_the_hierarchy_does_not():
    scene = chain(8, keys=241)
    anim = scene.animations[0]
    meter = ErrorMeter(scene, anim)
    bound = 0.01
    lever = meter.lever_lengths()
    # the wrong answer: every track within the bound at its own lever, the errors left to add up the chain
    wrong = _per_track(anim, lever, bound)
    assert meter.measure(wrong).max > 2.5 * bound  # 3.13 x
    # the safe split (9 tracks on the longest chain) holds with a third of the bound used, at twice the keys
    safe = _per_track(anim, lever, bound / 9)
    assert meter.measure(safe).max < 0.4 * bound
    reduced, report = compress_clip(scene, anim, bound)
    assert report.max_error <= bound and meter.measure(reduced).max == pytest.approx(report.max_error)
    assert report.max_error > 0.9 * bound and report.budget_scale > 2
    assert safe.num_keys > 1.8 * reduced.num_keys  # 1297 and 676
    assert report.keys_optimal < report.keys_rdp  # 560 and 692 under the same per-track tolerances


def test_constant_and_spline_tracks():
    scene = chain(3, keys=101)
    anim = scene.animations[0]
    times = anim.samplers[0].times
    turned = quat_from_axis_angle([0, 0, 1], 0.3)
    flat = Sampler(times, np.tile(turned, (101, 1)))  # constant, but not the node's rest rotation
    line = np.stack([times, times, times], 1)
    cubic = Sampler(times, line, "CUBICSPLINE", np.ones((101, 3)), np.ones((101, 3)))  # a straight line
    anim.samplers[1] = flat
    anim.samplers[3] = cubic
    reduced, report = compress_clip(scene, anim, 1e-3)
    assert reduced.samplers[1].num_keys == 1 and report.tracks_constant == 1 and report.tracks_rest == 0
    assert reduced.samplers[3].interpolation == "LINEAR" and reduced.samplers[3].num_keys == 2
    bend = np.array([[2.0, 0, 0], [0, 0, 0], [-2.0, 0, 0]])
    few = Sampler([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "CUBICSPLINE", bend, bend)
    anim.samplers[3] = few  # 3 keys of an arch: smaller than the LINEAR keys that follow it within 1e-3
    reduced, report = compress_clip(scene, anim, 1e-3)
    assert reduced.samplers[3] is few and report.tracks_spline_kept == 1


def test_a_track_at_the_rest_value_loses_its_channel():
    scene = chain(3, keys=101)
    anim = scene.animations[0]
    times = anim.samplers[1].times
    wobble = quat_from_axis_angle([0, 0, 1], 1e-5 * np.sin(7 * times))  # 1e-5 rad: within any tolerance here
    anim.samplers[1] = Sampler(times, wobble)  # node j1 rests unturned (identity)
    reduced, report = compress_clip(scene, anim, 1e-3)
    assert report.tracks_rest == 1 and len(reduced.channels) == len(anim.channels) - 1
    assert not [c for c in reduced.channels if c.node == 1 and c.path == "rotation"]
    assert report.by_path["rotation"][1] == sum(reduced.samplers[c.sampler].num_keys for c in reduced.channels
                                                if c.path == "rotation")
    assert ErrorMeter(scene, anim).measure(reduced).max <= 1e-3  # node 1 now shows its rest rotation
    assert report.bytes_after == animation_bytes(reduced, True) == sum(report.bytes_by_kind.values())
    still = Animation("still", [Sampler(times, np.tile([0.0, 0, 0, 1], (101, 1))) for _ in range(2)],
                      [Channel(0, 1, "rotation"), Channel(1, 2, "rotation")])
    reduced, report = compress_clip(scene, still, 1e-3)  # every track at rest: one channel stays, or the clip vanishes
    assert report.tracks_rest == 1 and len(reduced.channels) == 1 and reduced.num_keys == 1


def test_tracks_with_their_own_times_share_keys_chosen_jointly(tmp_path):
    scene = chain(6, keys=241)
    anim = scene.animations[0]
    alone, report_alone = compress_clip(scene, anim, 0.02, optimal=False, share=False)
    reduced, report = compress_clip(scene, anim, 0.02, optimal=False)
    assert report_alone.tracks_joint == 0 and report.tracks_joint >= 2  # 4 of the 6 rotations: 42-49 keys -> 57 each
    assert report.bytes_after < report_alone.bytes_after  # 3,060 against 3,180
    assert report.bytes_by_kind["times"] < report_alone.bytes_by_kind["times"]  # 552 against 1,048
    assert report.max_error <= 0.02 and ErrorMeter(scene, anim).measure(reduced).max <= 0.02
    out = tmp_path / "joint.glb"
    animkit.save(Scene(scene.nodes, animations=[reduced]), out)
    import pygltflib

    gltf = pygltflib.GLTF2().load(str(out))
    inputs = [s.input for s in gltf.animations[0].samplers]
    assert len(set(inputs)) == len({s.times.tobytes() for s in reduced.samplers}) < len(inputs)
    assert max(inputs.count(i) for i in inputs) >= report.tracks_joint  # the joint keys: one time accessor


def jitter_pair(keys: int = 241, amplitude_deg: float = 0.5, seed: int = 0) -> Scene:
    """A parent swinging with jitter and a child that takes the jitter back (mocap's local angles):
    the child's world rotation, and so the 10-unit bone below it, is smooth."""
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, 2.0, keys)
    jitter = np.radians(amplitude_deg) * rng.uniform(-1.0, 1.0, keys)
    swing = 0.4 * np.sin(2.0 * times)
    nodes = [Node("root"), Node("parent", 0, translation=[0, 1.0, 0]), Node("child", 1, translation=[0.05, 0, 0]),
             Node("tip", 2, translation=[10.0, 0, 0])]
    samplers = [Sampler(times, quat_from_axis_angle([0, 0, 1], swing + jitter)),
                Sampler(times, quat_from_axis_angle([0, 0, 1], -jitter))]
    channels = [Channel(0, 1, "rotation"), Channel(1, 2, "rotation")]
    return Scene(nodes, animations=[Animation("jitter", samplers, channels)])


def test_children_absorb_their_parents_error(tmp_path):
    scene = jitter_pair()
    anim = scene.animations[0]
    plain, report_plain = compress_clip(scene, anim, 0.01, compensate=False, optimal=False)
    # 0.5 degrees of jitter on a 10-unit lever is 0.087 > 0.01: without compensation every key stays
    assert [s.num_keys for s in plain.samplers] == [241, 241] and not report_plain.compensated
    reduced, report = compress_clip(scene, anim, 0.01, optimal=False, compensate=True)
    assert report.compensated and reduced.num_keys < 60 and report.ratio > 10  # 5 + 31 keys, 17.9:1
    # the child's keys are its world rotation against the parent as approximated, not its own jitter
    assert report.max_error <= 0.01
    for t in (*reference_times(anim), report.worst[0]):
        assert max(reference.shell_error(scene, anim, reduced, t, report.shell_distance)) <= 0.01 * (1 + 1e-9)
    out = tmp_path / "jitter.glb"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # decoded 16-bit values are written as they are
        animkit.save(Scene(scene.nodes, animations=[reduced]), out)
    back = animkit.load(out)  # the written file, measured against the original keys
    assert [n.name for n in back.nodes] == [n.name for n in scene.nodes]
    assert ErrorMeter(back, anim).measure(back.animations[0]).max <= 0.01


def reference_times(anim: Animation) -> list[float]:
    times = anim.samplers[0].times
    return [float(times[k]) for k in (0, 17, 120, 239)]


CMU = {"01_01.bvh": 2.45, "Boxing_Toes.bvh": 1.85}  # measured 2.50 and 1.90: noise keeps most keys


@pytest.fixture(scope="module", params=sorted(CMU))
def cmu(request: pytest.FixtureRequest) -> tuple[str, Scene, Animation, object]:
    scene = animkit.load(corpus_dir() / "assimp" / "BVH" / request.param)
    reduced, report = compress_clip(scene, scene.animations[0])
    return request.param, scene, reduced, report


def test_cmu_clip_within_the_bound_measured_independently(cmu: tuple) -> None:
    name, scene, reduced, report = cmu
    anim = scene.animations[0]
    assert report.bound == pytest.approx(ERROR_FRACTION * skeleton_size(scene, anim))
    assert report.max_error <= report.bound and report.p99_error < report.max_error
    assert report.quantized and report.ratio >= CMU[name]
    assert report.raw_bytes == raw_bytes(anim) and report.bytes_after == animation_bytes(reduced, True)
    assert report.keys_optimal is not None and report.keys_optimal <= report.keys_rdp
    assert 0.0 <= report.gap_to_optimal < 0.2
    # the slow loop at the worst time and a few others: the same numbers, within the bound
    worst_t, worst_node = report.worst
    for t in (worst_t, float(anim.samplers[0].times[len(anim.samplers[0].times) // 3])):
        slow = reference.shell_error(scene, anim, reduced, t, report.shell_distance)
        assert max(slow) <= report.bound * (1 + 1e-9)
    slow = reference.shell_error(scene, anim, reduced, worst_t, report.shell_distance)
    assert slow[worst_node] == pytest.approx(report.max_error, rel=1e-3)  # exact slerp here, nlerp below 3.6 deg there


def test_cmu_clip_round_trips_through_gltf(cmu: tuple, tmp_path) -> None:
    name, scene, reduced, report = cmu
    out = tmp_path / "reduced.glb"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the decoded 16-bit rotations are written as they are: nothing lost
        animkit.save(Scene(scene.nodes, animations=[reduced]), out)
    back = animkit.load(out)
    meter = ErrorMeter(back, scene.animations[0])  # the file's clip against the original keys
    assert meter.measure(back.animations[0]).max <= report.bound
    import pygltflib

    gltf = pygltflib.GLTF2().load(str(out))
    outputs = [gltf.accessors[s.output] for s in gltf.animations[0].samplers]
    quats = [a for a in outputs if a.type == "VEC4"]
    assert quats and all(a.componentType == 5122 and a.normalized for a in quats)
    views = {a.bufferView for a in outputs} | {gltf.accessors[s.input].bufferView for s in gltf.animations[0].samplers}
    assert sum(gltf.bufferViews[v].byteLength for v in views) == report.bytes_after
    kinds = {"times": sum(gltf.bufferViews[gltf.accessors[i].bufferView].byteLength
                          for i in {s.input for s in gltf.animations[0].samplers})}
    for ch in gltf.animations[0].channels:  # where the bytes go, read from the file
        view = gltf.bufferViews[gltf.accessors[gltf.animations[0].samplers[ch.sampler].output].bufferView]
        kinds[ch.target.path] = kinds.get(ch.target.path, 0) + view.byteLength
    assert kinds == report.bytes_by_kind
    rest = {c.node for c in scene.animations[0].channels} - {c.target.node for c in gltf.animations[0].channels}
    assert len(rest) == report.tracks_rest  # 01_01: the hip joints and shoulders, which never turn


def test_mesh_vertices_are_measured_on_a_skinned_character():
    scene = animkit.demo_character()
    anim = scene.animation("walk")
    reduced, report = compress_clip(scene, anim, optimal=False)
    assert report.max_error <= report.bound and report.mesh_error is not None
    worst = 0.0
    for t in ErrorMeter(scene, anim).times[::4]:
        a, b = animkit.evaluate(scene, anim, float(t)), animkit.evaluate(scene, reduced, float(t))
        for ma, mb in zip(a.meshes, b.meshes, strict=True):
            worst = max(worst, float(np.linalg.norm(ma.positions - mb.positions, axis=1).max()))
    assert worst <= report.mesh_error[0] * (1 + 1e-4) + 1e-6
    assert report.mesh_error[0] < 10 * report.bound


@pytest.mark.extra("gltf")
def test_reduce_command_prints_the_figures_and_writes_atomically(tmp_path, capsys: pytest.CaptureFixture):
    from animkit.cli import main

    src = corpus_dir() / "assimp" / "BVH" / "01_01.bvh"
    out = tmp_path / "walk.glb"
    argv = ["reduce", str(src), str(out), "--json", "--no-optimal"]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    clip = report["clips"][0]
    assert clip["keys_before"] == 88064 and clip["raw_bytes"] == 1398016
    assert clip["max_error"] <= report["max_error"] == pytest.approx(0.0078204, rel=1e-4)
    assert clip["ratio"] >= 2.3 and clip["keys_optimal"] is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.glb"]  # no temporary file left
    assert main(argv) == 2 and "exists; pass --force" in capsys.readouterr().err
    assert main(["reduce", str(src), str(tmp_path / "x.glb"), "--max-error", "lots"]) == 2
    assert "--max-error 'lots'" in capsys.readouterr().err
    assert not (tmp_path / "x.glb").exists()


def test_per_track_reduction_is_left_as_it_was():
    scene = chain(3, keys=51)
    reduced, report = reduce_animation(scene.animations[0], rotation_tol_deg=0.5)
    assert report.keys_after < report.keys_before
