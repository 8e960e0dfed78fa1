"""COLLADA reader on documents written in code (tests/dae_writer.py): numbers computed by hand or by an
independent evaluation here, and bad input (FormatError naming the file and the element or line)."""

from __future__ import annotations

import io
import time
import warnings
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

import animkit
import dae_writer as w
from animkit.io.collada import from_bytes
from animkit.io.registry import detect
from animkit.scene.transforms import compose, quat_from_axis_angle, quat_to_matrix3
from helpers import assert_quat_close, assert_scenes_or_format_errors, fuzz_examples

INSTANCE_G = '<node id="n"><instance_geometry url="#g"/></node>'
TRANSLATED_N = '<node id="n"><translate sid="t">0 0 0</translate></node>'
QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)


def load(text: str, tmp_path: Path | None = None, name: str = "doc.dae", **options) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if tmp_path is None:
            return from_bytes(text.encode(), name, **options)
        p = tmp_path / name
        p.write_text(text)
        return animkit.load(p, **options)


def quad_geometry(gid: str = "quad", positions: np.ndarray = QUAD) -> str:
    return w.geometry(gid, positions, f'<triangles count="2" material="m">{w.vertex_input(gid)}<p>0 1 2 0 2 3</p>'
                                      "</triangles>")


def local(scene: animkit.Scene, anim: animkit.Animation | None, t: float, name: str) -> np.ndarray:
    pose = animkit.evaluate(scene, anim if anim is not None else animkit.Animation("rest"), t).pose
    i = scene.node_index(name)
    return compose(pose.translation[i], pose.rotation[i], pose.scale[i])


def rot(axis: str, degrees: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = quat_to_matrix3(quat_from_axis_angle(np.eye(3)["xyz".index(axis)], np.radians(degrees)))
    return m


# -- animation ----------------------------------------------------------------------------------


def test_one_rotate_angle_channel_is_exact(tmp_path: Path) -> None:
    doc = w.document(animations=w.animation("a", "spin/rz.ANGLE", [0.0, 1.0], [0.0, 90.0], "LINEAR"),
                     nodes='<node id="spin"><translate sid="t">1 2 3</translate><rotate sid="rz">0 0 1 0</rotate></node>')
    scene = load(doc, tmp_path)
    anim = scene.animations[0]
    assert anim.name == "a" and anim.duration == 1.0
    assert scene.source.changes == []  # exact: no key added
    assert {s.num_keys for s in anim.samplers} == {2}
    i = scene.node_index("spin")
    rotation = next(anim.samplers[c.sampler] for c in anim.channels if c.node == i and c.path == "rotation")
    assert_quat_close(rotation.values[1], quat_from_axis_angle([0, 0, 1], np.pi / 2))
    np.testing.assert_allclose(local(scene, anim, 0.5, "spin"), w_translate([1, 2, 3]) @ rot("z", 45), atol=1e-6)


def w_translate(t: list[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def test_two_axes_at_once_are_resampled_within_the_tolerance() -> None:
    """rotateX and rotateY both 0 -> 90 degrees: slerp of the two end keys is not Rx(a) Ry(a); keys are added
    until the quarter points of every segment are within 1e-5, and the rebuilt matrix stays within 3e-5."""
    anims = (w.animation("ax", "two/rx.ANGLE", [0.0, 1.0], [0.0, 90.0], "LINEAR")
             + w.animation("ay", "two/ry.ANGLE", [0.0, 1.0], [0.0, 90.0], "LINEAR"))
    nodes = '<node id="two"><rotate sid="rx">1 0 0 0</rotate><rotate sid="ry">0 1 0 0</rotate></node>'
    scene = load(w.document(animations=anims, nodes=nodes))
    added = scene.source.count("keys_added_by_resampling")
    assert 5 < added < 400
    anim = scene.animations[0]
    assert anim.name == "default"  # two top-level animations, no clip
    worst = max(np.abs(local(scene, anim, t, "two") - rot("x", 90 * t) @ rot("y", 90 * t)).max()
                for t in np.linspace(0, 1, 97))
    assert worst < 3e-5
    coarse = load(w.document(animations=anims, nodes=nodes), tolerance=1e-2)
    assert coarse.source.count("keys_added_by_resampling") < added


def test_resampling_is_bounded() -> None:
    """An unreachable tolerance stops at MAX_KEYS keys a node instead of growing without end."""
    from animkit.io.collada.animation import MAX_KEYS

    anims = (w.animation("ax", "two/rx.ANGLE", [0.0, 1.0], [0.0, 720.0], "LINEAR")
             + w.animation("ay", "two/ry.ANGLE", [0.0, 1.0], [0.0, 720.0], "LINEAR"))
    nodes = '<node id="two"><rotate sid="rx">1 0 0 0</rotate><rotate sid="ry">0 1 0 0</rotate></node>'
    scene = load(w.document(animations=anims, nodes=nodes), tolerance=1e-15)
    assert max(s.num_keys for s in scene.animations[0].samplers) <= MAX_KEYS


def test_instancing_a_controller_too_often_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    import animkit.io.collada.convert as convert

    monkeypatch.setattr(convert, "MAX_VERTICES", 100)
    doc = skinned_doc().replace("</visual_scene>", '<node id="more">' + '<instance_controller url="#sk"/>' * 30
                                + "</node></visual_scene>")
    with pytest.raises(animkit.FormatError, match="more than 100 vertices"):
        from_bytes(doc.encode(), "many.dae")


def test_a_whole_turn_in_one_segment_is_kept() -> None:
    """0 -> 360 degrees between two keys: both keys are the identity, so the turn lives only between them."""
    doc = w.document(animations=w.animation("a", "spin/r.ANGLE", [0.0, 1.0], [0.0, 360.0], "LINEAR"),
                     nodes='<node id="spin"><rotate sid="r">0 1 0 0</rotate></node>')
    scene = load(doc)
    for t, deg in ((0.25, 90), (0.5, 180), (0.8, 288)):
        np.testing.assert_allclose(local(scene, scene.animations[0], t, "spin"), rot("y", deg), atol=3e-5)


def test_bezier_keys_follow_the_two_dimensional_curve() -> None:
    """translate.X from (0 s, 0) to (1 s, 10) with handles (0.1, 5) and (0.9, 10): the curve's time is not
    linear in its parameter, so the value at time t comes from inverting x(s) (here by dense sampling)."""
    tangents_out = np.array([[0.1, 5.0], [1.0, 10.0]])
    tangents_in = np.array([[0.0, 0.0], [0.9, 10.0]])
    doc = w.document(animations=w.animation("a", "mover/t.X", [0.0, 1.0], [0.0, 10.0], "BEZIER", tangents_in,
                                            tangents_out),
                     nodes='<node id="mover"><translate sid="t">0 7 0</translate></node>')
    scene = load(doc)
    s = np.linspace(0, 1, 200_001)
    x = 3 * (1 - s) ** 2 * s * 0.1 + 3 * (1 - s) * s * s * 0.9 + s ** 3
    y = 3 * (1 - s) ** 2 * s * 5.0 + 3 * (1 - s) * s * s * 10.0 + s ** 3 * 10.0
    for t in (0.05, 0.2, 0.5, 0.7, 0.95):
        m = local(scene, scene.animations[0], t, "mover")
        assert m[0, 3] == pytest.approx(np.interp(t, x, y), abs=2e-4)
        assert m[1, 3] == pytest.approx(7.0)


def test_cubic_translation_maps_exactly_to_cubicspline() -> None:
    """translate.X with 1-D BEZIER handles (control times at 1/3, 2/3) and translate.Y LINEAR with a key in
    between: one CUBICSPLINE track, split at the other channel's key and at the clip's start, equal to the
    Bezier everywhere (1e-9), no key added."""
    anims = (w.animation("bx", "mover/t.X", [0.0, 2.0], [0.0, 6.0], "BEZIER", [[0.0], [6.0]], [[4.0], [6.0]])
             + w.animation("ly", "mover/t.Y", [0.0, 1.0, 2.0], [0.0, 1.0, 0.0], "LINEAR"))
    clip = ('<animation_clip id="c" name="c" start="0.5" end="2.0"><instance_animation url="#bx"/>'
            '<instance_animation url="#ly"/></animation_clip>')
    nodes = '<node id="mover"><translate sid="t">0 0 3</translate><rotate sid="r">0 0 1 30</rotate></node>'
    scene = load(w.document(animations=anims, clips=clip, nodes=nodes))
    (anim,) = scene.animations
    (track,) = anim.samplers
    assert track.interpolation == "CUBICSPLINE" and anim.channels[0].path == "translation"
    np.testing.assert_allclose(track.times, [0.0, 0.5, 1.5])  # 0.5 (start), 1.0 (the Y key), 2.0, shifted
    for t in np.linspace(0, 1.5, 31):
        s = (t + 0.5) / 2.0
        x = 3 * (1 - s) ** 2 * s * 4.0 + 3 * (1 - s) * s * s * 6.0 + s ** 3 * 6.0
        y = 1 - abs(t + 0.5 - 1.0)
        np.testing.assert_allclose(local(scene, anim, t, "mover"), w_translate([x, y, 3]) @ rot("z", 30), atol=1e-9)


def test_hermite_and_step_keys() -> None:
    """HERMITE translate.Y 0 -> 1 with tangents 3 and 0: at s = 0.5, 3 h10 + h01 = 3/8 + 1/2; STEP holds."""
    anims = (w.animation("h", "n/t.Y", [0.0, 1.0], [0.0, 1.0], "HERMITE", [[0.0], [0.0]], [[3.0], [0.0]])
             + w.animation("s", "k/t", [0.0, 1.0, 2.0], [[0, 0, 0], [1, 2, 3], [4, 5, 6]], "STEP"))
    nodes = '<node id="n"><translate sid="t">0 0 0</translate></node><node id="k"><translate sid="t">0 0 0</translate></node>'
    scene = load(w.document(animations=anims, nodes=nodes))
    anim = scene.animations[0]
    assert local(scene, anim, 0.5, "n")[1, 3] == pytest.approx(0.875, abs=1e-4)
    k = scene.node_index("k")
    step = next(anim.samplers[c.sampler] for c in anim.channels if c.node == k and c.path == "translation")
    assert step.interpolation == "STEP" and step.num_keys == 3
    np.testing.assert_allclose(local(scene, anim, 1.99, "k")[:3, 3], [1, 2, 3])
    np.testing.assert_allclose(local(scene, anim, 2.0, "k")[:3, 3], [4, 5, 6])


def test_matrix_element_target_first_index_is_the_column() -> None:
    """transform(3)(0) is flat index 3 (Assimp's and three.js's reading): row 0, column 3, the x translation."""
    doc = w.document(animations=w.animation("a", "m/transform(3)(0)", [0.0, 1.0], [0.0, 2.0], "LINEAR"),
                     nodes=f'<node id="m"><matrix sid="transform">{w.nums(np.eye(4))}</matrix></node>')
    scene = load(doc)
    np.testing.assert_allclose(local(scene, scene.animations[0], 0.5, "m"), w_translate([1, 0, 0]), atol=1e-9)


def test_whole_matrix_keys_are_decomposed_and_slerped() -> None:
    keys = np.stack([w_translate([0, 0, 0]), w_translate([2, 0, 0]) @ rot("z", 80)])
    doc = w.document(animations=w.animation("a", "m/transform", [0.0, 2.0], keys.reshape(2, 16), "LINEAR"),
                     nodes=f'<node id="m"><matrix sid="transform">{w.nums(np.eye(4))}</matrix></node>')
    scene = load(doc)
    np.testing.assert_allclose(local(scene, scene.animations[0], 1.0, "m"), w_translate([1, 0, 0]) @ rot("z", 40),
                               atol=1e-9)


def test_clips_select_and_shift_their_keys() -> None:
    """A clip from 0.5 s to 1.5 s of a 0 .. 2 s channel: clip time 0 is document time 0.5 (a new key,
    interpolated), the clip lasts 1 s; the keys no clip names go to 'default'."""
    anims = (w.animation("a", "n/t.X", [0.0, 1.0, 2.0], [0.0, 10.0, 30.0], "LINEAR")
             + w.animation("b", "n/t.Y", [0.0, 1.0], [0.0, 1.0], "LINEAR"))
    clip = '<animation_clip id="c" name="middle" start="0.5" end="1.5"><instance_animation url="#a"/></animation_clip>'
    scene = load(w.document(animations=anims, clips=clip, nodes='<node id="n"><translate sid="t">0 0 0</translate></node>'))
    assert [a.name for a in scene.animations] == ["middle", "default"]
    middle = scene.animations[0]
    assert middle.duration == pytest.approx(1.0) and middle.extras["collada_window"] == [0.5, 1.5]
    x = next(middle.samplers[c.sampler] for c in middle.channels if c.path == "translation")
    np.testing.assert_allclose(x.times, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(x.values[:, 0], [5.0, 10.0, 20.0])


# -- geometry, skins, morphs ----------------------------------------------------------------------


def test_primitives_triangulate_with_fronts_kept() -> None:
    """An L-shaped hexagon (concave) is ear-clipped: 4 triangles, area 3, all counter-clockwise (+Z); a polygon
    with a hole keeps its outer ring; a triangle strip alternates so every face looks +Z; lines are dropped."""
    ell = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], np.float64)
    vi = w.vertex_input("g")
    prims = (f'<polylist count="1" material="m">{vi}<vcount>6</vcount><p>1 2 3 4 5 0</p></polylist>'
             f'<polygons count="1">{vi}<ph><p>0 1 2 5</p><h>3 4</h></ph></polygons>'
             f'<tristrips count="1">{vi}<p>0 1 5 2</p></tristrips>'
             f'<trifans count="1">{vi}<p>0 1 2 3 4</p></trifans><lines count="1">{vi}<p>0 1</p></lines>')
    scene = load(w.document(geometries=w.geometry("g", ell, prims), nodes=INSTANCE_G))
    report = scene.source
    assert report.count("ear_clipped") == 1 and report.count("holes_dropped") == 1 and report.count("lines_dropped") == 1
    areas = []
    for mesh in scene.meshes:
        p = mesh.positions.astype(np.float64)[mesh.indices.astype(np.int64)]
        cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        assert np.all(cross[:, 2] > 0), mesh.indices
        areas.append(cross[:, 2].sum() / 2)
    # L: 3 squares; outer ring (0,0) (2,0) (2,1) (0,2); strip 2 + 1; fan 1 + 0.5 + 0.5
    np.testing.assert_allclose(areas, [3.0, 3.0, 3.0, 2.0])
    assert [scene.nodes[i].extras["kind"] for i in range(2, 6)] == ["collada_mesh_part"] * 4


def test_concave_polygons_among_triangles_are_ear_clipped() -> None:
    """A polylist of a triangle, the concave L hexagon and another triangle: only the hexagon is ear-clipped (the
    concavity test skips triangles, which never fold), every face counter-clockwise, area 1 + 3 + 2."""
    ell = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], np.float64)
    vi = w.vertex_input("g")
    prims = f'<polylist count="3">{vi}<vcount>3 6 3</vcount><p>0 1 2 1 2 3 4 5 0 0 2 5</p></polylist>'
    scene = load(w.document(geometries=w.geometry("g", ell, prims), nodes=INSTANCE_G))
    assert scene.source.count("ear_clipped") == 1
    (mesh,) = scene.meshes
    p = mesh.positions.astype(np.float64)[mesh.indices.astype(np.int64)]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert mesh.indices.shape == (6, 3) and np.all(cross[:, 2] > 0)
    np.testing.assert_allclose(cross[:, 2].sum() / 2, 1.0 + 3.0 + 2.0)


def test_uv_sets_colours_and_normals() -> None:
    g = "g"
    sources = (w.source("uv0", [0, 0, 1, 0, 1, 1, 0, 1], ("S", "T")) + w.source("uv1", [0.5] * 8, ("S", "T"))
               + w.source("col", [1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1], ("R", "G", "B"))
               + w.source("nrm", [0, 0, 1], ("X", "Y", "Z")))
    prim = (f'<triangles count="2">{w.vertex_input(g)}<input semantic="NORMAL" source="#nrm" offset="1"/>'
            '<input semantic="TEXCOORD" source="#uv1" offset="0" set="1"/>'
            '<input semantic="TEXCOORD" source="#uv0" offset="0" set="0"/><input semantic="COLOR" source="#col" offset="0"/>'
            "<p>0 0 1 0 2 0 0 0 2 0 3 0</p></triangles>")
    scene = load(w.document(geometries=w.geometry(g, QUAD, prim, sources), nodes=INSTANCE_G))
    mesh = scene.meshes[0]
    order = np.lexsort(mesh.positions.T[::-1])
    np.testing.assert_allclose(mesh.uvs[order], [[0, 1], [0, 0], [1, 1], [1, 0]])  # v = 1 - t
    np.testing.assert_allclose(mesh.extras["uv_sets"][1], 0.5)
    np.testing.assert_allclose(mesh.colors[:, 3], 1.0)
    np.testing.assert_allclose(mesh.normals, [[0, 0, 1]] * 4)


def skinned_doc(extra_anim: str = "") -> str:
    ibm = np.stack([np.eye(4), np.linalg.inv(w_translate([1, 0, 0]))])
    bsm = w_translate([0, 0, 5])
    # vertex 0: root; 1: arm; 2: half and half; 3: only the bind shape (-1): left without influences
    skin = w.skin("sk", "quad", ["j_root", "j_arm"], ibm, [1, 1, 2, 1], [0, 0, 1, 1, 0, 2, 1, 2, -1, 3],
                  [1.0, 1.0, 0.5, 1.0], bsm)
    nodes = ('<node id="rootbone" sid="j_root" type="JOINT"><translate sid="t">0 0 0</translate>'
             '<node id="armbone" sid="j_arm" type="JOINT"><translate sid="t">1 0 0</translate>'
             '<rotate sid="r">0 0 1 0</rotate></node></node>'
             '<node id="holder"><translate sid="t">0 0 0</translate><instance_controller url="#sk">'
             "<skeleton>#rootbone</skeleton></instance_controller></node>")
    return w.document(geometries=quad_geometry(), controllers=skin, nodes=nodes, animations=extra_anim)


def test_skin_joints_by_sid_bind_shape_and_influences() -> None:
    scene = load(skinned_doc())
    skin = scene.skins[0]
    assert [scene.nodes[j].name for j in skin.joints] == ["rootbone", "armbone", "holder"]
    assert scene.source.count("bind_shape_influences_dropped") == 1
    mesh = scene.meshes[0]
    rest = animkit.evaluate(scene, animkit.Animation("rest"), 0.0).meshes[0].positions
    np.testing.assert_allclose(rest, QUAD + [0, 0, 5], atol=1e-6)  # bind shape folded into the inverse binds
    np.testing.assert_allclose(skin.inverse_bind[1], np.linalg.inv(w_translate([1, 0, 0])) @ w_translate([0, 0, 5]),
                               atol=1e-6)
    row = {tuple(p): k for k, p in enumerate(mesh.positions.tolist())}
    assert mesh.joints[row[(1.0, 1.0, 0.0)]].tolist() == [0, 1] and mesh.weights[row[(1.0, 1.0, 0.0)]].tolist() == [0.5, 0.5]
    assert mesh.joints[row[(0.0, 1.0, 0.0)], 0] == 2  # the holder node, rigidly


def test_a_missing_joint_with_a_singular_inverse_bind_is_a_format_error() -> None:
    """A joint that names no node is put at its bind pose, the inverse of its inverse bind matrix: a singular one
    is the controller's FormatError, with its line (was numpy's LinAlgError, found by the dae fuzz target)."""
    ibm = np.stack([np.eye(4), np.zeros((4, 4))])
    skin = w.skin("sk", "quad", ["j_root", "ghost"], ibm, [1, 1, 1, 1], [0, 0, 1, 0, 0, 0, 1, 0], [1.0])
    nodes = ('<node id="rootbone" sid="j_root" type="JOINT"/><node id="holder"><instance_controller url="#sk">'
             "<skeleton>#rootbone</skeleton></instance_controller></node>")
    with pytest.raises(animkit.FormatError, match="joint 'ghost' names no node, and its inverse bind matrix is singular"
                       ) as err:
        load(w.document(geometries=quad_geometry(), controllers=skin, nodes=nodes))
    assert err.value.line is not None


def test_skinned_vertex_follows_its_joint() -> None:
    scene = load(skinned_doc(w.animation("a", "armbone/r.ANGLE", [0.0, 1.0], [0.0, 90.0], "LINEAR")))
    frame = animkit.evaluate(scene, 0, 1.0)
    mesh = scene.meshes[0]
    k = int(np.flatnonzero((mesh.positions == [1, 0, 0]).all(axis=1))[0])
    # arm at (1, 0, 0) turned 90 degrees about Z: the vertex bound at the arm's origin stays there, lifted by 5
    np.testing.assert_allclose(frame.meshes[0].positions[k], [1, 0, 5], atol=1e-5)
    h = int(np.flatnonzero((mesh.positions == [1, 1, 0]).all(axis=1))[0])
    # half root (1, 1, 5), half arm: (1, 0, 0) + Rz(90) (0, 1, 5) = (0, 0, 5)
    np.testing.assert_allclose(frame.meshes[0].positions[h], [0.5, 0.5, 5], atol=1e-5)


@pytest.mark.parametrize(("method", "target_z", "expected_z"), [("NORMALIZED", 1.0, 0.5), ("RELATIVE", 1.0, 0.5),
                                                                 ("RELATIVE", 3.0, 1.5)])
def test_morph_targets_and_weight_channel(method: str, target_z: float, expected_z: float) -> None:
    up = QUAD + [0, 0, target_z] if method == "NORMALIZED" else np.tile([0, 0, target_z], (4, 1))
    doc = w.document(geometries=quad_geometry() + quad_geometry("quad-up", up),
                     controllers=w.morph("mo", "quad", ["quad-up"], [0.0], method),
                     animations=w.animation("a", "mo-weights(0)", [0.0, 1.0], [0.0, 1.0], "LINEAR"),
                     nodes='<node id="n"><instance_controller url="#mo"/></node>')
    scene = load(doc)
    mesh = scene.meshes[0]
    assert mesh.num_morph_targets == 1 and mesh.target_names == ["quad-up"]
    frame = animkit.evaluate(scene, 0, 0.5)
    np.testing.assert_allclose(frame.meshes[0].positions[:, 2], expected_z, atol=1e-6)


def test_a_morph_of_no_targets_gives_a_mesh_without_targets() -> None:
    """A ``<morph>`` naming no target (a fuzz finding: NumPy's reshape of no deltas raised ValueError): the base
    mesh, its (0, V, 3) targets none."""
    doc = w.document(geometries=quad_geometry(), controllers=w.morph("mo", "quad", [], [], "NORMALIZED"),
                     nodes='<node id="n"><instance_controller url="#mo"/></node>')
    mesh = load(doc).meshes[0]
    assert mesh.num_vertices == 4 and mesh.num_morph_targets == 0 and mesh.target_names == []
    np.testing.assert_array_equal(mesh.positions, QUAD.astype(np.float32))


def test_up_axis_and_unit_on_the_root() -> None:
    nodes = '<node id="n"><translate sid="t">1 2 3</translate></node>'
    for axis, expected in (("Z_UP", [1, 3, -2]), ("X_UP", [-2, 1, 3]), ("Y_UP", [1, 2, 3])):
        scene = load(w.document(nodes=nodes, up_axis=axis, meter=0.01))
        world = animkit.evaluate(scene, None, 0).node_world[scene.node_index("n")]
        np.testing.assert_allclose(world[:3, 3], 0.01 * np.array(expected), atol=1e-12)
        assert scene.nodes[0].name == "vs" and scene.source.up_axis == axis


def test_instance_node_copies_and_cycles() -> None:
    nodes = ('<node id="a"><translate sid="t">1 0 0</translate><instance_geometry url="#quad"/></node>'
             '<node id="b"><translate sid="t">0 5 0</translate><instance_node url="#a"/></node>')
    scene = load(w.document(geometries=quad_geometry(), nodes=nodes))
    copies = [i for i, n in enumerate(scene.nodes) if n.name == "a"]
    assert len(copies) == 2 and len(scene.meshes) == 1  # one mesh, two instances
    frame = animkit.evaluate(scene, None, 0)
    np.testing.assert_allclose(frame.node_world[copies[1]][:3, 3], [1, 5, 0])
    loop = '<node id="a"><instance_node url="#b"/></node><node id="b"><instance_node url="#a"/></node>'
    with pytest.raises(animkit.FormatError, match="instance_node cycle"):
        load(w.document(nodes=loop))


def test_registry_detects_collada_by_content(tmp_path: Path) -> None:
    p = tmp_path / "model.xml"
    p.write_bytes(b"\xef\xbb\xbf" + w.document(nodes='<node id="n"/>').encode())
    assert detect(p).name == "collada"
    assert animkit.load(p).nodes[1].name == "n"
    z = tmp_path / "m.zae"
    with zipfile.ZipFile(z, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("manifest.xml", "<dae_root>./in%20side.dae</dae_root>")
        zf.writestr("in side.dae", w.document(nodes='<node id="zipped"/>'))
    assert detect(z).name == "collada"
    assert animkit.load(z).nodes[1].name == "zipped"


def test_gltf_export_is_valid_and_plays_like_animkit(tmp_path: Path) -> None:
    from test_gltf_js import TOLERANCE, assert_valid, convert, playback_error

    anims = (w.animation("a", "armbone/r.ANGLE", [0.0, 1.0], [0.0, 90.0], "LINEAR")
             + w.animation("b", "rootbone/t.Y", [0.0, 1.0], [0.0, 1.0], "BEZIER", [[0, 0], [2 / 3, 1.0]],
                           [[1 / 3, 0.0], [1, 1]]))
    scene = load(skinned_doc(anims))
    animkit.validate(scene)
    assert {s.interpolation for s in scene.animations[0].samplers} == {"LINEAR", "CUBICSPLINE"}
    glb = tmp_path / "skinned.glb"
    report = convert(scene, glb)
    assert_valid(glb)
    result = playback_error(scene, glb, report)
    assert result["worst"] < TOLERANCE and result["worst_node"] < TOLERANCE, result


# -- bad input ----------------------------------------------------------------------------------


def bad(text: str | bytes, name: str = "bad.dae") -> animkit.FormatError:
    data = text.encode() if isinstance(text, str) else text
    with pytest.raises(animkit.FormatError) as err:
        from_bytes(data, name)
    assert err.value.path == name
    return err.value


def test_entities_and_doctypes_are_refused() -> None:
    bomb = ('<?xml version="1.0"?><!DOCTYPE COLLADA [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;">]>'
            "<COLLADA><asset><up_axis>&b;</up_axis></asset></COLLADA>")
    assert "DOCTYPE" in str(bad(bomb)) and bad(bomb).offset == len('<?xml version="1.0"?>')
    external = '<?xml version="1.0"?><!DOCTYPE COLLADA SYSTEM "file:///etc/passwd"><COLLADA/>'
    assert "refused" in str(bad(external))
    # the same in the forms ElementTree's own parser must not read (UTF-16, another encoding, behind comments)
    for doc in (bomb.replace('"1.0"?>', '"1.0" encoding="UTF-16"?>').encode("utf-16"),
                bomb.replace('"1.0"?>', '"1.0" encoding="cp1252"?>').encode(),
                bomb.replace('"1.0"?>', '"1.0"?><!-- c --><?pi x?>\n').encode(), b"\xef\xbb\xbf" + bomb.encode()):
        assert "refused a <!DOCTYPE COLLADA>" in str(bad(doc))


def test_no_doctype_reads_the_prolog_only_where_it_is_sure() -> None:
    """``no_doctype`` lets ElementTree's own (faster) parser read a document only when its prolog reaches the root
    element in an encoding expat reads natively; every other document goes through the refusing tree builder."""
    from animkit.io.collada.xmlsafe import no_doctype

    assert no_doctype(b'<?xml version="1.0" encoding="utf-8"?>\n<!-- c -->\n<?pi x?> <COLLADA/>')
    assert no_doctype(b"\xef\xbb\xbf<COLLADA/>") and no_doctype(b"<?xml version='1.0' encoding='ISO-8859-1'?><a/>")
    for doc in (b"<!DOCTYPE a><a/>", b"<!-- <a> --><!DOCTYPE a><a/>", b'<?xml version="1.0" encoding="UTF-16"?><a/>',
                b'<?xml version="1.0" encoding="cp500"?><a/>', "<a/>".encode("utf-16"), b"<\x00a\x00/\x00>\x00",
                b"<!-- unclosed", b'<?xml version="1.0"', b"", b"text", b"<1/>",
                # a DOCTYPE behind prolog items whose text looks like the other kind's end, or behind white space
                # XML does not count as such, or a BOM with a declaration of another encoding
                b"<?pi -->?><!DOCTYPE a><a/>", b"<!-- ?> --><!DOCTYPE a><a/>", b"<!--->--><!DOCTYPE a><a/>",
                b"<?xml-stylesheet x?><!DOCTYPE a><a/>", b"\x0c<!DOCTYPE a><a/>",
                b'\xef\xbb\xbf<?xml version="1.0" encoding="UTF-16"?><a/>'):
        assert not no_doctype(doc), doc
    assert no_doctype(b"<?xml version='1.0' encoding = 'US-ASCII' ?>\r\n\t<a/>")


@pytest.mark.parametrize(("old", "new", "message"), [
    ("<p>0 1 2 0 2 3</p>", "<p>0 1 2 0 2 4</p>", r"<triangles .*index 4 is outside source 'quad-pos' \(0..3\)"),
    ("<p>0 1 2 0 2 3</p>", "<p>0 1 2 0 2</p>", "do not make whole triangles"),
    ("<p>0 1 2 0 2 3</p>", "<p>0 1 2 0 2 x</p>", r"<p>: 'x' is not an integer index"),
    ('count="4" stride="3"', 'count="5" stride="3"', r"<source id='quad-pos'>: the accessor reads 5 x 3"),
    ('count="4" stride="3"', 'count="99999999999999" stride="3"', "out of range"),
    ('<instance_geometry url="#quad"/>', '<instance_geometry url="http://x/y.dae#quad"/>', "not a local '#id'"),
    ('<instance_geometry url="#quad"/>', '<instance_geometry url="#nothing"/>',
     "<instance_geometry url='#nothing'> names <geometry id='nothing'>, which is not in the file"),
    ("1.0 1.0 0.0", "1.0 1e999 0.0", "non-finite"),
    ("</COLLADA>", "", "not well-formed XML"),
])
def test_bad_documents_name_the_element(old: str, new: str, message: str) -> None:
    import re

    good = w.document(geometries=quad_geometry(), nodes='<node id="n"><instance_geometry url="#quad"/></node>')
    assert old in good
    err = bad(good.replace(old, new, 1))
    assert re.search(message, str(err)), err


@pytest.mark.parametrize(("old", "new", "element"), [
    ("<p>0 1 2 0 2 3</p>", "<p>0 1 2 0 2 x</p>", "<p>"),  # read: the element the Reader names
    ('count="4" stride="3"', 'count="5" stride="3"', '<source id="quad-pos">'),
    ("<p>0 1 2 0 2 3</p>", "<p>0 1 2 0 2 4</p>", "<triangles"),  # found when the primitive is built
    ('<instance_geometry url="#quad"/>', '<instance_geometry url="http://x/y.dae#quad"/>', "<instance_geometry"),
    # found when the scene is built, the message naming the element: the line of that element
    ('<instance_geometry url="#quad"/>', '<instance_geometry url="#quad"/>\n<instance_node url="#ghost"/>',
     '<instance_node url="#ghost"/>'),
    ('<instance_geometry url="#quad"/>', '<instance_controller url="#quad"/>', '<instance_controller'),
    # a geometry no element holds: the line of the instance that names it
    ('<instance_geometry url="#quad"/>', '<instance_geometry url="#nothing"/>', '<instance_geometry url="#nothing"/>'),
])
def test_element_errors_name_the_elements_line(old: str, new: str, element: str) -> None:
    """ElementTree keeps no positions: the line is found again, on error only, by counting start tags."""
    good = w.document(geometries=quad_geometry(), nodes='<node id="n"><instance_geometry url="#quad"/></node>')
    text = good.replace("><", ">\n<").replace(old, new, 1)
    err = bad(text)
    assert err.line == next(k for k, line in enumerate(text.splitlines(), 1) if line.startswith(element)), err


def test_bad_skins_and_samplers() -> None:
    doc = skinned_doc()
    assert "a joint index is outside -1..1" in str(bad(doc.replace("0 0 1 1 0 2 1 2 -1 3", "0 0 5 1 0 2 1 2 -1 3")))
    assert "the vcounts need" in str(bad(doc.replace("<vcount>1 1 2 1</vcount>", "<vcount>1 1 2 2</vcount>")))
    assert "a skin weight is negative" in str(bad(doc.replace("1.0 1.0 0.5 1.0<", "1.0 -1.0 0.5 1.0<")))
    anim = w.animation("a", "n/t.X", [0.0, 1.0], [0.0, 1.0], "LINEAR")
    anim = anim.replace("0.0 1.0</float_array>", "1.0 0.0</float_array>", 1)
    assert "INPUT times decrease" in str(bad(w.document(animations=anim, nodes=TRANSLATED_N)))


def test_numbers_python_reads_and_numpy_does_not_are_format_errors() -> None:
    """A float_array word Python's float() reads and NumPy's parser does not ('1_0', Arabic-Indic digits), or a
    Unicode space str.split() takes and NumPy does not: a FormatError on its line (a fuzz finding: the search for
    the bad word found none and raised StopIteration, a RuntimeError through the generator that called it)."""
    doc = w.document(geometries=quad_geometry("g"), nodes=INSTANCE_G)
    good = ">0.0 0.0 0.0 1.0 0.0 0.0 "
    assert good in doc and load(doc).meshes[0].positions.shape == (4, 3)
    for bad_text, message in ((">0.0 0.0 0.0 1_0 0.0 0.0 ", "'1_0' is not a number"),
                              (">0.0 0.0 0.0 \u0661 0.0 0.0 ", "'\u0661' is not a number"),
                              (">0.0 0.0 0.0\u20031.0 0.0 0.0 ", "separates its numbers by characters other than spaces")):
        err = bad(doc.replace(good, bad_text, 1))
        assert message in str(err) and err.line is not None, err


def test_empty_and_not_collada() -> None:
    assert bad(b"").offset == 0
    assert "not <COLLADA>" in str(bad("<?xml version='1.0'?><svg/>"))
    line = bad("<COLLADA>\n<asset>\n<unit meter='x'/></asset></COLLADA>")
    assert "meter='x'" in str(line) or "is not a number" in str(line)


def test_zip_bombs_and_broken_archives_are_refused() -> None:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("a.dae", w.document())
        zf.writestr("big.png", b"\0" * (40 << 20))  # 40 MiB of zeros: about 40 KiB deflated
    start = time.perf_counter()
    assert "inflates to more than" in str(bad(buf.getvalue(), "bomb.zae"))
    assert time.perf_counter() - start < 10
    cut = bad(buf.getvalue()[:200], "cut.zae")
    assert "not a readable .zae" in str(cut) and "no end of central directory record" in str(cut)
    assert cut.offset == 200  # where the record was looked for: the end
    whole = buf.getvalue()
    end = whole.rfind(b"PK\x05\x06")
    cd = int.from_bytes(whole[end + 16:end + 20], "little")  # the central directory's first header
    damaged = whole[:cd] + b"XXXX" + whole[cd + 4:]  # its signature broken
    broken = bad(damaged, "damaged.zae")
    assert "not a readable .zae" in str(broken) and broken.offset == end
    empty = io.BytesIO()
    with zipfile.ZipFile(empty, "w") as zf:
        zf.writestr("readme.txt", "no document")
    assert "no .dae document" in str(bad(empty.getvalue(), "empty.zae"))


def test_deep_nesting_and_many_nodes_do_not_recurse() -> None:
    depth = 3000
    nodes = "".join(f'<node id="n{k}"><translate sid="t">0 1 0</translate>' for k in range(depth)) + "</node>" * depth
    scene = load(w.document(nodes=nodes))
    assert len(scene.nodes) == depth + 1
    world = animkit.evaluate(scene, None, 0).node_world
    assert world[-1][1, 3] == pytest.approx(depth)


def test_truncated_documents_raise_format_errors() -> None:
    good = skinned_doc(w.animation("a", "armbone/r.ANGLE", [0.0, 1.0], [0.0, 90.0], "BEZIER")).encode()
    for cut in range(0, len(good) - 12, 61):
        with pytest.raises(animkit.FormatError) as err:
            from_bytes(good[:cut], "cut.dae")
        if cut == 0:
            assert err.value.offset == 0 and "empty" in err.value.reason
        else:  # expat stops at the end of what is there: a line the cut still holds
            assert err.value.line is not None and 1 <= err.value.line <= good[:cut].count(b"\n") + 1, err.value


def test_fuzzed_documents_raise_only_format_errors() -> None:
    """Random edits of a skinned, animated, morphed document: a Scene or a FormatError, never another exception."""
    anim = w.animation("a", "armbone/r.ANGLE", [0.0, 0.5, 1.0], [0.0, 40.0, 90.0], ["LINEAR", "BEZIER", "STEP"],
                       [[0, 0], [0.4, 30], [1, 90]], [[0.1, 0], [0.6, 50], [1, 90]])
    source = skinned_doc(anim).encode()
    pieces = [b"0", b"1", b"-1", b"99999", b"1e308", b"nan", b"", b"<", b">", b'"', b"#", b"/", b"(3)(0)", b".ANGLE",
              b"STEP", b"<node>", b"</node>", b"&amp;", b"&x;", b" "]
    rng = np.random.default_rng(11)

    def loads() -> Iterator[Callable[[], object]]:
        for _ in range(fuzz_examples(150)):
            data = bytearray(source)
            for _ in range(int(rng.integers(1, 4))):
                at = int(rng.integers(len(data)))
                span = int(rng.integers(0, 6))
                data[at:at + span] = pieces[int(rng.integers(len(pieces)))]
            yield lambda mutated=bytes(data): from_bytes(mutated, "fuzz.dae")

    assert_scenes_or_format_errors(loads())


def test_node_cap_scales_with_the_document() -> None:
    """Twenty levels of a node instanced twice: 2^20 nodes from 2 KB; refused at NODES_BASE + a node per 64 bytes."""
    levels = "".join(f'<node id="l{k}"><instance_node url="#l{k - 1}"/><instance_node url="#l{k - 1}"/></node>'
                     for k in range(1, 21))
    lib = f'<library_nodes><node id="l0"/>{levels}</library_nodes>'
    data = w.document(nodes='<node id="top"><instance_node url="#l20"/></node>').replace(
        "<library_visual_scenes>", lib + "<library_visual_scenes>").encode()
    cap = 16_384 + len(data) // 64
    err = bad(data)
    assert err.reason == f"the scene has more than {cap} nodes for a document of {len(data)} bytes (instance_node loops?)"


def test_clip_channel_cap_scales_with_the_document() -> None:
    """200 clips, each naming one animation of 64 channels: 12,800 clip channels, over 8192 + one per 32 bytes."""
    anims = "".join(w.animation(f"a{i}", f"m{i}/r.ANGLE", [0.0, 1.0], [0.0, 50.0], "LINEAR") for i in range(64))
    nodes = "".join(f'<node id="m{i}"><rotate sid="r">0 0 1 0</rotate></node>' for i in range(64))
    clips = "".join(f'<animation_clip id="c{k}"><instance_animation url="#all"/></animation_clip>' for k in range(200))
    data = w.document(animations=f'<animation id="all">{anims}</animation>', clips=clips, nodes=nodes).encode()
    limit = 8192 + len(data) // 32
    assert 64 * 200 > limit
    err = bad(data)
    assert err.reason == (f"<library_animation_clips>: the clips name 12800 channels in all, more than {limit} for a "
                          f"document of {len(data)} bytes")


@pytest.mark.parametrize("body, per_element", [(b"<a/>", 86), (b'<a b="1"/>', 339), (b'<a b="1" c="2" d="3" e="4" f="5"/>', 370),
                                               (b"<a>1.5</a>", 143), (b"<a><b/></a>", 237), (b"<a/>x1", 142)])
def test_the_tree_estimate_bounds_what_elementtree_takes(body: bytes, per_element: int) -> None:
    """tree_estimate is an upper bound of ElementTree's traced memory for each element shape (measured here: the
    figures given are CPython 3.11's, per repeated body)."""
    import tracemalloc
    from xml.etree import ElementTree as ET

    from animkit.io.collada.xmlsafe import tree_estimate

    data = b"<C>" + body * 20_000 + b"</C>"
    tracemalloc.start()
    try:
        root = ET.fromstring(data)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(root) == 20_000
    assert peak < tree_estimate(data)[2], f"{peak / 20_000:.0f} B a body (about {per_element} when measured)"


def test_a_document_of_tiny_elements_is_refused_before_it_is_parsed() -> None:
    """4 MB of <a b="1"/> would take 136 MiB as a tree (34 x the file): refused from its counts, in well under the
    seconds the parse takes; 1 MB of them (34 MiB of tree) is below the bound and reads as a document."""
    from animkit.io.collada.xmlsafe import TREE_PER_BYTE, TREE_SLACK, parse_xml

    big = b"<COLLADA>" + b'<a b="1"/>' * 400_000 + b"</COLLADA>"
    start = time.perf_counter()
    err = bad(big, "tiny.dae")
    assert time.perf_counter() - start < 0.5
    assert "400001 elements and 400000 attributes in 4000019 bytes" in str(err)
    assert f"over {TREE_PER_BYTE} x the document + {TREE_SLACK >> 20} MiB" in str(err)
    assert len(parse_xml(b"<COLLADA>" + b'<a b="1"/>' * 100_000 + b"</COLLADA>")) == 100_000


def test_union_times_is_np_unique_of_the_key_times() -> None:
    from animkit.io.collada.animation import union_times

    rng = np.random.default_rng(3)
    for _ in range(300):
        arrays = [np.sort(rng.choice([0.0, 0.5, 1.0, 2.0, 1 / 3], int(rng.integers(0, 6)))) if rng.random() < 0.5
                  else np.cumsum(rng.random(int(rng.integers(0, 6)))) for _ in range(int(rng.integers(1, 4)))]
        if rng.random() < 0.3:  # a column of a (K, 2) block: a strided view
            arrays[0] = np.repeat(arrays[0], 2).reshape(-1, 2)[:, 0]
        got = union_times(arrays)
        assert got.dtype == np.float64 and np.array_equal(got, np.unique(np.concatenate(arrays)))
        assert got.base is None or not any(np.shares_memory(got, a) for a in arrays)


def test_batched_local_matrices_are_the_products_of_each_stack() -> None:
    """``convert.local_matrices`` (every node at once) against each node's elements multiplied in order, on stacks
    of every element kind and depth."""
    from animkit.io.collada.animation import element_matrices
    from animkit.io.collada.convert import local_matrices
    from animkit.io.collada.document import TRANSFORM_SIZES, NodeDef, Transform

    rng = np.random.default_rng(5)
    kinds = ["matrix", "translate", "rotate", "scale", "lookat", "skew"]
    nodes = []
    for _ in range(60):
        elements = [Transform(kind, "", rng.standard_normal(TRANSFORM_SIZES[kind]))
                    for kind in rng.choice(kinds, int(rng.integers(0, 7)))]
        nodes.append(NodeDef("", "", "", "NODE", elements, []))
    got = local_matrices(nodes)
    for nd, m in zip(nodes, got, strict=True):
        want = np.eye(4)
        for t in nd.transforms:
            want = want @ element_matrices(t.kind, t.values[None, :])[0]
        np.testing.assert_allclose(m, want, rtol=1e-12, atol=1e-12)


def test_rotate_matrices_are_the_quaternion_path_bit_for_bit() -> None:
    """``animation._rotations`` (few rotate elements: Python floats past NumPy's norm, sin and cos) gives exactly the
    bits of ``quat_to_matrix3(quat_from_axis_angle(...))``, signed zeros included: zero angles and axes, -0, big
    angles, and more rows than ``FEW_ROTATIONS`` (the NumPy path itself)."""
    from animkit.io.collada.animation import FEW_ROTATIONS, _rotations

    rng = np.random.default_rng(11)
    for _ in range(3000):
        v = rng.standard_normal((int(rng.integers(1, FEW_ROTATIONS + 3)), 4)) * rng.choice([1e-3, 1.0, 1e5])
        special = rng.random(v.shape) < 0.3
        v[special] = rng.choice([0.0, -0.0, 1.0, 90.0, -180.0, 720.0], int(special.sum()))
        want = quat_to_matrix3(quat_from_axis_angle(v[:, :3], np.radians(v[:, 3])))
        got = _rotations(v)
        assert got.shape == want.shape and got.dtype == want.dtype
        assert np.array_equal(got.view(np.int64), want.view(np.int64))


def test_reader_integer_fast_path_keeps_every_answer() -> None:
    """``Reader.integer``'s plain-digits shortcut gives what its checks give, and every other text still gets them."""
    from xml.etree.ElementTree import Element

    from animkit.errors import FormatError
    from animkit.io.collada.reader import Reader

    r = Reader(Element("COLLADA"), "x.dae")
    for text, low, want in [("0", 0, 0), ("0012", 0, 12), (" 7 ", 0, 7), ("+5", 0, 5), ("999999999999", 0, 999999999999),
                            ("1", 1, 1)]:
        assert r.integer(Element("a", count=text), "count", low=low) == want
    for text, low in [("0", 1), ("-1", 0), ("1099511627777", 0), ("\u00b2", 0), ("1.5", 0), ("", 0), ("12a", 0)]:
        with pytest.raises(FormatError):
            r.integer(Element("a", count=text), "count", low=low)
    assert r.integer(Element("a"), "count", 3) == 3


def test_continuous_runs_is_continuous_of_each_run() -> None:
    from animkit.io.collada.animation import continuous, continuous_runs

    rng = np.random.default_rng(8)
    for _ in range(200):
        counts = rng.integers(0, 6, int(rng.integers(1, 6))).tolist()
        q = rng.standard_normal((sum(counts), 4))
        got = continuous_runs(q, counts)
        want = [continuous(part) for part in np.split(q, np.cumsum(counts)[:-1])]
        assert np.array_equal(got, np.concatenate(want) if want else q)


def test_window_cuts_match_segments_and_batch_per_node() -> None:
    """``clips._cut`` finds each window boundary's key interval and alpha exactly as ``anim.sampling.segments``
    does (Python floats, the same arithmetic), and ``window_trs`` of several nodes equals ``window_keys`` of each."""
    from animkit.anim.sampling import segments
    from animkit.io.collada.clips import _cut, window_keys, window_trs

    assert _cut(np.array([0.0, 1.0, 2.0]), (0.5, 1.5), False) == ([0.5, 1.5], 1, 2, [0, 1], [1, 2], [0.5, 0.5])
    assert _cut(np.array([0.0, 1.0, 2.0]), (1.0, 0.5), True) == ([1.0], 2, 2, [1], [2], [0.0])
    rng = np.random.default_rng(21)
    for _ in range(300):
        k = int(rng.integers(1, 7))
        times = np.unique(rng.choice(np.arange(0.0, 3.0, 0.25), k))
        start = float(rng.choice([-0.5, 0.0, 0.25, 0.6, 1.0, 3.5]))
        end = None if rng.random() < 0.2 else float(rng.choice([-1.0, 0.25, 0.6, 1.0, 2.9, 4.0]))
        step = bool(rng.random() < 0.3)
        bounds, lo, hi, i0, i1, alpha = _cut(times, (start, end), step)
        want0, want1, want_alpha, _ = segments(times, np.array(bounds))
        assert i0 == want0.tolist() and i1 == want1.tolist()
        assert alpha == (np.zeros_like(want_alpha) if step else want_alpha).tolist()
        inside = np.flatnonzero((times > bounds[0]) & (times < bounds[-1]))
        assert list(range(lo, hi)) == inside.tolist()
    bakes = []
    for n in (1, 3, 5):
        times = np.sort(rng.uniform(0, 2, n))
        q = rng.standard_normal((n, 4))
        bakes.append((times, rng.standard_normal((n, 3)), q / np.linalg.norm(q, axis=1, keepdims=True),
                      rng.standard_normal((n, 3)), n == 3))
    window = (0.5, 1.5)
    for (times, t, r, s, step), (got_times, got) in zip(bakes, window_trs(bakes, window), strict=True):
        want_times, want = window_keys(times, [(t, False), (r, True), (s, False)], step, window)
        assert np.array_equal(got_times, want_times) and got_times[0] == 0.0 and got_times[-1] == 1.0
        for a, b in zip(got, want, strict=True):
            assert np.array_equal(a, b)


def test_lone_matrices_baked_in_one_batch_equal_bake_node() -> None:
    """``clips.bake_lone_matrices`` (every lone animated ``<matrix>`` decomposed at once, ``continuous_runs``) keeps
    for each node what ``bake_node`` gives it alone; stacks that are not a lone matrix are left to ``bake_node``."""
    from animkit.io.collada.animation import Stack, bake_node
    from animkit.io.collada.animdefs import AnimSampler
    from animkit.io.collada.clips import bake_lone_matrices, stack_key
    from animkit.io.collada.document import NodeDef, Transform
    from animkit.scene.transforms import compose

    rng = np.random.default_rng(5)
    stacks = []
    for n, interp in ((1, "LINEAR"), (4, "STEP"), (7, "LINEAR"), (12, "LINEAR")):
        q = rng.standard_normal((n, 4))
        keys = compose(rng.standard_normal((n, 3)), q / np.linalg.norm(q, axis=1, keepdims=True),
                       rng.uniform(0.5, 2.0, (n, 3)))
        sampler = AnimSampler("s", np.arange(n) * 0.5, keys.reshape(n, 16), [interp] * n, None, None)
        node = NodeDef("n", "", "n", "NODE", [Transform("matrix", "m", keys[0].reshape(16))], [])
        stacks.append(Stack(node, [(0, None, sampler)]))
    other = Stack(NodeDef("t", "", "t", "NODE", [Transform("translate", "t", np.zeros(3))], []),
                  [(0, 0, AnimSampler("x", np.array([0.0, 1.0]), np.array([[0.0], [2.0]]), ["LINEAR"] * 2, None, None))])
    baked: dict = {}
    bake_lone_matrices([*stacks, other], baked)
    assert stack_key(other) not in baked and len(baked) == 4
    for stack in stacks:
        got, want = baked[stack_key(stack)], bake_node(stack)
        assert got[4] == want[4] and got[5] == want[5] == 0
        for a, b in zip(got[:4], want[:4], strict=True):
            assert np.array_equal(a, b)
    assert baked[stack_key(stacks[1])][4] == "STEP" and baked[stack_key(stacks[0])][0].tolist() == [0.0]


def test_transforms_read_in_one_pass_as_element_by_element(monkeypatch: pytest.MonkeyPatch) -> None:
    """``Reader.floats_of`` (every transform element's numbers in one pass, an effect's colours and floats in one)
    gives the documents' nodes and effects the values ``Reader.floats`` element by element gives them, and the same
    first error: on random node trees and effects whose numbers are plain, with blanks of every kind, long runs (cut
    out of the document before expat reads it), too few or too many numbers, words that are not numbers,
    non-finite numbers, and instances naming external files."""
    import random

    from animkit.io.collada import document as d
    from animkit.io.collada import xmlsafe
    from animkit.io.collada.materials import COLOURED
    from animkit.io.collada.reader import Reader

    rng = random.Random(31)
    sizes = d.TRANSFORM_SIZES
    words = ["1", "-2.5", "+.5", "3e2", "0.000001", "12345678.87654321", "-0", "0." + "1234567890" * 5]
    odd = ["nan", "inf", "1e999", "x", "1,0", "0x10", "1.5.5", "\u00a02", "", "1e", "--1"]

    def text(kind: str) -> str:
        n = sizes[kind] + (rng.choice([-1, 1]) if rng.random() < 0.04 else 0)
        out = [rng.choice(words) if rng.random() < 0.97 else rng.choice(odd) for _ in range(max(n, 0))]
        sep = rng.choice([" ", "  ", "\n\t", "\r\n ", "\t"])
        return rng.choice(["", " ", "\n"]) + sep.join(out) + rng.choice(["", " ", "\n "])

    def node(depth: int) -> str:
        parts = [f'<{kind} sid="s">{text(kind)}</{kind}>' for kind in rng.choices(list(sizes), k=rng.randrange(4))]
        if rng.random() < 0.03:
            parts.append('<instance_node url="other.dae#n"/>')
        kids = "".join(node(depth + 1) for _ in range(rng.randrange(3))) if depth < 3 else ""
        return f'<node id="n{rng.randrange(10**6)}">{"".join(parts)}{kids}</node>'

    def outcome(data: bytes) -> object:
        """The nodes' transforms and the effects' numbers, or the error."""
        try:
            root, cut = xmlsafe.parse_document(data)
            doc = d.read_document(root, "t.dae", data, cut)
        except animkit.FormatError as err:
            return str(err)
        return ([(t.kind, t.sid, t.values.tolist()) for nd in doc.all_nodes for t in nd.transforms],
                [[None if v is None else np.asarray(v).tolist() for v in vars(e).values()] for e in doc.effects.values()])

    def effect(k: int) -> str:  # colours and floats of any count (a size None)
        kids = "".join(f'<{name}><{"float" if name in ("shininess", "transparency") else "color"}>{text("scale")}'
                       f'</{"float" if name in ("shininess", "transparency") else "color"}></{name}>'
                       for name in rng.sample(COLOURED, rng.randrange(len(COLOURED) + 1)))
        return f'<effect id="e{k}"><profile_COMMON><technique sid="t"><phong>{kids}</phong></technique></profile_COMMON></effect>'

    errors = 0
    for k in range(300):
        data = w.document(nodes="".join(node(0) for _ in range(rng.randrange(1, 4))), materials=(
            f"<library_effects>{''.join(effect(j) for j in range(rng.randrange(3)))}</library_effects>" if k % 2 else
            "")).encode()
        got = outcome(data)
        with monkeypatch.context() as m:
            m.setattr(Reader, "floats_of", lambda r, els, counts: [r.floats(e, c) for e, c in zip(els, counts, strict=True)])
            want = outcome(data)
        assert got == want
        errors += isinstance(got, str)
    assert 20 < errors < 280


def test_a_skin_of_a_missing_geometry_names_its_controller_line() -> None:
    doc = skinned_doc()
    assert 'source="#quad"' in doc
    text = doc.replace('source="#quad"', 'source="#ghost"', 1)
    err = bad(text)
    assert "<controller id='sk'> names <geometry id='ghost'>, which is not in the file" in str(err), err
    assert err.line == text[:text.index('<controller id="sk"')].count("\n") + 1


@pytest.mark.parametrize("native", [True, False])
def test_a_run_of_blanks_holds_no_numbers(native: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """An element whose text is blanks only (spaces, tabs, line ends) holds no numbers, as an empty one: NumPy's text
    parser, which reads what the compiled scan declines, read it as [-1.0] (floats) or [0] (indices)."""
    from xml.etree.ElementTree import Element

    from animkit.io.collada import reader

    if not native:
        monkeypatch.setattr(reader, "_numbers", lambda el, integer, hint=-1: None)
    r = reader.Reader(Element("COLLADA"), "x.dae")
    for text in ("", " ", "\n \t ", "\r\n"):
        el = Element("float_array")
        el.text = text
        floats, ints = r.floats(el), r.ints(el)
        assert floats.shape == (0,) and floats.dtype == np.float64 and ints.shape == (0,) and ints.dtype == np.int64
    el = Element("float_array")
    el.text = " 1.5 "
    assert r.floats(el).tolist() == [1.5] and r.floats(el, 1).tolist() == [1.5]
