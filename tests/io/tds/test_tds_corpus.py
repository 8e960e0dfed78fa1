"""Every loadable corpus .3ds against the Assimp oracle; the camera animations against oracle/poses/3DS."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import animkit
from helpers import corpus_dir

FILES = ["CameraRollAnim.3ds", "CameraRollAnimWithChildObject.3ds", "cube_with_diffuse_texture.3DS",
         "cube_with_specular_texture.3DS", "cubes_with_alpha.3DS", "fels.3ds", "test1.3ds", "nonbsd/Granate.3DS",
         "nonbsd/cart_wheel.3DS", "nonbsd/jeep1.3ds", "nonbsd/mar_rifle.3ds"]
FPS = 30.0


def model(name: str) -> tuple[animkit.Scene, dict]:
    root = corpus_dir()
    scene = animkit.load(root / "assimp" / "3DS" / name)
    oracle = json.loads((root / "oracle" / "assimp" / "3DS" / f"{name}.json").read_text())
    return scene, oracle


def mesh_nodes(scene: animkit.Scene) -> list[animkit.Node]:
    return [n for n in scene.nodes if n.mesh is not None]


@pytest.mark.parametrize("name", FILES)
def test_counts_agree_with_assimp(name):
    scene, oracle = model(name)
    meshes = oracle["meshes"]
    # Assimp: one mesh per (object, material), one vertex per face corner; the same split here, indexed
    assert len(scene.meshes) == oracle["counts"]["meshes"]
    assert [m.num_triangles for m in scene.meshes] == [m["faces"] for m in meshes]
    assert sum(3 * m.num_triangles for m in scene.meshes) == sum(m["vertices"] for m in meshes)
    for ours, theirs in zip(scene.meshes, meshes, strict=True):
        assert len(np.unique(ours.positions[ours.indices.reshape(-1)], axis=0)) == theirs["unique_positions"]
        assert (ours.uvs is not None) == bool(theirs["uv_channels"])
    # Assimp adds "%%%DEFAULT" when a face has no material
    default = any(m.material is None for m in scene.meshes)
    assert len(scene.materials) + default == oracle["counts"]["materials"]
    ours_tex = sorted((m.name, slot, tex) for m in scene.materials for slot, tex in m.textures.items())
    theirs_tex = sorted((m["name"], slot, t) for m in oracle["materials"] for slot, ts in m["textures"].items() for t in ts)
    assert ours_tex == theirs_tex
    # nodes: Assimp has no nodes for camera targets
    plain = [n for n in scene.nodes if not n.extras.get("kind", "").endswith("_target")]
    assert len(plain) == oracle["counts"]["nodes"]
    assert oracle["counts"]["cameras"] == sum(n.extras.get("kind") == "3ds_camera" for n in scene.nodes)


@pytest.mark.parametrize("name", FILES)
def test_local_vertices_agree_with_assimp(name):
    """Node-local vertices (inverse mesh matrix, minus pivot) match Assimp's mesh bounds and first vertex."""
    scene, oracle = model(name)
    for ours, theirs in zip(scene.meshes, oracle["meshes"], strict=True):
        corners = ours.positions[ours.indices.reshape(-1)]
        np.testing.assert_allclose(corners.min(axis=0), theirs["aabb"]["min"], atol=1e-3)
        np.testing.assert_allclose(corners.max(axis=0), theirs["aabb"]["max"], atol=1e-3)
        np.testing.assert_allclose(corners[0], theirs["first_vertex"], atol=1e-3)
        np.testing.assert_allclose(corners.sum(axis=0), theirs["position_sum"], atol=2e-2 * max(1, len(corners) / 100))


@pytest.mark.parametrize("name", ["CameraRollAnim.3ds", "CameraRollAnimWithChildObject.3ds"])
def test_channels_and_keys_agree_with_assimp(name):
    scene, oracle = model(name)
    anim = scene.animations[0]
    theirs = {c["node"]: c for c in oracle["animations"][0]["channels"]}
    assert anim.duration * FPS == pytest.approx(oracle["animations"][0]["duration"])
    box = theirs.get("Box02")
    if box is not None:
        i = scene.node_index("Box02")
        ch = next(c for c in anim.channels if c.node == i and c.path == "translation")
        smp = anim.samplers[ch.sampler]
        assert smp.num_keys == box["position"]["count"] == 119
        assert smp.times[0] * FPS == box["position"]["first"][0] and smp.times[-1] * FPS == box["position"]["last"][0]
        np.testing.assert_allclose(smp.values[0], box["position"]["first"][1], atol=1e-3)
        np.testing.assert_allclose(smp.values[-1], box["position"]["last"][1], atol=1e-3)
    cam = scene.nodes[scene.node_index("Camera01")]
    # the lens is in mm and FOV = 2400 / lens (lib3ds): 53.33 mm <-> the FOV track's 45 degrees
    assert cam.extras["fov_deg"] == pytest.approx(cam.extras["fov_track"]["values"][0][0]) == pytest.approx(45.0)
    roll = cam.extras["roll_track"]
    assert len(roll["frames"]) == theirs["Camera01"]["rotation"]["count"] == 2
    assert roll["frames"][-1] == theirs["Camera01"]["rotation"]["last"][0] == 120


@pytest.mark.parametrize("name", ["CameraRollAnim.3ds", "CameraRollAnimWithChildObject.3ds"])
def test_camera_animation_positions_agree_with_pose_oracle(name):
    scene, _ = model(name)
    poses = json.loads((corpus_dir() / "oracle" / "poses" / "3DS" / f"{name}.anim0.json").read_text())
    for pose in poses["poses"]:
        frame = animkit.evaluate(scene, None, pose["ticks"] / FPS)
        for node_name, matrix in pose["nodes"].items():
            if node_name == "Box02":
                continue  # Assimp ignores the camera's aim (below)
            i = 0 if node_name == "<3DSRoot>" else scene.node_index(node_name)
            np.testing.assert_allclose(frame.node_world[i][:3, 3], np.reshape(matrix, (4, 4))[:3, 3], atol=1e-4)


def test_child_of_camera_matches_its_mesh_matrix():
    """Where animkit and Assimp differ.  MESH_MATRIX holds each object's world transform when the file was
    written (KFCURTIME = frame 0 here).  Box02 hangs below Camera01, whose frame is aimed at its target:
    animkit's Box02 world matrix at frame 0 equals Box02's mesh matrix (rotation and position, 1e-4, float32
    file data), so the aimed camera frame and the negated rotation angle are right.  Assimp gives the camera
    only a roll rotation and no aim: its Box02 is 118 units away from where the mesh matrix puts it."""
    scene, _ = model("CameraRollAnimWithChildObject.3ds")
    frame = animkit.evaluate(scene, None, 0.0)
    box = scene.node_index("Box02")
    zup = np.linalg.inv(frame.node_world[0]) @ frame.node_world[box]
    mesh_matrix = np.array(scene.meshes[scene.nodes[box].mesh].extras["mesh_matrix"])
    np.testing.assert_allclose(zup, mesh_matrix, atol=1e-4)
    poses = json.loads((corpus_dir() / "oracle" / "poses" / "3DS" / "CameraRollAnimWithChildObject.3ds.anim0.json").read_text())
    assimp = np.reshape(poses["poses"][0]["nodes"]["Box02"], (4, 4))
    assimp_zup = np.linalg.inv(frame.node_world[0]) @ assimp
    assert np.linalg.norm(assimp_zup[:3, 3] - mesh_matrix[:3, 3]) > 100


def test_textures_resolve_inside_the_model_folder():
    scene, _ = model("cube_with_diffuse_texture.3DS")
    assert scene.materials[0].textures == {"diffuse": "TEST.PNG"}
    assert Path(scene.materials[0].texture_paths["diffuse"]).name == "test.png"
    alpha, _ = model("cubes_with_alpha.3DS")
    missing = next(m for m in alpha.materials if m.textures)
    assert missing.textures == {"diffuse": "BERETTA_.JPG"} and missing.texture_paths == {}
    transparent = next(m for m in alpha.materials if m.name == "Transparent")
    assert transparent.base_color[3] < 1.0


def test_cli_info_json_and_sample(tmp_path):
    from animkit.cli import main

    path = corpus_dir() / "assimp" / "3DS" / "CameraRollAnimWithChildObject.3ds"
    assert main(["info", str(path), "--json"]) == 0
    out = tmp_path / "pose.npz"
    assert main(["sample", str(path), "--time", "2.0", "-o", str(out)]) == 0
    data = np.load(out)
    assert data["node_world"].shape == (5, 4, 4) and "mesh_1_positions" in data


@pytest.mark.parametrize("name", [f for f in FILES if f not in ("fels.3ds", "nonbsd/jeep1.3ds")])
def test_keyframer_pose_reproduces_every_mesh_matrix(name):
    """At the file's current frame each object's node world matrix times T(-pivot) is its MESH_MATRIX:
    hierarchy, accumulated (negated) rotations, scales, pivots and camera aims all agree with the file."""
    from animkit.scene.transforms import translation_matrix

    scene, _ = model(name)
    current = (scene.animations[0].extras.get("current_frame") if scene.animations else None) or 0
    frame = animkit.evaluate(scene, None, current / FPS)
    zup = np.linalg.inv(frame.node_world[0]) @ frame.node_world
    checked = 0
    for i, node in enumerate(scene.nodes):
        if node.mesh is None:
            continue
        extras = scene.meshes[node.mesh].extras
        mesh_matrix = np.array(extras["mesh_matrix"])
        ours = zup[i] @ translation_matrix(-np.array(extras["pivot"]))
        scale = max(1.0, float(np.abs(mesh_matrix[:3, 3]).max()))
        np.testing.assert_allclose(ours, mesh_matrix, atol=2e-6 * scale + 1e-6)
        checked += 1
    assert checked == len(mesh_nodes(scene)) > 0


def test_the_corpus_is_far_from_the_smoothing_budget(monkeypatch):
    """Every corpus file loads with a sixteenth of the normals' pair-step budget (4 a corner, at least 65,536):
    they have at most 4 distinct masks at a vertex, 3,280 steps in a file (cart_wheel) and 1.06 a corner."""
    from animkit.ops import normals

    monkeypatch.setattr(normals, "STEPS_PER_CORNER", normals.STEPS_PER_CORNER // 16)
    monkeypatch.setattr(normals, "STEPS_FLOOR", normals.STEPS_FLOOR // 16)
    for name in FILES:
        assert animkit.load(corpus_dir() / "assimp" / "3DS" / name).meshes
