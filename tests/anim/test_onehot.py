"""One-hot morph weights stored as frames (``Sampler.one_hot``): memory, sampling, loaders, glTF, ops.

Vertex animation keys one morph target per key.  The compact form keeps the (K,)
target of each key instead of a dense (K, M) one-hot matrix; the dense matrix
(``dense_values()``) is the reference every number here is checked against.
"""

from __future__ import annotations

import dataclasses
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.anim.sampling import one_hot_frames, sample
from animkit.io.gltf.writer import write_gltf
from animkit.io.quake.player import player_animation
from animkit.ops.bake import bake
from animkit.ops.reduce import keep_mask, one_hot_keep_mask, reduce_animation
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene
from helpers import corpus_dir
from reference import sample as reference_sample
from test_bake import turning_scene
from test_gltf_js import assert_valid

FRAMES = 3000


def vertex_animation(num_frames: int = FRAMES, num_vertices: int = 200, mode: str = "LINEAR",
                     frames: np.ndarray | None = None) -> Scene:
    """One mesh of ``num_vertices`` random vertices (one triangle per three) morphing through
    ``num_frames`` random targets at 30 fps; key k plays target ``frames[k]`` (default k)."""
    rng = np.random.default_rng(7)
    mesh = Mesh("m", rng.normal(size=(num_vertices, 3)), np.arange(num_vertices - num_vertices % 3).reshape(-1, 3),
                morph_targets=rng.normal(0.0, 0.1, (num_frames, num_vertices, 3)))
    keys = np.arange(num_frames) if frames is None else frames
    smp = Sampler.one_hot(np.arange(len(keys)) / 30.0, keys, num_frames, mode)
    return Scene([Node("n", mesh=0)], [mesh], animations=[Animation("a", [smp], [Channel(0, 0, "weights")])])


def dense(anim: Animation) -> Animation:
    """The same clip with every one-hot sampler as the dense (K, M) matrix it stands for."""
    samplers = [Sampler(s.times, s.dense_values(), s.interpolation) if s.frames is not None else s
                for s in anim.samplers]
    return Animation(anim.name, samplers, list(anim.channels), dict(anim.extras))


def dense_scene(scene: Scene) -> Scene:
    return dataclasses.replace(scene, animations=[dense(a) for a in scene.animations])


def assert_same_evaluation(scene: Scene, anim: Animation, times: np.ndarray, atol: float = 1e-6) -> None:
    """evaluate() of the compact clip equals evaluate() of its dense copy (the pre-one-hot form)."""
    reference = dense_scene(scene)
    ref_anim = dense(anim)
    for t in times:
        got, want = animkit.evaluate(scene, anim, float(t)), animkit.evaluate(reference, ref_anim, float(t))
        assert len(got.meshes) == len(want.meshes) > 0
        for a, b in zip(got.meshes, want.meshes, strict=True):
            np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=atol)
        np.testing.assert_allclose(got.node_world, want.node_world, rtol=0, atol=atol)


# -- the model -----------------------------------------------------------------------------------


def test_one_hot_sampler_stores_frames_only() -> None:
    smp = Sampler.one_hot([0.0, 0.1, 0.2, 0.3], [2, 0, 0, 1], 3, "STEP")
    assert smp.frames.dtype == np.int32 and smp.frames.tolist() == [2, 0, 0, 1]
    assert smp.values.shape == (4, 0) and smp.width == 3 and smp.num_targets == 3 and smp.num_keys == 4
    assert smp.nbytes() == 4 * 8 + 4 * 4  # float64 times + int32 frames
    assert smp.dense_values().tolist() == [[0, 0, 1], [1, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert smp.dense_values(np.array([3, 0])).tolist() == [[0, 1, 0], [0, 0, 1]]
    lerp = smp.with_interpolation("LINEAR")
    assert lerp.interpolation == "LINEAR" and smp.interpolation == "STEP"
    assert np.shares_memory(lerp.frames, smp.frames) and np.shares_memory(lerp.times, smp.times)
    shifted = dataclasses.replace(smp, times=smp.times + 1.0)
    assert shifted.frames.tolist() == [2, 0, 0, 1] and shifted.times[0] == 1.0
    plain = Sampler([0.0, 1.0], [[0, 0, 0], [1, 2, 3]])
    assert plain.frames is None and plain.width == 3 and plain.dense_values() is plain.values


@pytest.mark.parametrize("bad", [dict(interpolation="CUBICSPLINE"), dict(values=np.ones((2, 2))),
                                 dict(in_tangents=np.zeros((2, 2)))])
def test_one_hot_sampler_refuses_what_it_cannot_mean(bad: dict) -> None:
    args = dict(times=[0.0, 1.0], values=np.zeros((0, 0)), interpolation="LINEAR", frames=[0, 1], num_targets=2)
    with pytest.raises(ValueError, match="one-hot"):
        Sampler(**(args | bad))


def test_3000_frame_scene_memory_is_the_frames_plus_12_bytes_a_key() -> None:
    v = 200
    scene = vertex_animation(FRAMES, v)
    mesh_bytes = v * 3 * 4 + (v // 3) * 3 * 4 + FRAMES * v * 3 * 4  # base, triangles, morph targets
    assert scene.memory_bytes() == mesh_bytes + FRAMES * (8 + 4)  # + float64 times + int32 frames
    assert scene.memory_bytes() == 7_203_192 + 36_000
    # the dense one-hot form carried a 3000 x 3000 float32 matrix besides: 36 MB
    assert dense_scene(scene).memory_bytes() - scene.memory_bytes() == FRAMES * FRAMES * 4 - FRAMES * 4


def test_baked_3000_frames_memory_formula() -> None:
    scene = turning_scene()  # 3 vertices with normals and uvs, 1 triangle, 1 s
    baked = bake(scene, "turn", fps=FRAMES - 1)
    (smp,) = baked.animations[0].samplers
    assert smp.num_keys == FRAMES and smp.frames.tolist() == list(range(FRAMES)) and smp.num_targets == FRAMES
    base = 3 * 12 + 3 * 12 + 3 * 8 + 1 * 12  # positions, normals, uvs, indices
    frames = FRAMES * 3 * 12 * 2  # morph targets + morph normals
    assert baked.memory_bytes() == base + frames + FRAMES * 12 == 252_108
    assert animkit.validate(baked, raise_errors=False) == []


# -- sampling ------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["STEP", "LINEAR"])
def test_sample_equals_the_dense_computation_exactly(mode: str) -> None:
    rng = np.random.default_rng(11)
    frames = rng.integers(0, 40, 300)
    frames[50:60] = frames[50]  # holds: the same target at both ends of a segment
    times = np.cumsum(rng.uniform(0.01, 0.2, 300))
    smp = Sampler.one_hot(times, frames, 40, mode)
    t = np.concatenate([rng.uniform(times[0] - 2.0, times[-1] + 2.0, 500), times, [times[0] - 5, times[-1] + 5]])
    got = sample(smp, t)
    assert got.shape == (t.size, 40) and got.dtype == np.float64
    np.testing.assert_array_equal(got, sample(Sampler(times, smp.dense_values(), mode), t))
    np.testing.assert_allclose(got[:5], reference_sample(smp, t[:5]), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(got[-2], np.eye(40)[frames[0]])  # clamped before the first key
    np.testing.assert_array_equal(got[-1], np.eye(40)[frames[-1]])  # and after the last
    np.testing.assert_allclose(got.sum(axis=1), 1.0, rtol=0, atol=1e-15)


def test_linear_weights_between_two_keys_hand_computed() -> None:
    smp = Sampler.one_hot([0.0, 1.0, 3.0], [4, 1, 1], 5, "LINEAR")
    w = sample(smp, [0.25, 2.0, 3.5])
    assert w.tolist() == [[0, 0.25, 0, 0, 0.75], [0, 1, 0, 0, 0], [0, 1, 0, 0, 0]]


def test_sampling_one_frame_never_builds_the_key_by_target_matrix() -> None:
    smp = vertex_animation(FRAMES, 3).animations[0].samplers[0]
    sample(smp, 1.0)
    tracemalloc.start()
    try:
        w = sample(smp, 12.345)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert w.shape == (1, FRAMES) and np.flatnonzero(w).tolist() == [370, 371]
    assert peak < 4 * FRAMES * 8  # a few (M,) rows, not the 36 MB (K, M) float32 matrix (72 MB as float64)


def test_evaluate_3000_frames_equals_the_dense_form() -> None:
    scene = vertex_animation(FRAMES, 60)
    anim = scene.animations[0]
    assert_same_evaluation(scene, anim, [-1.0, 0.0, 17.01, 33.3, 99.95, 150.0])
    frame = animkit.evaluate(scene, anim, 10.0)  # key 300 exactly
    mesh = scene.meshes[0]
    np.testing.assert_allclose(frame.meshes[0].positions, mesh.positions + mesh.morph_targets[300], atol=1e-6)


# -- loaders -------------------------------------------------------------------------------------


@pytest.mark.parametrize("rel", ["faerie.md2", "nonbsd/flag.md2"])
@pytest.mark.parametrize("mode", ["LINEAR", "STEP"])
def test_md2_clips_load_compact_and_play_as_before(rel: str, mode: str) -> None:
    scene = animkit.load(corpus_dir() / "assimp" / "MD2" / rel, interpolation=mode)
    m = scene.meshes[0].num_morph_targets
    for anim in scene.animations:
        (smp,) = anim.samplers
        assert smp.frames is not None and smp.values.shape == (smp.num_keys, 0) and smp.num_targets == m
        clip = anim.extras["clip"]
        assert smp.frames[:clip["frames"]].tolist() == list(range(clip["first"], clip["last"] + 1))
    assert scene.memory_bytes() == sum(x.nbytes() for x in scene.meshes) + sum(12 * a.num_keys for a in scene.animations)
    for anim in scene.animations[:4]:
        assert_same_evaluation(scene, anim, np.array([-0.1, 0.0, 0.13, 0.37, 0.5]) * max(anim.duration, 0.1) * 2)


def test_faerie_run_frames_are_model_frames_40_to_45() -> None:
    scene = animkit.load(corpus_dir() / "assimp" / "MD2" / "faerie.md2")
    smp = scene.animation("run").samplers[0]
    assert smp.frames.tolist() == [40, 41, 42, 43, 44, 45]
    assert smp.times.tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])


def test_md3_model_loads_compact_and_plays_as_before() -> None:
    path = corpus_dir() / "openarena" / "models" / "players" / "gargoyle" / "lower.md3"
    scene = animkit.load(path)
    anim = scene.animations[0]
    weights = [anim.samplers[c.sampler] for c in anim.channels if c.path == "weights"]
    assert weights and all(s.frames is not None and s.values.shape[1] == 0 for s in weights)
    assert_same_evaluation(scene, anim, [0.0, 0.05, 1.234, 7.5, anim.duration + 1.0])


def test_q3_player_legs_and_torso_compact_and_play_as_before() -> None:
    player = animkit.load(corpus_dir() / "openarena" / "models" / "players" / "major")
    anim = player_animation(player, legs="LEGS_RUN", torso="TORSO_ATTACK")
    weights = [anim.samplers[c.sampler] for c in anim.channels if c.path == "weights"]
    assert len(weights) >= 2 and all(s.frames is not None for s in weights)
    assert_same_evaluation(player, anim, [0.0, 0.07, 0.2, 0.45, 3.0])


# -- glTF ----------------------------------------------------------------------------------------


def _round_trip(scene: Scene, path: Path) -> Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_gltf(scene, path)
    return animkit.load(path)


@pytest.mark.parametrize("mode", ["LINEAR", "STEP"])
def test_gltf_round_trip_stays_compact(tmp_path: Path, mode: str) -> None:
    frames = np.array([0, 1, 2, 3, 3, 3, 4, 5, 6, 7, 0])
    scene = vertex_animation(8, 12, mode, frames)
    path = tmp_path / f"onehot_{mode}.glb"
    back = _round_trip(scene, path)
    smp, got = scene.animations[0].samplers[0], back.animations[0].samplers[0]
    assert got.frames is not None and got.frames.tolist() == frames.tolist() and got.num_targets == 8
    assert got.interpolation == mode and got.values.shape == (11, 0)
    np.testing.assert_array_equal(got.times, smp.times.astype(np.float32))
    np.testing.assert_array_equal(back.meshes[0].morph_targets, scene.meshes[0].morph_targets)
    assert back.animations[0].nbytes() == 11 * 12
    assert_same_evaluation(back, back.animations[0], [0.0, 0.05, 0.11, 0.2, 0.4])
    for t in (0.05, 0.11, 0.21):  # off the keys: float32 key times may fall either side of a STEP key
        np.testing.assert_allclose(animkit.evaluate(back, 0, t).meshes[0].positions,
                                   animkit.evaluate(scene, 0, t).meshes[0].positions, rtol=0, atol=1e-6)
    assert_valid(path)


@pytest.mark.extra("gltf")
def test_gltf_writes_dense_one_hot_weights(tmp_path: Path) -> None:
    import pygltflib

    scene = vertex_animation(5, 6, "STEP", np.array([4, 0, 2]))
    path = tmp_path / "onehot.gltf"
    _round_trip(scene, path)
    gltf = pygltflib.GLTF2().load(str(path))
    out = gltf.accessors[gltf.animations[0].samplers[0].output]
    assert out.count == 3 * 5 and out.type == "SCALAR" and out.componentType == pygltflib.FLOAT


def test_baked_scene_round_trip_is_compact_and_valid(tmp_path: Path) -> None:
    baked = bake(turning_scene(), "turn", fps=20.0)
    path = tmp_path / "baked.glb"
    back = _round_trip(baked, path)
    smp = back.animations[0].samplers[0]
    assert smp.frames.tolist() == list(range(21)) and smp.num_targets == 21 and smp.interpolation == "LINEAR"
    assert_valid(path)


def test_weights_that_are_not_exactly_one_hot_stay_dense() -> None:
    assert one_hot_frames(np.array([[0, 1, 0], [1, 0, 0]], np.float32)).tolist() == [1, 0]
    assert one_hot_frames(np.array([[0, 1, 0], [0.5, 0.5, 0]], np.float32)) is None  # a blend
    assert one_hot_frames(np.array([[0, 1, 1], [1, 0, 0]], np.float32)) is None  # two targets on
    assert one_hot_frames(np.array([[0, 0, 0], [1, 0, 0]], np.float32)) is None  # none on
    assert one_hot_frames(np.array([[0, 0.999999, 0]], np.float32)) is None
    assert one_hot_frames(np.zeros((2, 0), np.float32)) is None


def test_blend_weights_round_trip_dense(tmp_path: Path) -> None:
    scene = vertex_animation(3, 6)
    scene.animations[0].samplers[0] = Sampler([0.0, 1.0], [[0.5, 0.5, 0.0], [0.0, 0.0, 1.0]], "LINEAR")
    back = _round_trip(scene, tmp_path / "blend.glb")
    smp = back.animations[0].samplers[0]
    assert smp.frames is None and smp.values.tolist() == [[0.5, 0.5, 0.0], [0.0, 0.0, 1.0]]


# -- validate, reduce ----------------------------------------------------------------------------


def test_validate_reports_bad_one_hot_samplers() -> None:
    scene = vertex_animation(4, 3)
    assert animkit.validate(scene, raise_errors=False) == []
    smp = scene.animations[0].samplers[0]
    smp.frames = np.array([0, 1, 4, -1], np.int32)
    scene.animations[0].samplers.append(Sampler.one_hot([0.0, 1.0, 2.0], [0, 1], 4))
    scene.animations[0].channels.append(Channel(1, 0, "translation"))
    findings = animkit.validate(scene, raise_errors=False)
    assert findings == [
        "animation 0 ('a') sampler 0 one-hot frames -1..4 are outside 0..3",
        "animation 0 ('a') sampler 1 has 2 one-hot frames for 3 keys",
        "animation 0 ('a') channel 1 drives translation with a one-hot (morph weights) sampler",
    ]


def test_reduce_drops_held_frames_and_stays_compact() -> None:
    frames = np.array([0, 1, 1, 1, 1, 2, 3, 3, 4])
    for mode, kept in (("LINEAR", [0, 1, 4, 5, 6, 7, 8]), ("STEP", [0, 1, 5, 6, 8])):
        scene = vertex_animation(5, 6, mode, frames)
        reduced, report = reduce_animation(scene.animations[0])
        smp = reduced.samplers[0]
        assert smp.frames is not None and smp.num_targets == 5
        assert smp.frames.tolist() == frames[kept].tolist() and report.by_path == {"weights": (9, len(kept))}
        np.testing.assert_array_equal(smp.times, np.array(kept) / 30.0)
        t = np.linspace(-0.1, 0.4, 61)
        np.testing.assert_allclose(sample(smp, t), sample(scene.animations[0].samplers[0], t), rtol=0, atol=1e-12)


@pytest.mark.parametrize("step", [False, True])
@pytest.mark.parametrize("componentwise", [False, True])
def test_one_hot_keep_mask_equals_the_dense_one(step: bool, componentwise: bool) -> None:
    rng = np.random.default_rng(5)
    for _ in range(40):
        frames = np.repeat(rng.integers(0, 6, 12), rng.integers(1, 4, 12))
        times = np.cumsum(rng.uniform(0.01, 1.0, frames.size))
        for tol in (1e-4, 0.4, 0.75, 1.2):
            want = keep_mask(times, np.eye(6)[frames], tol, step=step, componentwise=componentwise)
            got = one_hot_keep_mask(times, frames, tol, step=step, componentwise=componentwise)
            np.testing.assert_array_equal(got, want)
