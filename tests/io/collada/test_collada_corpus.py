"""Every corpus COLLADA file against the Assimp oracle; box_nested_animation against oracle/poses;
library_animation_clips.dae (which Assimp 5.2 cannot read) against the file itself.

Assimp's view differs from animkit's in known ways, handled here explicitly:
* Assimp keeps polygons (face sizes 3, 4, 5, 66 ...) where animkit triangulates: compare triangle
  counts (sum of (k - 2) per face), unique positions and bounds, not corner sums;
* a node holding several meshes: Assimp's node lists them, animkit gives each a child node
  (``collada_mesh_part``), so only the file's nodes are compared;
* cameras.dae and lights.dae hold no geometry: Assimp makes up a skeleton mesh
  ("SkeletonMaterial", bones named after the nodes) that is not in the file;
* Assimp lists every library material (cube_with_2UVs: 2), animkit the ones meshes use (1), and
  gives a mesh whose material is missing from the library "DefaultMaterial" (cube_emptyTags),
  where animkit leaves it without one;
* texture v is 1 - t here (glTF), t as stored in Assimp.
"""

from __future__ import annotations

import json
from functools import partial

import numpy as np
import pytest

import animkit
from animkit.scene.transforms import compose
from helpers import assimp_oracle, assimp_scene, bbox_diagonal, corpus_dir, point_set_distance

FILES = ["COLLADA.dae", "Cinema4D.dae", "ConcavePolygon.dae", "box_nested_animation.dae", "cameras.dae",
         "cube_UTF8BOM.dae", "cube_emptyTags.dae", "cube_triangulate.dae", "cube_tristrips.dae", "cube_with_2UVs.DAE",
         "duck.dae", "kwxport_test_vcolors.dae", "lights.dae", "sphere.dae", "teapot_instancenodes.DAE"]
NO_GEOMETRY = {"cameras.dae", "lights.dae"}


load = partial(assimp_scene, "Collada")
oracle = partial(assimp_oracle, "Collada")


def file_nodes(scene: animkit.Scene) -> list[animkit.Node]:
    return [n for n in scene.nodes if n.extras.get("kind") in ("collada_root", "collada_node")]


@pytest.mark.parametrize("name", FILES)
def test_counts_and_meshes_match_oracle(name: str) -> None:
    scene, ref = load(name), oracle(name)
    report = scene.source
    assert report.count("cameras") == ref["counts"]["cameras"]
    assert report.count("lights") == ref["counts"]["lights"]
    assert len(file_nodes(scene)) == ref["counts"]["nodes"]
    if name in NO_GEOMETRY:
        assert not scene.meshes and ref["materials"][0]["name"] == "SkeletonMaterial"
        return
    assert len(scene.meshes) == ref["counts"]["meshes"]
    for mesh, om in zip(scene.meshes, ref["meshes"], strict=True):
        assert mesh.name == om["name"]
        assert mesh.num_triangles == sum((int(k) - 2) * n for k, n in om["face_sizes"].items())
        corners = mesh.positions[mesh.indices.reshape(-1)].astype(np.float64)
        assert len(np.unique(mesh.positions, axis=0)) == om["unique_positions"]
        size = max(1.0, float(np.abs(corners).max()))
        np.testing.assert_allclose(corners.min(0), om["aabb"]["min"], atol=1e-5 * size)
        np.testing.assert_allclose(corners.max(0), om["aabb"]["max"], atol=1e-5 * size)
        assert (mesh.normals is not None) == om["has_normals"]
        assert (mesh.uvs is not None) + len(mesh.extras.get("uv_sets", {})) == len(om["uv_channels"])
        assert (mesh.colors is not None) == bool(om["color_channels"])
        theirs = ref["materials"][om["material_index"]]["name"]
        ours = scene.materials[mesh.material].name if mesh.material is not None else "DefaultMaterial"
        assert ours == theirs
        if set(om["face_sizes"]) == {"3"}:  # all triangles: Assimp's corners are animkit's corners
            np.testing.assert_allclose(corners.sum(0), om["position_sum"], rtol=1e-5, atol=1e-3 * size)
        if "first_uv" in om:
            first = mesh.indices[0, 0]
            np.testing.assert_allclose([mesh.uvs[first, 0], 1 - mesh.uvs[first, 1]], om["first_uv"], atol=1e-5)


@pytest.mark.parametrize("name", FILES)
def test_node_names_parents_and_transforms_match_oracle(name: str) -> None:
    """The visual-scene root holds the unit and the up axis as Assimp's does; every node's local matrix."""
    scene, ref = load(name), oracle(name)
    ours = file_nodes(scene)
    index = {id(n): i for i, n in enumerate(scene.nodes)}
    position = {index[id(n)]: k for k, n in enumerate(ours)}
    for k, (node, theirs) in enumerate(zip(ours, ref["nodes"], strict=True)):
        assert node.name == theirs["name"]
        assert (position.get(node.parent) if node.parent >= 0 else None) == theirs["parent"], k
        m = compose(node.translation, node.rotation, node.scale)
        t = np.reshape(theirs["transform"], (4, 4))
        np.testing.assert_allclose(m, t, atol=1e-5 * max(1.0, float(np.abs(t).max())))


def test_textures_resolve_inside_the_model_folder_or_the_archive() -> None:
    folder = (corpus_dir() / "assimp" / "Collada").resolve()
    duck = load("duck.dae")
    assert duck.materials[0].textures == {"diffuse": "./duckCM.tga"}
    assert duck.materials[0].texture_paths["diffuse"] == str(folder / "duckCM.tga")
    kw = load("kwxport_test_vcolors.dae")  # ./../X/top.tga: outside the model folder, so not resolved
    assert {m.textures["diffuse"] for m in kw.materials} == {"./../X/top.tga", "./../X/bottom.tga", "./../X/updown.tga"}
    assert all(not m.texture_paths for m in kw.materials)
    zae = load("duck_nomanifest.zae")
    mat = zae.materials[0]
    assert mat.extras["zae_member"] == "duckzaeCM.png"
    assert mat.extras["embedded_textures"]["diffuse"]["data"][:4] == b"\x89PNG"
    assert zae.source.document == "duckzae.dae"


def test_zae_without_manifest_reads_like_the_duck() -> None:
    duck, zae, ref = load("duck.dae"), load("duck_nomanifest.zae"), oracle("duck.dae")
    assert [m.num_triangles for m in zae.meshes] == [m.num_triangles for m in duck.meshes] == [4212]
    np.testing.assert_allclose(zae.meshes[0].positions, duck.meshes[0].positions)
    assert len(np.unique(zae.meshes[0].positions, axis=0)) == ref["meshes"][0]["unique_positions"]


def test_bone_and_keys_of_box_nested_animation_match_oracle() -> None:
    """Offset matrix (inverse bind x bind shape), weight count and sum; the nested clip's name, keys, duration."""
    scene, ref = load("box_nested_animation.dae"), oracle("box_nested_animation.dae")
    (bone,) = ref["meshes"][0]["bones"]
    skin = scene.skins[0]
    j = [scene.nodes[k].name for k in skin.joints].index(bone["name"])
    np.testing.assert_allclose(skin.inverse_bind[j], np.reshape(bone["offset_matrix"], (4, 4)), atol=1e-5)
    mesh = scene.meshes[0]
    corners = mesh.indices.reshape(-1)
    assert int(np.count_nonzero(mesh.weights[corners, 0] > 0)) == bone["num_weights"] == 36
    assert mesh.weights[corners].sum() == pytest.approx(bone["weight_sum"])
    (anim,), (oa,) = scene.animations, ref["animations"]
    assert anim.name == oa["name"] == "Armature"
    assert anim.duration * 1000 == pytest.approx(oa["duration"], abs=5e-3)  # the oracle keeps 6 digits
    (ch,) = oa["channels"]
    ours = {c.path: anim.samplers[c.sampler] for c in anim.channels if scene.nodes[c.node].name == ch["node"]}
    for key, path in (("position", "translation"), ("rotation", "rotation"), ("scale", "scale")):
        smp = ours[path]
        assert smp.num_keys == ch[key]["count"] == 40
        tick, value = ch[key]["first"]
        assert smp.times[0] * 1000 == pytest.approx(tick, rel=1e-6)
        expected = [*value[1:], value[0]] if path == "rotation" else value
        np.testing.assert_allclose(np.abs(smp.values[0]), np.abs(expected), atol=1e-5)


def test_poses_of_box_nested_animation_match_oracle() -> None:
    """Skinned vertices within 1e-4 of the diagonal (1.7e-7 measured) and every node's world matrix."""
    scene = load("box_nested_animation.dae")
    ref = json.loads((corpus_dir() / "oracle" / "poses" / "Collada" / "box_nested_animation.dae.anim0.json").read_text())
    worst = 0.0
    for pose in ref["poses"]:
        frame = animkit.evaluate(scene, 0, pose["ticks"] / 1000.0)
        for om, mf in zip(pose["meshes"], frame.meshes, strict=True):
            theirs = np.asarray(om["positions"])
            worst = max(worst, point_set_distance(theirs, mf.positions) / bbox_diagonal(theirs))
        for node, matrix in pose["nodes"].items():
            np.testing.assert_allclose(frame.node_world[scene.node_index(node)], np.reshape(matrix, (4, 4)), atol=1e-5)
    assert worst < 1e-5


# -- library_animation_clips.dae: Assimp 5.2 fails ("Cannot parse string '  0.0 0.0 0.0 1.0  ' as a real
# number": it does not skip the blanks before the first number of a <color>).  What the file says: -----


def test_library_animation_clips_is_two_named_clips() -> None:
    """Clips 'bend' (start 1/24 s, end 0.625 s) and 'turn' (0 .. 0.8333 s), six matrix channels each
    (Armature and its five bones); clip time 0 is the clip's start, so 'bend' lasts 0.5833 s and its
    first key is the file's key at 1/24 s, and 'turn' keeps its 21 keys."""
    assert oracle("library_animation_clips.dae")["status"] == "error"
    scene = load("library_animation_clips.dae")
    assert [a.name for a in scene.animations] == ["bend", "turn"]
    bend, turn = scene.animations
    assert bend.duration == pytest.approx(0.625 - 1 / 24) and turn.duration == pytest.approx(0.8333333333333333)
    animated = {scene.nodes[c.node].name for c in bend.channels}
    assert animated == {"Armature", "id-bone-3", "id-bone-4", "id-bone-5", "id-bone-6", "id-bone-7"}
    assert {s.num_keys for s in turn.samplers} == {21}
    assert {s.num_keys for s in bend.samplers} == {15}  # keys 1/24 .. 14/24 plus the values at 0.625 (held)
    assert scene.materials[0].base_color[:3] == pytest.approx([0.64, 0.64, 0.64])  # the <color> Assimp rejects


def test_library_animation_clips_keys_are_the_file_matrices() -> None:
    """At clip time k/24 - start each bone's local matrix is the k-th matrix of its channel in the file."""
    from animkit.io.collada import read_document
    from animkit.io.collada.xmlsafe import parse_xml

    path = corpus_dir() / "assimp" / "Collada" / "library_animation_clips.dae"
    doc = read_document(parse_xml(path.read_bytes()), path)
    scene = load("library_animation_clips.dae")
    for clip, anim in zip(doc.clips, scene.animations, strict=True):
        for url in clip.animations:
            (ch,) = doc.animations_by_id[url].channels
            node = scene.node_index(ch.target.split("/")[0])
            for k in (1, 5, ch.sampler.input.shape[0] - 1):
                t = ch.sampler.input[k] - clip.start
                pose = animkit.evaluate(scene, anim, float(t)).pose
                local = compose(pose.translation[node], pose.rotation[node], pose.scale[node])
                np.testing.assert_allclose(local, ch.sampler.output[k].reshape(4, 4), atol=2e-6)


def test_library_animation_clips_skin_binds_by_sid() -> None:
    """Name_array joints are the bones' sids (id-skelbones-2-k) under <skeleton>#id-bone-3: at the bind pose
    (no clip) every skinned vertex is its bind-shape position turned Z-up to +Y up."""
    scene = load("library_animation_clips.dae")
    skin = scene.skins[0]
    assert [scene.nodes[j].extras["collada_sid"] for j in skin.joints] == [f"id-skelbones-2-{k}" for k in range(5)]
    mesh = scene.meshes[0]
    frame = animkit.evaluate(scene, animkit.Animation("rest"), 0.0)
    zup = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], np.float64)
    np.testing.assert_allclose(frame.meshes[0].positions, mesh.positions @ zup.T, atol=1e-5)


def test_cli_info_json(tmp_path) -> None:
    from animkit.cli import main

    path = corpus_dir() / "assimp" / "Collada" / "library_animation_clips.dae"
    assert main(["info", str(path), "--json"]) == 0
    out = tmp_path / "pose.npz"
    assert main(["sample", str(path), "--animation", "turn", "--time", "0.4", "-o", str(out)]) == 0
    assert np.load(out)["node_world"].shape[0] == len(load("library_animation_clips.dae").nodes)
