"""Explicit (vertex) animation compressed: stored frames that lerp reproduces within the bound are dropped.

Checked by playing the clips (``animkit.evaluate``) at every original key time and half-way
between keys, original against reduced: no vertex moves more than the bound, and the memory of
the stored frames goes down by exactly the frames dropped.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import animkit
from animkit.ops.bake import bake
from animkit.ops.frames import compress_frames, compress_scene
from animkit.ops.pose_error import skeleton_size
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene
from helpers import corpus_dir


def sliding_cube(interpolation: str = "LINEAR") -> Scene:
    """A cube whose 8 vertices slide along x over frames 0..8, then along y over 8..10."""
    base = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], np.float32)
    shift = np.array([[k * 0.1, 0, 0] for k in range(9)] + [[0.8, 1.0, 0], [0.8, 2.0, 0]], np.float32)
    targets = np.broadcast_to(shift[:, None, :], (11, 8, 3)).copy()
    mesh = Mesh("cube", base, [[0, 1, 3], [0, 3, 2]], morph_targets=targets, target_names=[f"f{k}" for k in range(11)])
    frames = np.arange(11) if interpolation == "LINEAR" else np.repeat(np.arange(11)[[0, 4, 9]], [4, 5, 2])
    times = np.arange(11) * 0.1
    anim = Animation("slide", [Sampler.one_hot(times, frames, 11, interpolation)], [Channel(0, 0, "weights")])
    return Scene([Node("cube", mesh=0, scale=[2.0, 2.0, 2.0])], [mesh], animations=[anim])


def worst_distance(a: Scene, b: Scene, times_of: dict[int, np.ndarray]) -> float:
    """Largest vertex distance between two scenes played at the given times of each clip."""
    worst = 0.0
    for i, times in times_of.items():
        for t in times.tolist():
            fa, fb = animkit.evaluate(a, a.animations[i], t), animkit.evaluate(b, b.animations[i], t)
            for ma, mb in zip(fa.meshes, fb.meshes, strict=True):
                worst = max(worst, float(np.linalg.norm(ma.positions - mb.positions, axis=1).max(initial=0.0)))
    return worst


def probe(anim: Animation) -> np.ndarray:
    keys = np.unique(np.concatenate([s.times for s in anim.samplers]))
    return np.concatenate([keys, 0.5 * (keys[1:] + keys[:-1])])


def test_frames_on_a_straight_line_are_dropped():
    scene = sliding_cube()
    out, [report] = compress_frames(scene, 1e-4)
    smp = out.animations[0].samplers[0]
    assert smp.times.tolist() == pytest.approx([0.0, 0.8, 1.0])  # the ends of the two straight slides
    assert out.meshes[0].target_names == ["f0", "f8", "f10"] and smp.frames.tolist() == [0, 1, 2]
    assert (report.frames_before, report.frames_after) == (11, 3)
    assert (report.bytes_before, report.bytes_after) == (11 * 8 * 12, 3 * 8 * 12)
    assert worst_distance(scene, out, {0: probe(scene.animations[0])}) < 1e-6
    # the node's scale of 2 doubles every displacement: a bend of 0.05 is 0.1 in object space
    scene.meshes[0].morph_targets[4, :, 1] += 0.05
    assert compress_frames(scene, 0.099)[1][0].frames_after == 4
    assert compress_frames(scene, 0.101)[1][0].frames_after == 3


def test_held_frames_of_frame_animation_are_dropped():
    scene = sliding_cube("STEP")
    out, [report] = compress_frames(scene, 1e-6)
    assert out.animations[0].samplers[0].times.tolist() == pytest.approx([0.0, 0.4, 0.9, 1.0])  # the last key stays
    assert report.frames_after == 3 and out.animations[0].samplers[0].interpolation == "STEP"
    assert worst_distance(scene, out, {0: probe(scene.animations[0])}) == 0.0


def test_md2_clips_keep_every_vertex_within_the_bound():
    scene = animkit.load(corpus_dir() / "assimp" / "MD2" / "sydney.md2")
    bound = 0.01 * skeleton_size(scene)
    out, [report] = compress_frames(scene, bound)
    assert (report.frames_before, report.frames_after) == (198, 169)  # Quake 2's 10 fps moves a lot per frame
    assert report.bytes_after == report.bytes_before * 169 // 198 and 0.9 * bound < report.max_error <= bound
    assert [a.name for a in out.animations] == [a.name for a in scene.animations]
    assert [a.duration for a in out.animations] == pytest.approx([a.duration for a in scene.animations])
    times = {i: probe(a) for i, a in enumerate(scene.animations)}
    assert worst_distance(scene, out, times) <= bound * (1 + 1e-5)
    assert compress_frames(scene, 3e-4 * skeleton_size(scene))[1][0].frames_after == 198  # 0.03 %: none drops


def test_player_parts_drop_frames_for_every_surface_and_clip_together():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = animkit.load(corpus_dir() / "openarena" / "models" / "players" / "major")
    out, reports = compress_frames(scene)
    lower = next(r for r in reports if r.mesh == "l_lower")
    assert (lower.frames_before, lower.frames_after) == (213, 164)  # repeated frames: lerp needs neither copy
    for a, b in zip(scene.meshes, out.meshes, strict=True):
        if a.num_morph_targets:
            assert b.morph_targets.shape[1:] == a.morph_targets.shape[1:] and len(b.target_names) == b.num_morph_targets
    anims = {i: probe(a)[::7] for i, a in enumerate(scene.animations[:4])}
    assert worst_distance(scene, out, anims) <= reports[0].bound * (1 + 1e-5)


def test_baked_skeletal_frames_and_the_scene_report():
    scene = animkit.demo_character()
    baked = bake(scene, "walk", fps=30)
    bound = 3e-3 * skeleton_size(scene)
    out, result = compress_scene(baked, bound)
    [report] = result.frames
    assert not result.clips  # no skeleton left in a baked scene
    assert (report.frames_before, report.frames_after) == (31, 27)
    assert worst_distance(baked, out, {0: probe(baked.animations[0])}) <= bound * (1 + 1e-5)
    assert json.loads(json.dumps(result.as_dict()))["frames"][0]["ratio"] == pytest.approx(31 / 27)


@pytest.mark.extra("gltf")
def test_reduce_command_on_frames(tmp_path, capsys: pytest.CaptureFixture):
    from animkit.cli import main

    src = corpus_dir() / "assimp" / "MD2" / "sydney.md2"
    assert main(["reduce", str(src), str(tmp_path / "s.glb"), "--max-error", "1%", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["clips"] == [] and report["frames"][0]["frames_after"] == 169
    back = animkit.load(tmp_path / "s.glb")
    assert back.meshes[0].num_morph_targets == 169 and len(back.animations) == 16
