"""DirectX .x: the four encodings, 64-bit floats, conventions pinned by hand-made fixtures, the CLI."""

from __future__ import annotations

import json
import struct
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.cli import main as cli_main
from animkit.io.x import mszip, read_x
from animkit.io.x.parser import record_starts
from animkit.scene.transforms import compose, quat_rotate
from helpers import assert_quat_close, corpus_dir

MINIMAL = """xof 0303txt 0032
// minimal animated frame hierarchy (docs/formats.md 1.8 a)
AnimTicksPerSecond {
 30;
}
Frame Root {
 FrameTransformMatrix {
  1.0,0.0,0.0,0.0,
  0.0,1.0,0.0,0.0,
  0.0,0.0,1.0,0.0,
  0.0,0.0,0.0,1.0;;
 }
 Frame Child {
  FrameTransformMatrix {
   1.0,0.0,0.0,0.0, 0.0,1.0,0.0,0.0, 0.0,0.0,1.0,0.0, 0.0,2.0,0.0,1.0;;
  }
  Mesh Tri {
   3;
   0.0;0.0;0.0;,
   1.0;0.0;0.0;,
   0.0;1.0;0.0;;
   1;
   3;0,1,2;;
  }
 }
}
AnimationSet Walk {
 Animation {
  {Child}
  AnimationKey {
   0;
   2;
   0;4;1.000000,0.000000,0.000000,0.000000;;,
   30;4;0.707107,0.000000,0.707107,0.000000;;;
  }
  AnimationKey {
   2;
   2;
   0;3;0.0,2.0,0.0;;,
   30;3;1.0,2.0,0.0;;;
  }
 }
}
"""

# the same content as binary tokens (formats.md 1.8 b): N name, S string, I int list, F float list
MINIMAL_TOKENS = [
    ("N", "AnimTicksPerSecond"), "{", ("I", [30]), "}",
    ("N", "Frame"), ("N", "Root"), "{",
    ("N", "FrameTransformMatrix"), "{", ("F", [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]), "}",
    ("N", "Frame"), ("N", "Child"), "{",
    ("N", "FrameTransformMatrix"), "{", ("F", [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 2, 0, 1]), "}",
    ("N", "Mesh"), ("N", "Tri"), "{", ("I", [3]), ("F", [0, 0, 0, 1, 0, 0, 0, 1, 0]), ("I", [1, 3, 0, 1, 2]), "}",
    "}", "}",
    ("N", "AnimationSet"), ("N", "Walk"), "{",
    ("N", "Animation"), "{", "{", ("N", "Child"), "}",
    ("N", "AnimationKey"), "{", ("I", [0, 2, 0, 4]), ("F", [1, 0, 0, 0]), ("I", [30, 4]),
    ("F", [0.707107, 0, 0.707107, 0]), "}",
    ("N", "AnimationKey"), "{", ("I", [2, 2, 0, 3]), ("F", [0, 2, 0]), ("I", [30, 3]), ("F", [1, 2, 0]), "}",
    "}", "}",
]


def binary_body(tokens: list, float_bits: int = 32) -> bytes:
    """Binary .x token stream from a small token list (see MINIMAL_TOKENS)."""
    out = bytearray()
    fmt = "<f" if float_bits == 32 else "<d"
    for tok in tokens:
        if tok == "{" or tok == "}":
            out += struct.pack("<H", 10 if tok == "{" else 11)
            continue
        kind, value = tok
        if kind in ("N", "S"):
            raw = value.encode() if isinstance(value, str) else value
            out += struct.pack("<HI", 1 if kind == "N" else 2, len(raw)) + raw
            if kind == "S":
                out += struct.pack("<H", 20)
        elif kind == "I":
            out += struct.pack("<HI", 6, len(value)) + struct.pack(f"<{len(value)}I", *value)
        elif kind == "F":
            out += struct.pack("<HI", 7, len(value)) + b"".join(struct.pack(fmt, v) for v in value)
    return bytes(out)


def x_file(body: bytes, kind: bytes = b"txt ", float_bits: int = 32, shared_history: bool = True) -> bytes:
    """A complete .x file: header + body (MSZIP-compressed for tzip / bzip)."""
    head = b"xof 0303" + kind + (b"0032" if float_bits == 32 else b"0064")
    if kind in (b"tzip", b"bzip"):
        return head + mszip.compress(body, shared_history)
    return head + body


def load_bytes(tmp_path: Path, data: bytes, name: str = "f.x", **options) -> animkit.Scene:
    path = tmp_path / name
    path.write_bytes(data)
    return animkit.load(path, **options)


def _same(u: np.ndarray | None, v: np.ndarray | None, atol: float, what: str) -> None:
    assert (u is None) == (v is None), what
    if u is None:
        return
    if atol == 0 or u.dtype.kind in "iu":
        np.testing.assert_array_equal(u, v, err_msg=what)
    else:
        np.testing.assert_allclose(u, v, rtol=0, atol=atol, err_msg=what)


def assert_same_scene(a: animkit.Scene, b: animkit.Scene, atol: float = 0.0) -> None:
    """Every node, mesh array, skin, material and key of two scenes equal (floats within ``atol``).

    Text files print 6 decimals where binary files store the float itself: compare those with atol=1e-6.
    """
    assert [(n.name, n.parent, n.mesh, n.skin) for n in a.nodes] == [(n.name, n.parent, n.mesh, n.skin) for n in b.nodes]
    for x, y in zip(a.nodes, b.nodes, strict=True):
        _same(compose(x.translation, x.rotation, x.scale), compose(y.translation, y.rotation, y.scale), atol, x.name)
    assert len(a.meshes) == len(b.meshes)
    for x, y in zip(a.meshes, b.meshes, strict=True):
        for attr in ("positions", "indices", "normals", "uvs", "colors", "joints", "weights"):
            _same(getattr(x, attr), getattr(y, attr), atol, attr)
        assert x.material == y.material
    for x, y in zip(a.skins, b.skins, strict=True):
        _same(x.joints, y.joints, 0, "joints")
        _same(x.inverse_bind, y.inverse_bind, atol, "inverse_bind")
    assert [(m.name, m.textures) for m in a.materials] == [(m.name, m.textures) for m in b.materials]
    for x, y in zip(a.materials, b.materials, strict=True):
        for attr in ("base_color", "specular", "emissive"):
            _same(getattr(x, attr), getattr(y, attr), atol * 10, attr)
        assert x.shininess == pytest.approx(y.shininess, abs=atol * 100)
    assert len(a.animations) == len(b.animations)
    for x, y in zip(a.animations, b.animations, strict=True):
        assert [(c.node, c.path) for c in x.channels] == [(c.node, c.path) for c in y.channels]
        for s, t in zip(x.samplers, y.samplers, strict=True):
            _same(s.times, t.times, 0, "times")
            _same(s.values, t.values, atol, "values")


def to_64bit(data: bytes) -> bytes:
    """Rewrite a 32-bit binary .x file with every float list widened to f64 (header 0064)."""
    assert data[8:16] == b"bin 0032"
    out, p = bytearray(data[:12] + b"0064"), 16
    fixed = {3: 4, 5: 16}
    while p < len(data):
        tok = struct.unpack_from("<H", data, p)[0]
        out += data[p:p + 2]
        p += 2
        if tok in (1, 2):
            (n,) = struct.unpack_from("<I", data, p)
            size = 4 + n + (2 if tok == 2 else 0)
            out += data[p:p + size]
            p += size
        elif tok in fixed:
            out += data[p:p + fixed[tok]]
            p += fixed[tok]
        elif tok == 6:
            (n,) = struct.unpack_from("<I", data, p)
            out += data[p:p + 4 + 4 * n]
            p += 4 + 4 * n
        elif tok == 7:
            (n,) = struct.unpack_from("<I", data, p)
            values = np.frombuffer(data, "<f4", n, p + 4).astype("<f8")
            out += data[p:p + 4] + values.tobytes()
            p += 4 + 4 * n
    return bytes(out)


def test_text_binary_and_compressed_cube_give_identical_scenes() -> None:
    folder = corpus_dir() / "assimp" / "X"
    text = animkit.load(folder / "test_cube_text.x")
    binary = animkit.load(folder / "test_cube_binary.x")
    assert_same_scene(text, binary, atol=1e-6)  # the text prints 6 decimals of the binary's floats
    assert_same_scene(binary, animkit.load(folder / "test_cube_compressed.x"))  # bzip of the same bytes
    np.testing.assert_allclose(text.skins[0].inverse_bind[0], [[1, 0, 0, 0], [0, 0, -1, 0], [0, -1, 0, 0], [0, 0, 0, 1]],
                               atol=1e-6)


def test_64bit_float_binary_loads_like_the_32bit_one(tmp_path: Path) -> None:
    data = (corpus_dir() / "assimp" / "X" / "test_cube_binary.x").read_bytes()
    wide = to_64bit(data)
    assert len(wide) > len(data) and wide[12:16] == b"0064"
    assert_same_scene(animkit.load(corpus_dir() / "assimp" / "X" / "test_cube_binary.x"), load_bytes(tmp_path, wide))


def test_minimal_file_numbers(tmp_path: Path) -> None:
    """formats.md 1.8 (a): Child at (0, 2, 0); rotation identity at 0 s, X -> +Z (left-handed) at 1 s."""
    scene = load_bytes(tmp_path, MINIMAL.encode())
    child = scene.nodes[scene.node_index("Child")]
    np.testing.assert_allclose(child.translation, [0, 2, 0])
    anim = scene.animations[0]
    assert anim.name == "Walk" and anim.duration == pytest.approx(1.0)
    rot = next(anim.samplers[c.sampler] for c in anim.channels if c.path == "rotation")
    np.testing.assert_allclose(rot.times, [0.0, 1.0])
    assert_quat_close(rot.values[0], [0, 0, 0, 1])
    # file layout: +X goes to +Z (left-handed); mirrored to right-handed that is -Z
    np.testing.assert_allclose(quat_rotate(rot.values[1], [1.0, 0, 0]), [0, 0, -1], atol=1e-6)
    frame = animkit.evaluate(scene, anim, 1.0)
    np.testing.assert_allclose(frame.node_world[scene.node_index("Child")][:3, 3], [1, 2, 0], atol=1e-6)
    tri = frame.meshes[0].positions
    np.testing.assert_allclose(tri[np.argmax(tri[:, 2] ** 2)], [1, 2, -1], atol=1e-5)  # the vertex (1, 0, 0)
    assert scene.meshes[0].indices.tolist() == [[0, 2, 1]]  # winding reversed


@pytest.mark.parametrize(("kind", "bits"), [(b"bin ", 32), (b"bin ", 64), (b"tzip", 32), (b"bzip", 32), (b"bzip", 64)])
def test_minimal_file_in_every_encoding(tmp_path: Path, kind: bytes, bits: int) -> None:
    text = load_bytes(tmp_path, MINIMAL.encode(), "text.x")
    body = MINIMAL.encode().split(b"\n", 1)[1] if kind == b"tzip" else binary_body(MINIMAL_TOKENS, bits)
    data = x_file(body, kind, bits)
    if kind == b"bin " and bits == 32:
        assert len(data) == 668  # the size formats.md gives
    assert_same_scene(text, load_bytes(tmp_path, data, "other.x"), atol=0 if kind == b"tzip" else 1e-6)


def test_mszip_blocks_share_history(tmp_path: Path) -> None:
    """A body of several 32 KiB blocks, each using the previous block as its dictionary."""
    cube = (corpus_dir() / "assimp" / "X" / "test_cube_text.x").read_bytes()
    body = cube[16:] + b"\n" + b"".join(f"Frame Pad{i} {{ }}\n".encode() for i in range(6000))
    data = x_file(body, b"tzip")
    assert struct.unpack_from("<H", data, 20)[0] == 32768  # more than one full block
    second = 20 + 4 + struct.unpack_from("<H", data, 22)[0]
    raw_size, comp_size = struct.unpack_from("<HH", data, second)
    with pytest.raises(zlib.error):  # block 2 cannot be inflated without block 1's history
        zlib.decompressobj(-15).decompress(data[second + 6:second + 4 + comp_size])
    scene = load_bytes(tmp_path, data)
    assert len(scene.nodes) == 2 + 6000
    assert_same_scene(animkit.load(corpus_dir() / "assimp" / "X" / "test_cube_text.x"),
                      load_bytes(tmp_path, x_file(cube[16:], b"tzip", shared_history=False), "plain.x"))


FRAME_AND_KEYS = """xof 0303txt 0032
AnimTicksPerSecond { 10; }
Frame Bone {
 FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;; }
}
AnimationSet S {
 Animation {
  %s
  { Bone }
 }
}
"""


def _pose(tmp_path: Path, keys: str, name: str) -> np.ndarray:
    scene = load_bytes(tmp_path, (FRAME_AND_KEYS % keys).encode(), name)
    return animkit.evaluate(scene, 0, 1.0).node_world[0]


def test_rotation_key_equals_matrix_key_and_trs_order(tmp_path: Path) -> None:
    """The same pose as type-0/1/2 keys and as a type-4 matrix key (S @ R @ T in file layout)."""
    c, s = np.cos(0.6), np.sin(0.6)  # half angle 0.6 about the file's Y axis
    q = f"0;1;10;4;{c:.9f},0,{s:.9f},0;;;"
    rot = np.array([[1 - 2 * s * s, 0, 2 * c * s], [0, 1, 0], [-2 * c * s, 0, 1 - 2 * s * s]])  # textbook R(q)
    scale, move = np.diag([2.0, 3.0, 4.0]), np.array([5.0, 6.0, 7.0])
    m = np.eye(4)
    m[:3, :3] = scale @ rot  # row vectors: scale first, then rotate, then translate
    m[3, :3] = move
    flat = ",".join(f"{v:.9f}" for v in m.reshape(-1))
    separate = _pose(tmp_path, f"AnimationKey {{ {q} }} AnimationKey {{ 1;1;10;3;2,3,4;;; }} "
                     "AnimationKey { 2;1;10;3;5,6,7;;; }", "a.x")
    matrix = _pose(tmp_path, f"AnimationKey {{ 4;1;10;16;{flat};;; }}", "b.x")
    np.testing.assert_allclose(separate, matrix, atol=1e-6)
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    np.testing.assert_allclose(separate, mirror @ m.T @ mirror, atol=1e-6)
    assert _pose(tmp_path, f"AnimationKey {{ 3;1;10;16;{flat};;; }}", "c.x") == pytest.approx(matrix)


QUIRKS = """xof 0303txt 0032
template UserThing { <11111111-2222-3333-4444-555555555555> DWORD a; array FLOAT b[a]; [...] }
Header { 1; 0; 1; }
UserThing stuff { 2; 1.0, 2.0;; }   # unknown user data
Material Red { 1.0;0.0;0.0;1.0;; 5.0; 0.0;0.0;0.0;; 0.0;0.0;0.0;; TextureFileName { "Tex\\\\RED.PNG"; } }
Frame Top {
 FrameTransformMatrix { 1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0;; }
 Frame Arm {
  FrameTransformMatrix relative { 1,0,0,0, 0,1,0,0, 0,0,1,0, 1,0,0,1;; }
 }
 Mesh Quad {
  5;                          // four corners of a quad and one loose vertex
  0.0;0.0;0.0;, 2.0;0.0;0.0;, 2.0;2.0;0.0; 0.0;2.0;0.0;, -1.#IND00;5.0;0.0;;
  1;
  4;0,1,2,3;,
  MeshNormals { 2; 0;0;-1;, 0;0;1;; 1; 4; 0,0,1,1;; }
  MeshMaterialList { 1; 1; 0;; { Red } }
  XSkinMeshHeader { 1; 1; 1; }
  SkinWeights { "Arm"; 2; 1, 2; 1.0, 1.0; 1,0,0,0, 0,1,0,0, 0,0,1,0, -1,0,0,1;; }
 }
}
Frame Other { }
Mesh Loose { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3; 0,1,2;; }
AnimationSet Wave {
 Animation {
  AnimationKey { 0; 2; 0; 4; 1,0,0,0;;, 10; 4; 0.707107,0,0,0.707107;;; }
  AnimationOptions { 1; 1; }
  { Top }
 }
}
"""


def test_separator_quirks_references_and_unweighted_vertices(tmp_path: Path) -> None:
    (tmp_path / "tex").mkdir()
    (tmp_path / "tex" / "red.png").write_bytes(b"png")
    with pytest.warns(animkit.LossyConversionWarning, match="no AnimTicksPerSecond; using 4800"):
        scene = load_bytes(tmp_path, QUIRKS.encode())
    assert [n.name for n in scene.nodes] == ["Top", "Arm", "Other", "Loose"]
    assert scene.nodes[3].extras["kind"] == "x_global_mesh"
    quad = scene.meshes[scene.nodes[0].mesh]
    assert quad.num_triangles == 2 and quad.num_vertices == 4  # the loose vertex is not used
    assert {tuple(p) for p in quad.positions.tolist()} == {(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0)}
    np.testing.assert_allclose(np.abs(quad.normals[:, 2]), 1.0)
    red = scene.materials[quad.material]
    assert red.name == "Red" and red.textures["diffuse"] == "Tex\\RED.PNG"
    assert red.texture_paths["diffuse"] == str((tmp_path / "tex" / "red.png").resolve())
    skin = scene.skins[scene.nodes[0].skin]
    assert [scene.nodes[j].name for j in skin.joints] == ["Arm", "Top"]  # + the mesh's frame for unweighted ones
    np.testing.assert_allclose(skin.inverse_bind[1], np.eye(4))
    anim = scene.animations[0]
    assert anim.extras["ticks_per_second"] == 4800 and anim.duration == pytest.approx(10 / 4800)
    assert anim.extras["x_options"][0]["position_quality"] == 1
    # at the end the frame Top has turned 90 degrees about z; vertices 1, 2 follow Arm, 0, 3 follow Top
    frame = animkit.evaluate(scene, anim, anim.duration)
    moved = frame.meshes[0].positions
    top = frame.node_world[0]
    for i, p in enumerate(quad.positions):
        bone = quad.joints[i, 0]
        expected = (top if skin.joints[bone] == 0 else frame.node_world[1] @ skin.inverse_bind[bone]) @ [*p, 1.0]
        np.testing.assert_allclose(moved[i], expected[:3], atol=1e-5)
    info = scene.source
    assert info.template_declarations == 1
    assert info.count("UserThing") == 1 and info.change("UserThing").action == "dropped"
    assert {"template": "UserThing", "count": 1} in info.to_json()["x_skipped_objects"]  # info --json's layout
    assert load_bytes(tmp_path, QUIRKS.encode(), "g.x", ticks_per_second=10).animations[0].duration == pytest.approx(1.0)


def test_files_without_the_extension_are_detected_by_content(tmp_path: Path) -> None:
    scene = load_bytes(tmp_path, MINIMAL.encode(), "model.dat")
    assert scene.source_format == "x" and len(scene.nodes) == 2


def _slow_record_starts(values: np.ndarray, start: int, count: int, extra: int) -> list[int]:
    out, p = [], start
    for _ in range(count):
        out.append(p)
        p += int(values[p]) + 1 + extra
    return out


@pytest.mark.parametrize("extra", [0, 1])
def test_record_starts_matches_a_loop(extra: int) -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        sizes = rng.integers(0, 7, size=int(rng.integers(1, 300)))
        values = np.concatenate([np.concatenate([[n], rng.random(n), [0] * extra]) for n in sizes])
        got = record_starts(values, 0, sizes.shape[0], extra)
        assert got is not None and got.tolist() == _slow_record_starts(values, 0, sizes.shape[0], extra)
    assert record_starts(np.array([3.0, 1, 2]), 0, 1) is None
    assert record_starts(np.array([2.0, 1, 2, 5.5, 1]), 0, 2) is None


def test_read_x_keeps_the_file_terms() -> None:
    xf = read_x(MINIMAL.encode())
    assert xf.encoding == "text" and xf.version == "03.03" and xf.ticks_per_second == 30
    assert [f.name for f in xf.frames] == ["Root", "Child"] and xf.frames[1].parent == 0
    mesh = xf.frames[1].meshes[0]
    assert mesh.face_sizes.tolist() == [3] and mesh.face_indices.tolist() == [0, 1, 2]
    keys = xf.animation_sets[0].animations[0].keys
    assert keys[0].key_type == 0 and keys[0].times.tolist() == [0, 30]
    np.testing.assert_allclose(keys[0].values[1], [0.707107, 0, 0.707107, 0])


def test_cli_info_and_sample(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = corpus_dir() / "assimp" / "X" / "Testwuson.X"
    assert cli_main(["info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == "x" and [a["name"] for a in info["animations"]] == ["Wuson_Run", "Wuson_Walk", "Wuson_Bind"]
    assert info["animations"][1]["duration_s"] == pytest.approx(3.6)
    assert info["details"]["x_file"]["encoding"] == "text" and info["meshes"][0]["skinned"]
    out = tmp_path / "pose.npz"
    assert cli_main(["sample", str(path), "--animation", "Wuson_Walk", "--time", "1.5", "-o", str(out)]) == 0
    with np.load(out) as npz:
        assert npz["mesh_0_positions"].shape == (3205, 3)
        assert npz["node_world"].shape == (39, 4, 4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cli_main(["info", str(corpus_dir() / "assimp" / "X" / "test_cube_compressed.x")]) == 0


@pytest.mark.parametrize("name", ["BCN_Epileptic.X", "Testwuson.X", "anim_test.x", "kwxport_test_cubewithvcolors.x", "test.x"])
def test_corpus_text_files_as_binary_f64_and_bzip(name: str) -> None:
    """Each corpus text file transcoded to bin / bin 0064 / bzip gives the same Scene (to the text's 6 decimals)."""
    from animkit.io.x import from_bytes
    from animkit.io.x.transcode import text_to_binary

    path = corpus_dir() / "assimp" / "X" / name
    data = path.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        text = from_bytes(data, path)
        for bits, packed in ((32, False), (64, False), (32, True)):
            other = from_bytes(text_to_binary(data, bits, packed), path)
            assert_same_scene(text, other, atol=0.0 if bits == 64 else 2e-6)


INSTANCES = """xof 0303txt 0032
Mesh Shared { 6; 0;0;0;, 1;0;0;, 1;1;0;, 0;1;0;, 2;0;0;, 2;1;0;;
 3; 5;0,1,4,5,2;, 3;0,2,3;, 4;0,1,2,3;;
 MeshMaterialList { 2; 3; 0,1,1;; Material A { 1;1;1;1;; 1; 0;0;0;; 0;0;0;; } Material B { 0;0;1;1;; 1; 0;0;0;; 0;0;0;; } }
}
Frame Left { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, -5,0,0,1;; } { Shared } }
Frame Right { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 5,0,0,1;; } { Shared } }
"""


def test_mesh_references_polygons_of_any_size_and_material_parts(tmp_path: Path) -> None:
    """A top-level mesh placed by two frames ({ Shared }), a pentagon + triangle + quad, two materials."""
    scene = load_bytes(tmp_path, INSTANCES.encode())
    assert len(scene.meshes) == 2  # one part per material, shared by both instances
    assert [m.num_triangles for m in scene.meshes] == [3, 3]  # pentagon: 3; triangle + quad: 1 + 2
    parts = [(n.name, scene.nodes[n.parent].name, n.mesh) for n in scene.nodes if n.mesh is not None]
    assert parts == [("Shared:0", "Left", 0), ("Shared:1", "Left", 1), ("Shared:0", "Right", 0), ("Shared:1", "Right", 1)]
    assert [scene.materials[m.material].name for m in scene.meshes] == ["A", "B"]
    frame = animkit.evaluate(scene, None, 0.0)
    xs = [mf.positions[:, 0] for mf in frame.meshes]
    assert xs[0].min() == pytest.approx(-5.0) and xs[2].max() == pytest.approx(7.0)
    area = 0.0  # the fan covers the pentagon (area 1.5; corner 1 is on the edge 0-4) exactly
    p, t = scene.meshes[0].positions, scene.meshes[0].indices
    for a, b, c in t:
        area += 0.5 * np.cross(p[b] - p[a], p[c] - p[a])[2]
    assert area == pytest.approx(-1.5)  # counter-clockwise in the file's x, y; the winding flip reverses it


def test_every_corpus_x_file_loads_and_validates() -> None:
    folder = corpus_dir() / "assimp" / "X"
    files = [p for p in folder.rglob("*") if p.suffix.lower() == ".x" and p.stat().st_size]
    assert len(files) >= 8
    for path in files:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = animkit.load(path)
        assert animkit.validate(scene) == []
        assert scene.meshes and all(m.num_triangles for m in scene.meshes)
    with pytest.raises(animkit.FormatError, match="empty"):
        animkit.load(folder / "invalid" / "empty.x")


def _skin_file(num_bones: int, rng: np.random.Generator) -> tuple[str, np.ndarray]:
    """A 4-vertex mesh under num_bones sibling frames, every bone weighting every vertex; also the weights."""
    weights = rng.random((num_bones, 4)) + 0.1
    weights /= weights.sum(axis=0)
    frames, skins = [], []
    for b in range(num_bones):
        m = np.eye(4)
        m[3, :3] = rng.normal(size=3)
        m[:3, :3] *= 1.0 + 0.1 * b % 0.5
        off = np.eye(4)
        off[3, :3] = rng.normal(size=3)
        frames.append(f"Frame B{b} {{ FrameTransformMatrix {{ {','.join(f'{x:.6f}' for x in m.reshape(-1))};; }} }}")
        skins.append(f'SkinWeights {{ "B{b}"; 4; 0,1,2,3; {",".join(f"{w:.9f}" for w in weights[b])}; '
                     f"{','.join(f'{x:.6f}' for x in off.reshape(-1))};; }}")
    text = ("xof 0303txt 0032\n" + "\n".join(frames) + "\nFrame M { Mesh Q { 4; 0;0;0;, 1;0;0;, 1;1;0;, 0;1;1;; 1; 4;0,1,2,3;;\n"
            + "\n".join(skins) + "\n} }\n")
    return text, weights


def _slow_skinned(scene: animkit.Scene, xf) -> np.ndarray:
    """Reference: loop over the file's bones and vertices, sum w * world(bone) @ offset @ v (right-handed)."""
    from animkit.io.x.convert import to_rh_matrix

    world = animkit.evaluate(scene, None, 0.0).node_world
    mesh = xf.frames[-1].meshes[0]
    out = np.zeros((4, 3))
    for bone in mesh.bones:
        node = scene.node_index(bone.name)
        palette = world[node] @ to_rh_matrix(bone.offset)
        for v, w in zip(bone.vertices, bone.weights, strict=True):
            p = mesh.positions[v] * [1, 1, -1]
            out[v] += w * (palette @ [*p, 1.0])[:3]
    return out


def test_many_influences_per_vertex_match_a_loop(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    text, _ = _skin_file(6, rng)
    scene = load_bytes(tmp_path, text.encode())
    mesh = scene.meshes[0]
    assert mesh.joints.shape == (4, 6) and np.all(np.diff(mesh.weights, axis=1) <= 0)  # heaviest first
    skinned = animkit.evaluate(scene, None, 0.0).meshes[0].positions
    order = np.lexsort(np.round(mesh.positions, 4).T[::-1])
    reference = _slow_skinned(scene, read_x(text.encode()))
    ref_order = np.lexsort(np.round(read_x(text.encode()).frames[-1].meshes[0].positions * [1, 1, -1], 4).T[::-1])
    np.testing.assert_allclose(skinned[order], reference[ref_order], atol=1e-4)
    text, _ = _skin_file(70, rng)
    with pytest.warns(animkit.LossyConversionWarning, match="keep their 64 largest"):
        wide = load_bytes(tmp_path, text.encode(), "wide.x")
    assert wide.meshes[0].joints.shape == (4, 64)
    np.testing.assert_allclose(wide.meshes[0].weights.sum(axis=1), 1.0, atol=1e-6)


def test_plain_decimals_equal_numpys_parser() -> None:
    """The vectorised decimal parser gives exactly NumPy's values, and declines what it does not handle."""
    from animkit.io.x.tokens import plain_decimals

    rng = np.random.default_rng(11)
    texts = []
    for _ in range(3000):  # 1 to 15 digits, a point anywhere (or none), either sign
        digits = "".join(str(d) for d in rng.integers(0, 10, int(rng.integers(1, 16))))
        cut = int(rng.integers(0, len(digits) + 2))
        number = digits if cut > len(digits) else digits[:cut] + "." + digits[cut:]
        texts.append(("-" if rng.random() < 0.4 else "") + number)
    texts += ["-0", "0.", ".5", "-.5", "007", "123456789012345", "4294967295", "0.000001", "999999.999999999"]
    chunk = "  ".join(texts).encode()
    np.testing.assert_array_equal(plain_decimals(chunk), np.fromstring(chunk, sep=" "))
    for bad in (b"1e5", b"+1", b"1-2", b"1..2", b"- 1", b".", b"1234567890123456", b"1\t2"):
        assert plain_decimals(bad) is None, bad
    assert plain_decimals(b"   ").shape == (0,)


def test_msvc_nan_spellings_read_as_zero_and_nul_padding(tmp_path: Path) -> None:
    text = (b"xof 0303txt 0032\r\nMesh M {\r\n 3; -1.#IND00;2;0;, 1.#QNB;0;0;, 0;-1.#J;1.#INF00;;\r\n"
            b" 1; 3;0,1,2;;\r\n}\r\n\0\0\0\0")
    scene = load_bytes(tmp_path, text)
    np.testing.assert_array_equal(scene.meshes[0].positions, [[0, 2, 0], [0, 0, 0], [0, 0, 0]])
