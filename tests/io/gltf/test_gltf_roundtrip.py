"""load(save(scene)) keeps counts, key times and values (float32) and evaluated positions.

Scenes made in code (skinned chain with STEP / LINEAR / CUBICSPLINE, more than four
influences, morph targets with frame-lerp weights, a multi-level hierarchy), the demo
character, and every animated corpus file whose loader is registered.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.io.gltf.writer import influence_sets, write_gltf
from helpers import assert_quat_close
from test_gltf_js import CODE_SCENES, CORPUS, load_corpus, morph_cube, skinned_strip


def dense_weights(mesh: animkit.Mesh, num_joints: int) -> np.ndarray:
    """(V, J) weight of every joint for every vertex (independent of slot order)."""
    out = np.zeros((mesh.num_vertices, num_joints))
    rows = np.repeat(np.arange(mesh.num_vertices), mesh.joints.shape[1])
    np.add.at(out, (rows, mesh.joints.reshape(-1).astype(np.int64)), mesh.weights.reshape(-1))
    return out


def roundtrip(scene: animkit.Scene, path: Path, **options: object) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_gltf(scene, path, **options)
        return animkit.load(path)


def assert_same_structure(a: animkit.Scene, b: animkit.Scene) -> None:
    assert [n.name for n in b.nodes] == [n.name for n in a.nodes]
    assert [n.parent for n in b.nodes] == [n.parent for n in a.nodes]
    assert [n.mesh for n in b.nodes] == [n.mesh for n in a.nodes]
    assert [n.skin for n in b.nodes] == [n.skin for n in a.nodes]
    for na, nb in zip(a.nodes, b.nodes, strict=True):
        np.testing.assert_allclose(nb.translation, na.translation, rtol=1e-6, atol=1e-5)
        np.testing.assert_allclose(nb.scale, na.scale, rtol=1e-6)
        assert_quat_close(nb.rotation, na.rotation / np.linalg.norm(na.rotation), atol=1e-6)
    assert len(b.meshes) == len(a.meshes) and len(b.skins) == len(a.skins)
    for ma, mb in zip(a.meshes, b.meshes, strict=True):
        assert (mb.num_vertices, mb.num_triangles, mb.num_morph_targets) == (ma.num_vertices, ma.num_triangles,
                                                                           ma.num_morph_targets)
        np.testing.assert_array_equal(mb.positions, ma.positions)
        np.testing.assert_array_equal(mb.indices, ma.indices)
        if ma.morph_targets is not None:
            np.testing.assert_array_equal(mb.morph_targets, ma.morph_targets)
            assert mb.target_names == ma.target_names
        if ma.uvs is not None:
            np.testing.assert_array_equal(mb.uvs, ma.uvs)
    for sa, sb in zip(a.skins, b.skins, strict=True):
        np.testing.assert_array_equal(sb.joints, sa.joints)
        np.testing.assert_allclose(sb.inverse_bind[:, :3], sa.inverse_bind[:, :3], atol=1e-7)
    for m, ma in enumerate(a.meshes):
        if ma.skinned and any(n.mesh == m and n.skin is not None for n in a.nodes):
            j = int(max(ma.joints.max(), b.meshes[m].joints.max())) + 1
            want = dense_weights(ma, j)
            want /= want.sum(1, keepdims=True)  # glTF needs rows summing to 1: the writer renormalises
            np.testing.assert_allclose(dense_weights(b.meshes[m], j), want, atol=2e-7)


def assert_same_animations(a: animkit.Scene, b: animkit.Scene) -> None:
    assert [x.name for x in b.animations] == [x.name for x in a.animations]
    for aa, ab in zip(a.animations, b.animations, strict=True):
        assert len(ab.channels) == len(aa.channels)
        assert ab.num_keys == sum(aa.samplers[c.sampler].num_keys for c in aa.channels)
        for ca, cb in zip(aa.channels, ab.channels, strict=True):
            assert (cb.node, cb.path) == (ca.node, ca.path)
            sa, sb = aa.samplers[ca.sampler], ab.samplers[cb.sampler]
            assert sb.interpolation == sa.interpolation and sb.num_keys == sa.num_keys
            np.testing.assert_array_equal(sb.times, sa.times.astype(np.float32))
            if ca.path == "rotation":
                assert_quat_close(sb.values, sa.values / np.linalg.norm(sa.values, axis=1, keepdims=True), atol=1e-6)
            else:  # exactly one-hot weights come back compact, whether they were written compact or dense
                np.testing.assert_array_equal(sb.dense_values(), sa.dense_values())
                if sa.frames is not None:
                    assert sb.frames.tolist() == sa.frames.tolist() and sb.num_targets == sa.num_targets
            if sa.interpolation == "CUBICSPLINE":
                np.testing.assert_array_equal(sb.in_tangents, sa.in_tangents)
                np.testing.assert_array_equal(sb.out_tangents, sa.out_tangents)


def assert_same_motion(a: animkit.Scene, b: animkit.Scene, samples: int = 5, tol: float = 1e-5) -> float:
    """Worst evaluated-position difference relative to the bounding-box diagonal (asserted < ``tol``)."""
    worst = 0.0
    for k in range(max(len(a.animations), 1)):
        anim = a.animations[k] if a.animations else None
        duration = anim.duration if anim is not None else 0.0
        for t in np.linspace(0.0, duration, samples) + 1e-4:
            fa = animkit.evaluate(a, k if anim is not None else None, float(t))
            fb = animkit.evaluate(b, k if anim is not None else None, float(t))
            pts = np.concatenate([m.positions for m in fa.meshes]) if fa.meshes else fa.node_world[:, :3, 3]
            diag = max(float(np.linalg.norm(pts.max(0) - pts.min(0))), 1e-9)
            worst = max(worst, float(np.abs(fb.node_world[:, :3, 3] - fa.node_world[:, :3, 3]).max(initial=0)) / diag)
            for ma, mb in zip(fa.meshes, fb.meshes, strict=True):
                assert (ma.node, ma.mesh) == (mb.node, mb.mesh)
                worst = max(worst, float(np.abs(mb.positions - ma.positions).max(initial=0)) / diag)
    assert worst < tol, worst
    return worst


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
@pytest.mark.parametrize("name", sorted(CODE_SCENES))
def test_code_scene_round_trip(tmp_path: Path, name: str, suffix: str) -> None:
    scene = CODE_SCENES[name]()
    back = roundtrip(scene, tmp_path / f"s{suffix}")
    assert_same_structure(scene, back)
    if name == "tcb":  # TCB has no glTF form: converted (animkit.anim.tcb), so only the motion must match
        assert {s.interpolation for s in back.animations[0].samplers} <= {"STEP", "LINEAR", "CUBICSPLINE"}
        assert back.animations[0].samplers[0].num_keys > 4
    else:
        assert_same_animations(scene, back)
    assert_same_motion(scene, back)


def test_round_trip_numbers_by_hand(tmp_path: Path) -> None:
    scene = skinned_strip(2)
    back = roundtrip(scene, tmp_path / "s.glb")
    assert [n.name for n in back.nodes] == ["root", "j0", "j1", "j2", "skin_mesh"]
    assert back.nodes[4].mesh == 0 and back.nodes[4].skin == 0  # folded back from the holder node
    smp = back.animations[0].samplers[2]
    assert smp.times.tolist() == [0.0, 1.5] and smp.values.tolist() == [[0.5, 0, 0], [1.0, np.float32(0.2), 0]]
    # at t = 0.75 the root is halfway between its two keys
    f = animkit.evaluate(back, 0, 0.75)
    np.testing.assert_allclose(f.node_world[0, :3, 3], [0.75, 0.1, 0.0], atol=1e-6)
    # at t = 0 every rotation is the identity: the strip is its bind shape moved by the root's (0.5, 0, 0)
    rest = animkit.evaluate(back, 0, 0.0).meshes[0].positions
    np.testing.assert_allclose(rest, scene.meshes[0].positions + [0.5, 0.0, 0.0], atol=1e-6)
    assert rest[15].tolist() == pytest.approx([0.9, 3.5, 0.0], abs=1e-6)


def test_morph_frame_lerp_is_exact(tmp_path: Path) -> None:
    scene = morph_cube(6)
    back = roundtrip(scene, tmp_path / "m.glb")
    mesh = scene.meshes[0]
    # halfway between frame 2 (t = 0.2) and frame 3 (t = 0.3): the mean of the two frames, nothing else
    want = mesh.positions + 0.5 * (mesh.morph_targets[2] + mesh.morph_targets[3])
    local = animkit.evaluate(back, "lerp", 0.25).meshes[0].positions
    world = animkit.evaluate(back, "lerp", 0.25).node_world[1]
    np.testing.assert_allclose(local, want @ world[:3, :3].T + world[:3, 3], atol=1e-6)
    step = animkit.evaluate(back, "frames", 0.29).meshes[0].positions
    np.testing.assert_allclose(step, (mesh.positions + mesh.morph_targets[2]) @ world[:3, :3].T + world[:3, 3], atol=1e-6)


@pytest.mark.extra("gltf")
def test_more_than_four_influences_become_two_sets(tmp_path: Path) -> None:
    import pygltflib

    scene = skinned_strip(6, num_joints=7)
    roundtrip(scene, tmp_path / "six.glb")
    attrs = pygltflib.GLTF2().load(str(tmp_path / "six.glb")).meshes[0].primitives[0].attributes
    assert attrs.JOINTS_0 is not None and attrs.JOINTS_1 is not None and attrs.WEIGHTS_1 is not None
    reduced = roundtrip(scene, tmp_path / "four.glb", max_influences=4)
    assert reduced.meshes[0].joints.shape[1] == 4
    np.testing.assert_allclose(reduced.meshes[0].weights.sum(1), 1.0, atol=1e-6)


def test_influence_sets_merge_repeats_and_sort() -> None:
    lost: list[str] = []
    joints = np.array([[2, 2, 0, 5, 1], [0, 0, 0, 0, 0]])
    weights = np.array([[0.1, 0.2, 0.0, 0.5, 0.2], [0.0, 0.0, 0.0, 0.0, 0.0]])
    j, w = influence_sets(joints, weights, None, "m", lost)
    assert j.shape == (2, 4)
    assert j[0].tolist() == [5, 2, 1, 0] and np.allclose(w[0], [0.5, 0.3, 0.2, 0.0])
    assert j[1].tolist() == [0, 0, 0, 0] and w[1].tolist() == [1.0, 0.0, 0.0, 0.0]
    assert any("no joint weights" in line for line in lost)


@pytest.mark.extra("gltf")
def test_unsupported_interpolation_is_resampled(tmp_path: Path) -> None:
    from animkit import Animation, Channel, Node, Sampler, Scene

    def fake(sampler: Sampler, t: np.ndarray, rotation: bool = False) -> np.ndarray:
        return np.sin(np.asarray(t))[:, None] * np.ones((1, 3))

    scene = Scene([Node("n")], animations=[Animation("a", [Sampler([0.0, 1.0], [[0, 0, 0], [1, 1, 1]], "WOBBLE")],
                                                     [Channel(0, 0, "translation")])])
    import animkit.anim.sampling as sampling

    original = sampling.sample

    def patched(sampler: Sampler, t: np.ndarray | float, rotation: bool = False) -> np.ndarray:
        if sampler.interpolation == "WOBBLE":
            return fake(sampler, np.atleast_1d(t), rotation)
        return original(sampler, t, rotation)

    sampling.sample = patched
    try:
        with pytest.warns(animkit.LossyConversionWarning, match="resampled as LINEAR"):
            animkit.save(scene, tmp_path / "w.glb")
    finally:
        sampling.sample = original
    back = animkit.load(tmp_path / "w.glb")
    smp = back.animations[0].samplers[0]
    assert smp.interpolation == "LINEAR" and smp.num_keys >= 61
    np.testing.assert_allclose(smp.values[:, 0], np.sin(smp.times), atol=1e-6)


def test_demo_character_round_trip(tmp_path: Path) -> None:
    pytest.importorskip("animkit.demo.character")
    scene = animkit.demo_character()
    back = roundtrip(scene, tmp_path / "demo.glb")
    assert_same_structure(scene, back)
    assert_same_animations(scene, back)
    assert_same_motion(scene, back)


@pytest.mark.parametrize(("rel", "module"), CORPUS, ids=[c[0].split("/")[-1] for c in CORPUS])
def test_corpus_round_trip(tmp_path: Path, rel: str, module: str) -> None:
    scene, path = load_corpus(rel, module)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = write_gltf(scene, tmp_path / "c.glb", source=path)
        back = animkit.load(tmp_path / "c.glb")
    assert_same_structure(scene, back)
    assert_same_animations(scene, back)
    # weights that do not sum to 1 in the source are renormalised (reported): then allow 1e-4
    renormalised = any("renormalised" in line for line in report.lost)
    assert_same_motion(scene, back, samples=3, tol=1e-4 if renormalised else 1e-5)


def test_image_file_names_are_the_first_free_suffix_in_time_linear_in_the_images() -> None:
    """``Images._file_name`` gives each image ``stem.ext``, else ``stem_1.ext``, ``stem_2.ext`` ... the first not
    given out (any case), as trying every suffix from 1 on each time did (the reference below), but resuming where
    the last image of that name stopped: 20,000 images of one name once took 2 x 10^8 set look-ups."""
    from animkit.io.gltf.materials import Images

    rng = np.random.default_rng(7)
    stems = ["tex", "Tex", "tex_1", "tex_2", "skin", "skin_1", "a", "A_3"]
    exts = [".png", ".PNG", ".jpg"]
    fast = object.__new__(Images)
    fast.names, fast.tried = set(), {}
    given: set[str] = set()
    for _ in range(4000):
        stem, ext = stems[int(rng.integers(0, len(stems)))], exts[int(rng.integers(0, len(exts)))]
        name, n = f"{stem}{ext}", 1
        while name.lower() in given:
            name, n = f"{stem}_{n}{ext}", n + 1
        given.add(name.lower())
        assert fast._file_name(stem, ext) == name
    many = object.__new__(Images)
    many.names, many.tried = set(), {}
    names = [many._file_name("t", ".png") for _ in range(20_000)]
    assert names[:3] == ["t.png", "t_1.png", "t_2.png"] and names[-1] == "t_19999.png"
    assert len(many.names) == 20_000 and many.tried == {"t.png": 20_000}
