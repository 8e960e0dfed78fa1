"""The study's comparison on real files: memory counted by hand, agreement of the two players."""

from __future__ import annotations

import json

import numpy as np
import pytest

import animkit
from animkit.cli import main
from animkit.compare import compare_scene
from helpers import corpus_dir


def test_three_meshes_sharing_one_skeleton():
    scene = animkit.load(corpus_dir() / "assimp" / "X" / "BCN_Epileptic.X")
    report = compare_scene(scene, None, fps=30.0, repeats=1)
    anim = scene.animations[0]
    frames = int(np.floor(anim.duration * 30 + 1e-9)) + 1
    assert report["num_frames"] == frames == 100 and report["num_instances"] == 3
    sizes = [scene.meshes[n.mesh].num_vertices for n in scene.nodes if n.mesh is not None]
    assert report["num_vertices"] == sum(sizes)
    mem = report["memory_bytes"]
    # explicit: float32 xyz per vertex per frame, plus the frame times of each instance
    assert mem["explicit"]["frames"] == sum(frames * v * 12 + frames * 8 for v in sizes)
    assert mem["explicit"]["frame_normals"] == sum(frames * v * 12 for v in sizes)
    assert mem["skeletal"]["clip"] == anim.nbytes()
    skins = sum(m.joints.nbytes + m.weights.nbytes for m in scene.meshes)
    skins += sum(s.inverse_bind.nbytes + s.joints.nbytes for s in scene.skins)
    assert mem["skeletal"]["skins"] == skins
    assert mem["explicit"]["total"] > 20 * mem["skeletal"]["total"]
    # the stored frames are the skeleton's poses; between frames lerp departs a little from slerp
    assert report["max_distance"]["at_frames"] <= 1e-6 * report["diagonal"]
    assert 0 < report["max_distance"]["between_frames"] < 1e-2 * report["diagonal"]
    assert all(v > 0 for v in report["time_per_frame_us"].values())
    us, c = report["time_per_frame_us"], report["conclusion"]
    assert c["memory_ratio_explicit_to_skeletal"] == mem["explicit"]["total"] / mem["skeletal"]["total"]
    assert c["cpu_ratio_explicit_to_skeletal"] == us["explicit"] / us["skeletal"]
    assert f"{c['memory_ratio_explicit_to_skeletal']:.1f}x the memory" in c["line"]


def test_cli_compare_json_and_refusal(capsys):
    root = corpus_dir()
    assert main(["compare", str(root / "assimp" / "X" / "Testwuson.X"), "--animation", "Wuson_Walk",
                 "--repeats", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["animation"] == "Wuson_Walk" and report["num_frames"] == 109
    assert main(["compare", str(root / "assimp" / "MD2" / "faerie.md2")]) == 2
    assert "no skinned mesh" in capsys.readouterr().err


def test_compare_on_the_demo_character_agrees_with_the_demo(capsys):
    assert main(["compare", "--demo", "--animation", "walk", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "31 frames" in out and "memory" in out
    line = next(x for x in out.splitlines() if x.startswith("conclusion: explicit (frame) animation takes"))
    assert "x the memory of skeletal animation and" in line and "x its CPU time per frame" in line
    with pytest.raises(ValueError, match="no animation"):
        compare_scene(animkit.Scene([animkit.Node("a")]), None)


def test_compressed_forms_are_rows_of_the_table(capsys):
    scene = animkit.demo_character()
    report = compare_scene(scene, "walk", fps=30.0, repeats=1)
    mem, red = report["memory_bytes"], report["reduced"]
    frames = report["num_frames"]
    kept = red["frames"][1]
    assert red["frames"][0] == frames == 31 and kept <= frames
    vertices = report["num_vertices"]
    # the frames lerp still needs, float32 xyz (and normals) per vertex, plus their times
    assert mem["explicit_reduced"]["frames"] == kept * vertices * 12 + kept * 8
    assert mem["explicit_reduced"]["frame_normals"] == kept * vertices * 12
    assert mem["skeletal_reduced"]["meshes"] == mem["skeletal"]["meshes"]
    assert mem["skeletal_reduced"]["clip_as_gltf"] < mem["skeletal"]["clip"] / 2  # 16-bit rotations, fewer keys
    assert red["clip_max_error"] <= red["bound"] and red["frames_max_error"] <= red["bound"]
    assert red["clip_keys"][1] < red["clip_keys"][0]
    assert report["time_per_frame_us"]["skeletal_reduced"] > 0 and report["time_per_frame_us"]["explicit_reduced"] > 0
    assert main(["compare", "--demo", "--animation", "walk", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "skeletal reduced" in out and "explicit reduced" in out and "compressed forms within" in out


def test_skeletal_jobs_without_a_skinned_mesh_says_so():
    """A scene with no skinned mesh node is a clear ValueError, not a StopIteration from the node search."""
    from animkit.compare import skeletal_jobs
    from animkit.demo.character import build_character

    scene = build_character()
    anim = scene.animations[0]
    for node in scene.nodes:
        node.skin = None
    with pytest.raises(ValueError, match="skinned mesh"):
        skeletal_jobs(scene, anim, np.array([0.0]))
