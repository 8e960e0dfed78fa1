"""Doom 3 MD5: hand-computed fixtures, the Assimp oracle on Bob (counts, bones, nodes, keys, poses), bad input.

Assimp's view of Bob differs from animkit's in known ways, handled here explicitly: one vertex per
face corner (compare triangles, unique positions and corner sums), one mesh node holding all six
meshes under ``<MD5_Mesh>`` and the joints under ``<MD5_Hierarchy>`` (animkit: one node per mesh,
joints under ``<MD5_Root>``; both under the same root turn), one material per mesh (animkit: one per
shader), texture v stored as 1 - v, triangles in file order (animkit reverses them to
counter-clockwise fronts; corner sets and sums do not depend on the order).
"""

from __future__ import annotations

import dataclasses
import json
import random
import re
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.errors import FormatError
from animkit.io.md5 import _kind as md5_kind
from animkit.io.md5 import parse, read_md5anim, read_md5mesh
from animkit.io.registry import detect
from animkit.scene.transforms import compose, quat_to_matrix3
from helpers import (
    assert_quat_close,
    assert_scenes_or_format_errors,
    bbox_diagonal,
    corpus_dir,
    fuzz_examples,
    load_direct,
    point_set_distance,
)

# root at the origin; "arm" at (1, 0, 0) turned by stored (0, 0, 0.7071068): -90 degrees about Z in standard terms
MESH = """MD5Version 10 // a comment
commandline "made by hand"
numJoints 2
numMeshes 1
joints {
\t"root"\t-1 ( 0 0 0 ) ( 0 0 0 )\t\t// no parent
\t"arm"\t0 ( 1 0 0 ) ( 0 0 0.70710678 )
}
mesh {
\tshader "skin"
\tnumverts 4
\tvert 0 ( 0 0 ) 0 1
\tvert 1 ( 1 0 ) 1 1
\tvert 2 ( 1 1 ) 2 2
\tvert 3 ( 0 1 ) 4 1
\tnumtris 2
\ttri 0 0 1 2
\ttri 1 0 2 3
\tnumweights 5
\tweight 0 0 1 ( 0 0 0 )
\tweight 1 1 1 ( 1 0 0 )
\tweight 2 0 0.25 ( 0 0 4 )
\tweight 3 1 0.75 ( 0 0 0 )
\tweight 4 0 1 ( 0 1 0 )
}
"""

# arm animates Ty and Qz (flags 2 | 32) from component 0; root is not animated
ANIM = """MD5Version 10
commandline ""
numFrames 3
numJoints 2
frameRate 10
numAnimatedComponents 2
hierarchy {
\t"root"\t-1 0 0
\t"arm"\t0 34 0
}
bounds {
\t( -1 -1 -1 ) ( 1 1 1 )
\t( -1 -1 -1 ) ( 1 1 1 )
\t( -1 -1 -1 ) ( 1 1 1 )
}
baseframe {
\t( 0 0 0 ) ( 0 0 0 )
\t( 1 0 0 ) ( 0 0 0 )
}
frame 0 {
\t0 0
}
frame 1 {
\t2 0.70710678
}
frame 2 {
\t0 0
}
"""


def write(folder: Path, mesh: str | None = MESH, anim: str | None = ANIM, stem: str = "hand") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    if anim is not None:
        (folder / f"{stem}.md5anim").write_text(anim)
    if mesh is None:
        return folder / f"{stem}.md5anim"
    (folder / f"{stem}.md5mesh").write_text(mesh)
    return folder / f"{stem}.md5mesh"


def y_up(p: list[float]) -> np.ndarray:
    """Doom's Z-up (x, y, z) as +Y up: (x, z, -y)."""
    return np.array([p[0], p[2], -p[1]])


def test_bind_pose_positions_weights_and_w_convention(tmp_path: Path) -> None:
    scene = animkit.load(write(tmp_path, anim=None))
    animkit.validate(scene)
    mesh = scene.meshes[0]
    # vertex 1: arm (1, 0, 0) + Rz(-90)(1, 0, 0) = (1, -1, 0); vertex 2: 0.25 (0, 0, 4) + 0.75 (1, 0, 0)
    np.testing.assert_allclose(mesh.positions, [[0, 0, 0], [1, -1, 0], [0.75, 0, 1], [0, 1, 0]], atol=1e-6)
    np.testing.assert_allclose(mesh.weights[2], [0.25, 0.75])
    assert mesh.joints[2].tolist() == [0, 1] and mesh.joints.shape == (4, 2)
    np.testing.assert_allclose(mesh.weights[[0, 1, 3], 1], 0.0)
    arm = scene.nodes[scene.node_index("arm")]
    assert_quat_close(arm.rotation, [0, 0, -np.sqrt(0.5), np.sqrt(0.5)], atol=1e-7)
    np.testing.assert_allclose(arm.translation, [1, 0, 0])
    world = animkit.evaluate(scene, None, 0.0)
    np.testing.assert_allclose(world.meshes[0].positions[1], y_up([1, -1, 0]), atol=1e-6)
    np.testing.assert_allclose(world.meshes[0].positions[2], y_up([0.75, 0, 1]), atol=1e-6)
    # reversed to counter-clockwise fronts; area-weighted normals: face (0, 2, 1) has cross = (1, 1, -0.75),
    # face (0, 3, 2) cross = (1, 0, -0.75): vertex 3 takes the second alone, vertex 0 their sum (2, 1, -1.5)
    assert mesh.indices.tolist() == [[0, 2, 1], [0, 3, 2]]
    np.testing.assert_allclose(mesh.normals[3], [0.8, 0, -0.6], atol=1e-6)
    np.testing.assert_allclose(mesh.normals[0], np.array([2, 1, -1.5]) / np.sqrt(7.25), atol=1e-6)
    np.testing.assert_allclose(mesh.uvs, [[0, 0], [1, 0], [1, 1], [0, 1]])
    assert scene.materials[0].textures == {"diffuse": "skin"} and scene.materials[0].texture_paths == {}


def test_inverse_binds_are_the_object_space_joints(tmp_path: Path) -> None:
    scene = animkit.load(write(tmp_path, anim=None))
    skin = scene.skins[0]
    assert [scene.nodes[j].name for j in skin.joints] == ["root", "arm"]
    bind = np.linalg.inv(skin.inverse_bind[1])
    np.testing.assert_allclose(bind[:3, 3], [1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(bind[:3, :3], quat_to_matrix3([0, 0, -np.sqrt(0.5), np.sqrt(0.5)]), atol=1e-6)
    root = scene.nodes[0]
    assert root.name == "<MD5_Root>"
    np.testing.assert_allclose(compose(root.translation, root.rotation, root.scale)[:3, :3],
                               [[1, 0, 0], [0, 0, 1], [0, -1, 0]], atol=1e-12)


def test_anim_components_fill_the_base_frame_in_flag_order(tmp_path: Path) -> None:
    scene = animkit.load(write(tmp_path))
    anim = scene.animation("hand")
    assert anim.extras["fps"] == 10.0 and anim.duration == pytest.approx(0.2)
    arm = scene.node_index("arm")
    ch = {c.path: anim.samplers[c.sampler] for c in anim.channels if c.node == arm}
    np.testing.assert_allclose(ch["translation"].values, [[1, 0, 0], [1, 2, 0], [1, 0, 0]])
    assert_quat_close(ch["rotation"].values[1], [0, 0, -np.sqrt(0.5), np.sqrt(0.5)], atol=1e-7)
    assert_quat_close(ch["rotation"].values[0], [0, 0, 0, 1])
    root = {c.path: anim.samplers[c.sampler] for c in anim.channels if c.node == scene.node_index("root")}
    assert root["translation"].num_keys == root["rotation"].num_keys == 1  # not animated: one base-frame key
    frame = animkit.evaluate(scene, anim, 0.1)
    np.testing.assert_allclose(frame.node_world[arm][:3, 3], y_up([1, 2, 0]), atol=1e-6)
    # half-way between frames 1 and 2: lerp and slerp (Doom 3's BlendJoints)
    half = animkit.evaluate(scene, anim, 0.15)
    np.testing.assert_allclose(half.node_world[arm][:3, 3], y_up([1, 1, 0]), atol=1e-6)
    assert anim.extras["md5_bounds"].shape == (3, 2, 3)


def test_anim_alone_folder_and_no_autoload(tmp_path: Path) -> None:
    alone = animkit.load(write(tmp_path / "a", mesh=None))
    assert [n.name for n in alone.nodes] == ["<MD5_Root>", "root", "arm"] and not alone.meshes
    assert alone.animations[0].name == "hand"
    folder = animkit.load(write(tmp_path / "b").parent)
    assert len(folder.meshes) == 1 and len(folder.animations) == 1
    assert not animkit.load(tmp_path / "b" / "hand.md5mesh", animations=False).animations
    scaled = animkit.load(tmp_path / "b" / "hand.md5mesh", scale=0.0254, animations=False)
    np.testing.assert_allclose(animkit.evaluate(scaled, None, 0).meshes[0].positions[1], 0.0254 * y_up([1, -1, 0]),
                               atol=1e-7)


def test_an_anim_of_another_skeleton_is_skipped_with_a_warning(tmp_path: Path) -> None:
    path = write(tmp_path)
    (tmp_path / "other.md5anim").write_text(ANIM.replace('"arm"', '"leg"'))
    with pytest.warns(animkit.LossyConversionWarning, match="other.md5anim skipped: its joint 'leg'"):
        scene = animkit.load(path)
    assert [a.name for a in scene.animations] == ["hand"]
    assert scene.source.animations[1].skipped.startswith("its joint")
    dropped = scene.source.change("other.md5anim")
    assert dropped.action == "dropped" and dropped.count == 1 and dropped.reason == scene.source.animations[1].skipped


def test_registry_detects_md5_by_content(tmp_path: Path) -> None:
    p = tmp_path / "model.txt"
    p.write_text("// exported\n" + MESH)
    assert detect(p).name == "md5"
    assert len(animkit.load(p).meshes) == 1
    camera = tmp_path / "c.md5camera"
    camera.write_text("MD5Version 10\ncommandline \"\"\nnumFrames 1\nframeRate 24\nnumCuts 0\n")
    with pytest.raises(animkit.UnsupportedFeatureError, match="md5camera"):
        animkit.load(camera)


# -- the Assimp oracle: Bob ---------------------------------------------------------------------


def bob() -> animkit.Scene:
    return animkit.load(corpus_dir() / "assimp" / "MD5" / "nonbsd" / "Bob.md5mesh")


def oracle(name: str = "Bob.md5mesh") -> dict:
    return json.loads((corpus_dir() / "oracle" / "assimp" / "MD5" / "nonbsd" / f"{name}.json").read_text())


def test_counts_and_meshes_match_oracle() -> None:
    scene, ref = bob(), oracle()
    assert len(scene.meshes) == ref["counts"]["meshes"] == 6
    joints = [n for n in scene.nodes if n.extras.get("kind") == "md5_joint"]
    assert len(joints) == ref["counts"]["nodes"] - 3 == 33  # Assimp adds <MD5_Root>, <MD5_Mesh>, <MD5_Hierarchy>
    for mesh, om in zip(scene.meshes, ref["meshes"], strict=True):
        assert f"{mesh.name}.msh" == om["name"]
        assert mesh.num_triangles == om["faces"] and 3 * mesh.num_triangles == om["vertices"]
        corners = mesh.positions[mesh.indices.reshape(-1)].astype(np.float64)
        assert len(np.unique(mesh.positions, axis=0)) == om["unique_positions"]
        np.testing.assert_allclose(corners.min(0), om["aabb"]["min"], atol=1e-4)
        np.testing.assert_allclose(corners.max(0), om["aabb"]["max"], atol=1e-4)
        np.testing.assert_allclose(corners[0], om["first_vertex"], atol=1e-4)
        np.testing.assert_allclose(corners.sum(0), om["position_sum"], rtol=1e-5, atol=2e-2)
        first = mesh.indices[0, 0]
        np.testing.assert_allclose([mesh.uvs[first, 0], 1 - mesh.uvs[first, 1]], om["first_uv"], atol=1e-5)
        assert scene.materials[mesh.material].textures["diffuse"] == ref["materials"][om["material_index"]][
            "textures"]["diffuse"][0]
        assert not om["has_normals"] and mesh.normals is not None  # computed here, none in the file
    assert len(scene.materials) == 5  # one per shader; Assimp makes one per mesh (6, guard1_body.png twice)


def test_bones_match_oracle() -> None:
    """Offset matrices, weight counts per bone (face corners, as Assimp counts them) and weight sums."""
    scene, ref = bob(), oracle()
    skin = scene.skins[0]
    slot = {scene.nodes[j].name: k for k, j in enumerate(skin.joints.tolist())}
    checked = 0
    for mesh, om in zip(scene.meshes, ref["meshes"], strict=True):
        corners = mesh.indices.reshape(-1)
        for bone in om["bones"]:
            j = slot[bone["name"]]
            np.testing.assert_allclose(skin.inverse_bind[j], np.reshape(bone["offset_matrix"], (4, 4)), atol=2e-4)
            w = np.where(mesh.joints == j, mesh.weights, 0.0).sum(axis=1)[corners]
            assert int(np.count_nonzero(w > 0)) == bone["num_weights"]
            assert w.sum() == pytest.approx(bone["weight_sum"], rel=1e-5)
            checked += 1
    assert checked == ref["counts"]["bones"] == 35


def test_node_transforms_match_oracle() -> None:
    scene, ref = bob(), oracle()
    by_name = {n["name"]: n for n in ref["nodes"]}
    for node in scene.nodes:
        if node.extras.get("kind") in ("md5_joint", "md5_root"):
            theirs = np.reshape(by_name[node.name]["transform"], (4, 4))
            np.testing.assert_allclose(compose(node.translation, node.rotation, node.scale), theirs, atol=1e-4)
            parent = by_name[node.name]["parent"]
            if node.extras["kind"] == "md5_joint" and ref["nodes"][parent]["name"] != "<MD5_Hierarchy>":
                assert scene.nodes[node.parent].name == ref["nodes"][parent]["name"]


def test_animation_keys_match_oracle() -> None:
    scene, ref = bob(), oracle()
    (anim,), (oa,) = scene.animations, ref["animations"]
    assert anim.name == "Bob" and oa["name"] == ""  # Assimp leaves the clip unnamed
    assert anim.extras["fps"] == oa["ticks_per_second"] == 24
    assert anim.duration * 24 == pytest.approx(oa["duration"]) == 139
    ours = {(scene.nodes[c.node].name, c.path): anim.samplers[c.sampler] for c in anim.channels}
    assert len(oa["channels"]) == len({n for n, _ in ours}) == 33
    for ch in oa["channels"]:
        for key, path in (("position", "translation"), ("rotation", "rotation")):
            smp = ours[(ch["node"], path)]
            assert smp.num_keys == ch[key]["count"] == 140
            for idx, (tick, value) in ((0, ch[key]["first"]), (-1, ch[key]["last"])):
                assert smp.times[idx] * 24 == pytest.approx(tick)
                if path == "rotation":
                    assert_quat_close(smp.values[idx], [*value[1:], value[0]], atol=2e-5)
                else:
                    np.testing.assert_allclose(smp.values[idx], value, atol=5e-5)


def test_poses_match_oracle() -> None:
    """Skinned vertices at 0, 25, 50, 75, 100 % of the clip equal Assimp's within 1e-4 of the diagonal
    (2.5e-6 measured: the oracle's 6 significant digits); joint world matrices within 1e-5 of it."""
    scene = bob()
    ref = json.loads((corpus_dir() / "oracle" / "poses" / "MD5" / "Bob.md5mesh.anim0.json").read_text())
    worst = worst_node = 0.0
    for pose in ref["poses"]:
        frame = animkit.evaluate(scene, 0, pose["ticks"] / ref["animation"]["ticks_per_second_used"])
        assert len(frame.meshes) == len(pose["meshes"])
        for om, mf in zip(pose["meshes"], frame.meshes, strict=True):
            theirs = np.asarray(om["positions"])
            diagonal = bbox_diagonal(theirs)
            worst = max(worst, point_set_distance(theirs, mf.positions) / diagonal)
        size = bbox_diagonal(np.concatenate([m.positions for m in frame.meshes]))
        for name, matrix in pose["nodes"].items():
            if name not in ("<MD5_Mesh>", "<MD5_Hierarchy>"):
                err = np.abs(frame.node_world[scene.node_index(name)] - np.reshape(matrix, (4, 4)))
                worst_node = max(worst_node, float(err[:3, 3].max()) / size, float(err[:3, :3].max()))
    assert worst < 1e-5
    assert worst_node < 1e-5


def test_textures_resolve_inside_the_model_folder() -> None:
    scene = bob()
    folder = (corpus_dir() / "assimp" / "MD5" / "nonbsd").resolve()
    for mat in scene.materials:
        assert mat.texture_paths["diffuse"] == str(folder / mat.name)


def test_cli_info_and_sample(tmp_path: Path) -> None:
    from animkit.cli import main

    path = corpus_dir() / "assimp" / "MD5" / "nonbsd" / "Bob.md5mesh"
    assert main(["info", str(path), "--json"]) == 0
    out = tmp_path / "pose.npz"
    assert main(["sample", str(path), "--time", "1.5", "-o", str(out)]) == 0
    data = np.load(out)
    assert data["node_world"].shape == (40, 4, 4) and "mesh_1_positions" in data


# -- bad input ----------------------------------------------------------------------------------


def bad(tmp_path: Path, text: str, name: str = "bad.md5mesh") -> animkit.FormatError:
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(animkit.FormatError) as err:
        load_direct(p, "md5", animations=False)
    assert err.value.path == str(p)
    return err.value


@pytest.mark.parametrize(("old", "new", "message", "line"), [
    ("MD5Version 10", "MD5Version 11", "MD5Version 11 is not 10", 1),
    ("tri 1 0 2 3", "tri 1 0 2 4", r"tri 1: index 4 is outside 0..3", 18),
    ("vert 3 ( 0 1 ) 4 1", "vert 3 ( 0 1 ) 4 2", r"vert 3: weights 4..5 run past the 5 weights", 15),
    ("vert 3 ( 0 1 ) 4 1", "vert 3 ( 0 1 ) 4 0", "vert 3 has 0 weights", 15),
    ("weight 4 0 1", "weight 4 2 1", r"weight 4: index 2 is outside 0..1", 24),
    ("weight 4 0 1", "weight 4 0 -1", "weight 4 has a negative bias", 24),
    ('"arm"\t0', '"arm"\t5', r"joint 1: index 5 is outside -1..1", 7),
    ('"arm"\t0', '"arm"\t1', "joint 1 is its own parent", 7),
    ('"root"\t-1', '"root"\t1', "joint 0 has parent 1, not an earlier joint", 6),  # a cycle (fuzz finding md5mesh)
    ("numverts 4", "numverts 2147483647", "2147483647 vert records need", 12),
    ("numverts 4", "numverts -1", "numverts -1 is outside", 11),
    ("( 1 0 ) 1 1", "( 1 zero ) 1 1", "vert 1: 'zero' is not a number", 13),
    ("( 1 0 ) 1 1", "( 1 nan ) 1 1", "vert 1 has a non-finite number", 13),
    ("vert 2 ( 1 1 ) 2 2", "vert 2 ( 1 1 ) 2 2 extra", "vert 3: expected 'vert', found 'extra'", 14),
    ('shader "skin"', 'shader "skin', "a string is not closed", 10),
    ("numMeshes 1", "numMeshes 2", "numMeshes is 2 but the file has 1", 25),
    ("vert 1 (", "vert 7 (", "vert 1 is numbered 7", 13),
    ("mesh {", "mush {", "unknown key 'mush'", 9),
])
def test_bad_mesh_names_the_line(tmp_path: Path, old: str, new: str, message: str, line: int) -> None:
    assert old in MESH
    err = bad(tmp_path, MESH.replace(old, new, 1))
    assert err.line == line and re.search(message, str(err)), err


@pytest.mark.parametrize(("old", "new", "message"), [
    ("numFrames 3", "numFrames 4", "bounds 3: expected '\\('"),
    ("numFrames 3", "numFrames 2", "expected '}', found '\\('"),
    ('"arm"\t0 34 0', '"arm"\t0 64 0', r"index 64 is outside 0..63"),
    ('"arm"\t0 34 0', '"arm"\t0 34 1', r"components 1..2 are outside the 2 animated components"),
    ('"arm"\t0 34 0', '"arm"\t1 34 0', "parent 1 is not an earlier joint"),
    ("frame 1 {", "frame 2 {", "frame 2 where frame 1 was expected"),
    ("frameRate 10", "frameRate 0", "frameRate 0 is outside 1.."),
    ("numAnimatedComponents 2", "numAnimatedComponents 2147483647", "3 frame records need 6442450953 tokens"),
    ("\t2 0.70710678\n", "\t2\n", "3 frame records need 18 tokens; the file has 17 left"),
    ("\t2 0.70710678\n", "\t2 3 4\n", "frame 1: expected '}', found '4'"),
    ("hierarchy {", "numFrames 3\nhierarchy {", "numFrames is given twice"),
    ('"arm"\t0 34 0', 'arm\t0 34 0', "hierarchy joint 1: expected a quoted name"),
])
def test_bad_anim_names_the_line(tmp_path: Path, old: str, new: str, message: str) -> None:
    assert old in ANIM
    err = bad(tmp_path, ANIM.replace(old, new, 1), "bad.md5anim")
    assert err.line is not None and re.search(message, str(err)), err


def test_empty_and_binary_files(tmp_path: Path) -> None:
    assert bad(tmp_path, "").offset == 0
    p = tmp_path / "bin.md5mesh"
    p.write_bytes(b"MD5Version 10\0\1\2")
    with pytest.raises(animkit.FormatError, match="binary data") as err:
        load_direct(p, "md5")
    assert err.value.offset == 13


def test_truncation_at_every_token_gives_a_format_error() -> None:
    """Every cut between tokens is an error naming a line the cut still holds (or the line after its end)."""
    cuts = [i for i, ch in enumerate(MESH) if ch in " \n\t"]
    for cut in cuts[:-2]:
        with pytest.raises(animkit.FormatError) as err:
            read_md5mesh(MESH[:cut], "cut.md5mesh")
        assert err.value.line is not None and 1 <= err.value.line <= MESH[:cut].count("\n") + 1, (cut, err.value)
    for cut in (i for i, ch in enumerate(ANIM) if ch in " \n\t"):
        if ANIM[:cut].rstrip() == ANIM.rstrip():
            continue
        with pytest.raises(animkit.FormatError) as err:
            read_md5anim(ANIM[:cut], "cut.md5anim")
        assert err.value.line is not None and 1 <= err.value.line <= ANIM[:cut].count("\n") + 1, (cut, err.value)


def test_fuzzed_files_raise_only_format_errors(tmp_path: Path) -> None:
    """Random token edits of the fixtures: a Scene or FormatError, never another exception; bounded time."""
    rng = np.random.default_rng(5)
    pieces = ["-1", "0", "1", "2", "99", "2147483647", "1e309", "(", ")", "{", "}", '"', '"x"', "vert", "mesh",
              "numverts", "numJoints", "frame", "//", "0.5", "-0.0", "\n"]

    def loads() -> Iterator[Callable[[], object]]:
        for case in range(fuzz_examples(150)):
            source, suffix = (MESH, "md5mesh") if case % 2 else (ANIM, "md5anim")
            words = source.split(" ")
            for _ in range(int(rng.integers(1, 4))):
                k = int(rng.integers(len(words)))
                words[k] = str(rng.choice(pieces)) if rng.random() < 0.8 else ""
            p = tmp_path / f"f{case}.{suffix}"
            p.write_text(" ".join(words))
            yield lambda p=p: load_direct(p, "md5", animations=False)

    assert_scenes_or_format_errors(loads())


def _regex_tokens(text: str) -> list[str]:
    """The tokens as the regular expressions cut them (the reference of ``parse.tokenize``): strings and
    comments by ``STRING_OR_COMMENT``, the text between split; a quote left over: all by ``TOKEN``."""
    from animkit.io.md5 import parse

    out: list[str] = []
    last = 0
    for m in parse.STRING_OR_COMMENT.finditer(text):
        if '"' in text[last:m.start()]:
            return [t for t in parse.TOKEN.findall(text) if not t.startswith("//")]
        out += parse._split(text[last:m.start()]) + ([m.group(0)] if m.group(0)[0] == '"' else [])
        last = m.end()
    if '"' in text[last:]:
        return [t for t in parse.TOKEN.findall(text) if not t.startswith("//")]
    return out + parse._split(text[last:])


def test_tokenize_equals_the_regular_expressions_on_corpus_and_random_texts() -> None:
    """``tokenize`` finds strings and comments with str.find and splits the text between; it must cut every
    corpus MD5 file and 20,000 random texts of quotes, slashes, brackets, words and newlines as the regular
    expressions did (an unclosed quote: ``TOKEN``'s lone '"' token, which the reader reports)."""
    import random

    from animkit.io.md5.parse import tokenize

    files = sorted(corpus_dir().glob("**/*.md5*"))
    assert len(files) >= 4
    for f in files:
        text = f.read_text("latin-1")
        assert tokenize(text) == _regex_tokens(text), f.name
    rng = random.Random(3)
    pieces = ["ab", "1.5", "(", ")", "{", "}", '"', "//", "/", "x", " ", "\n", "\t"]
    for _ in range(20000):
        text = "".join(rng.choice(pieces) for _ in range(rng.randint(0, 30)))
        assert tokenize(text) == _regex_tokens(text), repr(text)

# -- the compiled token reader ------------------------------------------------------------------
# ``_numtext.md5_tokens`` + ``parse.CompiledTokens`` against the reference (``parse.tokenize`` + ``parse.Tokens``):
# the same tokens, and the same files read to the same arrays, on the corpus, the fixtures and random damaged
# texts; where the compiled reader does not read a text it must give up (``_Fallback``), never read it otherwise
# than the reference or read a text the reference refuses.

compiled = pytest.mark.skipif(not parse.COMPILED, reason="the compiled _numtext.md5_tokens is not built")

READERS: dict[str, Callable[[parse.Reader], object]] = {"mesh": parse._md5mesh, "anim": parse._md5anim}
PIECES = ["1.5", "-2", "+3", "1.0", "0", "7", "1e999", "1e5", ".5", "5.", "nan", "0x10", "1_0", "2147483648",
          "vert", "tri", "weight", "frame", "verts", "(", ")", "{", "}", '"x"', '"', "//c\n", "/", "\n", " ",
          "\t", "\x0b", "\x1c", "\xa0", "\xe9", "é", "-", "joint", "mesh", "numverts", "12345678901"]
NUMBERS = ["0", "1", "-1", "2", "3", "1.5", "-0.25", "1.0", "+3", "5.", "1e2", "-0", "0.5e-1"]


def _corpus_texts() -> list[tuple[str, str]]:
    """(kind, text) of every corpus MD5 file and of the test fixtures."""
    out = [("mesh", MESH), ("anim", ANIM)]
    for f in sorted(corpus_dir().glob("**/*.md5*")):
        if f.suffix.lower() in (".md5mesh", ".md5anim"):  # not the oracle's .json views
            out.append(("mesh" if f.suffix.lower() == ".md5mesh" else "anim", f.read_text("latin-1")))
    assert len(out) >= 4
    return out


def _compiled_tokens(text: str) -> list[str] | None:
    scanned = parse._numtext.md5_tokens(text)
    if scanned is None:
        return None
    tok = parse.CompiledTokens(text, None, scanned)
    return [tok._token(k) for k in range(tok.size)]


def _assert_same(a: object, b: object, where: str) -> None:
    """Two parse results field by field: arrays exactly equal, no tolerance (and of one shape and kind: both
    readers give the correctly rounded float of each number), the rest equal."""
    assert type(a) is type(b), where
    for f in dataclasses.fields(a):  # type: ignore[arg-type]
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and x.dtype.kind == y.dtype.kind, f"{where}.{f.name}"
            np.testing.assert_array_equal(x, y, err_msg=f"{where}.{f.name}")
        elif isinstance(x, list) and x and dataclasses.is_dataclass(x[0]):
            assert len(x) == len(y), f"{where}.{f.name}"
            for i, (u, v) in enumerate(zip(x, y, strict=True)):
                _assert_same(u, v, f"{where}.{f.name}[{i}]")
        else:
            assert x == y, f"{where}.{f.name}"


def _outcomes(kind: str, text: str) -> tuple[object | None, object | FormatError]:
    """(the compiled reader's result, None where it gave up; the reference's result or FormatError)."""
    reader = READERS[kind]
    scanned = parse._numtext.md5_tokens(text)
    fast = None
    if scanned is not None:
        try:
            fast = reader(parse.CompiledTokens(text, None, scanned))
        except parse._Fallback:
            fast = None
    try:
        ref: object | FormatError = reader(parse.Tokens(text, None))
    except FormatError as exc:
        ref = exc
    if kind == "mesh":
        _whole_mesh(text, ref)
    else:
        _whole_anim(text, ref)
    return fast, ref


def _same_of_bytes(reader: Callable[[str | bytes], object | None], text: str) -> None:
    """A compiled whole-file reader gives of the file's bytes (``load`` passes them) what it gives of the text."""
    of_text, of_bytes = reader(text), reader(text.encode("latin-1"))
    assert (of_text is None) is (of_bytes is None), text[:3000]
    if of_text is not None:
        _assert_same(of_bytes, of_text, "of bytes")


def _reference(reader: Callable[[parse.Tokens], object], text: str) -> object | FormatError:
    """What the Python reader (``parse._md5anim`` / ``parse._md5mesh``) makes of ``text``: its file, or its FormatError."""
    try:
        return reader(parse.Tokens(text, None))
    except FormatError as exc:
        return exc


def _whole_mesh(text: str, ref: object | FormatError) -> bool:
    """Whether the compiled whole-file reader ``md5_mesh`` read ``text``; where it did, the reference read it
    (no FormatError) to exactly the same arrays."""
    got = parse._numtext.md5_mesh(text, parse.MAX_SLOTS_BASE, parse.SLOTS_PER_RECORD) if parse.MESH_COMPILED else None
    _same_of_bytes(parse.compiled_mesh, text)
    if got is None:
        return False
    assert not isinstance(ref, FormatError), f"md5_mesh read a text the reference refuses ({ref}): {text[:3000]!r}"
    _assert_same(parse.compiled_mesh_file(got), ref, "md5_mesh")
    assert md5_kind(text, Path("x.md5mesh")) == "mesh"
    return True


def _whole_anim(text: str, ref: object | FormatError) -> bool:
    """Whether the compiled whole-file reader ``md5_anim`` read ``text``; where it did, the reference read it
    (no FormatError) to exactly the same arrays, and ``_kind`` names it an anim (``load`` does not ask it)."""
    got = parse.compiled_anim(text)
    _same_of_bytes(parse.compiled_anim, text)
    if got is None:
        return False
    assert not isinstance(ref, FormatError), f"md5_anim read a text the reference refuses ({ref}): {text[:3000]!r}"
    _assert_same(got, ref, "md5_anim")
    assert md5_kind(text, Path("x.md5anim")) == "anim"
    return True


@compiled
def test_corpus_files_read_the_same_by_both_readers() -> None:
    for kind, text in _corpus_texts():
        assert _compiled_tokens(text) == parse.tokenize(text)
        fast, ref = _outcomes(kind, text)
        assert fast is not None, "the compiled reader gave up on a well-formed file"
        assert not isinstance(ref, FormatError)
        _assert_same(fast, ref, kind)
        public = parse.read_md5mesh if kind == "mesh" else parse.read_md5anim
        _assert_same(public(text), ref, kind)


@compiled
@pytest.mark.parametrize("kind", ["mesh", "anim"])
def test_the_whole_file_reader_reads_the_corpus_as_the_reference(kind: str) -> None:
    """md5_mesh / md5_anim read every corpus file of the kind (never giving up) as the token reference does."""
    whole, reference, public = ((_whole_mesh, parse._md5mesh, read_md5mesh) if kind == "mesh" else
                                (_whole_anim, parse._md5anim, read_md5anim))
    texts = [text for k, text in _corpus_texts() if k == kind]
    assert texts, f"no corpus md5{kind}"
    for text in texts:
        assert whole(text, reference(parse.Tokens(text, None))), f"md5_{kind} gave up on a corpus file"
        _assert_same(public(text), reference(parse.Tokens(text, None)), f"read_md5{kind}")


# ANIM edits the reference reads in the usual way (md5_anim reads each as it does), then edits it reports or reads in
# a less usual way (md5_anim leaves each to the Python readers)
READ_ANIMS = [
    ("bounds {", "//\nbounds {"), ("\t2 0.70710678", "\t2e0 +.5"),
    ("bounds {\n" + "\t( -1 -1 -1 ) ( 1 1 1 )\n" * 3 + "}\n", ""), ('commandline ""', ""), ("frame 0 {", "frame 0{"),
    ('\t"arm"\t0 34 0', '\t"arm"\t0 32 1'), ('\t"root"\t-1 0 0', '\t"root"\t-1 0 -7'), ("frameRate 10", "frameRate +10"),
    ('"arm"', '"arm\xe9"'),
]
UNUSUAL_ANIMS = [
    ("numFrames 3", "numFrames 2000000000"), ("numFrames 3", "numFrames 4"), ("numFrames 3", "numFrames 2"),
    ("numJoints 2", "numJoints 3"), ("numJoints 2", "numJoints 0"), ("frameRate 10", "frameRate 0"),
    ("numAnimatedComponents 2", "numAnimatedComponents 1"), ("numAnimatedComponents 2", "numAnimatedComponents 13"),
    ("numAnimatedComponents 2", "numAnimatedComponents 2.0"), ("numAnimatedComponents 2", "numAnimatedComponents -1"),
    ("numFrames 3", "numFrames 3\nnumFrames 3"), ('commandline ""', 'commandline "a"\ncommandline "b"'),
    ('\t"arm"\t0 34 0', '\t"arm"\t1 34 0'), ('\t"arm"\t0 34 0', '\t"arm"\t0 64 0'), ('\t"arm"\t0 34 0', '\t"arm"\t0 34 1'),
    ('\t"arm"\t0 34 0', '\t"arm"\t0 34 -1'), ('\t"arm"\t0 34 0', '\t"arm"\t0.0 34 0'), ('\t"root"\t-1', '\t"root"\t-2'),
    ('\t"root"', "\troot"), ("frame 1 {", "frame 2 {"), ("frame 1 {", "frame 1.0 {"), ("frame 1 {", "frames 1 {"),
    ("\t2 0.70710678", "\t2 nan"), ("\t2 0.70710678", "\t2 1e999"), ("\t2 0.70710678", "\t2 0.7 0.7"),
    ("\t( 1 0 0 ) ( 0 0 0 )", "\t( 1 0 0 ) ( 0 0 )"), ("hierarchy {", "hierarchy {\n}\nhierarchy {"),
    ("bounds {", "bounds {\n" + "( 0 0 0 ) ( 0 0 0 )\n" * 3 + "}\nbounds {"), ("baseframe {", "basefrme {"),
    ("MD5Version 10", "MD5Version 11"), ("numFrames 3\n", ""), ("frame 2 {\n\t0 0\n}\n", ""),
    ("frame 0 {\n\t0 0\n}\n" "frame 1 {\n\t2 0.70710678\n}\nframe 2 {\n\t0 0\n}\n", ""), ("baseframe {", "mesh {"),
    ("hierarchy {", "numMeshes 1\nhierarchy {"), ("hierarchy {", "numCuts 1\nhierarchy {"),
]


@compiled
@pytest.mark.parametrize(("old", "new"), READ_ANIMS + UNUSUAL_ANIMS)
def test_the_whole_file_anim_reader_reads_usual_files_and_leaves_unusual_ones_to_the_reference(old: str,
                                                                                              new: str) -> None:
    """Each READ_ANIMS edit is read by md5_anim to the reference's arrays; each UNUSUAL_ANIMS one is reported by the
    reference or read only by it, and md5_anim gives up (None)."""
    assert old in ANIM
    text = ANIM.replace(old, new, 1)
    ref = _reference(parse._md5anim, text)
    assert _whole_anim(text, ref) is ((old, new) in READ_ANIMS), new
    if not isinstance(ref, FormatError):
        _assert_same(read_md5anim(text), ref, new)
        fallback = parse._read(parse._md5anim, text, None)  # the compiled tokens' reader, where md5_anim gives up
        _assert_same(fallback, ref, new)


def test_an_anim_with_no_animated_components_is_read_by_every_reader() -> None:
    """numAnimatedComponents 0 (no joint animated): (F, 0) frames from md5_anim, the compiled tokens and ``Tokens``."""
    text = ANIM.replace("numAnimatedComponents 2", "numAnimatedComponents 0").replace("\t0 34 0", "\t0 0 0")
    text = text.replace("\t0 0\n", "\n").replace("\t2 0.70710678\n", "\n")
    ref = parse._md5anim(parse.Tokens(text, None))
    assert ref.frames.shape == (3, 0)
    _assert_same(parse._read(parse._md5anim, text, None), ref, "compiled tokens")
    _assert_same(read_md5anim(text), ref, "read_md5anim")
    assert parse.compiled_anim(text) is not None or not parse.ANIM_COMPILED


# MESH edits the reference reports or reads in a less usual way: md5_mesh must leave each to the Python readers
UNUSUAL_MESHES = [
    ("numverts 4", "numverts 2000000000"), ("numtris 2", "numtris 999999999"), ("numweights 5", "numweights 9"),
    ("tri 1 0 2 3", "tri 1 0 2 4"), ("tri 1 0 2 3", "tri 1 0 -2 3"), ("vert 3 ( 0 1 ) 4 1", "vert 3 ( 0 1 ) 4 2"),
    ("vert 3 ( 0 1 ) 4 1", "vert 3 ( 0 1 ) 4 0"), ("vert 3 ( 0 1 ) 4 1", "vert 3 ( 0 1 ) 5 1"),
    ("vert 3 ( 0 1 ) 4 1", "vert 3 ( 0 1 ) -1 1"), ("weight 4 0 1", "weight 4 2 1"), ("weight 4 0 1", "weight 4 -1 1"),
    ("weight 4 0 1", "weight 4 0 -1"), ('"arm"\t0', '"arm"\t1'), ('"root"\t-1', '"root"\t-2'),
    ('"arm"\t0', '"arm"\t0.0'), ("vert 1 (", "vert 7 ("), ("tri 1 0", "tri 1.0 0"), ("numMeshes 1", "numMeshes 2"),
    ("numMeshes 1", "numMeshes 0"), ("numMeshes 1", "numMeshes 1\nnumMeshes 1"), ("mesh {", "mush {"),
    ("numverts 4", "numverts 04.0"), ("MD5Version 10", "MD5Version 11"), ("joints {", "joints {\n}\njoints {"),
    ('commandline "made by hand"', 'commandline "a"\ncommandline "b"'), ('shader "skin"', 'shader "a" shader "b"'),
    ("numtris 2", "numtris +2"), ("\tnumtris 2\n\ttri 0 0 1 2\n\ttri 1 0 2 3\n", ""), ("numJoints 2", "numJoints 3"),
]


@compiled
@pytest.mark.parametrize(("old", "new"), UNUSUAL_MESHES)
def test_the_whole_file_mesh_reader_leaves_unusual_files_to_the_reference(old: str, new: str) -> None:
    """Each edit is reported by the reference or read only by it; md5_mesh gives up (None) on all but '+2' (a
    plain integer to md5_tokens too, which it then reads as the reference does)."""
    assert old in MESH
    text = MESH.replace(old, new, 1)
    ref = _reference(parse._md5mesh, text)
    assert _whole_mesh(text, ref) is (new == "numtris +2"), new
    if not isinstance(ref, FormatError):
        _assert_same(read_md5mesh(text), ref, new)


@compiled
@pytest.mark.parametrize(("kind", "seed"), [("anim", 13), ("mesh", 11)])
def test_damaged_files_are_read_by_the_whole_file_reader_as_the_reference_reads_them_or_left_to_it(kind: str,
                                                                                                  seed: int) -> None:
    """Random edits of the fixture and of the head of each corpus file of ``kind``, whole files and cut short:
    md5_anim / md5_mesh reads a text to the reference's arrays or leaves it (``_whole_anim`` / ``_whole_mesh``
    assert), never a text the reference refuses; some are read, some refused (and, for anims, some left)."""
    reader, whole = (parse._md5anim, _whole_anim) if kind == "anim" else (parse._md5mesh, _whole_mesh)
    rng = random.Random(seed)
    texts = [t if len(t) < 5000 else _head(k, t) for k, t in _corpus_texts() if k == kind]
    counts = {"read": 0, "left": 0, "refused": 0}
    for case in range(fuzz_examples(600)):
        text = _damaged(rng, texts[case % len(texts)])
        if case % 5 == 0:
            text = text[:rng.randrange(len(text) + 1)]
        ref = _reference(reader, text)
        counts["read" if whole(text, ref) else "left"] += 1
        counts["refused"] += isinstance(ref, FormatError)
    assert counts["read"] > 0 and counts["refused"] > 0, counts
    assert counts["left"] > 0 or kind == "mesh", counts


@compiled
def test_tokens_equal_the_reference_on_random_texts() -> None:
    """Where ``md5_tokens`` reads a text (None: the reference tokenizes it), it cuts it as ``tokenize``."""
    rng = random.Random(17)
    read = 0
    for _ in range(20000):
        text = "".join(rng.choice(PIECES + ["ab", "x"]) for _ in range(rng.randint(0, 30)))
        got = _compiled_tokens(text)
        if got is not None:
            read += 1
            assert got == parse.tokenize(text), repr(text)
    assert read > 5000


def _damaged(rng: random.Random, text: str) -> str:
    """``text`` with 1-3 of its tokens replaced, dropped or doubled, or a piece put in."""
    starts = [i for i in range(1, len(text)) if text[i - 1].isspace() and not text[i].isspace()]
    for _ in range(rng.randint(1, 3)):
        at = rng.choice(starts) if starts else 0
        end = at
        while end < len(text) and not text[end].isspace():
            end += 1
        word = text[at:end]
        if parse._is_number(word) and rng.random() < 0.6:  # another number: mostly a file still well-formed
            text = text[:at] + rng.choice(NUMBERS) + text[end:]
            continue
        how = rng.randrange(4)
        new = (rng.choice(PIECES), "", word + " " + word, rng.choice(PIECES) + " " + word)[how]
        text = text[:at] + new + text[end:]
    return text


@compiled
def test_damaged_files_are_read_as_the_reference_reads_them_or_left_to_it() -> None:
    """Random edits of the fixtures and of the start of each corpus file (whole blocks kept small): the
    compiled reader either gives up or returns what the reference returns; it never reads a file the
    reference refuses."""
    rng = random.Random(5)
    texts = _corpus_texts()
    small = [(k, t if len(t) < 5000 else _head(k, t)) for k, t in texts]
    counts = {"same": 0, "gave up": 0, "refused": 0}
    for case in range(fuzz_examples(500)):
        kind, text = small[case % len(small)]
        bad = _damaged(rng, text)
        fast, ref = _outcomes(kind, bad)
        if fast is None:
            counts["gave up"] += 1
            counts["refused"] += isinstance(ref, FormatError)
            continue
        assert not isinstance(ref, FormatError), f"read a text the reference refuses ({ref}): {bad[:3000]!r}"
        _assert_same(fast, ref, kind)
        counts["same"] += 1
    assert counts["same"] > 0 and counts["refused"] > 0, counts


def _head(kind: str, text: str) -> str:
    """A well-formed small version of a big corpus file: the mesh with its first mesh block only, the anim
    with its first 3 frames (numFrames and the bounds cut to match)."""
    if kind == "mesh":
        first = text.index("mesh {")
        end = text.index("}", text.index("numweights", first)) + 1
        head = text[:first].replace(text[text.index("numMeshes"):text.index("\n", text.index("numMeshes"))],
                                    "numMeshes 1")
        return head + text[first:end] + "\n"
    frames = text.index("frame 3 ")
    bounds = text.index("bounds {")
    bounds_end = text.index("}", bounds) + 1
    rows = text[bounds:bounds_end].split("\n")
    cut = "\n".join(rows[:4] + ["}"])
    line = text[text.index("numFrames"):text.index("\n", text.index("numFrames"))]
    return (text[:bounds] + cut + text[bounds_end:frames]).replace(line, "numFrames 3")


@compiled
def test_the_heads_of_the_corpus_files_are_well_formed() -> None:
    for kind, text in _corpus_texts():
        if len(text) >= 5000:
            fast, ref = _outcomes(kind, _head(kind, text))
            assert fast is not None and not isinstance(ref, FormatError)
            _assert_same(fast, ref, kind)


@compiled
def test_token_values_are_float_of_the_token() -> None:
    """Every number ``md5_tokens`` reads (its quick loop up to 15 digits, ``read_float`` past it, exponents) has
    exactly ``float(token)`` as its value, kind 7 exactly the plain integers of at most 9 digits."""
    rng = random.Random(3)
    words = []
    for _ in range(20000):
        digits = "".join(rng.choice("0123456789") for _ in range(rng.randint(1, 20)))
        dot = rng.randint(0, len(digits))
        word = rng.choice(["", "-", "+"]) + (digits[:dot] + "." + digits[dot:] if rng.random() < 0.8 else digits)
        words.append(word + (f"e{rng.randint(-30, 30)}" if rng.random() < 0.1 else ""))
    text = " ".join(words)
    kinds, starts, ends, values = parse._numtext.md5_tokens(text)
    got = np.frombuffer(values, np.float64)
    assert [text[s:e] for s, e in zip(np.frombuffer(starts, np.int64), np.frombuffer(ends, np.int64),
                                      strict=True)] == words
    assert got.tolist() == [float(w) for w in words]
    assert [k == parse.INTEGER_KIND for k in kinds] == [re.fullmatch(r"[-+]?\d{1,9}", w) is not None for w in words]
    assert set(kinds) <= {0, parse.INTEGER_KIND}


def _random_anim(rng: np.random.Generator, joints: int, frames: int) -> parse.MD5AnimFile:
    """An MD5AnimFile of random flags, start indices inside the frame and values of every size (tiny, about 1 so
    that a quaternion's x² + y² + z² passes 1, huge, past float32), as the parser would give it."""
    flags = rng.integers(0, 64, joints) * (rng.random(joints) < 0.8)
    used = np.array([bin(int(f)).count("1") for f in flags])
    components = int(used.sum()) + int(rng.integers(0, 4))
    starts = np.array([int(rng.integers(0, components - u + 1)) if u else int(rng.integers(-5, 5)) for u in used])
    scale = rng.choice([1e-30, 0.3, 0.7, 1.0, 1e3, 1e200], size=(frames, components))
    values = (rng.random((frames, components)) * 2 - 1) * scale
    base = (rng.random((joints, 6)) * 2 - 1) * rng.choice([0.5, 0.8, 1e40], size=(joints, 6))
    parents = np.arange(joints) - 1
    return parse.MD5AnimFile("", 24, [f"j{i}" for i in range(joints)], parents, flags, starts,
                             np.zeros((frames, 2, 3)), base[:, :3], base[:, 3:], values)


def test_compiled_key_blocks_are_the_numpy_ones_to_the_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """``convert.key_blocks`` through ``md5_tracks`` and through NumPy (``frame_components`` + ``complete_quat``, the
    reference): the same float32 bits on the corpus anim and on random anims; inconsistent hierarchies are left to
    NumPy (None)."""
    from animkit.io.md5 import convert

    if not convert.TRACKS_COMPILED:
        pytest.skip("the compiled _numtext.md5_tracks is not built")
    rng = np.random.default_rng(7)
    anims = [read_md5anim(t) for k, t in _corpus_texts() if k == "anim"]
    anims += [_random_anim(rng, int(rng.integers(1, 40)), int(rng.integers(1, 30))) for _ in range(200)]
    for i, anim in enumerate(anims):
        animated = np.flatnonzero(anim.flags != 0)
        base = np.concatenate([anim.base_pos, anim.base_orient], axis=1)
        fast = convert.key_blocks(anim, animated, base)
        with monkeypatch.context() as m, np.errstate(over="ignore"):  # (NumPy warns of values past float32)
            m.setattr(convert, "TRACKS_COMPILED", False)
            ref = convert.key_blocks(anim, animated, base)
        for a, b in zip(fast, ref, strict=True):
            assert a.dtype == b.dtype == np.float32 and a.shape == b.shape, i
            assert a.tobytes() == b.tobytes(), i
    anim = anims[-1]
    frames = anim.frames.shape[0]
    for flags, starts in ((anim.flags * 0 + 63, anim.starts * 0 + anim.frames.shape[1] - 5), (anim.flags * 0 + 64, anim.starts),
                          (anim.flags, anim.starts * 0 - 1)):
        animated = np.flatnonzero(flags != 0)
        out = (np.empty((len(animated), frames, 3), np.float32), np.empty((len(animated), frames, 4), np.float32),
               np.empty((len(flags), 4)))
        base = np.concatenate([anim.base_pos, anim.base_orient], axis=1)
        assert convert._numtext.md5_tracks(np.ascontiguousarray(flags, np.int64), np.ascontiguousarray(starts, np.int64),
                                           base, anim.frames, frames, *out) is None


def _random_mesh(rng: np.random.Generator, joints: int) -> parse.MD5Mesh:
    """Mesh records of 1-7 weights a vertex, biases of every kind (0 for some vertices' every weight, tiny, huge),
    offsets of every size (now and then one past float64's range once turned) and random triangles (degenerate ones
    too), as the parser would give them."""
    verts = int(rng.integers(1, 60))
    counts = rng.integers(1, int(rng.integers(1, 8)) + 1, verts)
    spare = int(rng.integers(0, 5))
    weights = int(counts.sum()) + spare
    starts = np.cumsum(counts) - counts + rng.integers(0, spare + 1, verts) * (rng.random(verts) < 0.3)
    starts = np.minimum(starts, weights - counts)
    bias = rng.random(weights) * rng.choice([0.0, 1e-300, 0.25, 1.0, 1e300], size=weights, p=[0.1, 0.05, 0.5, 0.3, 0.05])
    offset = (rng.random((weights, 3)) * 2 - 1) * rng.choice([1e-20, 1.0, 50.0, 1e150], size=(weights, 1))
    if rng.random() < 0.1:  # a point past float64 (weight 0's: every unused slot's, where 0 x inf is NaN)
        offset[0] = 1.7e308
    tris = rng.integers(0, verts, (int(rng.integers(0, 80)), 3))
    return parse.MD5Mesh("", np.zeros((verts, 2)), starts, counts, tris, rng.integers(0, joints, weights), bias,
                         offset)


def test_compiled_skin_groups_are_the_numpy_ones_to_the_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """``convert.skin_group`` through ``md5_skin`` and through NumPy (the records concatenated, ``skin_arrays`` +
    ``vertex_normals``, the reference): the same bits on the corpus meshes (each alone and all together, as
    ``skinned_meshes`` groups them) and on 300 groups of 1-3 random meshes; records it does not take (more than 7
    slots, an index outside its mesh, an array of another type) are left to NumPy."""
    from animkit.io.md5 import convert

    if not convert.SKIN_COMPILED:
        pytest.skip("the compiled _numtext.md5_skin is not built")
    rng = np.random.default_rng(9)
    cases = []
    for kind, text in _corpus_texts():
        if kind == "mesh":
            md5 = read_md5mesh(text)
            quat = convert.complete_quat(md5.joint_orient)
            cases += [([m], md5.joint_pos, quat) for m in md5.meshes] + [(md5.meshes, md5.joint_pos, quat)]
            ref_md5 = parse._md5mesh(parse.Tokens(text, None))  # the Python reader's strided views
            cases.append((ref_md5.meshes, md5.joint_pos, quat))
    for _ in range(300):
        joints = int(rng.integers(1, 20))
        pos = (rng.random((joints, 3)) * 2 - 1) * rng.choice([1.0, 1e3, 1e200])
        quat = convert.complete_quat((rng.random((joints, 3)) * 2 - 1) * 0.7)
        cases.append(([_random_mesh(rng, joints) for _ in range(int(rng.integers(1, 4)))], pos, quat))
    for i, (group, pos, quat) in enumerate(cases):
        fast = convert.skin_group(group, pos, quat)
        with monkeypatch.context() as m, np.errstate(all="ignore"):  # (huge values overflow in both)
            m.setattr(convert, "SKIN_COMPILED", False)
            ref = convert.skin_group(group, pos, quat)
        for a, b in zip(fast, ref, strict=True):
            assert a.dtype == b.dtype and a.shape == b.shape, i
            assert np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes(), i
    group, pos, quat = cases[-1]
    mesh = group[0]
    wide = dataclasses.replace(mesh, weight_count=mesh.weight_count * 0 + 8, weight_start=mesh.weight_start * 0)
    for bad in (wide, dataclasses.replace(mesh, weight_joint=mesh.weight_joint + pos.shape[0]),
                dataclasses.replace(mesh, tris=mesh.tris + mesh.weight_count.shape[0]),
                dataclasses.replace(mesh, weight_bias=np.ones_like(mesh.weight_bias, dtype=np.float32))):
        if bad is wide and mesh.weight_bias.shape[0] < 8 or bad.tris.shape[0] == 0:
            continue
        count, k = bad.weight_count.shape[0], int(bad.weight_count.max())
        out = (np.empty((count, 3)), np.empty((count, 3)), np.empty((count, k), np.int64), np.empty((count, k)),
               np.empty((bad.tris.shape[0], 3), np.int64))
        arrays = [(bad.weight_start, bad.weight_count, bad.tris, bad.weight_joint, bad.weight_bias, bad.weight_pos)]
        assert convert._numtext.md5_skin(arrays, pos, quat, *out) is None


def test_compiled_mesh_joints_are_the_numpy_ones_to_the_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """``convert.mesh_joints`` through ``md5_joints`` and through NumPy (``complete_quat``, ``relative_joints``,
    ``compose``: its Python-float rows up to ``transforms.SMALL`` joints, NumPy past them): the same float64 bits on
    the corpus meshes and 300 random skeletons; a parent that is not an earlier joint is left to NumPy."""
    from animkit.io.md5 import convert

    if not convert.JOINTS_COMPILED:
        pytest.skip("the compiled _numtext.md5_joints is not built")
    rng = np.random.default_rng(11)
    files = [read_md5mesh(t) for k, t in _corpus_texts() if k == "mesh"]
    for _ in range(300):
        count = int(rng.integers(1, 40))
        parents = np.array([int(rng.integers(-1, j)) if j else -1 for j in range(count)])
        pos = (rng.random((count, 3)) * 2 - 1) * rng.choice([1e-30, 1.0, 100.0, 1e150], size=(count, 1))
        orient = (rng.random((count, 3)) * 2 - 1) * rng.choice([0.3, 0.6, 1.0, 1e3], size=(count, 1))
        files.append(parse.MD5MeshFile("", [f"j{i}" for i in range(count)], parents, pos, orient))
    for i, md5 in enumerate(files):
        fast = convert.mesh_joints(md5)
        with monkeypatch.context() as m, np.errstate(all="ignore"):
            m.setattr(convert, "JOINTS_COMPILED", False)
            ref = convert.mesh_joints(md5)
        for a, b in zip(fast, ref, strict=True):
            assert a.dtype == b.dtype and a.shape == b.shape, i
            assert a.tobytes() == np.ascontiguousarray(b).tobytes(), i
    md5 = files[-1]
    count = md5.joint_parents.shape[0]
    out = (np.empty((count, 4)), np.empty((count, 3)), np.empty((count, 4)), np.empty((count, 4, 4)))
    bad = np.arange(count, dtype=np.int64)  # every joint its own parent
    assert convert._numtext.md5_joints(md5.joint_pos, md5.joint_orient, bad, *out) is None


@compiled
def test_compiled_readers_and_kernels_refuse_sizes_past_their_integers() -> None:
    """A caller's size past what the C integers hold is refused, not wrapped: ``md5_tracks`` with a frame count
    whose byte size is past Py_ssize_t gives None (it computed ``len % (8 * F)``: 8 x 2**61 wrapped to 0), and
    ``md5_mesh``'s influence-slot limits must be 0..2**31 (their products with the record counts fit int64)."""
    anim = read_md5anim(ANIM)
    animated = np.flatnonzero(anim.flags != 0)
    base = np.concatenate([anim.base_pos, anim.base_orient], axis=1)
    for frames in (2**61, 2**62, 2**63 - 1):
        out = (np.empty((len(animated), 3, 3), np.float32), np.empty((len(animated), 3, 4), np.float32),
               np.empty((2, 4)))
        assert parse._numtext.md5_tracks(np.ascontiguousarray(anim.flags, np.int64),
                                         np.ascontiguousarray(anim.starts, np.int64), base, anim.frames, frames,
                                         *out) is None
    assert parse._numtext.md5_mesh(MESH, 0, 2**31) is not None
    for limits in ((-1, 4), (1 << 18, -1), (2**31 + 1, 4), (1 << 18, 2**62), (2**62, 2**62)):
        with pytest.raises(ValueError, match="influence slot"):
            parse._numtext.md5_mesh(MESH, *limits)


@compiled
def test_compiled_skin_refuses_record_counts_that_would_wrap() -> None:
    """``md5_skin`` sums the meshes' rows: rows of zero-stride (broadcast) arrays whose sum wraps past Py_ssize_t
    onto the outputs' size give None at once (before, the sum matched the outputs and the record loops ran over
    2**63 rows)."""
    huge = 2**58  # 64 meshes of 2**58 rows: 2**64, wrapped to 0 (each array's bytes still under 2**63)
    one = np.zeros(1, np.int64)
    big = (np.broadcast_to(one, (huge,)), np.broadcast_to(one + 1, (huge,)), np.zeros((0, 3), np.int64),
           np.broadcast_to(one, (huge,)), np.broadcast_to(np.ones(1), (huge,)), np.broadcast_to(np.zeros((1, 3)), (huge, 3)))
    small = [np.zeros(2, np.int64), np.ones(2, np.int64), np.zeros((0, 3), np.int64), np.zeros(3, np.int64), np.ones(3),
             np.zeros((3, 3))]
    out = (np.empty((2, 3)), np.empty((2, 3)), np.empty((2, 1), np.int64), np.empty((2, 1)), np.empty((0, 3), np.int64))
    assert parse._numtext.md5_skin([big] * 64 + [tuple(small)], np.zeros((1, 3)), np.array([[0.0, 0.0, 0.0, 1.0]]),
                                   *out) is None
