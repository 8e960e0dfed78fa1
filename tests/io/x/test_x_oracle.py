"""DirectX .x loader against the Assimp oracle (counts, matrices, keys, durations, evaluated poses).

Assimp's view differs from animkit's in known ways, handled here explicitly:
one vertex per face corner (compare triangles, unique positions and corner
sums), a ``$dummy_root`` node above several top-level frames, mesh names taken
from the frame, and texture v stored as 1 - v.
"""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest

import animkit
from animkit.scene.transforms import compose
from helpers import assert_quat_close, bbox_diagonal, corpus_dir, point_set_distance

LOADABLE = ["BCN_Epileptic.X", "Testwuson.X", "anim_test.x", "kwxport_test_cubewithvcolors.x", "test.x",
            "test_cube_text.x", "test_cube_binary.x", "test_cube_compressed.x"]


def oracle(name: str) -> dict:
    return json.loads((corpus_dir() / "oracle" / "assimp" / "X" / f"{name}.json").read_text())


def load(name: str) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return animkit.load(corpus_dir() / "assimp" / "X" / name)


def mesh_instances(scene: animkit.Scene) -> list[tuple[int, animkit.Mesh]]:
    """(node, mesh) in node order, the order assimp lists its (split) meshes."""
    return [(i, scene.meshes[n.mesh]) for i, n in enumerate(scene.nodes) if n.mesh is not None]


def frame_of(scene: animkit.Scene, node: int) -> str:
    n = scene.nodes[node]
    return scene.nodes[n.parent].name if n.extras.get("kind") == "x_mesh_part" else n.name


@pytest.mark.parametrize("name", LOADABLE)
def test_counts_match_oracle(name: str) -> None:
    ref, scene = oracle(name), load(name)
    frames = [n for n in scene.nodes if n.extras.get("x_template") == "Frame"]
    assimp_nodes = [n for n in ref["nodes"] if n["name"] != "$dummy_root"]
    assert [n.name for n in frames] == [n["name"] for n in assimp_nodes]
    instances = mesh_instances(scene)
    assert len(instances) == ref["counts"]["meshes"]
    for (node, mesh), om in zip(instances, ref["meshes"], strict=True):
        assert frame_of(scene, node) == om["name"]
        tris = sum((int(k) - 2) * v for k, v in om["face_sizes"].items())
        assert mesh.num_triangles == tris
        corners = mesh.positions[mesh.indices.reshape(-1)].astype(np.float64)
        assert len(np.unique(mesh.positions, axis=0)) == om["unique_positions"]
        np.testing.assert_allclose(corners.min(axis=0), om["aabb"]["min"], atol=1e-5)
        np.testing.assert_allclose(corners.max(axis=0), om["aabb"]["max"], atol=1e-5)
        np.testing.assert_allclose(corners[0], om["first_vertex"], atol=1e-5)
        np.testing.assert_allclose(corners.sum(axis=0), om["position_sum"], rtol=1e-5, atol=1e-4)
        assert (mesh.normals is not None) == om["has_normals"]
        assert (mesh.uvs is not None) == bool(om["uv_channels"])
        assert (mesh.colors is not None) == bool(om["color_channels"])
        if "first_uv" in om:
            np.testing.assert_allclose([mesh.uvs[mesh.indices[0, 0], 0], 1 - mesh.uvs[mesh.indices[0, 0], 1]],
                                       om["first_uv"], atol=1e-5)
        their_material = ref["materials"][om["material_index"]]["name"]
        if their_material is None:  # no MeshMaterialList: assimp adds a default material, animkit none
            assert mesh.material is None
        elif scene.materials[mesh.material].name == "":  # assimp names an unnamed material "material<line>"
            assert re.fullmatch(r"material\d+", their_material)
        else:
            assert scene.materials[mesh.material].name == their_material


@pytest.mark.parametrize("name", LOADABLE)
def test_node_transforms_match_oracle(name: str) -> None:
    ref, scene = oracle(name), load(name)
    by_name = {n["name"]: n for n in ref["nodes"]}
    for node in scene.nodes:
        if node.extras.get("x_template") != "Frame":
            continue
        m = compose(node.translation, node.rotation, node.scale)
        np.testing.assert_allclose(m, np.reshape(by_name[node.name]["transform"], (4, 4)), atol=1e-5)


@pytest.mark.parametrize("name", [n for n in LOADABLE if n != "test.x" and not n.startswith("kw")])
def test_bones_match_oracle(name: str) -> None:
    """Offset matrices, per-bone weight counts (face corners, as assimp counts them) and weight sums."""
    ref, scene = oracle(name), load(name)
    for (node, mesh), om in zip(mesh_instances(scene), ref["meshes"], strict=True):
        skin = scene.skins[scene.nodes[node].skin]
        corners = mesh.indices.reshape(-1)
        for bone in om["bones"]:
            slots = [j for j, n in enumerate(skin.joints) if scene.nodes[n].name == bone["name"]]
            assert len(slots) == 1, bone["name"]
            j = slots[0]
            np.testing.assert_allclose(skin.inverse_bind[j], np.reshape(bone["offset_matrix"], (4, 4)), atol=1e-5)
            w = np.where(mesh.joints == j, mesh.weights, 0.0).sum(axis=1)
            assert int(np.count_nonzero(w[corners] > 0)) == bone["num_weights"]
            assert w[corners].sum() == pytest.approx(bone["weight_sum"], rel=1e-5)
        assert np.all(mesh.weights.sum(axis=1) > 0.99)


def _check_key(ours: animkit.Sampler, path: str, theirs: dict, rate: float) -> None:
    assert ours.num_keys == theirs["count"]
    for idx, (tick, value) in ((0, theirs["first"]), (-1, theirs["last"])):
        assert ours.times[idx] * rate == pytest.approx(tick, abs=1e-6)
        if path == "rotation":
            w, x, y, z = value
            assert_quat_close(ours.values[idx], [x, y, z, w], atol=1e-5)
        else:
            np.testing.assert_allclose(ours.values[idx], value, atol=1e-5)


@pytest.mark.parametrize("name", ["BCN_Epileptic.X", "Testwuson.X", "anim_test.x"])
def test_animations_match_oracle(name: str) -> None:
    """Channels, key counts, first / last keys (ticks, values) and durations in seconds."""
    ref, scene = oracle(name), load(name)
    assert [a.name for a in scene.animations] == [a["name"] for a in ref["animations"]]
    for anim, oa in zip(scene.animations, ref["animations"], strict=True):
        rate = anim.extras["ticks_per_second"]
        assert rate == oa["ticks_per_second"]
        assert anim.duration == pytest.approx(oa["duration"] / oa["ticks_per_second"], abs=1e-9)
        ours = {(scene.nodes[c.node].name, c.path): anim.samplers[c.sampler] for c in anim.channels}
        assert len({n for n, _ in ours}) == len(oa["channels"])
        for ch in oa["channels"]:
            node = scene.nodes[scene.node_index(ch["node"])]
            rest = {"position": node.translation, "rotation": node.rotation, "scale": node.scale}
            for key, path in (("position", "translation"), ("rotation", "rotation"), ("scale", "scale")):
                if (ch["node"], path) in ours:
                    _check_key(ours[(ch["node"], path)], path, ch[key], rate)
                else:  # assimp fills a missing key type with one key from the node's transform
                    assert ch[key]["count"] == 1
                    tick, value = ch[key]["first"]
                    if key == "rotation":
                        assert_quat_close(rest[key], [*value[1:], value[0]], atol=1e-5)
                    else:
                        np.testing.assert_allclose(rest[key], value, atol=1e-5)


POSES = [("BCN_Epileptic.X", "anim0", 0), ("Testwuson.X", "anim0", 0), ("Testwuson.X", "anim1", 1),
         ("test_cube_text.x", "bind", None)]


@pytest.mark.parametrize(("name", "suffix", "anim"), POSES)
def test_poses_match_oracle(name: str, suffix: str, anim: int | None) -> None:
    """Evaluated skinned vertices equal assimp's within 1e-4 of the bounding-box diagonal (as point sets)."""
    ref = json.loads((corpus_dir() / "oracle" / "poses" / "X" / f"{name}.{suffix}.json").read_text())
    scene = load(name)
    rate = ref["animation"].get("ticks_per_second_used", 1.0) if anim is not None else 1.0
    worst = 0.0
    for pose in ref["poses"]:
        frame = animkit.evaluate(scene, anim, pose["ticks"] / rate if anim is not None else 0.0)
        assert len(frame.meshes) == len(pose["meshes"])
        for om, mf in zip(pose["meshes"], frame.meshes, strict=True):
            theirs = np.asarray(om["positions"])
            worst = max(worst, point_set_distance(theirs, mf.positions) / bbox_diagonal(theirs))
    assert worst < 1e-4


def test_anim_test_plays_without_breaking_apart() -> None:
    """anim_test.x names 4 bones but has 2 in its hierarchy: the missing ones stay at bind pose."""
    with pytest.warns(animkit.LossyConversionWarning, match="has no frame"):
        scene = animkit.load(corpus_dir() / "assimp" / "X" / "anim_test.x")
    missing = [n.name for n in scene.nodes if n.extras.get("kind") == "x_missing_bone"]
    assert len(missing) == 2
    anim = scene.animations[0]
    assert anim.duration == pytest.approx(1.0)  # keys 1..24 at 24 ticks/s
    rest = animkit.evaluate(scene, None, 0.0).meshes[0].positions
    bind_size = bbox_diagonal(rest)
    previous = None
    for t in np.linspace(0.0, anim.duration, 25):
        pos = animkit.evaluate(scene, anim, float(t)).meshes[0].positions
        assert np.all(np.isfinite(pos))
        assert 0.5 * bind_size < bbox_diagonal(pos) < 1.5 * bind_size
        if previous is not None:  # no vertex jumps by more than a tenth of the model between 1/24 s steps
            assert np.abs(pos - previous).max() < 0.1 * bind_size
        previous = pos


def test_textures_resolve_inside_the_model_folder() -> None:
    scene = load("kwxport_test_cubewithvcolors.x")
    folder = (corpus_dir() / "assimp" / "X").resolve()
    names = {m.name: m for m in scene.materials}
    for mat, tex in (("bottom", "bottom.tga"), ("top", "top.tga"), ("side", "updown.tga")):
        assert names[mat].textures["diffuse"].endswith("\\" + tex)
        assert names[mat].textures["diffuse"].startswith("C:\\code\\")
        assert names[mat].texture_paths["diffuse"] == str(folder / tex)
    colors = scene.meshes[0].colors
    assert colors is not None and colors.shape[1] == 4
    cube = load("test.x")
    assert cube.materials[0].textures["diffuse"] == ".\\test.png"
    assert cube.materials[0].texture_paths["diffuse"] == str(folder / "test.png")


def test_skin_weights_out_of_bounds_rejected_where_assimp_writes_past_the_array(tmp_path) -> None:
    """Assimp indexes its weight array with the file's vertex index unchecked; animkit refuses the file."""
    text = (corpus_dir() / "assimp" / "X" / "test_cube_text.x").read_text()
    bad = text.replace('"Cube";\n    24;\n    0,', '"Cube";\n    24;\n    24,', 1)
    assert bad != text
    path = tmp_path / "oob.x"
    path.write_text(bad)
    with pytest.raises(animkit.FormatError, match=r"skin weight vertex: index 24 .* outside 0..23") as info:
        animkit.load(path)
    assert info.value.line is not None
