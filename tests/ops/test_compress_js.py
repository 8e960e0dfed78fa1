"""Compressed clips in standard glTF: 16-bit normalised rotations, checked by the Khronos validator and
played by three.js (tests/js, see test_gltf_js.py; skipped without node and the npm packages).

three.js decodes normalised SHORT outputs itself (GLTFLoader's ``getNormalizedComponentScale``), so
its playback of a compressed file against animkit's evaluation of the *original* clip measures the
whole chain: key reduction, quantisation and a player that slerps without renormalising.  Blender's
importer is not checked here: ``bpy`` is not installed on this machine.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.io.gltf.writer import write_gltf
from animkit.ops.compress import compress_clip
from animkit.ops.pose_error import ErrorMeter, shell_error
from animkit.scene.model import Scene
from helpers import corpus_dir
from test_gltf_js import TOLERANCE, assert_valid, playback_error, run_node, skinned_strip


def compressed_scene(scene: Scene, max_error: float | None = None) -> tuple[Scene, list]:
    out, reports = [], []
    for anim in scene.animations:
        reduced, report = compress_clip(scene, anim, max_error, optimal=False)
        out.append(reduced)
        reports.append(report)
    return Scene(scene.nodes, scene.meshes, scene.skins, out, scene.materials, scene.name), reports


def write(scene: Scene, path: Path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return write_gltf(scene, path)


def short_rotation_outputs(path: Path) -> list[bool]:
    import pygltflib

    gltf = pygltflib.GLTF2().load(str(path))
    return [gltf.accessors[s.output].componentType == 5122 and bool(gltf.accessors[s.output].normalized)
            for a in gltf.animations for s, c in ((a.samplers[c.sampler], c) for c in a.channels)
            if c.target.path == "rotation"]


@pytest.mark.parametrize("name", ["strip", "demo"])
def test_quantised_skinned_clips_validate_and_play_as_animkit_plays_them(tmp_path: Path, name: str):
    scene = skinned_strip(3, num_joints=4) if name == "strip" else animkit.demo_character()
    reduced, reports = compressed_scene(scene, 1e-3 if name == "strip" else None)
    glb = tmp_path / f"{name}.glb"
    export = write(reduced, glb)
    assert_valid(glb)
    assert all(short_rotation_outputs(glb)) and short_rotation_outputs(glb)
    result = playback_error(reduced, glb, export)  # three.js against animkit on the same (compressed) clip
    assert result["worst"] < TOLERANCE and result["worst_node"] < TOLERANCE, result
    assert all(r.max_error <= r.bound for r in reports)


def threejs_error(scene: Scene, anim, glb: Path, times: np.ndarray) -> np.ndarray:
    """(T, N) virtual-vertex errors of three.js's playback of ``glb`` against ``anim``'s original keys."""
    times = times[times <= anim.duration].astype(np.float32).astype(np.float64)
    played = run_node("play.mjs", str(glb), json.dumps([times.tolist()]))
    frames = played["animations"][0]["frames"]
    world = np.array([[np.asarray(f["nodes"][str(n)]).reshape(4, 4).T for n in range(len(scene.nodes))]
                      for f in frames])
    meter = ErrorMeter(scene, anim, times=np.array([f["time"] for f in frames]))
    return shell_error(world, meter.world_ref, meter.shell)


def test_threejs_keeps_the_cmu_clip_within_the_bound(tmp_path: Path):
    scene = animkit.load(corpus_dir() / "assimp" / "BVH" / "01_01.bvh")
    anim = scene.animations[0]
    reduced, report = compress_clip(scene, anim, optimal=False)
    glb = tmp_path / "walk.glb"
    write(Scene(scene.nodes, animations=[reduced]), glb)
    reports = assert_valid(glb)
    assert reports[0]["info"]["animationCount"] == 1
    keys = anim.samplers[0].times
    times = np.unique(np.concatenate([keys[::37], keys[1::91] + 0.3 * np.diff(keys)[0], [report.worst[0]]]))
    err = threejs_error(scene, anim, glb, times)  # three.js's pose against the original keys
    assert err.max() <= report.bound * 1.001, (err.max(), report.bound)  # float32 matrices in three.js
    assert err.max() > 0.5 * report.bound  # the worst time is among them: the bound is used, not loose


def test_threejs_plays_a_compensated_clip_within_the_bound(tmp_path: Path):
    from test_compress import jitter_pair

    scene = jitter_pair()
    anim = scene.animations[0]
    reduced, report = compress_clip(scene, anim, 0.01, optimal=False, compensate=True)
    assert report.compensated and reduced.num_keys < 60
    glb = tmp_path / "jitter.glb"
    write(Scene(scene.nodes, animations=[reduced]), glb)
    assert_valid(glb)
    times = np.unique(np.concatenate([anim.samplers[0].times, anim.samplers[0].times[:-1] + 0.004, [report.worst[0]]]))
    err = threejs_error(scene, anim, glb, times)
    assert err.max() <= report.bound * 1.001, (err.max(), report.bound)
    assert err.max() > 0.5 * report.bound


def test_float_rotations_stay_float_when_not_quantised(tmp_path: Path):
    scene = skinned_strip(2)
    reduced, _ = compress_clip(scene, scene.animations[0], 1e-3, quantize=False, optimal=False)
    glb = tmp_path / "float.glb"
    write(Scene(scene.nodes, scene.meshes, scene.skins, [reduced]), glb)
    assert not any(short_rotation_outputs(glb))
    write_gltf(scene, tmp_path / "forced.glb", quantize_rotations=True)  # any clip, on request
    assert all(short_rotation_outputs(tmp_path / "forced.glb"))
    assert_valid(glb, tmp_path / "forced.glb")


def test_threejs_plays_a_fitted_clip_resampled_to_24_fps_within_the_bound(tmp_path: Path):
    from animkit.ops.compress import resampled

    scene = animkit.load(corpus_dir() / "assimp" / "BVH" / "01_01.bvh")
    anim = scene.animations[0]
    reduced, report = compress_clip(scene, anim, optimal=False, fit=True, fps=24)
    assert report.tracks_fitted > 0 and report.fps == 24
    glb = tmp_path / "walk24.glb"
    write(Scene(scene.nodes, animations=[reduced]), glb)
    assert_valid(glb)
    assert all(short_rotation_outputs(glb))
    reference = resampled(anim, 24)  # the bound holds against the 24 fps clip, ACL's way
    keys = reference.samplers[0].times
    times = np.unique(np.concatenate([keys[::7], keys[1::23] + 0.3 / 24, [report.worst[0]]]))
    err = threejs_error(scene, reference, glb, times)
    assert err.max() <= report.bound * 1.001, (err.max(), report.bound)
    assert err.max() > 0.5 * report.bound
