"""Every corpus FBX against the Assimp oracle; animation_with_skeleton against oracle/poses.

Assimp 5.2's view differs from animkit's in known ways, handled here explicitly:
* its RootNode is the identity (this version applies neither the axes nor UnitScaleFactor); animkit's
  RootNode holds both, so animkit's matrices are compared in file space, ``inv(root) @ world``;
* it keeps polygons and one vertex per corner: compare triangles (sum of (k - 2) per face) and unique
  positions, not vertex counts;
* pivots, offsets, pre / post rotation and geometric transforms become ``<name>_$AssimpFbx$_<part>``
  helper nodes; animkit folds them into the Model's own node (the product of the chain) and bakes the
  geometric transform into the vertices, so only Models are compared, by their world matrices, and
  meshes by their bounds in world space;
* box.fbx: Assimp puts the geometric helpers *above* the Model (G before L: wrong for a non-identity L,
  right here because root's L is the identity), so the world bounds agree;
* skin weights: Assimp keeps the file's weights (they sum to 0.94 .. 1.38 per control point in
  animation_with_skeleton.fbx), animkit normalises them (glTF, and Blender's armature deform); the
  oracle's skinned point is then ``sum x`` animkit's, in file space (``extras["fbx_weight_sums"]``).
"""

from __future__ import annotations

import json
from functools import partial

import numpy as np
import pytest

import animkit
from helpers import assimp_oracle, assimp_scene, bbox_diagonal, corpus_dir, point_set_distance

FILES = ["animation_with_skeleton.fbx", "box.fbx", "boxWithCompressedCTypeArray.FBX",
         "boxWithUncompressedCTypeArray.FBX", "close_to_identity_transforms.fbx", "cubes_with_mirroring_and_pivot.fbx",
         "cubes_with_names.fbx", "embedded_ascii/box.FBX", "global_settings.fbx", "maxPbrMaterial_metalRough.fbx",
         "phong_cube.fbx"] + [f"nonbsd/2013_{kind}/{name}" for kind in ("ASCII", "BINARY")
                              for name in ("Cinema4D.fbx", "cube_with_2UVs.fbx", "duck.fbx", "jeep1.fbx")] + [
         "nonbsd/2013_BINARY/COLLADA.fbx", "nonbsd/2013_BINARY/ConcavePolygon.fbx",
         "nonbsd/2013_BINARY/multiple_animations_test.fbx"]
HELPER = "_$AssimpFbx$_"
ASSIMP_OFF = {"embedded_ascii/box.FBX": 2e-4}
"""Box001's ``Lcl Translation`` is (0.000114116096496582, 0, 0) in the file; Assimp's node has 0 there
(cause not found; it is 1.1e-4 file units, 1e-4 of the box), so the match is that close."""


load = partial(assimp_scene, "FBX")
oracle = partial(assimp_oracle, "FBX")


def assimp_worlds(ref: dict) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for n in ref["nodes"]:  # parents come first in the oracle's list
        local = np.reshape(n["transform"], (4, 4))
        out.append(local if n["parent"] is None else out[n["parent"]] @ local)
    return out


def file_space_worlds(scene: animkit.Scene) -> np.ndarray:
    frame = animkit.evaluate(scene, animkit.Animation("rest"), 0.0)
    return np.linalg.inv(frame.node_world[0]) @ frame.node_world


def model_parent(ref: dict, i: int) -> str | None:
    p = ref["nodes"][i]["parent"]
    while p is not None and HELPER in ref["nodes"][p]["name"]:
        p = ref["nodes"][p]["parent"]
    return None if p is None else ref["nodes"][p]["name"]


@pytest.mark.parametrize("name", FILES)
def test_counts_match_oracle(name: str) -> None:
    scene, ref = load(name), oracle(name)
    assert ref["status"] == "ok"
    assert len(scene.meshes) == ref["counts"]["meshes"]
    ours = sorted((m.num_triangles, len(np.unique(m.positions, axis=0)), m.normals is not None,
                   (m.uvs is not None) + len(m.extras.get("uv_sets", {}))) for m in scene.meshes)
    theirs = sorted((sum((int(k) - 2) * n for k, n in om["face_sizes"].items()), om["unique_positions"],
                     om["has_normals"], len(om["uv_channels"])) for om in ref["meshes"])
    assert ours == theirs
    assert len(scene.animations) == ref["counts"]["animations"]
    assert sum(s.num_joints for s in scene.skins) == ref["counts"]["bones"]


@pytest.mark.parametrize("name", FILES)
def test_models_names_parents_and_world_matrices_match_oracle(name: str) -> None:
    scene, ref = load(name), oracle(name)
    worlds, ours = assimp_worlds(ref), file_space_worlds(scene)
    models = [i for i, n in enumerate(scene.nodes) if n.extras.get("kind") == "fbx_model"]
    theirs = [i for i, n in enumerate(ref["nodes"]) if HELPER not in n["name"] and n["parent"] is not None]
    assert sorted(scene.nodes[i].name for i in models) == sorted(ref["nodes"][i]["name"] for i in theirs)
    by_name: dict[str, list[int]] = {}
    for i in models:
        by_name.setdefault(scene.nodes[i].name, []).append(i)
    for i in theirs:
        node = ref["nodes"][i]
        candidates = by_name[node["name"]]
        size = max(1.0, float(np.abs(worlds[i]).max()))
        errors = [np.abs(ours[j] - worlds[i]).max() / size for j in candidates]
        k = int(np.argmin(errors))
        j = candidates.pop(k)
        parent = scene.nodes[j].parent
        assert scene.nodes[parent].name == model_parent(ref, i)
        if not any(HELPER + "Geometric" in n["name"] for n in ref["nodes"]):
            assert errors[k] < ASSIMP_OFF.get(name, 1e-5), (node["name"], errors[k])


@pytest.mark.parametrize("name", FILES)
def test_mesh_world_bounds_match_oracle(name: str) -> None:
    """Every mesh's world-space bounding box (Assimp: its local box through its node's world matrix, exact for
    the axis-aligned worlds compared here) within 1e-5 of the diagonal."""
    scene, ref = load(name), oracle(name)
    if scene.skins:
        pytest.skip("skinned: compared by pose below")
    worlds, ours = assimp_worlds(ref), file_space_worlds(scene)
    node_of = {om: i for i, n in enumerate(ref["nodes"]) for om in n["meshes"]}
    theirs = []
    for k, om in enumerate(ref["meshes"]):
        w = worlds[node_of[k]]
        r = w[:3, :3] / np.linalg.norm(w[:3, :3], axis=0)
        if np.abs(np.abs(r) - np.round(np.abs(r))).max() > 1e-6:
            continue  # a rotated box's box is larger than the mesh's: not exact
        lo, hi = np.array(om["aabb"]["min"]), np.array(om["aabb"]["max"])
        corners = np.array([[a[0], b[1], c[2]] for a in (lo, hi) for b in (lo, hi) for c in (lo, hi)])
        p = corners @ w[:3, :3].T + w[:3, 3]
        theirs.append((np.round(p.min(0), 3).tolist(), p.min(0), p.max(0)))
    mine = {}
    for i, n in enumerate(scene.nodes):
        if n.mesh is not None:
            m = scene.meshes[n.mesh]
            p = m.positions.astype(np.float64) @ ours[i][:3, :3].T + ours[i][:3, 3]
            mine.setdefault(len(mine), (p.min(0), p.max(0)))
    assert theirs or name in ("box.fbx",)
    for _, lo, hi in theirs:
        diag = float(np.linalg.norm(hi - lo))
        best = min(max(np.abs(a - lo).max(), np.abs(b - hi).max()) for a, b in mine.values())
        assert best <= ASSIMP_OFF.get(name, 1e-5) * diag + 1e-6, (lo, hi)


def test_poses_of_animation_with_skeleton_match_oracle() -> None:
    """Skinned vertices at 0, 25 .. 100 % within 1e-6 of the diagonal (2.2e-7 measured) once Assimp's
    unnormalised weights are accounted for; every node's world matrix within 1e-5."""
    scene = load("animation_with_skeleton.fbx")
    ref = json.loads((corpus_dir() / "oracle" / "poses" / "FBX" / "animation_with_skeleton.fbx.anim0.json").read_text())
    sums = scene.meshes[0].extras["fbx_weight_sums"].astype(np.float64)[:, None]
    assert 0.93 < sums.min() < 0.94 and 1.37 < sums.max() < 1.38
    worst = 0.0
    for pose in ref["poses"]:
        frame = animkit.evaluate(scene, 0, pose["ticks"] / 24.0)
        to_file = np.linalg.inv(frame.node_world[0])
        ours = (frame.meshes[0].positions @ to_file[:3, :3].T + to_file[:3, 3]) * sums
        theirs = np.asarray(pose["meshes"][0]["positions"])
        worst = max(worst, point_set_distance(theirs, ours) / bbox_diagonal(theirs))
        for node, matrix in pose["nodes"].items():
            if node != "RootNode":
                m = np.reshape(matrix, (4, 4))
                np.testing.assert_allclose(to_file @ frame.node_world[scene.node_index(node)], m,
                                           atol=1e-5 * max(1.0, float(np.abs(m).max())))
    assert worst < 1e-6


def test_skin_offsets_match_oracle() -> None:
    scene, ref = load("animation_with_skeleton.fbx"), oracle("animation_with_skeleton.fbx")
    skin = scene.skins[0]
    names = [scene.nodes[j].name for j in skin.joints]
    for bone in ref["meshes"][0]["bones"]:
        ibm = skin.inverse_bind[names.index(bone["name"])]
        theirs = np.reshape(bone["offset_matrix"], (4, 4))
        np.testing.assert_allclose(ibm, theirs, atol=2e-5 * max(1.0, float(np.abs(theirs).max())))


def test_three_stacks_of_multiple_animations_test() -> None:
    scene, ref = load("nonbsd/2013_BINARY/multiple_animations_test.fbx"), oracle(
        "nonbsd/2013_BINARY/multiple_animations_test.fbx")
    assert [a.name for a in scene.animations] == [a["name"] for a in ref["animations"]] == ["anim 1", "anim 2", "spin"]
    for anim, theirs in zip(scene.animations, ref["animations"], strict=True):
        assert anim.duration == pytest.approx(theirs["duration"] / theirs["ticks_per_second"], abs=1e-6)
        assert {scene.nodes[c.node].name for c in anim.channels} == {"Box001"}


def test_cubic_curves_play_within_tolerance_of_the_model_transform(monkeypatch) -> None:
    """multiple_animations_test's Box001 in each clip, baked to CUBICSPLINE keys (cubic Euler curves; the
    only corpus FBX with cubic curves: animation_with_skeleton's are linear and keep LINEAR keys): the
    scene's float32 samplers, played as glTF plays them (``animkit.anim.sampling``: Hermite, quaternion
    normalised), against the Model's full local matrix from its curves at 4,000 times a clip: within the
    tolerance 1e-5 (rotation / scale entries; translation relative to the largest).  The spin clip takes
    20 keys where LINEAR keys took 731."""
    from animkit.anim.sampling import sample
    from animkit.io.fbx import animation
    from animkit.scene.transforms import compose

    baked = []
    real = animation._cubic_samplers

    def spy(track, window, result):
        out = real(track, window, result)
        baked.append((track, window, out))
        return out

    monkeypatch.setattr(animation, "_cubic_samplers", spy)
    scene = load("nonbsd/2013_BINARY/multiple_animations_test.fbx")
    channels = {id(a.samplers[c.sampler]): c for a in scene.animations for c in a.channels}
    assert all(s.interpolation == "CUBICSPLINE" for _, _, out in baked for s in out)
    for track, (start, end), samplers in baked:
        node = next(channels[id(s)].node for s in samplers if id(s) in channels)
        rest = (scene.nodes[node].translation, scene.nodes[node].rotation, scene.nodes[node].scale)
        t = np.linspace(0.0, end - start, 4000)
        played = compose(*[sample(s, t, rotation=i == 1) if id(s) in channels else np.broadcast_to(rest[i], (4000, 3 + (i == 1)))
                           for i, s in enumerate(samplers)])
        truth = track.local(t + start)
        scale = max(1.0, float(np.abs(truth[:, :3, 3]).max()))
        assert np.abs(played[:, :3, :3] - truth[:, :3, :3]).max() < 1e-5
        assert np.abs(played[:, :3, 3] - truth[:, :3, 3]).max() / scale < 1e-5
    assert [s.times.shape[0] for _, _, (_, s, _) in baked] == [5, 7, 20]  # 2, 4, 20 unweighted (see the weights test)


def test_units_and_embedded_texture() -> None:
    gs = load("global_settings.fbx")
    np.testing.assert_allclose(gs.nodes[0].scale, [5.0] * 3)  # UnitScaleFactor 500: 5 m a unit
    box = load("embedded_ascii/box.FBX")
    (mat,) = box.materials
    ref = oracle("embedded_ascii/box.FBX")
    assert mat.textures["diffuse"] == ref["materials"][0]["textures"]["diffuse"][0]
    emb = mat.extras["embedded_textures"]["diffuse"]
    assert emb["mime_type"] == "image/png" and len(emb["data"]) == ref["embedded_textures"][0]["width"]
    assert not mat.texture_paths  # ..\..\..\Desktop\uv_test.png is outside the model's folder
    # Z-up (UpAxis 2, FrontAxis 1 sign -1): the root turns (x, y, z) -> (x, z, -y), centimetres to metres
    frame = animkit.evaluate(box, animkit.Animation("rest"), 0.0)
    np.testing.assert_allclose(frame.node_world[0][:3, :3], np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]]), atol=1e-12)


def test_stack_keys_match_oracle_channels() -> None:
    """Box001's local T and R at each channel's last key (and anim 1's first) equal Assimp's key values.

    Assimp's keys hold the whole local rotation, PreRotation (-90 degrees about X) included, and its
    ``Box001_$AssimpFbx$_PreRotation`` helper applies PreRotation once more above them: its animated Box001
    lies 90 degrees off (the pivot-helper problem of assimp/assimp#1068, #4005).  animkit applies it once.
    Assimp also keeps keys before LocalStart at negative ticks (anim 2 from -25, spin from -45), where
    animkit's clips start at LocalStart."""
    scene = load("nonbsd/2013_BINARY/multiple_animations_test.fbx")
    ref = oracle("nonbsd/2013_BINARY/multiple_animations_test.fbx")
    box = scene.node_index("Box001")
    for anim, theirs in zip(scene.animations, ref["animations"], strict=True):
        (ch,) = theirs["channels"]
        keys = [ch["position"]["last"], ch["rotation"]["last"]]
        if ch["position"]["first"][0] == 0:
            keys += [ch["position"]["first"], ch["rotation"]["first"]]
        for k in range(0, len(keys), 2):
            (tick, position), (_, wxyz) = keys[k], keys[k + 1]
            pose = animkit.evaluate(scene, anim, tick / theirs["ticks_per_second"]).pose
            np.testing.assert_allclose(pose.translation[box], position, atol=1e-4)
            q = np.array([*wxyz[1:], wxyz[0]])
            assert abs(float(np.dot(pose.rotation[box], q))) == pytest.approx(1.0, abs=1e-6)
