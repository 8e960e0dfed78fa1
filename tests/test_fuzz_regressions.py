"""What the fuzz campaign (fuzz/, ``python -m fuzz run``) found, each as a generated file.

Every case names the harness and the outcome it produced before the fix.
"""

from __future__ import annotations

import struct
import warnings

import numpy as np
import pytest

import animkit
from animkit.errors import FormatError, LossyConversionWarning
from helpers import load_direct
from test_gltf_reader import document, write
from test_md2 import write_md2
from test_md3 import surface, write_md3
from test_md3_player import CFG_EXAMPLE, write_player


def _valid(scene: animkit.Scene) -> animkit.Scene:
    assert animkit.validate(scene, raise_errors=False) == []
    return scene


# -- md3: tag axes that lerp through zero (harness md3: LinAlgError "SVD did not converge") ----------------


@pytest.mark.parametrize("axes", [np.zeros((2, 3, 3)), np.stack([np.eye(3), -np.eye(3)])],
                         ids=["all-zero", "turning-half-way-through-zero"])
def test_md3_tag_axes_through_zero_load_with_unit_rotations(tmp_path, axes):
    """Quake 3's VectorNormalize leaves a zero axis row zero; the lerp divided by zero and the SVD got NaN."""
    tri = surface("body", np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]] * 2), [(0, 1, 2)])
    path = tmp_path / "tag.md3"
    path.write_bytes(write_md3(2, {"tag_weapon": np.zeros((2, 3))}, [tri], axes={"tag_weapon": axes}))
    scene = _valid(load_direct(path, "md3"))
    rotations = [s.values for s in scene.animations[0].samplers if s.values.shape[1:] == (4,)]
    assert rotations and np.allclose(np.linalg.norm(rotations[0], axis=1), 1.0, atol=1e-6)


# -- Quake 3 player: animation.cfg numbers Quake 3 cannot play (harness q3player: a loaded Scene with frame -1) --


@pytest.mark.parametrize(("entry", "match"), [
    ("0 1 1 10", "first frame 0 is before the legs offset 1"),  # found by the fuzzer: a one-hot frame -1
    ("3 1 1 2000", "fps above 1000"),  # 0 ms frames: times not increasing
    ("3 1 1 inf", "fps above 1000"),
    ("3 1 1 nan", "bad numbers 3 1 1 nan"),  # was "unexpected ValueError: cannot convert float NaN to integer"
])
def test_player_cfg_entries_quake3_cannot_play_are_format_errors_with_the_line(tmp_path, entry, match):
    folder = tmp_path / "player"
    write_player(folder, CFG_EXAMPLE.replace("3 1 1 10 // LEGS_RUN", f"{entry} // LEGS_RUN"))
    with pytest.raises(FormatError, match=match) as info:
        load_direct(folder, "q3player")
    assert info.value.line == 19 and info.value.path.endswith("animation.cfg")


def test_player_part_without_its_tag_names_the_tags_block(tmp_path):
    """A FormatError without a position in the campaign's counts: 'lower.md3 has no tag_torso to attach upper.md3'."""
    folder = tmp_path / "player"
    write_player(folder)
    tri = surface("body", np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]] * 3), [(0, 1, 2)])
    (folder / "lower.md3").write_bytes(write_md3(3, {"tag_other": np.zeros((3, 3))}, [tri]))
    with pytest.raises(FormatError, match="lower.md3 has no tag_torso") as info:
        load_direct(folder, "q3player")
    assert info.value.path.endswith("lower.md3") and info.value.offset == 108 + 3 * 56  # header, 3 frames


def test_player_cfg_at_1000_fps_still_loads(tmp_path):
    folder = tmp_path / "player"
    write_player(folder, CFG_EXAMPLE.replace("3 1 1 10 // LEGS_RUN", "3 1 1 1000 // LEGS_RUN"))
    run = next(a for a in _valid(load_direct(folder, "q3player")).animations if a.name == "LEGS_RUN")
    assert run.extras["clip"]["fps"] == 1000


# -- BVH: numbers past float32 (the campaign's errors without a line: "non-finite numbers: animation 0 ...") ------


@pytest.mark.parametrize(("where", "value"), [("motion", "1e39"), ("motion", "-4e38"), ("motion", "nan"),
                                              ("offset", "1e39")])
def test_bvh_numbers_past_float32_name_their_line(tmp_path, where, value):
    """1e39 is finite as a float64 but became infinity in the float32 keys; only the registry's check caught it."""
    offset = value if where == "offset" else "0"
    motion = value if where == "motion" else "0"
    text = (f"HIERARCHY\nROOT Hips\n{{\n OFFSET 0 {offset} 0\n CHANNELS 2 Xposition Zrotation\n}}\nMOTION\n"
            f"Frames: 2\nFrame Time: 0.5\n1 2\n3 {motion}\n")
    path = tmp_path / "big.bvh"
    path.write_text(text)
    with pytest.raises(FormatError, match=rf"'{value}' is not a finite number \(as a 32-bit float\)") as info:
        load_direct(path, "bvh")
    assert info.value.line == (4 if where == "offset" else 11)


# -- md2: a frame name with a newline inside (harness md2: AttributeError, the clip regex did not match) -------


def test_md2_frame_names_with_newlines_group_into_clips(tmp_path):
    packed = np.array([[0, 0, 0, 5], [255, 0, 0, 5], [0, 255, 0, 5]], np.uint8)
    names = ["walk\n01", "walk\n02", "a\nb", "run\r\n1"]
    frames = [((0.1, 0.1, 0.1), (0, 0, 0), name, packed) for name in names]
    path = tmp_path / "newline.md2"
    path.write_bytes(write_md2(frames, [(0, 0), (63, 0), (0, 63)], [(0, 1, 2, 0, 1, 2)]))
    scene = _valid(load_direct(path, "md2"))
    assert [a.name for a in scene.animations] == ["walk\n", "a\nb", "run\r\n"]


# -- glTF: rotations off unit length (harness glb: a loaded Scene with non-unit rotation keys) --------------


def _rotation_doc(node_rotation: list[float], keys: np.ndarray, interpolation: str = "LINEAR") -> dict:
    times = np.array([0.0, 1.0], np.float32)
    buf = times.tobytes() + keys.astype(np.float32).tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": keys.size * 4}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
                 {"bufferView": 1, "componentType": 5126, "count": len(keys), "type": "VEC4"}]
    anim = {"samplers": [{"input": 0, "output": 1, "interpolation": interpolation}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}]}
    return document(buf, bufferViews=views, accessors=accessors, animations=[anim],
                    nodes=[{"name": "a", "rotation": node_rotation}])


def test_gltf_rotations_off_unit_length_are_normalised_with_a_warning(tmp_path):
    keys = np.array([[0, 0, 0, 2], [0, 3, 0, 0]])
    with pytest.warns(LossyConversionWarning, match="not of unit length; normalised"):
        scene = _valid(load_direct(write(tmp_path, _rotation_doc([0, 0, 0.5, 0], keys)), "gltf"))
    np.testing.assert_allclose(scene.nodes[0].rotation, [0, 0, 1, 0])
    np.testing.assert_allclose(scene.animations[0].samplers[0].values, [[0, 0, 0, 1], [0, 1, 0, 0]])


def test_gltf_cubic_rotation_tangents_scale_with_their_key(tmp_path):
    keys = np.array([[0, 0, 0, 0], [0, 0, 0, 2], [0, 0, 2, 0], [0, 0, 4, 0], [0, 2, 0, 0], [0, 0, 0, 0]])
    with pytest.warns(LossyConversionWarning):
        smp = _valid(load_direct(write(tmp_path, _rotation_doc([0, 0, 0, 1], keys, "CUBICSPLINE")), "gltf")
                     ).animations[0].samplers[0]
    np.testing.assert_allclose(smp.values, [[0, 0, 0, 1], [0, 1, 0, 0]])
    np.testing.assert_allclose(smp.out_tangents[0], [0, 0, 1, 0])
    np.testing.assert_allclose(smp.in_tangents[1], [0, 0, 2, 0])


def _buffers(*arrays: np.ndarray) -> tuple[bytes, list[dict], list[dict]]:
    """One buffer, a view and an accessor per (count, width) array (float32, or uint8 for integer arrays)."""
    blob, views, accessors = b"", [], []
    for a in arrays:
        kind = "<f4" if a.dtype.kind == "f" else "<u1"
        raw = a.astype(kind).tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw)})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5126 if kind == "<f4" else 5121,
                          "count": len(a), "type": {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}[a.shape[1]]})
        blob += raw + b"\0" * (-len(raw) % 4)
    return blob, views, accessors


TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)


def _skinned_doc(joints: np.ndarray, weights: np.ndarray) -> dict:
    blob, views, accessors = _buffers(TRI, joints, weights)
    prim = {"attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2}}
    return document(blob, bufferViews=views, accessors=accessors, meshes=[{"primitives": [prim]}],
                    skins=[{"joints": [1, 2]}], nodes=[{"mesh": 0, "skin": 0}, {"children": [2]}, {}])


def test_gltf_position_must_be_vec3_and_a_vec3_texcoord_keeps_two_columns(tmp_path):
    """A VEC2 POSITION or VEC3 TEXCOORD_0 was reshaped into a different number of vertices (harness gltf)."""
    blob, views, accessors = _buffers(TRI[:, :2], TRI)
    doc = document(blob, bufferViews=views, accessors=accessors, meshes=[{"primitives": [{"attributes": {"POSITION": 0}}]}],
                   nodes=[{"mesh": 0}])
    with pytest.raises(FormatError, match="POSITION has 2 components, not 3"):
        load_direct(write(tmp_path, doc), "gltf")
    doc["meshes"][0]["primitives"][0]["attributes"] = {"POSITION": 1, "TEXCOORD_0": 1}
    mesh = _valid(load_direct(write(tmp_path, doc), "gltf")).meshes[0]
    np.testing.assert_array_equal(mesh.uvs, TRI[:, :2])


def test_gltf_skin_weights_are_normalised_and_an_unweighted_vertex_gets_its_first_joint(tmp_path):
    joints = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0]])
    weights = np.array([[2, 2, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0]], np.float32)
    with pytest.warns(LossyConversionWarning, match="1 vertices normalised.*1 unweighted vertices given to their first"):
        mesh = _valid(load_direct(write(tmp_path, _skinned_doc(joints, weights)), "gltf")).meshes[0]
    np.testing.assert_allclose(mesh.weights, [[0.5, 0.5, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]])


def test_gltf_negative_weights_and_weighted_joints_past_the_skin_are_format_errors(tmp_path):
    joints = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 5, 0, 0]])
    negative = np.array([[1.5, -0.5, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], np.float32)
    with pytest.raises(FormatError, match="negative skin weights"):
        load_direct(write(tmp_path, _skinned_doc(joints, negative)), "gltf")
    past = np.array([[1, 0, 0, 0], [1, 0, 0, 0], [0.5, 0.5, 0, 0]], np.float32)
    with pytest.raises(FormatError, match="weights joint 5 of skin 0, which has 2"):
        load_direct(write(tmp_path, _skinned_doc(joints, past)), "gltf")
    unweighted = np.array([[1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], np.float32)
    with pytest.warns(LossyConversionWarning, match="1 unweighted joint indices past skin 0 set to 0"):
        mesh = _valid(load_direct(write(tmp_path, _skinned_doc(joints, unweighted)), "gltf")).meshes[0]
    assert mesh.joints[2].tolist() == [0, 0, 0, 0]


def test_gltf_weights_channels_need_morph_targets_of_their_width(tmp_path):
    times, keys = np.array([[0.0], [1.0]], np.float32), np.array([[0.0], [1.0], [0.5], [0.5]], np.float32)
    blob, views, accessors = _buffers(TRI, times, keys)
    anim = {"samplers": [{"input": 1, "output": 2}], "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}
    doc = document(blob, bufferViews=views, accessors=accessors, animations=[anim],
                   meshes=[{"primitives": [{"attributes": {"POSITION": 0}}]}], nodes=[{"mesh": 0}])
    with pytest.warns(LossyConversionWarning, match="no morph targets; dropped"):
        scene = _valid(load_direct(write(tmp_path, doc), "gltf"))
    assert scene.animations[0].channels == []
    doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": 0}]  # one target, two weights per key
    with pytest.raises(FormatError, match="2 weights per key for the 1 morph targets of node 0"):
        load_direct(write(tmp_path, doc), "gltf")


def test_gltf_invalid_json_names_the_byte_and_line(tmp_path):
    """The campaign's most common errors without a position: 'invalid JSON: Expecting ...' with no offset."""
    text = b'{"asset": {"version": "2.0"},\n "nodes": [x]}'
    path = tmp_path / "bad.gltf"
    path.write_bytes(text)
    with pytest.raises(FormatError, match="invalid JSON") as info:
        load_direct(path, "gltf")
    assert (info.value.line, info.value.offset) == (2, text.index(b"x"))
    chunk = b'{"asset": {"version": "2.0"}, "n\xffodes": []}  '
    glb = struct.pack("<4sII", b"glTF", 2, 20 + len(chunk)) + struct.pack("<II", len(chunk), 0x4E4F534A) + chunk
    path = tmp_path / "bad.glb"
    path.write_bytes(glb)
    with pytest.raises(FormatError, match="can't decode byte 0xff") as info:
        load_direct(path, "gltf")
    assert info.value.offset == glb.index(b"\xff") and info.value.line is None


@pytest.mark.parametrize("where", ["node", "key"])
def test_gltf_zero_rotation_is_a_format_error(tmp_path, where):
    node = [0, 0, 0, 0] if where == "node" else [0, 0, 0, 1]
    keys = np.array([[0, 0, 0, 1], [0, 0, 0, 0]] if where == "key" else [[0, 0, 0, 1]] * 2)
    with warnings.catch_warnings(), pytest.raises(FormatError, match="zero-length rotation quaternion") as info:
        load_direct(write(tmp_path, _rotation_doc(node, keys)), "gltf")
    assert info.value.path is not None


# -- 3ds: aims baked over far-apart key frames (harness 3ds: 77 MiB for a 1 KiB file; 4 GiB, 20 s for 25 KiB) --


def _aimed_3ds(cameras: int, chain: int, last: int) -> bytes:
    """``cameras`` cameras with targets, keyed at frames 0 and ``last``, under a chain of ``chain`` moving dummies."""
    import tds_writer as w

    nodes = [w.node("$$$DUMMY", w.pos_track([(0, (0, 0, 1)), (last, (1, 0, 0))]), node_id=i,
                    parent=i - 1 if i else 0xFFFF, instance=f"d{i}") for i in range(chain)]
    editor = []
    for c in range(cameras):
        cam = chain + 2 * c
        nodes += [w.node(f"C{c}", w.pos_track([(0, (0, 0, 0)), (last, (5, 0, c))]), kind=0xB003, node_id=cam,
                         parent=chain - 1 if chain else 0xFFFF),
                  w.node(f"C{c}", w.pos_track([(0, (0, 10, 0))]), kind=0xB004, node_id=cam + 1)]
        editor.append(w.camera(f"C{c}", (0, 0, 0), (0, 10, 0)))
    return w.file(editor, nodes)


@pytest.mark.parametrize(("cameras", "chain"), [(3, 0), (60, 0), (2, 300)], ids=["few-cameras", "many-cameras", "deep-chain"])
def test_3ds_aims_over_a_million_frames_bake_in_bounded_memory(tmp_path, cameras, chain):
    import tracemalloc

    data = _aimed_3ds(cameras, chain, 1 << 20)
    path = tmp_path / "far.3ds"
    path.write_bytes(data)
    tracemalloc.start()
    try:
        scene = _valid(load_direct(path, "3ds"))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < (64 << 20) + 20 * len(data), f"{peak >> 20} MiB for a {len(data)}-byte file"
    from animkit.io.tds.convert import AIM_BUDGET, MAX_BAKED_FRAMES

    anim = scene.animations[0]
    aims = [anim.samplers[c.sampler] for c in anim.channels if c.path == "rotation"]
    assert len(aims) == cameras
    limit = min(MAX_BAKED_FRAMES, AIM_BUDGET // (1 + chain + 2 * cameras))
    assert all(s.num_keys <= limit + 4 for s in aims), [s.num_keys for s in aims]
    near = tmp_path / "near.3ds"  # the same cameras keyed 30 frames apart aim the same way at frame 0
    near.write_bytes(_aimed_3ds(cameras, chain, 30))
    near_anim = load_direct(near, "3ds").animations[0]
    near_aims = [near_anim.samplers[c.sampler] for c in near_anim.channels if c.path == "rotation"]
    np.testing.assert_allclose([s.values[0] for s in aims], [s.values[0] for s in near_aims], atol=1e-6)


# -- 3ds: non-finite numbers named by field and offset (the campaign's errors without a position) ---------------


@pytest.mark.parametrize("where", ["camera", "key"])
def test_3ds_non_finite_numbers_name_the_field_and_offset(tmp_path, where):
    """They were caught after conversion as "the file's data breaks scene invariants: node 1 ('Cam') translation"."""
    import tds_writer as w

    bad = float("inf") if where == "camera" else float("nan")
    cam = w.camera("Cam", (bad if where == "camera" else 0, 0, 0), (0, 10, 0))
    nodes = [w.node("Cam", w.pos_track([(0, (0, 0, 0)), (10, (0, bad if where == "key" else 0, 0))]), kind=0xB003,
                    node_id=0), w.node("Cam", w.pos_track([(0, (0, 10, 0))]), kind=0xB004, node_id=1)]
    path = tmp_path / "bad.3ds"
    path.write_bytes(w.file([cam], nodes))
    with pytest.raises(FormatError, match="camera: a non-finite" if where == "camera" else "record 1 holds a non-finite") as info:
        load_direct(path, "3ds")
    assert info.value.offset is not None
    record = struct.unpack_from("<8f" if where == "camera" else "<iH3f", path.read_bytes(), info.value.offset)
    assert not np.isfinite(record).all()  # the offset is the record's (the camera's / the key's)


# -- FBX: a skinned geometry with no polygons (harness fbx-ascii: ValueError "cannot reshape array of size 0") ---


@pytest.mark.parametrize("form", ["ascii", "binary"])
def test_fbx_skinned_mesh_without_polygons_loads_empty(tmp_path, form):
    """The part's (0, K) influences went through reshape(0, -1), which cannot infer K from no rows."""
    import fbx_writer as fw

    geometry = fw.obj("Geometry", 20, "Empty", "Mesh", fw.arr("Vertices", np.zeros(9)),
                      fw.arr("PolygonVertexIndex", [], "i4"))
    cluster = fw.obj("Deformer", 41, "", "Cluster", fw.arr("Indexes", [0, 1, 2], "i4"), fw.arr("Weights", [1.0] * 3),
                     fw.arr("TransformLink", np.eye(4).reshape(-1)))
    nodes = fw.scene([fw.obj("Model", 10, "Box", "Mesh", fw.props70()), fw.obj("Model", 11, "Bone", "LimbNode", fw.props70()),
                      geometry, fw.obj("Deformer", 40, "", "Skin"), cluster],
                     [(10, 0), (11, 0), (20, 10), (40, 20), (41, 40), (11, 41)])
    path = tmp_path / "empty.fbx"
    path.write_bytes(fw.ascii(nodes) if form == "ascii" else fw.binary(nodes))
    scene = _valid(load_direct(path, "fbx"))
    # one part with no vertices, still bound to its skin: (0, 1) influences (K = 1: the reader's narrowest)
    assert [(m.num_vertices, m.joints.shape, m.weights.shape) for m in scene.meshes] == [(0, (0, 1), (0, 1))]
    assert [scene.nodes[j].name for j in scene.skins[0].joints] == ["Bone"]  # every control point weighted


# -- COLLADA: an XML declaration naming an encoding expat cannot use (harness dae: "unexpected LookupError") -----


@pytest.mark.parametrize("encoding", ["utf-8PPPP", "rot13", "shift_jis", "utf-32", "idna", "punycode"])
def test_collada_unreadable_declared_encodings_name_line_1(tmp_path, encoding):
    """expat asks Python's codecs for an encoding it lacks: LookupError (unknown, not a text codec) or
    ValueError (multi-byte, or a codec failing on expat's table) came out of the parser."""
    path = tmp_path / "enc.dae"
    path.write_text(f'<?xml version="1.0" encoding="{encoding}"?>\n<COLLADA version="1.4.1"/>')
    with pytest.raises(FormatError, match="the XML declaration's encoding cannot be read") as info:
        load_direct(path, "collada")
    assert info.value.line == 1 and info.value.path.endswith("enc.dae")


# -- COLLADA: a NORMAL source read through fewer than 3 params (harness dae: "normals has 4 rows for 6 vertices") --


@pytest.mark.parametrize("semantic", ["NORMAL", "COLOR"])
def test_collada_normals_and_colours_of_two_components_are_format_errors(tmp_path, semantic):
    import dae_writer as w

    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)
    extra = w.source("two", [0.0, 1.0], ("X", "Y"))  # 2 components a vertex (the fuzzer cut the stride to 2)
    prim = (f'<triangles count="2">{w.vertex_input("g")}<input semantic="{semantic}" source="#two" offset="1"/>'
            "<p>0 0 1 0 2 0 0 0 2 0 3 0</p></triangles>")
    path = tmp_path / "two.dae"
    path.write_text(w.document(geometries=w.geometry("g", quad, prim, extra),
                               nodes='<node id="n"><instance_geometry url="#g"/></node>'))
    with pytest.raises(FormatError, match=rf"<triangles>: the {semantic} input's source 'two' has 2 components"):
        load_direct(path, "collada")


# -- COLLADA .zae: a damaged deflate stream and a member with an empty name (harness zae: zlib.error, IndexError) --


def _zae(members: dict[str, bytes]) -> bytes:
    import io
    import zipfile

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(zipfile.ZipInfo(name) if name == "" else name, data, zipfile.ZIP_DEFLATED)
    return buf.getvalue()


def test_zae_damaged_deflate_stream_names_the_member_and_its_offset(tmp_path):
    import dae_writer as w

    data = bytearray(_zae({"skin.png": b"\x89PNG" + bytes(range(256)) * 8, "model.dae": w.document().encode()}))
    data[30 + len("skin.png")] = 0xFF  # the first byte of the deflate stream: block type 3 (invalid)
    path = tmp_path / "bad.zae"
    path.write_bytes(bytes(data))
    with pytest.raises(FormatError, match=r"member 'skin.png' cannot be read: error: Error -3") as info:
        load_direct(path, "collada")
    assert info.value.offset == 0  # the member's local header


def _encrypted(archive: bytes) -> bytes:
    """Every member flagged encrypted (general purpose bit 0) in the central directory, as a password-protected
    archive has it; zipfile then refuses to read it with RuntimeError ("password required")."""
    data = bytearray(archive)
    at = data.find(b"PK\x01\x02")
    while at >= 0:
        data[at + 8] |= 1
        at = data.find(b"PK\x01\x02", at + 4)
    return bytes(data)


def test_zae_encrypted_member_is_a_format_error(tmp_path):
    """The CI slice of the zae harness found it: RuntimeError@xmlsafe.py ('File ... is encrypted, password required')."""
    import dae_writer as w

    path = tmp_path / "locked.zae"
    path.write_bytes(_encrypted(_zae({"model.dae": w.document().encode()})))
    with pytest.raises(FormatError, match="member 'model.dae' is encrypted; animkit reads no password-protected") as info:
        load_direct(path, "collada")
    assert info.value.offset == 0  # the member's local header


def test_batch_discovery_passes_over_an_encrypted_member(tmp_path):
    import zipfile

    from animkit.batch.discover import discover
    from test_md2 import minimal_md2

    archive = tmp_path / "pak0.pk3"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("models/a.md2", minimal_md2())
    archive.write_bytes(_encrypted(archive.read_bytes()))
    items, notes = discover(tmp_path)
    assert items == [] and notes == ["pak0.pk3: member 'models/a.md2' passed over (encrypted: no password-protected archives)"]


def test_zae_member_with_an_empty_name_is_skipped(tmp_path):
    import dae_writer as w

    path = tmp_path / "empty-name.zae"
    path.write_bytes(_zae({"": b"nothing", "model.dae": w.document().encode()}))
    scene = _valid(load_direct(path, "collada"))
    assert scene.source.document == "model.dae"


# -- md5mesh: joints whose parents form a cycle (harness md5mesh: "the loaded scene is invalid: node 1 comes before its parent 2")


def test_md5mesh_joint_parent_cycle_is_an_error_on_its_line(tmp_path):
    from test_md5 import MESH

    text = MESH.replace('"root"\t-1', '"root"\t1', 1)  # root's parent is arm, whose parent is root
    path = tmp_path / "cycle.md5mesh"
    path.write_text(text)
    with pytest.raises(FormatError, match="joint 0 has parent 1, not an earlier joint") as info:
        load_direct(path, "md5", animations=False)
    assert info.value.line == text.splitlines().index(next(x for x in text.splitlines() if '"root"' in x)) + 1


# -- FBX: a last polygon not terminated by a negative index (harness fbx-binary: IndexError in geometry.py) -------


def test_fbx_unterminated_last_polygon_keeps_its_plain_indices(tmp_path):
    """PolygonVertexIndex [0, 1, ~2, 1, 2, 3]: the last polygon ends at the array's end, its 3 stored plainly.
    It was complemented like a terminator: ~3 = -4 indexed from the end (a wrong corner), or past it (IndexError)."""
    import fbx_writer as fw

    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    geometry = fw.obj("Geometry", 20, "G", "Mesh", fw.arr("Vertices", square.reshape(-1)),
                      fw.arr("PolygonVertexIndex", [0, 1, ~2, 1, 2, 3], "i4"))
    path = tmp_path / "open.fbx"
    path.write_bytes(fw.binary(fw.scene([fw.obj("Model", 10, "M", "Mesh", fw.props70()), geometry], [(10, 0), (20, 10)])))
    (mesh,) = _valid(load_direct(path, "fbx")).meshes
    corners = mesh.positions[mesh.indices]
    np.testing.assert_allclose(corners, square[[[0, 1, 2], [1, 2, 3]]], atol=1e-7)  # no GlobalSettings: as stored


# -- text formats checked by the registry: non-finite numbers named without a line (dae, md5 campaigns) --------


def test_registry_names_the_line_of_a_non_finite_number_in_text_formats(tmp_path):
    """The registry's finiteness check runs on the Scene; for a text file it finds the first such number again."""
    import dae_writer as w
    from test_collada import quad_geometry
    from test_md5 import MESH

    text = MESH.replace("weight 4 0 1 ( 0 1 0 )", "weight 4 0 1 ( 0 4e38 0 )")
    path = tmp_path / "hand.md5mesh"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(FormatError, match="non-finite numbers: mesh 0 .*positions.*past float32's range") as info:
            animkit.load(path, animations=False)
    assert info.value.line == next(k for k, row in enumerate(text.splitlines(), 1) if "4e38" in row)
    text = w.document(geometries=quad_geometry(), nodes='<node id="n"><instance_geometry url="#quad"/></node>')
    text = text.replace("><", ">\n<").replace("1.0 1.0 0.0", "1.0 4e38 0.0", 1)
    path = tmp_path / "quad.dae"
    path.write_text(text)
    with warnings.catch_warnings(), pytest.raises(FormatError, match="mesh 0 .*positions.*past float32") as info:
        warnings.simplefilter("ignore")
        animkit.load(path)  # COLLADA and md5 name a 1e999 themselves
    assert info.value.line == next(k for k, row in enumerate(text.splitlines(), 1) if "4e38" in row)


def test_registry_leaves_binary_files_unplaced_rather_than_guess(tmp_path):
    from animkit.io.registry import nonfinite_error

    path = tmp_path / "model.bin"
    path.write_bytes(b"\0\1 1e999 nan")
    assert nonfinite_error("x", path).line is None
    path.write_bytes(b"a\n b 1e999")
    assert nonfinite_error("x", path).line == 2
    assert nonfinite_error("x", tmp_path).line is None  # a folder (player, md5 folder): nothing to search
