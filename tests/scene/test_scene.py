"""Scene model invariants, normalisation, transforms, registry and path safety."""

from __future__ import annotations

import os

import numpy as np
import pytest

import animkit
from animkit import Animation, Channel, FormatError, Mesh, Node, Sampler, Scene, Skin, ValidationError
from animkit.io.binary import read_array, unpack, zstring
from animkit.io.paths import Listings, resolve_inside
from animkit.scene.normalize import sort_nodes
from animkit.scene.transforms import compose, decompose, matrix3_to_quat, quat_from_axis_angle, quat_to_matrix3


def test_public_api_is_explicit_and_sorted():
    assert animkit.__all__ == sorted(animkit.__all__)
    import types

    public = {n for n in dir(animkit) if not n.startswith("_") and not isinstance(getattr(animkit, n), types.ModuleType)}
    assert public == set(animkit.__all__) - {"__version__"}
    for name in animkit.__all__:
        assert hasattr(animkit, name), name


def valid_scene() -> Scene:
    nodes = [Node("root"), Node("a", parent=0), Node("m", mesh=0, skin=0)]
    mesh = Mesh("m", positions=np.zeros((3, 3)), indices=[[0, 1, 2]], joints=[[0], [1], [1]], weights=[[1], [1], [1]])
    anim = Animation("x", [Sampler([0.0, 1.0], [[0, 0, 0, 1], [0, 0, 0, 1]])], [Channel(0, 1, "rotation")])
    return Scene(nodes, [mesh], [Skin([0, 1], np.tile(np.eye(4), (2, 1, 1)))], [anim])


def test_valid_scene_has_no_findings():
    assert animkit.validate(valid_scene()) == []


@pytest.mark.parametrize(
    ("breaker", "message"),
    [
        (lambda s: setattr(s.animations[0].samplers[0], "times", np.array([1.0, 1.0])), "strictly increasing"),
        (lambda s: setattr(s.animations[0].samplers[0], "values", np.array([[0, 0, 0, 2], [0, 0, 0, 1]], np.float32)),
         "unit quaternions"),
        (lambda s: setattr(s.meshes[0], "weights", np.array([[0.5], [1], [1]], np.float32)), "do not sum to 1"),
        (lambda s: setattr(s.meshes[0], "indices", np.array([[0, 1, 3]], np.uint32)), "triangle index 3"),
        (lambda s: setattr(s.nodes[1], "parent", 2), "comes before its parent"),
        (lambda s: setattr(s.skins[0], "joints", np.array([0, 7])), "joint node outside"),
        (lambda s: setattr(s.animations[0].channels[0], "path", "color"), "unknown path"),
        (lambda s: setattr(s.nodes[0], "rotation", np.array([0, 0, 0, 3.0])), "not a unit quaternion"),
        (lambda s: setattr(s.meshes[0], "joints", np.array([[0], [1], [5]], np.uint16)), "uses joint 5"),
        (lambda s: s.animations[0].samplers.append(Sampler([0.0, 1.0], np.zeros((2, 3))))  # rotations 4 and 3 wide
         or s.animations[0].channels.append(Channel(1, 0, "rotation")), "values have 3 components"),
    ],
)
def test_each_invariant_is_checked(breaker, message):
    scene = valid_scene()
    breaker(scene)
    findings = animkit.validate(scene, raise_errors=False)
    assert any(message in f for f in findings), findings
    with pytest.raises(ValidationError, match=message):
        animkit.validate(scene)


def test_influences_of_no_vertices_are_kept_by_the_constructor_as_by_set_influences():
    """(0, K) joints and weights: the constructor stores them as ``set_influences`` does (reshape(0, -1) raised)."""
    built = Mesh(positions=np.zeros((0, 3)), joints=np.zeros((0, 4), np.int64), weights=np.zeros((0, 4)))
    bound = Mesh(positions=np.zeros((0, 3)))
    bound.set_influences(np.zeros((0, 4), np.int64), np.zeros((0, 4)))
    for mesh in (built, bound):
        assert (mesh.joints.shape, mesh.joints.dtype, mesh.weights.shape, mesh.weights.dtype) == (
            (0, 4), np.uint16, (0, 4), np.float32)
    assert Mesh(positions=np.zeros((2, 3)), joints=[[0, 1, 2, 3], [4, 5, 6, 7]]).joints.tolist() == [[0, 1, 2, 3],
                                                                                                   [4, 5, 6, 7]]


def test_sort_nodes_puts_parents_first_and_remaps_references():
    nodes = [Node("hand", parent=2), Node("root"), Node("arm", parent=1), Node("mesh", mesh=0, skin=0)]
    mesh = Mesh("m", positions=np.zeros((1, 3)), indices=np.zeros((0, 3)), joints=[[1]], weights=[[1]])
    anim = Animation("a", [Sampler([0.0], [[1, 2, 3]])], [Channel(0, 0, "translation")])
    scene = Scene(nodes, [mesh], [Skin([0, 2], np.tile(np.eye(4), (2, 1, 1)))], [anim])
    sort_nodes(scene)
    assert [n.name for n in scene.nodes] == ["root", "arm", "hand", "mesh"]
    assert [n.parent for n in scene.nodes] == [-1, 0, 1, -1]
    assert scene.animations[0].channels[0].node == 2
    assert scene.skins[0].joints.tolist() == [2, 1]
    animkit.validate(scene)


def test_sort_nodes_rejects_cycles():
    scene = Scene([Node("a", parent=1), Node("b", parent=0)])
    with pytest.raises(ValidationError, match="cycle"):
        sort_nodes(scene)


def test_compose_decompose_round_trip_including_mirror():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    t = rng.normal(size=(50, 3))
    s = rng.uniform(0.2, 3.0, size=(50, 3))
    s[::3, 0] *= -1  # mirrors
    m = compose(t, q, s)
    t2, q2, s2 = decompose(m)
    np.testing.assert_allclose(compose(t2, q2, s2), m, atol=1e-9)
    np.testing.assert_allclose(t2, t, atol=1e-12)
    r = quat_to_matrix3(q)
    np.testing.assert_allclose(quat_to_matrix3(matrix3_to_quat(r)), r, atol=1e-9)


def test_quaternion_matrix_convention_is_right_handed():
    # +90 degrees about Z takes +X to +Y (right-handed, column vectors)
    r = quat_to_matrix3(quat_from_axis_angle([0, 0, 1], np.pi / 2))
    np.testing.assert_allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_binary_reader_bounds_are_checked_before_allocating():
    data = b"\x01\x00\x00\x00abc\x00"
    assert unpack("I", data, 0, "count") == (1,)
    with pytest.raises(FormatError, match="byte 6") as err:
        unpack("I", data, 6, "count", "f.bin")
    assert err.value.offset == 6 and err.value.path == "f.bin"
    with pytest.raises(FormatError, match="1000000000"):
        read_array(data, 0, "<f4", 1_000_000_000, "vertices")
    assert zstring(data, 4, len(data), "name") == ("abc", 8)
    with pytest.raises(FormatError, match="NUL"):
        zstring(b"abc", 0, 3, "name")


def test_format_error_message_names_file_line_and_offset():
    assert str(FormatError("bad brace", "a.x", line=12)) == "a.x, line 12: bad brace"
    assert str(FormatError("short", "a.3ds", offset=40)) == "a.3ds, byte 40: short"


def test_resolve_inside_never_escapes(tmp_path):
    model = tmp_path / "model"
    (model / "textures").mkdir(parents=True)
    (model / "textures" / "Skin.TGA").write_bytes(b"x")
    (model / "face.jpg").write_bytes(b"x")
    (tmp_path / "secret.png").write_bytes(b"x")
    assert resolve_inside(model, "textures\\skin.tga") == (model / "textures" / "Skin.TGA").resolve()
    assert resolve_inside(model, "C:\\Users\\me\\art\\FACE.JPG") == (model / "face.jpg").resolve()
    assert resolve_inside(model, "face.tga", extensions=(".jpg",)) == (model / "face.jpg").resolve()
    assert resolve_inside(model, "../secret.png") is None
    assert resolve_inside(model, str(tmp_path / "secret.png")) is None
    assert resolve_inside(model, "skin.tga", search=("textures",)) == (model / "textures" / "Skin.TGA").resolve()


def test_resolve_inside_follows_links_only_to_inside_and_shares_listings(tmp_path):
    """A name reached through a symbolic link is resolved and kept only inside the root (a link out is refused,
    a folder link in is followed); a shared ``Listings`` gives what separate calls give, reading each folder once."""
    model = tmp_path / "model"
    (model / "real").mkdir(parents=True)
    (model / "real" / "Skin.tga").write_bytes(b"x")
    (tmp_path / "outside.tga").write_bytes(b"x")
    (model / "out.tga").symlink_to(tmp_path / "outside.tga")
    (model / "alias").symlink_to(model / "real", target_is_directory=True)
    (model / "in.tga").symlink_to(model / "real" / "Skin.tga")
    assert resolve_inside(model, "out.tga") is None
    assert resolve_inside(model, "alias/skin.tga") == (model / "real" / "Skin.tga").resolve()
    assert resolve_inside(model, "in.jpg", extensions=(".tga",)) == (model / "real" / "Skin.tga").resolve()
    assert resolve_inside(model, "real/skin.tga") == model.resolve() / "real" / "Skin.tga"
    shared = Listings()
    names = ["out.tga", "alias/skin.tga", "real/SKIN.TGA", "missing.tga", "in.tga", "skin", "../outside.tga"]
    assert [resolve_inside(model, n, (".tga",), ("real",), listings=shared) for n in names] == \
        [resolve_inside(model, n, (".tga",), ("real",)) for n in names]
    assert set(shared.folders) == {str(model.resolve()), str(model.resolve() / "real"), str(model.resolve() / "alias")}


def test_settled_listings_are_kept_across_loads_and_read_again_when_the_folder_changes(tmp_path, monkeypatch):
    """A folder listed once its times are settled keeps its listing for the next loads (one stat, no scan) until
    its inode, mtime or ctime moves: a file added, or a file swapped for a link out of the root, is seen by the next
    load (the mtime set apart by utime here, so the test does not depend on the clock's tick)."""
    from animkit.io import paths

    model = tmp_path / "model"
    model.mkdir()
    (model / "skin.tga").write_bytes(b"x")
    (tmp_path / "outside.tga").write_bytes(b"x")
    folder = str(model.resolve())
    assert paths.settled_listing(folder) == {"skin.tga": ("skin.tga", False)}
    assert folder not in paths._KEPT  # just made: not settled, listed afresh each load
    monkeypatch.setattr(paths, "SETTLED_NS", 0)
    kept = paths.settled_listing(folder)
    assert paths._KEPT[folder][1] is kept and paths.settled_listing(folder) is kept  # kept: the same listing
    (model / "face.jpg").write_bytes(b"x")
    os.utime(model, ns=(1, 1))
    assert paths.settled_listing(folder) == {"skin.tga": ("skin.tga", False), "face.jpg": ("face.jpg", False)}
    assert resolve_inside(model, "face.jpg") == model.resolve() / "face.jpg"
    (model / "skin.tga").unlink()
    (model / "skin.tga").symlink_to(tmp_path / "outside.tga")
    os.utime(model, ns=(2, 2))
    assert resolve_inside(model, "skin.tga") is None  # the link out is seen, and refused
    assert paths.settled_listing(str(tmp_path / "missing")) == {}
    monkeypatch.setattr(paths, "LISTINGS_KEPT", 1)
    paths.settled_listing(str(tmp_path))
    assert list(paths._KEPT) == [str(tmp_path)]  # full: emptied before the next is kept


def test_array_defaults_are_each_objects_own():
    """Material, Mesh and Skin array defaults (copies of module constants) are fresh, writable, of the old values."""
    a, b = animkit.Material(), animkit.Material()
    a.base_color[0] = 0.5
    assert b.base_color.tolist() == [1.0, 1.0, 1.0, 1.0] and animkit.Material().base_color.tolist() == [1.0] * 4
    mesh, skin = Mesh(), Skin()
    assert (mesh.positions.shape, mesh.positions.dtype, mesh.indices.shape, mesh.indices.dtype) == \
        ((0, 3), np.float32, (0, 3), np.uint32)
    assert (skin.joints.dtype, skin.inverse_bind.shape, skin.inverse_bind.dtype) == (np.int64, (0, 4, 4), np.float32)
    assert mesh.positions is not Mesh().positions and skin.joints is not Skin().joints


def test_registry_rejects_unknown_and_empty_files(tmp_path):
    unknown = tmp_path / "thing.xyz"
    unknown.write_bytes(b"hello")
    with pytest.raises(animkit.UnsupportedFeatureError):
        animkit.load(unknown)
    with pytest.raises(FileNotFoundError):
        animkit.load(tmp_path / "missing.x")


def _shepperd(m: list[list[float]]) -> list[float]:
    """One rotation matrix -> xyzw, w >= 0, by Shepperd's method in plain Python floats (the reference)."""
    import math

    tr = m[0][0] + m[1][1] + m[2][2]
    cand = [tr, m[0][0], m[1][1], m[2][2]]
    k = cand.index(max(cand))  # the first largest, as argmax
    if k == 0:
        s = math.sqrt(max(1.0 + tr, 1e-300)) * 2
        q = [(m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s, 0.25 * s]
    elif k == 1:
        s = math.sqrt(max(1.0 + m[0][0] - m[1][1] - m[2][2], 1e-300)) * 2
        q = [0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s, (m[2][1] - m[1][2]) / s]
    elif k == 2:
        s = math.sqrt(max(1.0 + m[1][1] - m[0][0] - m[2][2], 1e-300)) * 2
        q = [(m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s, (m[0][2] - m[2][0]) / s]
    else:
        s = math.sqrt(max(1.0 + m[2][2] - m[0][0] - m[1][1], 1e-300)) * 2
        q = [(m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s, (m[1][0] - m[0][1]) / s]
    n = math.sqrt(((q[0] * q[0] + q[1] * q[1]) + q[2] * q[2]) + q[3] * q[3])
    q = [v / n for v in q] if n > 1e-300 else [0.0, 0.0, 0.0, 1.0]
    return [-v for v in q] if q[3] < 0 else q


def test_matrix3_to_quat_computes_each_candidate_as_shepperds_method_does() -> None:
    """The vectorised conversion (only the chosen candidate computed) gives, bit for bit, what the per-matrix
    method gives: random rotations of every size, half turns about each axis (ties between candidates), the
    identity, scaled and sheared matrices, and leading batch axes."""
    from animkit.io.fbx.transform import euler_matrices

    rng = np.random.default_rng(21)
    mats = [euler_matrices(rng.uniform(-720, 720, (400, 3)), order) for order in range(6)]
    mats += [rng.standard_normal((300, 3, 3)), np.eye(3)[None], np.diag([1.0, -1, -1])[None], np.diag([-1.0, 1, -1])[None],
             np.diag([-1.0, -1, 1])[None], euler_matrices(np.array([[180.0, 0, 0], [0, 180, 0], [0, 0, 180], [90, 90, 0]]))]
    for batch in mats:
        got = matrix3_to_quat(batch)
        want = np.array([_shepperd(m) for m in batch.tolist()])
        assert got.shape == want.shape and np.array_equal(got, want)
    stacked = rng.standard_normal((2, 5, 3, 3))
    assert np.array_equal(matrix3_to_quat(stacked).reshape(10, 4), matrix3_to_quat(stacked.reshape(10, 3, 3)))
    assert matrix3_to_quat(np.eye(3)).tolist() == [0.0, 0.0, 0.0, 1.0]
