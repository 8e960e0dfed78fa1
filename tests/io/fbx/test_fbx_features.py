"""FBX features past the first layer of a 7.x stack: 6.x ``Takes`` (ASCII and binary), animation layers
blended by BlendMode / Weight / accumulation modes, and in-between blend shapes.  Every expected number is
worked out by hand in the test (files from tests/fbx_writer.py)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import animkit
import fbx_writer as fw
from animkit.errors import FormatError
from animkit.io.fbx import from_bytes, parse
from animkit.io.fbx.layers import euler_from_matrices
from animkit.io.fbx.takes import add_takes
from animkit.io.fbx.transform import euler_matrices
from animkit.scene.transforms import quat_to_matrix3
from helpers import corpus_dir

TICKS = 46186158000
C = fw.Char


def load(data: bytes, **options) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return from_bytes(data, "model.fbx", **options)


def pose_at(scene: animkit.Scene, t: float, name: str = "Tri") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = animkit.evaluate(scene, 0, t).pose
    i = scene.node_index(name)
    return p.translation[i], p.rotation[i], p.scale[i]


# -- 6.x Takes ------------------------------------------------------------------------------------------------


def _axis(name: str, default: float, keys: list, key_ver: int = 4005, count: int | None = None) -> tuple:
    n = sum(1 for k in keys if isinstance(k, C) and k in "LCU") if count is None else count
    return ("Channel", [name], [fw.field("Default", default), fw.field("KeyVer", key_ver), fw.field("KeyCount", n),
                                ("Key", list(keys), [])])


def _take61(t_axes: list[tuple], r_axes: list[tuple] = (), local: tuple[int, int] = (0, TICKS)) -> list[tuple]:
    """A 6.1 document: Model "Tri" at (1, 2, 3) under the scene root, and one Take "Walk" animating it."""
    model = ("Model", ["Tri\x00\x01Model", "Null"], [
        fw.field("Version", 232),
        ("Properties60", [], [("Property", ["Lcl Translation", "Lcl Translation", "A+", 1.0, 2.0, 3.0], [])])])
    channels = [("Channel", ["T"], [*t_axes, fw.field("LayerType", 1)])]
    if r_axes:
        channels.append(("Channel", ["R"], [*r_axes, fw.field("LayerType", 2)]))
    take = ("Take", ["Walk"], [fw.field("FileName", "Walk.tak"), fw.field("LocalTime", fw.L(local[0]), fw.L(local[1])),
                               ("Model", ["Tri\x00\x01Model"], [fw.field("Version", 1.1),
                                                                ("Channel", ["Transform"], channels)])])
    return [("FBXHeaderExtension", [], [fw.field("FBXHeaderVersion", 1003), fw.field("FBXVersion", 6100)]),
            ("Objects", [], [model]),
            ("Connections", [], [("Connect", ["OO", "Tri\x00\x01Model", "Scene\x00\x01Model"], [])]),
            ("Takes", [], [fw.field("Current", "Walk"), take])]


def _encodings(nodes: list[tuple]) -> list[bytes]:
    return [fw.ascii(nodes, 6100), fw.binary(nodes, 6100)]


H = TICKS // 2  # half a second in ticks

KEYS_X = [fw.L(0), 1.0, C("L"), fw.L(H), 5.0, C("C"), C("n"), fw.L(TICKS), 3.0, C("L")]
KEYS_Y = [fw.L(0), 0.0, C("U"), C("s"), 0.0, 0.0, C("n"), fw.L(TICKS), 1.0, C("U"), C("s"), 0.0, 0.0, C("n")]
KEYS_Z = [fw.L(0), 7.0, C("C"), C("s"), fw.L(H), 9.0, C("L")]


@pytest.mark.parametrize("encoding", [0, 1], ids=["ascii", "binary"])
def test_take_keys_linear_constant_and_cubic(encoding: int) -> None:
    """X: linear 1 -> 5 over 0.5 s, then C,n (holds the next key, 3); Y: U,s with slopes 0 (smoothstep 0 -> 1);
    Z: C,s holds 7 until 0.5 s, then 9; R.Z linear 90 -> 180 degrees."""
    nodes = _take61([_axis("X", 1.0, KEYS_X), _axis("Y", 2.0, KEYS_Y), _axis("Z", 3.0, KEYS_Z)],
                    [_axis("Z", 90.0, [fw.L(0), 90.0, C("L"), fw.L(TICKS), 180.0, C("L")])])
    scene = load(_encodings(nodes)[encoding])
    (anim,) = scene.animations
    assert anim.name == "Walk" and {c.path for c in anim.channels} == {"translation", "rotation"}
    assert scene.source.version == 6100 and scene.source.objects == 1
    for t, x, z in ((0.0, 1.0, 7.0), (0.25, 3.0, 7.0), (0.4999, 1.0 + 8.0 * 0.4999, 7.0), (0.6, 3.0, 9.0),
                    (1.0, 3.0, 9.0)):
        u = t
        tr, rot, _ = pose_at(scene, t)
        np.testing.assert_allclose(tr, [x, 3 * u * u - 2 * u ** 3, z], atol=2e-5)
        half = np.radians(90.0 + 90.0 * t) / 2
        np.testing.assert_allclose(np.abs(rot), [0, 0, np.sin(half), np.cos(half)], atol=2e-5)


def test_take_explicit_slopes_and_automatic_tangents() -> None:
    """U,s slopes 2 and -2 (value per second) over one second: Hermite 2u - 2u^2 ... ; U,a keys (0,0) (1,1) (2,3):
    the middle key's slope is (3 - 0) / 2 = 1.5 (within the clamp: 1 / (1/3) and 2 / (1/3)), the first key's 0."""
    keys_x = [fw.L(0), 0.0, C("U"), C("s"), 2.0, -2.0, C("n"), fw.L(TICKS), 0.0, C("L")]
    keys_y = [fw.L(0), 0.0, C("U"), C("a"), C("n"), fw.L(TICKS), 1.0, C("U"), C("a"), C("n"),
              fw.L(2 * TICKS), 3.0, C("L")]
    keys_z = [fw.L(0), 0.0, C("U"), C("a"), C("n"), fw.L(TICKS), 1.0, C("U"), C("a"), C("n"),
              fw.L(2 * TICKS), 0.0, C("U"), C("a"), C("n")]  # an extremum: clamped flat
    nodes = _take61([_axis("X", 0.0, keys_x), _axis("Y", 0.0, keys_y), _axis("Z", 0.0, keys_z)],
                    local=(0, 2 * TICKS))
    for data in _encodings(nodes):
        scene = load(data, tolerance=1e-7)
        for u in (0.25, 0.5, 0.75):
            h00, h10, h01, h11 = 2 * u ** 3 - 3 * u * u + 1, u ** 3 - 2 * u * u + u, 3 * u * u - 2 * u ** 3, u ** 3 - u * u
            tr, _, _ = pose_at(scene, u)
            assert tr[0] == pytest.approx(h10 * 2.0 + h11 * -2.0, abs=1e-5)
            assert tr[1] == pytest.approx(h01 * 1.0 + h11 * 1.5, abs=1e-5)  # m0 = 0, m1 = 1.5 * 1 s
            assert tr[2] == pytest.approx(h01 * 1.0, abs=1e-5)  # both slopes 0
            tr2, _, _ = pose_at(scene, 1.0 + u)
            assert tr2[1] == pytest.approx(h00 * 1.0 + h10 * 1.5 + h01 * 3.0, abs=1e-5)  # into a linear key: m1 0
            assert tr2[2] == pytest.approx(h00 * 1.0, abs=1e-5)


def test_take_local_time_window_and_old_key_versions() -> None:
    """LocalTime 0.5 s .. 1 s: keys outside are cut and the start moved to 0; KeyVer 4003 constants have no letter."""
    keys = [fw.L(0), 0.0, C("L"), fw.L(TICKS), 10.0, C("C"), fw.L(2 * TICKS), 4.0, C("L")]
    scene = load(fw.ascii(_take61([_axis("X", 0.0, keys, key_ver=4003)], local=(H, 2 * TICKS)), 6100))
    anim = scene.animations[0]
    assert anim.extras["fbx_start_seconds"] == pytest.approx(0.5)
    assert pose_at(scene, 0.0)[0][0] == pytest.approx(5.0, abs=1e-5)
    assert pose_at(scene, 0.75)[0][0] == pytest.approx(10.0, abs=1e-5)  # 1.25 s: held at 10
    assert anim.duration == pytest.approx(1.5, abs=1e-6)


@pytest.mark.parametrize("keys, match", [
    ([fw.L(0), 0.0, C("L"), fw.L(TICKS), 1.0, C("L")], "KeyCount 3"),
    ([fw.L(0), 0.0, C("U"), C("z"), fw.L(TICKS), 1.0, C("L")], "slope mode"),
    ([fw.L(0), 0.0, C("U"), C("s"), 1.0, C("n"), fw.L(TICKS), 1.0, C("L")], "does not fit"),
    ([fw.L(0), 0.0, C("C"), fw.L(TICKS), 1.0, C("L")], "constant key"),
    ([0.5, fw.L(0), 0.0, C("L")], "does not start"),
    ([float("inf"), 0.0, C("L"), fw.L(TICKS), 1.0, C("L")], "finite number of ticks|inf. is neither"),
])
def test_take_key_lists_that_do_not_decode_are_format_errors(keys: list, match: str) -> None:
    count = 3 if match == "KeyCount 3" else None
    for encoding, data in enumerate(_encodings(_take61([_axis("X", 0.0, keys, count=count)]))):
        with pytest.raises(FormatError, match=match) as err:
            load(data)
        assert (err.value.offset if encoding else err.value.line) is not None


def test_7x_takes_section_is_not_read_as_animation() -> None:
    """7.x files keep a Takes section of names and times only; their stacks are the AnimationStack objects."""
    nodes = fw.scene([fw.obj("Model", 10, "Box", "Null")], [(10, 0)])
    nodes.append(("Takes", [], [("Take", ["Take 001"], [fw.field("LocalTime", fw.L(0), fw.L(TICKS))])]))
    assert load(fw.binary(nodes)).animations == []
    doc = parse(fw.binary(nodes))  # the Take alone would give no clip anyway: add_takes must not read it
    assert add_takes(doc) == 0 and not any(o.cls == "AnimationStack" for o in doc.objects.values())


# -- animation layers ----------------------------------------------------------------------------------------


def _curve(oid: int, times_s: list[float], values: list[float]) -> tuple:
    k = len(values)
    return fw.obj("AnimationCurve", oid, "", "", fw.field("Default", 0.0),
                  fw.arr("KeyTime", np.round(np.asarray(times_s) * TICKS), "i8"), fw.arr("KeyValueFloat", values, "f4"),
                  fw.arr("KeyAttrFlags", [4], "i4"), fw.arr("KeyAttrDataFloat", [0.0] * 4, "f4"),
                  fw.arr("KeyAttrRefCount", [k], "i4"))


def _layered(layers: list[tuple[tuple, list[tuple]]], model_props: tuple = (), ascii: bool = False) -> bytes:
    """Model "Box" and one stack; each layer is (Properties70 entries, [(property, component, times, values)]);
    a property "Weight" animates the layer's weight.  Curve nodes carry d|X d|Y d|Z = 0 (1 for scaling)."""
    objs = [fw.obj("Model", 10, "Box", "Null", fw.props70(*model_props)), fw.obj("AnimationStack", 100, "Take", "")]
    conns: list[tuple] = [(10, 0)]
    oid = 1000
    for k, (props, curves) in enumerate(layers):
        lid = 200 + k
        objs.append(fw.obj("AnimationLayer", lid, f"L{k}", "", fw.props70(*props)))
        conns.append((lid, 100))
        nodes: dict[str, int] = {}
        for prop, comp, times, values in curves:
            if prop not in nodes:
                oid += 1
                nodes[prop] = oid
                d = 1.0 if prop == "Lcl Scaling" else 0.0
                statics = [fw.P(f"d|{prop}", "Number", 100.0)] if prop == "Weight" else \
                    [fw.P(f"d|{c}", "Number", d) for c in "XYZ"]
                objs.append(fw.obj("AnimationCurveNode", oid, prop, "", fw.props70(*statics)))
                conns += [(oid, lid), (oid, lid if prop == "Weight" else 10, prop)]
            oid += 1
            objs.append(_curve(oid, times, values))
            conns.append((oid, nodes[prop], f"d|{comp}"))
    nodes_ = fw.scene(objs, conns)
    return fw.ascii(nodes_) if ascii else fw.binary(nodes_)


def P(name: str, value: float) -> tuple:
    return fw.P(name, "Number" if name == "Weight" else "enum", value)


def test_layers_additive_passthrough_and_override_translation() -> None:
    """Base: x 0 -> 10 over 1 s.  Additive at 50 %: x += 0.5 * 4, y += 0.5 * 2.  Passthrough at 25 %:
    z = 0.75 * 0 + 0.25 * 8.  Override at 10 % on y: y = 7 (an override ignores its weight, as ufbx)."""
    base = ((), [("Lcl Translation", "X", [0.0, 1.0], [0.0, 10.0])])
    add = ((P("BlendMode", 0), P("Weight", 50.0)), [("Lcl Translation", "X", [0.0, 1.0], [4.0, 4.0]),
                                                     ("Lcl Translation", "Y", [0.0, 1.0], [2.0, 2.0])])
    through = ((P("BlendMode", 2), P("Weight", 25.0)), [("Lcl Translation", "Z", [0.0, 1.0], [8.0, 8.0])])
    for ascii_ in (False, True):
        scene = load(_layered([base, add, through], ascii=ascii_))
        for t in (0.0, 0.3, 1.0):
            # the passthrough layer's x and y are its curve node's 0: x, y = 0.75 r + 0.25 * 0
            np.testing.assert_allclose(pose_at(scene, t, "Box")[0], [0.75 * (10 * t + 2), 0.75 * 1.0, 2.0], atol=1e-4)
        assert scene.source.count("layers_dropped") == 0
    over = ((P("BlendMode", 1), P("Weight", 10.0)), [("Lcl Translation", "Y", [0.0, 1.0], [7.0, 7.0])])
    scene = load(_layered([base, add, over]))
    np.testing.assert_allclose(pose_at(scene, 0.5, "Box")[0], [0.0, 7.0, 0.0], atol=1e-4)  # d|X d|Z = 0 too


def test_layer_weight_curve_scales_an_additive_layer() -> None:
    """Weight 0 -> 100 % over 1 s on an additive x = 4: x = 10 t + 4 t (the static Weight 30 is not used)."""
    base = ((), [("Lcl Translation", "X", [0.0, 1.0], [0.0, 10.0])])
    add = ((P("Weight", 30.0),), [("Lcl Translation", "X", [0.0, 1.0], [4.0, 4.0]), ("Weight", "Weight", [0.0, 1.0],
                                                                                     [0.0, 100.0])])
    scene = load(_layered([base, add]))
    for t in (0.0, 0.25, 0.5, 1.0):
        assert pose_at(scene, t, "Box")[0][0] == pytest.approx(14.0 * t, abs=1e-4)


def _rz(deg: float) -> np.ndarray:
    return euler_matrices(np.array([[0.0, 0.0, deg]]))[0]


def _rx(deg: float) -> np.ndarray:
    return euler_matrices(np.array([[deg, 0.0, 0.0]]))[0]


@pytest.mark.parametrize("accumulate", [0, 1])
def test_layer_rotation_by_layer_composes_quaternions_by_channel_adds_angles(accumulate: int) -> None:
    """Base: rotation x 90.  Additive z 90 at weight w: by layer (mode 0) R = Rx(90) Rz(90 w) (q_base * slerp(1, q, w));
    by channel (mode 1) the Euler angles add: (90, 0, 90 w), so R = Rz(90 w) Rx(90) in XYZ order."""
    base = ((), [("Lcl Rotation", "X", [0.0, 1.0], [90.0, 90.0])])
    add = ((P("RotationAccumulationMode", accumulate), P("Weight", 50.0)),
           [("Lcl Rotation", "Z", [0.0, 1.0], [90.0, 90.0])])
    scene = load(_layered([base, add]))
    _, q, _ = pose_at(scene, 0.5, "Box")
    got = quat_to_matrix3(q)
    want = _rx(90) @ _rz(45) if accumulate == 0 else _rz(45) @ _rx(90)
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert not np.allclose(_rx(90) @ _rz(45), _rz(45) @ _rx(90), atol=1e-3)


def test_layer_passthrough_rotation_slerps_in_the_model_order() -> None:
    """Passthrough at 25 % from Rz(0) toward Rz(80) by layer: Rz(20); the Model's order ZXY changes nothing here."""
    base = ((), [("Lcl Rotation", "Z", [0.0, 1.0], [0.0, 0.0])])
    through = ((P("BlendMode", 2), P("Weight", 25.0)), [("Lcl Rotation", "Z", [0.0, 1.0], [80.0, 80.0])])
    scene = load(_layered([base, through], (fw.P("RotationOrder", "enum", 4), fw.P("RotationActive", "bool", 1))))
    np.testing.assert_allclose(quat_to_matrix3(pose_at(scene, 0.5, "Box")[1]), _rz(20), atol=1e-5)


@pytest.mark.parametrize("accumulate, want", [(0, 2.0 * 9.0 ** 0.5), (1, 2.0 + 0.5 * 9.0)])
def test_layer_scale_multiplies_with_weight_as_exponent_or_adds(accumulate: int, want: float) -> None:
    """Base scale x 2; additive x = 9 at 50 %: multiply 2 * 9^0.5 = 6, add 2 + 4.5 = 6.5.  y has no curve in
    the layer: its curve node's 1 (multiply: 2 * 1; add: 2 + 0.5 * 1)."""
    base = ((), [("Lcl Scaling", "X", [0.0, 1.0], [2.0, 2.0]), ("Lcl Scaling", "Y", [0.0, 1.0], [2.0, 2.0])])
    add = ((P("ScaleAccumulationMode", accumulate), P("Weight", 50.0)), [("Lcl Scaling", "X", [0.0, 1.0], [9.0, 9.0])])
    scene = load(_layered([base, add]))
    s = pose_at(scene, 0.5, "Box")[2]
    assert s[0] == pytest.approx(want, abs=1e-4)
    assert s[1] == pytest.approx(2.0 if accumulate == 0 else 2.5, abs=1e-4)


def test_euler_from_matrices_inverts_every_order() -> None:
    rng = np.random.default_rng(3)
    angles = rng.uniform(-170, 170, (50, 3))
    angles[:, 1] = rng.uniform(-80, 80, 50)
    for order in range(6):
        m = euler_matrices(angles, order)
        back = euler_from_matrices(m, order)
        np.testing.assert_allclose(euler_matrices(back, order), m, atol=1e-9)
    lock = euler_matrices(np.array([[30.0, 90.0, 10.0]]), 0)
    np.testing.assert_allclose(euler_matrices(euler_from_matrices(lock, 0), 0), lock, atol=1e-9)


# -- in-between blend shapes -----------------------------------------------------------------------------------

CORNER4 = np.array([-0.5, -0.5, 0.5])  # cube_geometry's control point 4


def _inbetween_file(percent: float, animated: list[tuple[tuple, list]] = (), full: tuple = (100.0, 50.0),
                    shapes: tuple = (53, 52)) -> bytes:
    """Cube "Box" with channel "Lift": shapes Full (53, moving control point 4 up by 4) and Half (52, by 1),
    connected in the order ``shapes`` with FullWeights ``full`` in that order (so Half at 50 %, Full at 100 %).
    ``animated``: layers as in ``_layered`` whose curves are DeformPercent."""
    shape_objs = [fw.obj("Geometry", 52, "Half", "Shape", fw.arr("Indexes", [4], "i4"), fw.arr("Vertices", [0, 0, 1.0])),
                  fw.obj("Geometry", 53, "Full", "Shape", fw.arr("Indexes", [4], "i4"), fw.arr("Vertices", [0, 0, 4.0]))]
    objs = [fw.obj("Model", 10, "Box", "Mesh", fw.props70()), fw.cube_geometry(20),
            fw.obj("Deformer", 50, "Morph", "BlendShape"),
            fw.obj("Deformer", 51, "Lift", "BlendShapeChannel", fw.props70(fw.P("DeformPercent", "Number", percent)),
                   fw.arr("FullWeights", list(full))), *shape_objs]
    conns: list[tuple] = [(10, 0), (20, 10), (50, 20), (51, 50), *((sid, 51) for sid in shapes)]
    if animated:
        objs.append(fw.obj("AnimationStack", 100, "Take", ""))
        oid = 1000
        for k, (props, curves) in enumerate(animated):
            lid = 200 + k
            objs.append(fw.obj("AnimationLayer", lid, f"L{k}", "", fw.props70(*props)))
            conns.append((lid, 100))
            for times, values in curves:
                objs += [fw.obj("AnimationCurveNode", oid, "DeformPercent", "",
                                fw.props70(fw.P("d|DeformPercent", "Number", 0.0))), _curve(oid + 1, times, values)]
                conns += [(oid, lid), (oid, 51, "DeformPercent"), (oid + 1, oid, "d|DeformPercent")]
                oid += 2
    return fw.binary(fw.scene(objs, conns))


def _lift(scene: animkit.Scene, anim: int | animkit.Animation, t: float) -> float:
    """How far (file units) control point 4 has moved up at clip time ``t`` (the root scales cm to m)."""
    frame = animkit.evaluate(scene, anim, t)
    mesh = scene.meshes[0]
    at4 = np.all(np.isclose(mesh.positions, CORNER4), axis=1)
    assert at4.any()
    rest = mesh.positions[at4] * 0.01
    moved = frame.meshes[0].positions[at4] - rest
    np.testing.assert_allclose(moved[:, :2], 0.0, atol=1e-9)
    np.testing.assert_allclose(moved[:, 2], moved[0, 2], atol=1e-12)
    others = ~at4
    np.testing.assert_allclose(frame.meshes[0].positions[others], mesh.positions[others] * 0.01, atol=1e-12)
    return float(moved[0, 2]) * 100.0


@pytest.mark.parametrize("percent, lift", [(0.0, 0.0), (25.0, 0.5), (50.0, 1.0), (75.0, 2.5), (100.0, 4.0),
                                           (120.0, -0.4 * 1.0 + 1.4 * 4.0), (-10.0, -0.2)])
def test_inbetween_shapes_blend_piecewise_linearly(percent: float, lift: float) -> None:
    """Shapes at 50 % (lift 1) and 100 % (lift 4): below 50 the base blends to Half (p / 50), between the two
    Half -> Full linearly, past 100 the last segment extends (120: t = 1.4), below 0 the first one (-10: -0.2)."""
    scene = load(_inbetween_file(percent))
    mesh = scene.meshes[0]
    assert mesh.target_names == ["Lift@50", "Lift@100"]
    rest = animkit.Animation("rest")
    assert _lift(scene, rest, 0.0) == pytest.approx(lift, abs=1e-6)  # float32 positions
    assert scene.source.count("inbetween_shapes_dropped") == 0


def test_inbetween_weights_follow_an_animated_percent_exactly() -> None:
    """DeformPercent 0 -> 100 over 1 s: the weight tracks get a key where the percent passes 50 (0.5 s), so the
    glTF lerp between keys is the FBX blend at every time: lift = 2 t below 0.5 s, 1 + 6 (t - 0.5) above."""
    scene = load(_inbetween_file(0.0, [((), [([0.0, 1.0], [0.0, 100.0])])]))
    (anim,) = scene.animations
    (ch,) = anim.channels
    smp = anim.samplers[ch.sampler]
    np.testing.assert_allclose(smp.times, [0.0, 0.5, 1.0], atol=1e-7)
    np.testing.assert_allclose(smp.values, [[0, 0], [1, 0], [0, 1]], atol=1e-6)
    for t in (0.1, 0.3, 0.5, 0.6, 0.9):
        want = 2 * t if t <= 0.5 else 1 + 6 * (t - 0.5)
        assert _lift(scene, 0, t) == pytest.approx(want, abs=1e-5)


def test_inbetweens_with_a_blended_percent_layer() -> None:
    """Base percent 0 -> 100, additive layer 20 at weight 50 %: p = 100 t + 10, passing 50 at t = 0.4."""
    layers = [((), [([0.0, 1.0], [0.0, 100.0])]), ((P("Weight", 50.0),), [([0.0, 1.0], [20.0, 20.0])])]
    scene = load(_inbetween_file(0.0, layers))
    for t in (0.2, 0.4, 0.7):
        p = 100 * t + 10
        want = p / 50 if p <= 50 else 1 + 3 * (p - 50) / 50
        assert _lift(scene, 0, t) == pytest.approx(want, abs=1e-5)


def test_single_shape_keeps_its_full_weight_and_repeats_are_dropped() -> None:
    """One shape (Full) at FullWeights 50: weight p / 50.  Full and Half both at 50: Half, the repeat, is dropped."""
    for full, shapes, dropped in (((50.0,), (53,), 0), ((50.0, 50.0), (53, 52), 1)):
        scene = load(_inbetween_file(25.0, full=full, shapes=shapes))
        assert scene.meshes[0].target_names == ["Lift"]
        assert scene.source.count("inbetween_shapes_dropped") == dropped
        assert _lift(scene, animkit.Animation("rest"), 0.0) == pytest.approx(25.0 / 50.0 * 4.0, abs=1e-6)


def test_features_export_validator_clean_and_play_the_same_in_three_js(tmp_path) -> None:
    """A 6.x take, a layered stack and animated in-betweens, each written as .glb: the Khronos validator reports
    nothing and three.js plays the same vertex and node positions as animkit (within 1e-4 of the diagonal)."""
    from test_gltf_js import TOLERANCE, assert_valid, convert, playback_error

    take = _take61([_axis("X", 1.0, KEYS_X), _axis("Y", 2.0, KEYS_Y), _axis("Z", 3.0, KEYS_Z)],
                   [_axis("Z", 90.0, [fw.L(0), 90.0, C("L"), fw.L(TICKS), 180.0, C("L")])])
    layered = _layered([((), [("Lcl Rotation", "X", [0.0, 1.0], [0.0, 90.0])]),
                        ((P("Weight", 50.0),), [("Lcl Rotation", "Z", [0.0, 1.0], [90.0, 0.0]),
                                                ("Lcl Scaling", "Y", [0.0, 1.0], [1.0, 3.0])])])
    morph = _inbetween_file(0.0, [((), [([0.0, 1.0], [0.0, 120.0])])])
    for name, data in (("take", fw.binary(take, 6100)), ("layers", layered), ("inbetween", morph)):
        scene = load(data)
        glb = tmp_path / f"{name}.glb"
        report = convert(scene, glb)
        assert_valid(glb)
        result = playback_error(scene, glb, report)
        assert result["worst"] < TOLERANCE and result["worst_node"] < TOLERANCE, (name, result)


def test_too_many_layers_is_a_format_error(monkeypatch) -> None:
    from animkit.io.fbx import animation

    monkeypatch.setattr(animation, "MAX_LAYERS", 2)
    layer = ((), [("Lcl Translation", "X", [0.0, 1.0], [0.0, 1.0])])
    assert load(_layered([layer, layer])).animations
    with pytest.raises(FormatError, match="3 layers, more than 2") as err:
        load(_layered([layer, layer, layer]))
    assert err.value.offset is not None


def test_take_keys_agree_with_blender_at_every_key(tmp_path) -> None:
    """Blender 5's FBX importer (ufbx inside) reads the 6.1 take, ASCII and binary, into an action keyed at the
    union of the key times, linear between (so only the key times compare).  Its location is the FBX
    translation in metres (x 0.01) and its rotation_euler z the FBX rotation z; animkit's local pose must give
    the same values there.  Runs when ANIMKIT_BPY_PYTHON names a Python with bpy >= 4.5; skips otherwise."""
    import json
    import os
    import subprocess
    from pathlib import Path

    python = os.environ.get("ANIMKIT_BPY_PYTHON")
    if not python:
        pytest.skip("set ANIMKIT_BPY_PYTHON to a Python with bpy installed to compare with Blender's importer")
    nodes = _take61([_axis("X", 1.0, KEYS_X), _axis("Y", 2.0, KEYS_Y), _axis("Z", 3.0, KEYS_Z)],
                    [_axis("Z", 90.0, [fw.L(0), 90.0, C("L"), fw.L(TICKS), 180.0, C("L")])])
    paths = []
    for name, data in zip(("take_ascii.fbx", "take_binary.fbx"), _encodings(nodes), strict=True):
        paths.append(tmp_path / name)
        paths[-1].write_bytes(data)
    script = Path(__file__).with_name("blender_fbx_dump.py")
    run = subprocess.run([python, str(script), "--anim", *map(str, paths)], capture_output=True, text=True,
                         timeout=600, check=False)
    line = next((x for x in run.stdout.splitlines() if x.startswith("JSON")), None)
    assert line is not None, run.stderr[-2000:]
    for path, objects in json.loads(line[4:]).items():
        assert "error" not in objects, objects
        scene = load(Path(path).read_bytes())
        tri = objects["Tri"]
        checked = 0
        for data_path, index, keys in tri["fcurves"]:
            if data_path not in ("location", "rotation_euler") or (data_path == "rotation_euler" and index != 2):
                continue
            for frame, value in keys:
                t = (frame - 1.0) / tri["fps"]
                tr, rot, _ = pose_at(scene, t)
                if data_path == "location":
                    assert tr[index] * 0.01 == pytest.approx(value, abs=1e-6), (path, data_path, index, frame)
                else:
                    angle = 2 * np.degrees(np.arctan2(rot[2], rot[3]))
                    assert angle == pytest.approx(np.degrees(value), abs=1e-4), (path, frame)
                checked += 1
        assert checked == 12  # 3 key times x (x, y, z, rotation z)


def test_layered_morph_refinement_keeps_bake_nodes_key_cap() -> None:
    """A fast percentage curve under a cubic layer stops refining at max(MAX_KEYS, 16 x its keys), as node tracks
    do (it grew 101 keys to 22,961), and keeps refining where the cap allows: within tolerance on a gentle curve."""
    from animkit.io.collada.animation import MAX_KEYS
    from animkit.io.fbx.layers import refine

    times = np.linspace(0.0, 1.0, 101)
    fast = refine(times, lambda t: 100.0 * np.sin(40 * np.pi * t), 1e-5 * 100.0)
    assert times.shape[0] < fast.shape[0] <= MAX_KEYS
    gentle = refine(np.array([0.0, 1.0]), lambda t: np.sin(np.pi * t), 1e-3)
    probe = np.linspace(0.0, 1.0, 1001)
    assert 10 < gentle.shape[0] < 200
    assert np.abs(np.interp(probe, gentle, np.sin(np.pi * gentle)) - np.sin(np.pi * probe)).max() < 2e-3


# -- animated properties with no glTF target -------------------------------------------------------------------


def test_channels_with_no_gltf_target_are_reported_by_name() -> None:
    """7.x: a Visibility curve node on the Model is named in channels_dropped (a layer's animated Weight is not: the
    layer reads it); 6.x: a keyed Visibility channel beside Transform and a keyed channel inside Transform other than
    T / R / S are named too, and unkeyed ones are not."""
    base = ((), [("Lcl Translation", "X", [0.0, 1.0], [0.0, 10.0]), ("Visibility", "Visibility", [0.0, 1.0], [1.0, 0.0])])
    add = ((P("Weight", 30.0),), [("Lcl Translation", "X", [0.0, 1.0], [4.0, 4.0]),
                                  ("Weight", "Weight", [0.0, 1.0], [0.0, 100.0])])
    for ascii_ in (False, True):
        scene = load(_layered([base, add], ascii=ascii_))
        (change,) = [c for c in scene.source.changes if c.what == "channels_dropped"]
        assert change.names == ("Box.Visibility",) and change.count == 1 and change.action == "dropped"
        np.testing.assert_allclose(pose_at(scene, 1.0, "Box")[0], [14.0, 0.0, 0.0], atol=1e-4)  # the rest plays
    assert load(_layered([((), [("Lcl Translation", "X", [0.0, 1.0], [0.0, 10.0])])])).source.count("channels_dropped") == 0

    nodes = _take61([_axis("X", 1.0, KEYS_X)])
    model = nodes[3][2][1][2][2]  # Takes > Take "Walk" > Model "Tri"
    keyed = [fw.L(0), 1.0, C("L"), fw.L(TICKS), 0.0, C("L")]
    model[2].append(("Channel", ["Visibility"], [fw.field("Default", 1.0), fw.field("KeyVer", 4005),
                                                 fw.field("KeyCount", 2), ("Key", keyed, [])]))
    model[2].append(("Channel", ["Unkeyed"], [fw.field("Default", 1.0)]))
    transform = model[2][1]
    transform[2].append(("Channel", ["Q"], [_axis("X", 0.0, keyed)]))
    for data in _encodings(nodes):
        scene = load(data)
        (change,) = [c for c in scene.source.changes if c.what == "channels_dropped"]
        assert change.names == ("Tri.Visibility", "Tri.Transform.Q")
        tr, _, _ = pose_at(scene, 0.25)
        np.testing.assert_allclose(tr, [3.0, 2.0, 3.0], atol=2e-5)  # the T channel still plays


# -- weighted tangents -----------------------------------------------------------------------------------------

_WEIGHTED_KEYS = ([0.0, 1.0, 3.0], [0.0, 2.0, 1.0], [(1.5, -2.0), (0.5, 1.0), (0.0, 0.0)],
                  [(0.1, 0.6), (0.7, 0.25), (0.99, 1 / 3)])  # times (s), values, (right, next-left) slopes, weights


def _packed(right: float, left: float) -> np.float32:
    """The 3rd KeyAttrDataFloat of a weighted key: int16 right | int16 next-left << 16, as float32 bits."""
    return np.array([round(right * 9999), round(left * 9999)], "<i2").view("<f4")[0]


def _weighted_file(ascii: bool = False, printed_bits: bool = False, weights: list | None = None) -> bytes:
    times, values, slopes, weights = *_WEIGHTED_KEYS[:3], weights or _WEIGHTED_KEYS[3]
    data = []
    for (sr, sl), (wr, wl) in zip(slopes, weights, strict=True):
        w = _packed(wr, wl)
        data += [sr, sl, float(w.view("<i4")) if printed_bits else float(w), 0.0]
    flags = [0x8 | 0x01000000 | 0x02000000] * 2 + [0x8 | 0x01000000]
    curve = fw.obj("AnimationCurve", 1002, "", "", fw.field("Default", 0.0),
                   fw.arr("KeyTime", np.round(np.asarray(times) * TICKS), "i8"), fw.arr("KeyValueFloat", values, "f4"),
                   fw.arr("KeyAttrFlags", flags, "i4"), fw.arr("KeyAttrDataFloat", data, "f8" if printed_bits else "f4"),
                   fw.arr("KeyAttrRefCount", [1, 1, 1], "i4"))
    objs = [fw.obj("Model", 10, "Box", "Null", fw.props70()), fw.obj("AnimationStack", 100, "Take", ""),
            fw.obj("AnimationLayer", 200, "L0", "", fw.props70()),
            fw.obj("AnimationCurveNode", 1001, "T", "", fw.props70(*[fw.P(f"d|{c}", "Number", 0.0) for c in "XYZ"])), curve]
    conns = [(10, 0), (200, 100), (1001, 200), (1001, 10, "Lcl Translation"), (1002, 1001, "d|X")]
    nodes = fw.scene(objs, conns)
    return fw.ascii(nodes) if ascii else fw.binary(nodes)


def _bezier_points(count: int, weights: list | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of the hand-made weighted segments at ``count`` curve parameters each, evaluated directly
    (``weights``: other (right, next-left) weights than ``_WEIGHTED_KEYS``')."""
    times, values, slopes, default = _WEIGHTED_KEYS
    weights = weights or default
    ts, vs = [], []
    u = np.linspace(0.0, 1.0, count)
    w = 1.0 - u
    for k in range(2):
        h = times[k + 1] - times[k]
        right, left = round(weights[k][0] * 9999) / 9999, round(weights[k][1] * 9999) / 9999
        p = [(times[k], values[k]), (times[k] + right * h, values[k] + right * h * slopes[k][0]),
             (times[k + 1] - left * h, values[k + 1] - left * h * slopes[k][1]), (times[k + 1], values[k + 1])]
        basis = [w**3, 3 * w * w * u, 3 * w * u * u, u**3]
        ts.append(sum(b * q[0] for b, q in zip(basis, p, strict=True)))
        vs.append(sum(b * q[1] for b, q in zip(basis, p, strict=True)))
    return np.concatenate(ts), np.concatenate(vs)


def test_weighted_cubic_keys_are_bezier_segments_in_time_and_value() -> None:
    """Cubic keys with weighted tangents (KeyAttrFlags 0x01000000 / 0x02000000; the weights int16 / 9999 packed in
    the 3rd data float, low half the right weight): a segment is the cubic Bezier through (t0, v0),
    (t0 + w_r h, v0 + w_r h s_r), (t1 - w_l h, v1 - w_l h s_l), (t1, v1).  A hand-made curve of 3 keys with weights
    0.1 / 0.6 and 0.7 / 0.25, against that Bezier evaluated directly at 1,001 parameters a segment: the curve read
    from the binary file, from an ASCII copy and from one whose packed float is printed as its bits gives the same
    values at the same times within 1e-9; the baked clip plays them within the bake tolerance (1e-5 of the largest
    translation); weights of 1/3 give the Hermite segments."""
    from animkit.anim.sampling import sample
    from animkit.io.fbx.animation import evaluate, read_curves

    times, want = _bezier_points(1001)
    assert np.abs(want - np.interp(times, _WEIGHTED_KEYS[0], _WEIGHTED_KEYS[1])).max() > 0.1  # not a lerp
    for data in (_weighted_file(), _weighted_file(ascii=True), _weighted_file(ascii=True, printed_bits=True)):
        doc = parse(data)
        (curve,) = read_curves(doc, [o for o in doc.objects.values() if o.cls == "AnimationCurve"])
        assert curve.weights is not None
        np.testing.assert_allclose(curve(times), want, rtol=0, atol=1e-9)
        np.testing.assert_allclose(evaluate([curve, curve], times)[1], want, rtol=0, atol=1e-9)
    scene = load(_weighted_file())
    (anim,) = scene.animations
    (channel,) = [c for c in anim.channels if c.path == "translation"]
    sampler = anim.samplers[channel.sampler]
    assert sampler.interpolation == "CUBICSPLINE"
    played = sample(sampler, times - times[0])[:, 0]
    assert np.abs(played - want).max() <= 1e-5 * max(1.0, np.abs(want).max())
    doc = parse(_weighted_file(weights=[(1 / 3, 1 / 3)] * 3))  # 3333: the Hermite case, no weights kept
    (plain,) = read_curves(doc, [o for o in doc.objects.values() if o.cls == "AnimationCurve"])
    assert plain.weights is None
    u = np.linspace(0.0, 1.0, 101)
    hermite = (2 * u**3 - 3 * u**2 + 1) * 0.0 + (u**3 - 2 * u**2 + u) * 1.5 + (-2 * u**3 + 3 * u**2) * 2.0 + (u**3 - u**2) * -2.0
    np.testing.assert_allclose(plain(u), hermite, rtol=0, atol=1e-12)


def _weighted_take(modes: list[list], binary: bool = False) -> bytes:
    """The hand-made weighted keys as a 6.1 take (ASCII, or binary): ``U,s`` with their slopes, then ``modes[k]``
    (a weight mode and its numbers) after key k."""
    times, values, slopes, _ = _WEIGHTED_KEYS
    keys = []
    for t, v, (sr, sl), mode in zip(times, values, slopes, modes, strict=True):
        keys += [fw.L(round(t * TICKS)), v, C("U"), C("s"), sr, sl, C(mode[0]), *mode[1:]]
    nodes = _take61([_axis("X", 0.0, keys)], local=(0, 3 * TICKS))
    return fw.binary(nodes, 6100) if binary else fw.ascii(nodes, 6100)


def _take_curve(data: bytes):
    from animkit.io.fbx.animation import read_curves

    doc = parse(data)
    add_takes(doc)
    (curve,) = read_curves(doc, [o for o in doc.objects.values() if o.cls == "AnimationCurve"])
    return curve


def test_take_weight_modes_give_the_bezier_segments_of_weighted_7x_keys() -> None:
    """6.x weight modes after a cubic key (KeyVer 4005: one after ``s``): ``a`` gives the right and the next key's
    left weight, ``r`` the right one, ``l`` the next-left one, ``n`` neither (1/3), as ufbx reads them.  The
    hand-made keys of the 7.x test, written as a take, play the same Bezier segments within 1e-9 at 1,001
    parameters a segment (weights quantised to 1/9999 as the SDK stores them, as the 7.x keys are); the ``r`` /
    ``l`` forms weigh their side only.  The binary encoding of the take reads the same curve."""
    times, want = _bezier_points(1001)
    assert np.abs(want - _bezier_points(1001, [(1 / 3, 1 / 3)] * 3)[1]).max() > 0.05  # the weights matter
    weights = _WEIGHTED_KEYS[3]
    for binary in (False, True):
        curve = _take_curve(_weighted_take([["a", *w] for w in weights], binary))
        assert curve.weights is not None
        np.testing.assert_allclose(curve(times), want, rtol=0, atol=1e-9)
    sides = [(weights[0][0], 1 / 3), (1 / 3, weights[1][1]), (1 / 3, 1 / 3)]
    times, want = _bezier_points(1001, sides)
    curve = _take_curve(_weighted_take([["r", weights[0][0]], ["l", weights[1][1]], ["n"]]))
    np.testing.assert_allclose(curve(times), want, rtol=0, atol=1e-9)
    plain = _take_curve(_weighted_take([["n"]] * 3))
    assert plain.weights is None  # no weight given: the Hermite segments, as before


def test_take_automatic_slope_is_clamped_by_the_given_weights() -> None:
    """ufbx clamps an automatic slope so the tangent stays within the neighbours' values over the key's left and
    right weights of the segments.  Keys (0, 0) (1 s, 1) (2 s, 4), the middle automatic: slope (4 - 0) / 2 = 2,
    under 1 / (1/3) = 3, so unclamped with default weights; with the previous key's next-left weight 0.6 (``l``)
    the bound is 1 / 0.6, which clamps it.  Both segments against the Bezier / Hermite evaluated directly."""
    w = round(0.6 * 9999) / 9999  # 0.6 as stored: 5999 / 9999
    slope = 1.0 / w
    keys = [fw.L(0), 0.0, C("U"), C("s"), 0.0, 0.0, C("l"), 0.6, fw.L(TICKS), 1.0, C("U"), C("a"), C("n"),
            fw.L(2 * TICKS), 4.0, C("L")]
    curve = _take_curve(fw.ascii(_take61([_axis("X", 0.0, keys)], local=(0, 2 * TICKS)), 6100))
    u = np.linspace(0.0, 1.0, 1001)
    b = [(1 - u) ** 3, 3 * (1 - u) ** 2 * u, 3 * (1 - u) * u * u, u**3]
    points = [(0.0, 0.0), (1 / 3, 0.0), (1.0 - w, 1.0 - w * slope), (1.0, 1.0)]  # key 0 right slope 0, key 1 left
    t0 = sum(bi * p[0] for bi, p in zip(b, points, strict=True))
    v0 = sum(bi * p[1] for bi, p in zip(b, points, strict=True))
    np.testing.assert_allclose(curve(t0), v0, rtol=0, atol=1e-9)
    hermite = (2 * u**3 - 3 * u**2 + 1) * 1.0 + (u**3 - 2 * u**2 + u) * slope + (-2 * u**3 + 3 * u**2) * 4.0
    np.testing.assert_allclose(curve(1.0 + u), hermite, rtol=0, atol=1e-9)  # into the linear key: its left slope 0
    unclamped = (u**3 - 2 * u**2 + u) * 2.0 - (u**3 - 2 * u**2 + u) * slope
    assert np.abs(unclamped).max() > 0.045  # slope 2 would play visibly otherwise (0.049)


def test_weighted_tangents_of_the_corpus_barely_move_its_poses() -> None:
    """multiple_animations_test, the corpus file with weighted flags: interior weights 3332 / 9999 (1/3 - 1e-4) and
    9899 (0.99, the SDK's largest) on last keys, whose right weight has no segment.  Against the same curves
    unweighted: translations move by 4.83e-4 at most (of 15) and rotations by 0.0058 degrees (of 180): pinned from
    below too, so a reader that dropped the weights (moving nothing) fails."""
    import dataclasses

    from animkit.io.fbx.animation import read_curves

    data = (corpus_dir() / "assimp" / "FBX" / "nonbsd" / "2013_BINARY" / "multiple_animations_test.fbx").read_bytes()
    doc = parse(data)
    curves = read_curves(doc, [o for o in doc.objects.values() if o.cls == "AnimationCurve"])
    weighted = [c for c in curves if c is not None and c.weights is not None]
    assert len(weighted) == 27
    assert all(np.allclose(c.weights[:-1], 3332 / 9999) and np.isclose(c.weights[-1, 0], 9899 / 9999) for c in weighted)
    moved = []
    for c in weighted:
        t = np.linspace(c.times[0], c.times[-1], 5001)
        moved.append((np.ptp(c.values), np.abs(c(t) - dataclasses.replace(c, weights=None)(t)).max()))
    assert 4.8e-4 < max(m for r, m in moved if r == 15.0) < 4.9e-4
    assert 5.7e-3 < max(m for r, m in moved if r == 180.0) < 5.9e-3
    assert all(m < 1e-12 for r, m in moved if r == 0.0)
