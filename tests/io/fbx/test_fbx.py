"""FBX reader on hand-made files (tests/fbx_writer.py): binary 7400 / 7500, raw and zlib arrays, ASCII;
the Model transform against matrices multiplied out here; GlobalSettings; layer mappings; skins; blend
shapes; animation curves; hostile files."""

from __future__ import annotations

import struct
import warnings
import zlib

import numpy as np
import pytest

import animkit
import fbx_writer as fw
from animkit.errors import FormatError
from animkit.io.fbx import animation as fbx_animation
from animkit.io.fbx import from_bytes
from animkit.io.fbx.transform import euler_matrices
from animkit.io.report import FBXReport
from animkit.scene.transforms import compose

TICKS = 46186158000


def load(data: bytes, tmp_path=None, name: str = "model.fbx", **options) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return from_bytes(data, name if tmp_path is None else tmp_path / name, **options)


def model(oid: int, name: str, *props: tuple, kind: str = "Mesh") -> tuple:
    return fw.obj("Model", oid, name, kind, fw.props70(*props))


def cube_file(fmt: str = "binary", version: int = 7400, compress: bool = False, layers: tuple = (),
              props: tuple = (), settings: tuple = ()) -> bytes:
    nodes = fw.scene([model(10, "Box", *props), fw.cube_geometry(20, *layers)], [(10, 0), (20, 10)], settings, version)
    return fw.binary(nodes, version, compress) if fmt == "binary" else fw.ascii(nodes, version)


def world(scene: animkit.Scene, name: str) -> np.ndarray:
    frame = animkit.evaluate(scene, animkit.Animation("rest"), 0.0)
    return frame.node_world[scene.node_index(name)]


@pytest.mark.parametrize("fmt, version, compress", [("binary", 7400, False), ("binary", 7500, False),
                                                     ("binary", 7500, True), ("binary", 7400, True),
                                                     ("ascii", 7400, False)])
def test_cube_loads_the_same_in_every_encoding(fmt: str, version: int, compress: bool) -> None:
    scene = load(cube_file(fmt, version, compress))
    assert [n.name for n in scene.nodes] == ["RootNode", "Box"]
    (mesh,) = scene.meshes
    assert mesh.num_vertices == 8 and mesh.num_triangles == 12
    assert scene.nodes[1].mesh == 0
    np.testing.assert_allclose(mesh.positions.min(0), [-0.5] * 3)
    np.testing.assert_allclose(scene.nodes[0].scale, [0.01] * 3)  # UnitScaleFactor 1: centimetres
    p = mesh.positions[mesh.indices].astype(np.float64)
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    centre = p.mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", normal, centre) > 0)  # counter-clockwise: every face looks outwards
    info = scene.source
    assert isinstance(info, FBXReport) and info.version == version and info.binary == (fmt == "binary")


def _reference_local(t, r, s, pre, post, roff, rp, soff, sp, order) -> np.ndarray:
    """The Autodesk formula multiplied out with explicit matrices (one per factor)."""
    def tr(v):
        m = np.eye(4)
        m[:3, 3] = v
        return m

    def rot(deg, o=0):
        m = np.eye(4)
        m[:3, :3] = _euler(deg, o)
        return m

    sc = np.diag([*s, 1.0])
    return (tr(t) @ tr(roff) @ tr(rp) @ rot(pre) @ rot(r, order) @ np.linalg.inv(rot(post)) @ np.linalg.inv(tr(rp))
            @ tr(soff) @ tr(sp) @ sc @ np.linalg.inv(tr(sp)))


def _euler(deg, order: int) -> np.ndarray:
    """Rotation of Euler angles, order name = axes in the order applied (written independently of transform.py)."""
    rx, ry, rz = np.radians(deg)
    x = np.array([[1, 0, 0], [0, np.cos(rx), -np.sin(rx)], [0, np.sin(rx), np.cos(rx)]])
    y = np.array([[np.cos(ry), 0, np.sin(ry)], [0, 1, 0], [-np.sin(ry), 0, np.cos(ry)]])
    z = np.array([[np.cos(rz), -np.sin(rz), 0], [np.sin(rz), np.cos(rz), 0], [0, 0, 1]])
    m = {"X": x, "Y": y, "Z": z}
    name = ["XYZ", "XZY", "YZX", "YXZ", "ZXY", "ZYX"][order]
    return m[name[2]] @ m[name[1]] @ m[name[0]]


@pytest.mark.parametrize("order", range(6))
def test_euler_orders_match_independent_matrices(order: int) -> None:
    deg = np.array([30.0, -50.0, 70.0])
    np.testing.assert_allclose(euler_matrices(deg, order)[0], _euler(deg, order), atol=1e-12)


def test_full_transform_with_pivots_offsets_pre_post_rotation() -> None:
    vals = dict(t=[1.0, 2.0, 3.0], r=[10.0, 20.0, 30.0], s=[2.0, 0.5, 1.5], pre=[-90.0, 0.0, 0.0],
                post=[0.0, 45.0, 0.0], roff=[0.3, -0.2, 0.1], rp=[1.0, -1.0, 0.5], soff=[-0.4, 0.0, 0.2],
                sp=[0.5, 0.25, -1.0], order=4)
    props = (fw.P("Lcl Translation", "Lcl Translation", *vals["t"]), fw.P("Lcl Rotation", "Lcl Rotation", *vals["r"]),
             fw.P("Lcl Scaling", "Lcl Scaling", *vals["s"]), fw.P("PreRotation", "Vector3D", *vals["pre"]),
             fw.P("PostRotation", "Vector3D", *vals["post"]), fw.P("RotationOffset", "Vector3D", *vals["roff"]),
             fw.P("RotationPivot", "Vector3D", *vals["rp"]), fw.P("ScalingOffset", "Vector3D", *vals["soff"]),
             fw.P("ScalingPivot", "Vector3D", *vals["sp"]), fw.P("RotationOrder", "enum", 4),
             fw.P("RotationActive", "bool", 1))
    for fmt in ("binary", "ascii"):
        scene = load(cube_file(fmt, props=props))
        box = scene.nodes[1]
        np.testing.assert_allclose(compose(box.translation, box.rotation, box.scale), _reference_local(**vals),
                                   atol=1e-12)


def test_rotation_active_off_ignores_pre_rotation_and_order() -> None:
    props = (fw.P("Lcl Rotation", "Lcl Rotation", 10.0, 20.0, 30.0), fw.P("PreRotation", "Vector3D", 90.0, 0.0, 0.0),
             fw.P("RotationOrder", "enum", 5))
    box = load(cube_file(props=props)).nodes[1]
    np.testing.assert_allclose(compose(box.translation, box.rotation, box.scale)[:3, :3],
                               _euler([10.0, 20.0, 30.0], 0), atol=1e-12)


def test_geometric_transform_moves_the_geometry_not_the_children() -> None:
    geo = (fw.P("GeometricTranslation", "Vector3D", 5.0, 0.0, 0.0), fw.P("GeometricScaling", "Vector3D", -2.0, 1.0, 1.0))
    nodes = fw.scene([model(10, "Box", *geo), model(11, "Child", fw.P("Lcl Translation", "Lcl Translation", 0.0, 1.0, 0.0),
                                                        kind="Null"), fw.cube_geometry(20)],
                     [(10, 0), (11, 10), (20, 10)])
    scene = load(fw.binary(nodes))
    mesh = scene.meshes[0]
    np.testing.assert_allclose(mesh.positions.min(0), [4.0, -0.5, -0.5])
    np.testing.assert_allclose(mesh.positions.max(0), [6.0, 0.5, 0.5])
    np.testing.assert_allclose(scene.nodes[scene.node_index("Child")].translation, [0.0, 1.0, 0.0])
    p = mesh.positions[mesh.indices].astype(np.float64)  # the mirror reversed the winding back to outwards
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.einsum("ij,ij->i", normal, p.mean(axis=1) - [5.0, 0.0, 0.0]) > 0)


def test_global_settings_z_up_centimetres_become_y_up_metres() -> None:
    settings = (fw.P("UpAxis", "int", 2), fw.P("UpAxisSign", "int", 1), fw.P("FrontAxis", "int", 1),
                fw.P("FrontAxisSign", "int", -1), fw.P("CoordAxis", "int", 0), fw.P("CoordAxisSign", "int", 1),
                fw.P("UnitScaleFactor", "double", 2.54))
    scene = load(cube_file(settings=settings, props=(fw.P("Lcl Translation", "Lcl Translation", 1.0, 2.0, 3.0),)))
    expected = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]]) * 0.0254  # (x, y, z) -> (x, z, -y), inches
    np.testing.assert_allclose(world(scene, "RootNode")[:3, :3], expected, atol=1e-15)
    np.testing.assert_allclose(world(scene, "Box")[:3, 3], [0.0254, 0.0762, -0.0508], atol=1e-12)


def _layer(name: str, mapping: str, ref: str, *data: tuple) -> tuple:
    return (name, [0], [fw.field("MappingInformationType", mapping), fw.field("ReferenceInformationType", ref), *data])


def test_layer_mappings_split_vertices_and_materials() -> None:
    normals = _layer("LayerElementNormal", "ByVertice", "Direct",
                     fw.arr("Normals", np.repeat([[0.0, 0.0, 1.0]], 8, axis=0)))
    uvs = _layer("LayerElementUV", "ByPolygonVertex", "IndexToDirect", fw.arr("UV", [0, 0, 1, 0, 1, 1, 0, 1]),
                 fw.arr("UVIndex", [0, 1, 2, 3] * 6, "i4"))
    colors = _layer("LayerElementColor", "AllSame", "Direct", fw.arr("Colors", [1.0, 0.5, 0.25, 1.0]))
    mats = _layer("LayerElementMaterial", "ByPolygon", "IndexToDirect", fw.arr("Materials", [0, 0, 1, 1, 1, 1], "i4"))
    nodes = fw.scene([model(10, "Box"), fw.cube_geometry(20, normals, uvs, colors, mats),
                      fw.obj("Material", 30, "Red", "", fw.props70(fw.P("DiffuseColor", "Color", 1.0, 0.0, 0.0))),
                      fw.obj("Material", 31, "Blue", "", fw.props70(fw.P("DiffuseColor", "Color", 0.0, 0.0, 1.0)))],
                     [(10, 0), (20, 10), (30, 10), (31, 10)])
    for data in (fw.binary(nodes), fw.ascii(nodes)):
        scene = load(data)
        assert [m.num_triangles for m in scene.meshes] == [4, 8]
        assert [scene.materials[m.material].name for m in scene.meshes] == ["Red", "Blue"]
        assert [m.num_vertices for m in scene.meshes] == [8, 16]  # 2 faces x 4 corners; 4 faces sharing 16 corners
        red = scene.meshes[0]
        np.testing.assert_allclose(red.normals, np.repeat([[0.0, 0.0, 1.0]], 8, axis=0))
        np.testing.assert_allclose(red.colors, np.repeat([[1.0, 0.5, 0.25, 1.0]], 8, axis=0))
        assert sorted(map(tuple, np.unique(red.uvs, axis=0))) == [(0, 0), (0, 1), (1, 0), (1, 1)]
        part = scene.nodes[scene.nodes.index(next(n for n in scene.nodes if n.mesh == 1))]
        assert part.extras["kind"] == "fbx_mesh_part" and scene.nodes[part.parent].name == "Box"


def _curve(oid: int, times_s, values, flags: int = 4) -> tuple:
    return fw.obj("AnimationCurve", oid, "", "", fw.field("Default", 0.0),
                  fw.arr("KeyTime", np.round(np.asarray(times_s) * TICKS), "i8"), fw.arr("KeyValueFloat", values, "f4"),
                  fw.arr("KeyAttrFlags", [flags], "i4"), fw.arr("KeyAttrDataFloat", [0.0, 0.0, 0.0, 0.0], "f4"),
                  fw.arr("KeyAttrRefCount", [len(values)], "i4"))


def _animated(curves: list[tuple[str, str, tuple]], order: int = 0) -> bytes:
    """Box with curve nodes: (property, component, curve tuple)."""
    objs = [model(10, "Box", fw.P("RotationOrder", "enum", order), fw.P("RotationActive", "bool", 1)),
            fw.cube_geometry(20), fw.obj("AnimationStack", 100, "Take", "", fw.props70()),
            fw.obj("AnimationLayer", 101, "Base", "")]
    conns = [(10, 0), (20, 10), (101, 100)]
    nodes_by_prop: dict[str, int] = {}
    for k, (prop, comp, curve) in enumerate(curves):
        if prop not in nodes_by_prop:
            nodes_by_prop[prop] = 200 + len(nodes_by_prop)
            objs.append(fw.obj("AnimationCurveNode", nodes_by_prop[prop], prop[4], "", fw.props70()))
            conns += [(nodes_by_prop[prop], 101), (nodes_by_prop[prop], 10, prop)]
        cid = 300 + k
        objs.append((curve[0], [fw.L(cid), *curve[1][1:]], curve[2]))
        conns.append((cid, nodes_by_prop[prop], comp))
    return fw.binary(fw.scene(objs, conns))


def test_linear_translation_keys_are_kept_exactly() -> None:
    data = _animated([("Lcl Translation", "d|X", _curve(0, [0.0, 0.5, 2.0], [0.0, 10.0, -4.0])),
                      ("Lcl Translation", "d|Y", _curve(0, [0.0, 2.0], [1.0, 3.0]))])
    scene = load(data)
    (anim,) = scene.animations
    assert anim.name == "Take"
    (ch,) = [c for c in anim.channels if c.path == "translation"]
    smp = anim.samplers[ch.sampler]
    np.testing.assert_allclose(smp.times, [0.0, 0.5, 2.0], atol=1e-9)
    np.testing.assert_allclose(smp.values, [[0, 1, 0], [10, 1.5, 0], [-4, 3, 0]], atol=1e-5)
    assert smp.interpolation == "LINEAR" and {c.path for c in anim.channels} == {"translation"}


def test_constant_keys_become_step() -> None:
    scene = load(_animated([("Lcl Translation", "d|X", _curve(0, [0.0, 1.0, 2.0], [0.0, 5.0, 7.0], flags=2))]))
    smp = scene.animations[0].samplers[0]
    assert smp.interpolation == "STEP"
    np.testing.assert_allclose(smp.values[:, 0], [0.0, 5.0, 7.0])


@pytest.mark.parametrize("order", [0, 4])
def test_euler_curves_become_quaternions_within_tolerance(order: int) -> None:
    """X 0 -> 120 and Z 0 -> -200 degrees over one second, lerped as Euler angles in the model's order: the
    quaternion track matches the Euler rotation at 200 times between the keys within the stated tolerance."""
    data = _animated([("Lcl Rotation", "d|X", _curve(0, [0.0, 1.0], [0.0, 120.0])),
                      ("Lcl Rotation", "d|Z", _curve(0, [0.0, 1.0], [0.0, -200.0]))], order)
    scene = load(data, tolerance=1e-5)
    node = scene.node_index("Box")
    times = np.linspace(0.0, 1.0, 200)
    for t in times:
        pose = animkit.evaluate(scene, 0, float(t)).pose
        m = compose(pose.translation[node], pose.rotation[node], pose.scale[node])[:3, :3]
        np.testing.assert_allclose(m, _euler([120.0 * t, 0.0, -200.0 * t], order), atol=2e-5)
    assert scene.source.count("keys_added_by_resampling") > 0


def test_cubic_keys_follow_hermite_slopes() -> None:
    """One cubic segment 0 -> 1 over 1 s with slopes 0 and 0 (value per second): smoothstep 3u^2 - 2u^3."""
    curve = _curve(0, [0.0, 1.0], [0.0, 1.0], flags=8)
    data = _animated([("Lcl Translation", "d|X", curve)])
    scene = load(data, tolerance=1e-6)
    node = scene.node_index("Box")
    for u in (0.25, 0.5, 0.8):
        x = animkit.evaluate(scene, 0, u).pose.translation[node][0]
        assert x == pytest.approx(3 * u * u - 2 * u ** 3, abs=1e-5)


def _sloped_curve(times_s, values, slopes) -> tuple:
    """A cubic curve, one attribute a key: (right slope, next-left slope) per key, values per second."""
    k = len(values)
    data = np.concatenate([[a, b, 0.0, 0.0] for a, b in slopes])
    return fw.obj("AnimationCurve", 0, "", "", fw.field("Default", 0.0),
                  fw.arr("KeyTime", np.round(np.asarray(times_s) * TICKS), "i8"), fw.arr("KeyValueFloat", values, "f4"),
                  fw.arr("KeyAttrFlags", [8] * k, "i4"), fw.arr("KeyAttrDataFloat", data, "f4"),
                  fw.arr("KeyAttrRefCount", [1] * k, "i4"))


def _hermite(times, values, slopes, t: np.ndarray) -> np.ndarray:
    """The curve at ``t``, written out here: per segment p0 h00 + h m0 h10 + p1 h01 + h m1 h11."""
    out = np.empty_like(t)
    for j in range(len(times) - 1):
        at = (t >= times[j]) & (t <= times[j + 1])
        h = times[j + 1] - times[j]
        u = (t[at] - times[j]) / h
        out[at] = ((2 * u**3 - 3 * u**2 + 1) * values[j] + (u**3 - 2 * u**2 + u) * h * slopes[j][0]
                   + (-2 * u**3 + 3 * u**2) * values[j + 1] + (u**3 - u**2) * h * slopes[j][1])
    return out


@pytest.mark.parametrize("order", [0, 4])
def test_cubic_euler_curves_become_cubicspline_keys_within_tolerance(order: int, monkeypatch) -> None:
    """Cubic X (two turns and back) and Z curves with slopes, a cubic translation: CUBICSPLINE T R S keys whose
    played matrix (Hermite, quaternion normalised) is within the tolerance of the Euler truth at 1,001 times,
    with far fewer keys than the LINEAR bake needs for the same tolerance (measured: 98 against 2,557)."""
    times = [0.0, 0.4, 1.0, 1.5]
    x, x_slopes = [0.0, 300.0, 720.0, 0.0], [(900.0, 600.0), (800.0, 500.0), (0.0, -1000.0), (0.0, 0.0)]
    z, z_slopes = [0.0, -45.0, 10.0, 90.0], [(-200.0, 0.0), (50.0, 100.0), (100.0, 400.0), (0.0, 0.0)]
    tx, tx_slopes = [0.0, 2.0, -1.0, 0.5], [(5.0, 0.0), (-3.0, -4.0), (0.0, 2.0), (0.0, 0.0)]
    data = _animated([("Lcl Rotation", "d|X", _sloped_curve(times, x, x_slopes)),
                      ("Lcl Rotation", "d|Z", _sloped_curve(times, z, z_slopes)),
                      ("Lcl Translation", "d|X", _sloped_curve(times, tx, tx_slopes))], order)
    scene = load(data, tolerance=1e-5)
    (anim,) = scene.animations
    samplers = [anim.samplers[c.sampler] for c in anim.channels]
    assert {s.interpolation for s in samplers} == {"CUBICSPLINE"} and {c.path for c in anim.channels} == {
        "translation", "rotation"}
    node = scene.node_index("Box")
    t = np.linspace(0.0, 1.5, 1001)
    for ti, xi, zi, txi in zip(t, _hermite(times, x, x_slopes, t), _hermite(times, z, z_slopes, t),
                               _hermite(times, tx, tx_slopes, t), strict=True):
        pose = animkit.evaluate(scene, anim, float(ti)).pose
        m = compose(pose.translation[node], pose.rotation[node], pose.scale[node])
        np.testing.assert_allclose(m[:3, :3], _euler([xi, 0.0, zi], order), atol=1e-5)
        np.testing.assert_allclose(m[:3, 3], [txi, 0.0, 0.0], atol=1e-5 * 2.0)  # relative to the largest, 2
    keys = samplers[0].times.shape[0]
    monkeypatch.setattr(fbx_animation, "eligible", lambda modes: False)  # the LINEAR bake of the same curves
    linear = load(data, tolerance=1e-5).animations[0].samplers[0].times.shape[0]
    assert keys * 10 < linear


def test_cubicspline_tangents_are_the_quaternion_derivative() -> None:
    """X alone, 0 -> 180 degrees in one cubic segment of 1 s with slopes 90 and 270 degrees a second:
    q = (sin a/2, 0, 0, cos a/2), so the tangents at the ends are a'/2 (cos a/2, 0, 0, -sin a/2)."""
    data = _animated([("Lcl Rotation", "d|X", _sloped_curve([0.0, 1.0], [0.0, 180.0], [(90.0, 270.0), (0.0, 0.0)]))])
    (anim,) = load(data, tolerance=1e-5).animations
    (rot,) = [anim.samplers[c.sampler] for c in anim.channels if c.path == "rotation"]
    a = np.radians(np.array([0.0, 180.0]))
    rate = np.radians(np.array([90.0, 270.0])) / 2
    want = rate[:, None] * np.stack([np.cos(a / 2), 0 * a, 0 * a, -np.sin(a / 2)], axis=1)
    sign = np.sign(rot.values[[0, -1], 3] + rot.values[[0, -1], 0])[:, None]  # the key's hemisphere
    np.testing.assert_allclose(rot.out_tangents[0] * sign[0], want[0], atol=1e-5)  # one-sided differences: ~1e-6
    np.testing.assert_allclose(rot.in_tangents[-1] * sign[1], want[1], atol=1e-5)


def _skinned_nodes() -> list[tuple]:
    link = np.eye(4)
    link[:3, 3] = [0.0, 1.0, 0.0]
    cluster = fw.obj("Deformer", 41, "", "Cluster", fw.arr("Indexes", [0, 1, 2, 3], "i4"),
                     fw.arr("Weights", [1.0, 1.0, 0.5, 0.5]), fw.arr("TransformLink", link.T.reshape(-1)))
    return fw.scene([model(10, "Box", fw.P("Lcl Translation", "Lcl Translation", 0.0, 0.0, 2.0)),
                     model(11, "Bone", fw.P("Lcl Translation", "Lcl Translation", 0.0, 1.0, 0.0), kind="LimbNode"),
                     fw.cube_geometry(20), fw.obj("Deformer", 40, "", "Skin"), cluster],
                    [(10, 0), (11, 0), (20, 10), (40, 20), (41, 40), (11, 41)])


def test_skin_inverse_bind_and_rigid_vertices() -> None:
    """IBM = inv(TransformLink) @ global(mesh); control points 4..7 have no weight and follow the mesh node;
    weights 0.5 are normalised to 1 and their sums kept."""
    scene = load(fw.binary(_skinned_nodes()))
    (skin,) = scene.skins
    assert [scene.nodes[j].name for j in skin.joints] == ["Bone", "Box"]
    expected = np.eye(4)
    expected[:3, 3] = [0.0, -1.0, 2.0]
    np.testing.assert_allclose(skin.inverse_bind[0], expected)
    np.testing.assert_allclose(skin.inverse_bind[1], np.eye(4))
    mesh = scene.meshes[0]
    np.testing.assert_allclose(mesh.weights.sum(axis=1), 1.0)
    assert sorted(np.unique(mesh.extras["fbx_weight_sums"]).tolist()) == [0.0, 0.5, 1.0]  # 0: rigid
    frame = animkit.evaluate(scene, animkit.Animation("rest"), 0.0)  # at bind: every vertex where the mesh puts it
    rigid = frame.node_world[scene.node_index("Box")]
    np.testing.assert_allclose(frame.meshes[0].positions, mesh.positions @ rigid[:3, :3].T + rigid[:3, 3], atol=1e-6)


def test_blend_shape_with_deform_percent_animation() -> None:
    shape = fw.obj("Geometry", 52, "Up", "Shape", fw.arr("Indexes", [4, 5], "i4"), fw.arr("Vertices", [0, 0, 1, 0, 0, 2]))
    objs = [model(10, "Box"), fw.cube_geometry(20), fw.obj("Deformer", 50, "Morph", "BlendShape"),
            fw.obj("Deformer", 51, "Up", "BlendShapeChannel", fw.props70(fw.P("DeformPercent", "Number", 25.0))), shape,
            fw.obj("AnimationStack", 100, "Take", ""), fw.obj("AnimationLayer", 101, "Base", ""),
            fw.obj("AnimationCurveNode", 102, "DeformPercent", ""), _curve(103, [0.0, 1.0], [0.0, 100.0])]
    conns = [(10, 0), (20, 10), (50, 20), (51, 50), (52, 51), (101, 100), (102, 101), (102, 51, "DeformPercent"),
             (103, 102, "d|DeformPercent")]
    scene = load(fw.binary(fw.scene(objs, conns)))
    mesh = scene.meshes[0]
    assert mesh.target_names == ["Up"] and mesh.extras["default_weights"] == [0.25]
    deltas = mesh.morph_targets[0]
    assert np.count_nonzero(np.abs(deltas).sum(axis=1)) == 2 and deltas[:, 2].max() == pytest.approx(2.0)
    smp = scene.animations[0].samplers[0]
    assert scene.animations[0].channels[0].path == "weights"
    np.testing.assert_allclose(smp.values[:, 0], [0.0, 1.0])
    half = animkit.evaluate(scene, 0, 0.5).meshes[0].positions
    rest = animkit.evaluate(scene, animkit.Animation("rest"), 0.0).meshes[0].positions
    assert (half - rest)[:, 2].max() * 100 == pytest.approx(0.5 * 2.0 - 0.25 * 2.0, abs=1e-5)  # root: cm -> m


def test_embedded_texture_and_paths_stay_inside_the_folder(tmp_path) -> None:
    (tmp_path / "skin.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    outside = tmp_path.parent / "secret.png"
    video = fw.obj("Video", 61, "v", "Clip", fw.field("RelativeFilename", "..\\secret.png"),
                   fw.field("Content", b"\x89PNGdata"))
    objs = [model(10, "Box"), fw.cube_geometry(20), fw.obj("Material", 30, "M", ""),
            fw.obj("Texture", 60, "t", "", fw.field("RelativeFilename", "textures\\..\\..\\skin.png")), video]
    scene = load(fw.binary(fw.scene(objs, [(10, 0), (20, 10), (30, 10), (60, 30, "DiffuseColor"), (61, 60)])), tmp_path)
    mat = scene.materials[0]
    assert mat.textures["diffuse"] == "textures\\..\\..\\skin.png"
    assert mat.texture_paths["diffuse"] == str((tmp_path / "skin.png").resolve())
    assert str(outside) not in mat.texture_paths.values()
    assert mat.extras["embedded_textures"]["diffuse"]["data"] == b"\x89PNGdata"



@pytest.mark.parametrize(("content", "expected"), [
    (("iVBORw0KGgo=",), b"\x89PNG\r\n\x1a\n"),  # base64 text (ASCII FBX's form)
    (("iVBORw0KGgo=", b"\x00raw"), b"\x89PNG\r\n\x1a\n"),  # text then raw bytes: was a TypeError from str.join
    ((b"\x89PNGdata", "text"), b"\x89PNGdata"),  # raw bytes first: they are the image
], ids=["text", "text-then-raw", "raw-then-text"])
def test_embedded_texture_content_of_mixed_property_types(tmp_path, content, expected) -> None:
    video = fw.obj("Video", 61, "v", "Clip", fw.field("RelativeFilename", "skin.png"), fw.field("Content", *content))
    objs = [model(10, "Box"), fw.cube_geometry(20), fw.obj("Material", 30, "M", ""),
            fw.obj("Texture", 60, "t", "", fw.field("RelativeFilename", "skin.png")), video]
    scene = load(fw.binary(fw.scene(objs, [(10, 0), (20, 10), (30, 10), (60, 30, "DiffuseColor"), (61, 60)])), tmp_path)
    assert scene.materials[0].extras["embedded_textures"]["diffuse"]["data"] == expected


# -- hostile input -------------------------------------------------------------------------------------------


def test_every_truncation_is_a_format_error_or_a_smaller_scene() -> None:
    data = cube_file(compress=True)
    for cut in range(0, len(data), 7):
        try:
            load(data[:cut])
        except FormatError as err:
            assert err.path == "model.fbx" and (err.offset is not None or err.line is not None or cut < 40)



def test_bad_end_offset_names_its_byte() -> None:
    data = bytearray(cube_file())
    struct.pack_into("<I", data, 27, len(data) + 100)
    with pytest.raises(FormatError, match="end offset") as err:
        load(bytes(data))
    assert err.value.offset == 27


def _with_array(code: bytes, count: int, encoding: int, body: bytes) -> bytes:
    prop = code + struct.pack("<III", count, encoding, len(body)) + body
    name = b"Big"
    head = struct.pack("<IIIB", 27 + 13 + len(name) + len(prop), 1, len(prop), len(name))
    return b"Kaydara FBX Binary  \x00\x1a\x00" + struct.pack("<I", 7400) + head + name + prop + b"\0" * 13


def test_huge_array_counts_are_refused_before_allocating() -> None:
    with pytest.raises(FormatError, match="raw array") as err:
        load(_with_array(b"d", 0xFFFFFFFF, 0, b"\0" * 16))
    assert err.value.offset == 27 + 13 + 3 + 1


def test_zlib_bomb_is_refused_by_ratio_and_by_cap() -> None:
    bomb = zlib.compress(b"\0" * (64 << 20), 9)  # 64 MiB of zeros in about 64 kB
    with pytest.raises(FormatError, match="more than zlib can inflate"):
        load(_with_array(b"d", 0xFFFFFFFF // 8, 1, bomb))
    with pytest.raises(FormatError, match="max_inflated_bytes"):
        load(_with_array(b"d", (64 << 20) // 8, 1, bomb), max_inflated_bytes=1 << 20)
    with pytest.raises(FormatError, match="other than its declared"):
        load(_with_array(b"d", 1000, 1, zlib.compress(b"\0" * 80)))


def test_a_reader_error_inside_the_compiled_walk_reaches_the_caller() -> None:
    """An array the compiled walk leaves to the reader raises there; its FormatError must come out of the walk.
    (It once came out as SystemError, "returned NULL without setting an exception": the walk wrote the reader's
    budget back with the error pending, and where that attribute's entry had left CPython's type cache meanwhile,
    the lookup cleared the error.  The reader here fills the cache with other types' entries before it raises.)"""
    from animkit.io.fbx import binary

    if binary._fbxbin is None:
        pytest.skip("animkit.io.fbx._fbxbin is not built")

    class Evicting(binary._Reader):
        def array(self, code: str, pos: int, end: int) -> tuple:
            for i in range(20000):  # new types' lookups: entries that push the reader's out of the cache
                getattr(type(f"T{i}", (), {}), "budget", None)
            return super().array(code, pos, end)

    data = _with_array(b"d", 0xFFFFFFFF // 8, 1, zlib.compress(b"\0" * 4096))
    for _ in range(3):
        reader = Evicting(data, binary.Where("model.fbx", True), binary.DEFAULT_MAX_INFLATED)
        root = binary.FBXNode("", [], [], 0)
        with pytest.raises(FormatError, match="more than zlib can inflate"):
            binary._fbxbin.tree(data, False, binary.FBXNode, root, reader.array, np.frombuffer, binary._RAW_DTYPES)


def test_ascii_errors_name_the_line() -> None:
    good = cube_file("ascii").decode()
    with pytest.raises(FormatError, match="not closed") as err:
        load(good.rsplit("}", 1)[0].encode())
    assert err.value.line is not None
    bad = good.replace("Vertices: *24", "Vertices: *25")
    with pytest.raises(FormatError, match=r"declares \*25") as err:
        load(bad.encode())
    assert err.value.line == next(i for i, line in enumerate(bad.splitlines(), 1) if "Vertices:" in line)
    with pytest.raises(FormatError, match="stray character"):
        load(good.replace("Objects:  {", "Objects: @ {").replace("Objects: {", "Objects: @ {").encode())


def test_indices_past_the_control_points_are_format_errors() -> None:
    nodes = fw.scene([model(10, "Box"), fw.obj("Geometry", 20, "G", "Mesh", fw.arr("Vertices", [0.0] * 9),
                                                fw.arr("PolygonVertexIndex", [0, 1, ~5], "i4"))], [(10, 0), (20, 10)])
    with pytest.raises(FormatError, match="past the 3 vertices") as err:
        load(fw.binary(nodes))
    assert err.value.offset is not None


def test_registry_sniffs_both_encodings(tmp_path) -> None:
    for name, data in (("a.bin", cube_file()), ("b.txt", cube_file("ascii"))):
        (tmp_path / name).write_bytes(data)
        assert animkit.io.registry.detect(tmp_path / name).name == "fbx"
        assert animkit.load(tmp_path / name).meshes[0].num_triangles == 12


FBX61 = """; FBX 6.1.0 project file
; ----------------------------------------------------
FBXHeaderExtension:  {
	FBXHeaderVersion: 1003
	FBXVersion: 6100
}
Objects:  {
	Model: "Model::Tri", "Mesh" {
		Version: 232
		Properties60:  {
			Property: "Lcl Translation", "Lcl Translation", "A+",1,2,3
			Property: "Lcl Rotation", "Lcl Rotation", "A+",0,0,90
			Property: "Lcl Scaling", "Lcl Scaling", "A+",2,2,2
		}
		Vertices: 0,0,0,1,0,0,
			1,1,0,0,1,0
		PolygonVertexIndex: 0,1,2,-4
		LayerElementUV: 0 {
			Name: "map1"
			MappingInformationType: "ByPolygonVertex"
			ReferenceInformationType: "IndexToDirect"
			UV: 0,0,1,0,1,1,0,1
			UVIndex: 0,1,2,3
		}
	}
	Material: "Material::Red", "" {
		Properties60:  {
			Property: "DiffuseColor", "ColorRGB", "",1,0,0
		}
	}
	GlobalSettings:  {
		Version: 1000
		Properties60:  {
			Property: "UnitScaleFactor", "double", "",100
		}
	}
}
Connections:  {
	Connect: "OO", "Model::Tri", "Model::Scene"
	Connect: "OO", "Material::Red", "Model::Tri"
}
"""


def test_fbx_6_1_objects_by_name_properties60_and_connect() -> None:
    """6.1: objects keyed by name, the mesh inside its Model, Properties60, Connect links, plain number lists."""
    scene = load(FBX61.encode())
    assert scene.source.version == 6100
    assert [n.name for n in scene.nodes] == ["RootNode", "Tri"]
    np.testing.assert_allclose(scene.nodes[0].scale, [1.0] * 3)  # UnitScaleFactor 100: metres
    tri = scene.nodes[1]
    m = compose(tri.translation, tri.rotation, tri.scale)
    np.testing.assert_allclose(m[:3, 3], [1, 2, 3])
    np.testing.assert_allclose(m[:3, :3], [[0, -2, 0], [2, 0, 0], [0, 0, 2]], atol=1e-12)
    (mesh,) = scene.meshes
    assert mesh.num_triangles == 2 and scene.materials[mesh.material].name == "Red"
    np.testing.assert_allclose(scene.materials[0].base_color, [1, 0, 0, 1])
    np.testing.assert_allclose(mesh.uvs[np.argmax(mesh.positions.sum(axis=1))], [1, 0])  # (1, 1) with v flipped


def test_model_parent_cycle_is_a_format_error() -> None:
    nodes = fw.scene([model(10, "A"), model(11, "B")], [(10, 11), (11, 10)])
    with pytest.raises(FormatError, match="Model 'B' is its own ancestor") as err:
        load(fw.binary(nodes))
    assert err.value.offset is not None and err.value.offset > 0  # named by the Model's record (it was the file alone)


def test_influences_past_the_cap_keep_the_largest(monkeypatch) -> None:
    from animkit.io.fbx import meshes

    monkeypatch.setattr(meshes, "MAX_INFLUENCES", 2)
    objs = [model(10, "Box"), fw.cube_geometry(20), fw.obj("Deformer", 40, "", "Skin")]
    conns = [(10, 0), (20, 10), (40, 20)]
    for j, w in enumerate([0.1, 0.6, 0.3]):  # three bones on every control point
        objs += [model(11 + j, f"b{j}", kind="LimbNode"),
                 fw.obj("Deformer", 41 + j, "", "Cluster", fw.arr("Indexes", range(8), "i4"), fw.arr("Weights", [w] * 8))]
        conns += [(41 + j, 40), (11 + j, 41 + j)]
    scene = load(fw.binary(fw.scene(objs, conns)))
    mesh = scene.meshes[0]
    assert mesh.joints.shape[1] == 2
    np.testing.assert_allclose(mesh.weights[0], [2 / 3, 1 / 3])  # 0.6 and 0.3, normalised
    assert [scene.nodes[scene.skins[0].joints[j]].name for j in mesh.joints[0]] == ["b1", "b2"]
    assert scene.source.count("influences_dropped") == 8
    assert scene.source.to_json()["fbx"]["report"] == {"influences_dropped": 8}  # info --json's layout


def test_instanced_geometry_is_read_once_and_capped(monkeypatch) -> None:
    from animkit.io.fbx import convert

    objs = [fw.cube_geometry(20)] + [model(100 + i, f"m{i}") for i in range(5)]
    conns = [c for i in range(5) for c in ((100 + i, 0), (20, 100 + i))]
    data = fw.binary(fw.scene(objs, conns))
    scene = load(data)
    assert len(scene.meshes) == 5 and all(m.num_vertices == 8 for m in scene.meshes)
    monkeypatch.setattr(convert, "MAX_VERTICES", 30)
    with pytest.raises(FormatError, match="more than 30 vertices"):
        load(data)
