"""glTF import: the features of files animkit did not write, and bad input -> FormatError.

Hand-made documents (JSON + base64 buffers) exercise data URIs, .bin files, matrices,
multi-primitive meshes, triangle strips, sparse and normalized accessors and
CUBICSPLINE outputs.  Bad input must raise ``FormatError`` from the reader itself
(``animkit.io.gltf.reader.load``, not the registry's safety net): invalid JSON,
out-of-bounds accessors and views, URIs leaving the folder (never read), truncated GLB.
"""

from __future__ import annotations

import base64
import json
import struct
import sys
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.errors import FormatError, UnsupportedFeatureError
from animkit.io.gltf.reader import load as read_gltf
from animkit.io.gltf.writer import write_gltf
from helpers import corpus_dir, fuzz_examples
from test_gltf_js import skinned_strip


def document(buffer: bytes, **parts: object) -> dict:
    doc = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": len(buffer),
           "uri": "data:application/octet-stream;base64," + base64.b64encode(buffer).decode()}]}
    doc.update(parts)
    return doc


def write(tmp_path: Path, doc: dict, name: str = "t.gltf") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def triangle_doc(extra_prims: bool = False) -> dict:
    """One triangle (float32 positions at byte 0, uint16 indices at 36), optionally a strip too."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
    strip = np.array([0, 1, 2, 3], np.uint16)
    buf = pos.tobytes() + np.array([0, 1, 2, 0], np.uint16).tobytes() + strip.tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 6},
             {"buffer": 0, "byteOffset": 56, "byteLength": 8}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                 {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
                 {"bufferView": 2, "componentType": 5123, "count": 4, "type": "SCALAR"}]
    prims = [{"attributes": {"POSITION": 0}, "indices": 1}]
    if extra_prims:
        prims.append({"attributes": {"POSITION": 0}, "indices": 2, "mode": 5})
    matrix = [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 5, 6, 7, 1]  # column-major: scale 2, translate (5, 6, 7)
    return document(buf, bufferViews=views, accessors=accessors, meshes=[{"primitives": prims}],
                    nodes=[{"name": "tri", "mesh": 0, "matrix": matrix}], scenes=[{"nodes": [0]}], scene=0)


def test_data_uri_matrix_node_and_triangle(tmp_path: Path) -> None:
    scene = read_gltf(write(tmp_path, triangle_doc()))
    assert len(scene.nodes) == 1 and scene.meshes[0].indices.tolist() == [[0, 1, 2]]
    np.testing.assert_allclose(scene.nodes[0].translation, [5, 6, 7])
    np.testing.assert_allclose(scene.nodes[0].scale, [2, 2, 2])
    world = animkit.evaluate(scene).meshes[0].positions
    np.testing.assert_allclose(world[1], [7, 6, 7])


def test_second_primitive_goes_on_a_child_node_and_strips_become_triangles(tmp_path: Path) -> None:
    scene = read_gltf(write(tmp_path, triangle_doc(extra_prims=True)))
    assert [n.name for n in scene.nodes] == ["tri", "tri_primitive1"]
    assert scene.nodes[1].parent == 0 and scene.nodes[1].mesh == 1
    assert scene.meshes[1].indices.tolist() == [[0, 1, 2], [1, 3, 2]]  # glTF: odd strip triangles (i, i+2, i+1)


def test_sparse_normalized_and_cubic_animation(tmp_path: Path) -> None:
    times = np.array([0.0, 1.0], np.float32)
    # CUBICSPLINE translation: per key in-tangent, value, out-tangent
    cubic = np.array([[0, 0, 0], [0, 0, 0], [3, 0, 0], [3, 0, 0], [1, 0, 0], [0, 0, 0]], np.float32)
    q = np.array([[0, 0, 0, 32767], [0, 0, 23170, 23170]], np.int16)  # normalized shorts
    sparse_idx = np.array([1], np.uint8)
    sparse_val = np.array([[0, 4, 0]], np.float32)
    buf = times.tobytes() + cubic.tobytes() + q.tobytes() + sparse_idx.tobytes() + b"\0\0\0" + sparse_val.tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": 72},
             {"buffer": 0, "byteOffset": 80, "byteLength": 16}, {"buffer": 0, "byteOffset": 96, "byteLength": 1},
             {"buffer": 0, "byteOffset": 100, "byteLength": 12}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
                 {"bufferView": 1, "componentType": 5126, "count": 6, "type": "VEC3"},
                 {"bufferView": 2, "componentType": 5122, "normalized": True, "count": 2, "type": "VEC4"},
                 {"componentType": 5126, "count": 2, "type": "VEC3",
                  "sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 4}}}]
    anim = {"samplers": [{"input": 0, "output": 1, "interpolation": "CUBICSPLINE"}, {"input": 0, "output": 2},
                         {"input": 0, "output": 3, "interpolation": "STEP"}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}},
                         {"sampler": 1, "target": {"node": 0, "path": "rotation"}},
                         {"sampler": 2, "target": {"node": 1, "path": "scale"}}]}
    doc = document(buf, bufferViews=views, accessors=accessors, animations=[anim],
                   nodes=[{"name": "a", "children": [1]}, {"name": "b"}])
    scene = read_gltf(write(tmp_path, doc))
    s0, s1, s2 = scene.animations[0].samplers
    assert s0.interpolation == "CUBICSPLINE" and s0.values.tolist() == [[0, 0, 0], [1, 0, 0]]
    assert s0.out_tangents[0].tolist() == [3, 0, 0] and s0.in_tangents[1].tolist() == [3, 0, 0]
    np.testing.assert_allclose(s1.values[1], [0, 0, 23170 / 32767, 23170 / 32767], rtol=1e-6)
    assert s2.values.tolist() == [[0, 0, 0], [0, 4, 0]]
    # Hermite at s = 0.5 with v0 = 0, v1 = 1, b0 = a1 = 3: 0.5 + 0.125 * 3 - 0.125 * 3 = 0.5
    f = animkit.evaluate(scene, 0, 0.5)
    assert f.node_world[0, 0, 3] == pytest.approx(0.5)


def test_separate_bin_and_textures_next_to_a_gltf(tmp_path: Path) -> None:
    scene = skinned_strip(2)
    write_gltf(scene, tmp_path / "strip.gltf")
    assert (tmp_path / "strip.bin").is_file()
    back = read_gltf(tmp_path / "strip.gltf")
    assert back.meshes[0].num_vertices == 16 and back.skins[0].num_joints == 3


@pytest.mark.extra("gltf")
def test_textures_embedded_in_glb_survive_a_round_trip(tmp_path: Path) -> None:
    from PIL import Image

    Image.new("RGB", (4, 2), (200, 10, 10)).save(tmp_path / "skin.bmp")
    scene = skinned_strip(2)
    scene.materials = [animkit.Material("m", textures={"diffuse": "skin.bmp"},
                                        texture_paths={"diffuse": str(tmp_path / "skin.bmp")})]
    scene.meshes[0].material = 0
    write_gltf(scene, tmp_path / "a.glb")
    back = read_gltf(tmp_path / "a.glb")
    entry = back.materials[0].extras["embedded_textures"]["diffuse"]
    assert entry["mime_type"] == "image/png" and entry["data"].startswith(b"\x89PNG")
    write_gltf(back, tmp_path / "b.gltf")  # from embedded bytes to a file beside the .gltf
    with Image.open(tmp_path / "skin.png") as img:
        assert img.size == (4, 2) and img.convert("RGB").getpixel((0, 0)) == (200, 10, 10)


# -- bad input ----------------------------------------------------------------------------------


def test_invalid_json(tmp_path: Path) -> None:
    path = tmp_path / "bad.gltf"
    path.write_text('{"asset": {"version": "2.0"}, "nodes": [')
    with pytest.raises(FormatError, match="invalid JSON"):
        read_gltf(path)
    path.write_text("[1, 2]")
    with pytest.raises(FormatError, match="not a glTF document"):
        read_gltf(path)
    with pytest.raises(FormatError):
        animkit.load(path)


@pytest.mark.parametrize(("text", "by_orjson"), [
    (b'{"asset": {"version": "2.0"}, "nodes": [{"name": "\\u00e9", "translation": [1e-310, -0.0, 3]}]}', True),
    (b'\xef\xbb\xbf{"asset": {"version": "2.0"}, "nodes": [{"translation": [0.1, 2.5e3, 17]}]}', True),
    (b'{"asset": {"version": "2.0"}, "extras": {"a": NaN, "b": 1e400}}', False),  # only json reads these
    (b'{"asset": {"version": "2.0"}, "extras": {"s": "\\ud800"}}', False),  # a lone surrogate
    (b'{"asset": {"version": "2.0"}, "nodes": [', False),
    (b'{"asset": {"version": "2.0"}, "extras": ' + b"[" * 1100 + b"]" * 1100 + b"}", False),  # past orjson's depth
    (b'{"asset": {"version": "2.0"}, "name": "\xff"}', False),
])
def test_orjson_reads_what_json_reads_and_leaves_every_error_to_it(
        text: bytes, by_orjson: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """The fast JSON path (orjson) gives the document, or the FormatError, the standard json module gives; it is
    the path that reads a valid document (``fast_json`` answers), and leaves every other text to json."""
    from animkit.io.gltf import reader

    start = 3 if text.startswith(b"\xef\xbb\xbf") else 0
    assert (reader.fast_json(text, start) is not None) == by_orjson

    def parse() -> object:
        try:
            return reader.parse_document(text, Path("t.gltf"))._items
        except FormatError as exc:
            return str(exc)

    assert reader._orjson is not None, "orjson is a core dependency"
    with monkeypatch.context() as patch:
        if by_orjson:  # parse_document takes orjson's answer: json is not asked
            patch.setattr(reader.json, "loads", lambda *_a, **_k: pytest.fail("json read a document orjson read"))
        fast = parse()
    monkeypatch.setattr(reader, "_orjson", None)
    slow = parse()
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 5000))  # repr of the 1,100 nested lists
    try:
        assert repr(fast) == repr(slow)  # repr: NaN != NaN
    finally:
        sys.setrecursionlimit(limit)


def test_extras_nested_a_thousand_levels_are_read_and_written_without_them(tmp_path: Path) -> None:
    """A node's extras nested 1,020 levels (orjson reads up to 1,024): the writer used to recurse past the
    interpreter's limit (RecursionError); it now leaves out what nests past EXTRAS_DEPTH, and keeps the rest."""
    from animkit.io.gltf.writer import EXTRAS_DEPTH

    doc = {"asset": {"version": "2.0"}, "nodes": [{"name": "n", "extras": {"deep": "DEEP", "kept": [1, {"a": 2}]}}],
           "scenes": [{"nodes": [0]}]}
    path = tmp_path / "deep.gltf"
    path.write_text(json.dumps(doc).replace('"DEEP"', "[" * 1020 + "]" * 1020))
    scene = animkit.load(path)
    depth, value = 0, scene.nodes[0].extras["deep"]
    while value:
        depth, value = depth + 1, value[0]
    assert depth == 1019
    animkit.save(scene, tmp_path / "out.glb")
    back = animkit.load(tmp_path / "out.glb")
    assert back.nodes[0].extras["kept"] == [1, {"a": 2}] and "deep" not in back.nodes[0].extras
    shallow = {"x": "SHALLOW"}
    scene.nodes[0].extras = json.loads(json.dumps(shallow).replace('"SHALLOW"', "[" * (EXTRAS_DEPTH - 2) + "1" +
                                                                   "]" * (EXTRAS_DEPTH - 2)))
    animkit.save(scene, tmp_path / "shallow.glb")
    assert animkit.load(tmp_path / "shallow.glb").nodes[0].extras == scene.nodes[0].extras


def test_empty_file_and_wrong_version(tmp_path: Path) -> None:
    (tmp_path / "e.glb").write_bytes(b"")
    with pytest.raises(FormatError, match="empty"):
        read_gltf(tmp_path / "e.glb")
    with pytest.raises(UnsupportedFeatureError, match="1.0"):
        read_gltf(write(tmp_path, {"asset": {"version": "1.0"}}))


@pytest.mark.parametrize(("where", "value", "match"), [
    ("accessor_count", 5, "need"),
    ("accessor_offset", 40, "need"),
    ("view_length", 4000, "runs past the end"),
    ("index", 9, "out of bounds"),
    ("accessor_ref", 7, "out of range"),
    ("buffer_length", 1 << 20, "declares"),
])
def test_out_of_bounds(tmp_path: Path, where: str, value: int, match: str) -> None:
    doc = triangle_doc()
    if where == "accessor_count":
        doc["accessors"][0]["count"] = value
    elif where == "accessor_offset":
        doc["accessors"][0]["byteOffset"] = value
    elif where == "view_length":
        doc["bufferViews"][0]["byteLength"] = value
    elif where == "index":
        raw = bytearray(base64.b64decode(doc["buffers"][0]["uri"].split(",")[1]))
        raw[48:50] = struct.pack("<H", value)
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(raw)).decode()
    elif where == "accessor_ref":
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = value
    else:
        doc["buffers"][0]["byteLength"] = value
    with pytest.raises(FormatError, match=match):
        read_gltf(write(tmp_path, doc))


@pytest.mark.parametrize("uri", ["../secret.bin", "sub/../../secret.bin", "%2E%2E/secret.bin", "/etc/hostname",
                                 "file:///etc/hostname", "C:/secret.bin", "http://example.invalid/x.bin"])
def test_buffer_uri_outside_the_folder_is_never_read(tmp_path: Path, uri: str, monkeypatch: pytest.MonkeyPatch) -> None:
    inner = tmp_path / "model"
    inner.mkdir()
    (tmp_path / "secret.bin").write_bytes(b"\0" * 64)
    doc = triangle_doc()
    doc["buffers"][0]["uri"] = uri
    path = write(inner, doc)
    read: list[str] = []
    original = Path.read_bytes

    def spy(self: Path) -> bytes:
        read.append(str(self))
        return original(self)

    monkeypatch.setattr(Path, "read_bytes", spy)
    with pytest.raises(FormatError, match="outside the file's folder"):
        read_gltf(path)
    assert read == [str(path)]  # only the .gltf itself


def test_truncated_glb_every_cut(tmp_path: Path) -> None:
    write_gltf(skinned_strip(2), tmp_path / "s.glb")
    data = (tmp_path / "s.glb").read_bytes()
    cuts = sorted(set(range(0, 40)) | set(range(40, len(data), max(1, len(data) // 60))))
    for cut in cuts:
        (tmp_path / "cut.glb").write_bytes(data[:cut])
        with pytest.raises(FormatError) as err:
            read_gltf(tmp_path / "cut.glb")
        assert err.value.offset is not None and 0 <= err.value.offset <= cut, (cut, err.value.offset)
        if cut >= 20:  # the 12-byte header and a chunk header are there: the length field (byte 8) is at fault
            assert err.value.offset == 8 and f"says {len(data)} bytes" in err.value.reason, err.value.reason


def test_malformed_structures(tmp_path: Path) -> None:
    bad = [
        {"nodes": [{"translation": "abc"}]},
        {"nodes": [{"children": [0]}]},
        {"nodes": [{"children": [1]}, {"children": [0]}]},
        {"nodes": [{"mesh": 3}]},
        {"nodes": 5},
        {"accessors": [{"bufferView": 0, "componentType": 1, "count": 1, "type": "VEC3"}],
         "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]},
        {"accessors": [{"componentType": 5126, "count": 1 << 40, "type": "VEC3"}],
         "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]},
    ]
    for i, parts in enumerate(bad):
        doc = {"asset": {"version": "2.0"}, **parts}
        with pytest.raises(FormatError):
            read_gltf(write(tmp_path, doc, f"b{i}.gltf"))


@pytest.mark.filterwarnings("ignore::animkit.LossyConversionWarning")
def test_fuzzed_glb_raises_only_format_errors(tmp_path: Path) -> None:
    write_gltf(skinned_strip(2), tmp_path / "s.glb")
    data = (tmp_path / "s.glb").read_bytes()
    rng = np.random.default_rng(11)
    for k in range(fuzz_examples(60)):
        raw = bytearray(data)
        for pos in rng.integers(0, len(raw), size=int(rng.integers(1, 8))):
            raw[pos] = int(rng.integers(0, 256))
        path = tmp_path / f"f{k % 4}.glb"
        path.write_bytes(bytes(raw))
        try:
            read_gltf(path)
        except (FormatError, UnsupportedFeatureError):
            pass


JUNK = [None, -1, 1 << 40, 0.5, "x", [], [1, "a"], {}, {"a": 1}, True]


def _paths(obj: object, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, prefix + (i,))
    return out


@pytest.mark.filterwarnings("ignore::animkit.LossyConversionWarning")
def test_fuzzed_json_fields_raise_only_format_errors(tmp_path: Path) -> None:
    write_gltf(skinned_strip(2, "CUBICSPLINE"), tmp_path / "s.gltf")
    base = json.loads((tmp_path / "s.gltf").read_text())
    paths = [p for p in _paths(base) if p[0] not in ("asset",)]
    rng = np.random.default_rng(5)
    for k in range(fuzz_examples(150)):
        doc = json.loads(json.dumps(base))
        for _ in range(int(rng.integers(1, 3))):
            where = paths[int(rng.integers(len(paths)))]
            node = doc
            try:
                for key in where[:-1]:
                    node = node[key]
                node[where[-1]] = JUNK[int(rng.integers(len(JUNK)))]
            except (KeyError, IndexError, TypeError):
                continue
        path = write(tmp_path, doc, f"j{k % 4}.gltf")
        try:
            read_gltf(path)
        except (FormatError, UnsupportedFeatureError):
            pass


def test_morph_targets_read_in_one_block_equal_the_per_accessor_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The one-copy path for plainly laid out morph targets against read_accessor one target at a time."""
    from animkit.io.gltf import reader

    source = animkit.load(corpus_dir() / "assimp" / "MD2" / "faerie.md2")
    path = tmp_path / "faerie.glb"
    write_gltf(source, path)
    fast = read_gltf(path)
    calls = []
    monkeypatch.setattr(reader, "plain_vec3_block", lambda *a: calls.append(1) or False)
    slow = read_gltf(path)
    assert calls and fast.meshes[0].num_morph_targets == 198
    for a, b in zip(fast.meshes, slow.meshes, strict=True):
        assert a.morph_targets.tobytes() == b.morph_targets.tobytes()
        assert a.morph_normals.tobytes() == b.morph_normals.tobytes()
    np.testing.assert_allclose(fast.meshes[0].morph_targets, source.meshes[0].morph_targets, atol=0)


def test_plain_accessor_reads_equal_read_accessor(tmp_path: Path) -> None:
    """accessors.read_plain (raw JSON, few checks) against read_accessor on every accessor; odd ones are left to it."""
    from animkit.io.gltf import accessors, reader

    path = tmp_path / "bcn.glb"
    write_gltf(animkit.load(corpus_dir() / "assimp" / "X" / "BCN_Epileptic.X"), path)
    data = path.read_bytes()
    text, binary = reader.split_glb(data, path)
    gltf = reader.parse_document(text, path)
    buffers = reader.load_buffers(gltf, path.parent, binary, path)
    tables = accessors.raw_tables(gltf)
    plain = 0
    for index in range(len(gltf.accessors)):
        fast = accessors.read_plain(tables, buffers, index)
        slow = accessors.read_accessor(gltf, buffers, index, path)
        if fast is not None:
            plain += 1
            assert fast.dtype == slow.dtype and fast.tobytes() == slow.tobytes() and fast.flags.writeable
    assert plain == len(gltf.accessors) == 195
    first = tables[0][0]
    for change in ({"normalized": True}, {"sparse": {}}, {"count": 0}, {"componentType": 5130}, {"bufferView": 10**6},
                   {"byteOffset": -4}, {"count": 10**9}):
        assert accessors.read_plain(([{**first, **change}], tables[1]), buffers, 0) is None
    assert accessors.read_plain(tables, buffers, True) is None and accessors.read_plain(None, buffers, 0) is None


@pytest.mark.parametrize("model", ["X/BCN_Epileptic.X", "MD2/faerie.md2", "BVH/01_01.bvh"])
def test_plain_animation_equals_the_checked_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, model: str) -> None:
    """Reader.plain_animation (all samplers' checks at once, shared key times) against checked_animation,
    channel by channel, bytes for bytes; and files it must leave to checked_animation."""
    from animkit.io.gltf import reader

    path = tmp_path / "model.glb"
    write_gltf(animkit.load(corpus_dir() / "assimp" / model), path)
    plain = reader.Reader.plain_animation
    read: list[animkit.Animation | None] = []
    monkeypatch.setattr(reader.Reader, "plain_animation", lambda self, a, ga: read.append(plain(self, a, ga)) or read[-1])
    fast = read_gltf(path)
    assert read and None not in read  # every animation came from plain_animation, not the checked read
    calls = []
    monkeypatch.setattr(reader.Reader, "plain_animation", lambda self, a, ga: calls.append(a))
    slow = read_gltf(path)
    assert calls and len(fast.animations) == len(slow.animations) > 0
    for fa, sa in zip(fast.animations, slow.animations, strict=True):
        assert [(c.sampler, c.node, c.path) for c in fa.channels] == [(c.sampler, c.node, c.path) for c in sa.channels]
        for f, s in zip(fa.samplers, sa.samplers, strict=True):
            assert f.interpolation == s.interpolation and f.times.tobytes() == s.times.tobytes()
            assert f.values.tobytes() == s.values.tobytes() and f.values.dtype == s.values.dtype
            assert (f.frames is None) == (s.frames is None) and f.num_targets == s.num_targets
            if f.frames is not None:
                assert f.frames.tobytes() == s.frames.tobytes()


def test_plain_animation_leaves_bad_and_unnormalised_keys_to_the_checked_read(tmp_path: Path) -> None:
    """Falling times stay a FormatError and off-unit rotations a warning plus normalisation (checked_animation)."""
    path = tmp_path / "bcn.glb"
    write_gltf(animkit.load(corpus_dir() / "assimp" / "X" / "BCN_Epileptic.X"), path)
    from animkit.io.gltf import reader

    text, binary = reader.split_glb(path.read_bytes(), path)
    doc = json.loads(text)
    samplers = doc["animations"][0]["samplers"]
    rot = next(c["sampler"] for c in doc["animations"][0]["channels"] if c["target"]["path"] == "rotation"
               and doc["accessors"][samplers[c["sampler"]]["input"]]["count"] > 2)
    out = doc["accessors"][doc["animations"][0]["samplers"][rot]["output"]]
    view = doc["bufferViews"][out["bufferView"]]
    start = view.get("byteOffset", 0) + out.get("byteOffset", 0)
    scaled = bytearray(binary)
    first = np.frombuffer(scaled, np.float32, 4, start).copy()
    scaled[start:start + 16] = (first * 2).astype(np.float32).tobytes()
    with pytest.warns(animkit.errors.LossyConversionWarning, match="not of unit length"):
        scene = reader.read_document(_glb(doc, bytes(scaled)), path)
    np.testing.assert_allclose(np.linalg.norm(scene.animations[0].samplers[rot].values[0]), 1.0, atol=1e-6)
    times = doc["accessors"][doc["animations"][0]["samplers"][rot]["input"]]
    view = doc["bufferViews"][times["bufferView"]]
    start = view.get("byteOffset", 0) + times.get("byteOffset", 0)
    falling = bytearray(binary)
    falling[start + 4:start + 8] = np.float32(-1.0).tobytes()
    with pytest.raises(FormatError, match="not strictly increasing"):
        reader.read_document(_glb(doc, bytes(falling)), path)


def _glb(doc: dict, binary: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


@pytest.mark.extra("render")
def test_gltfs_in_one_folder_share_an_identical_texture_and_never_overwrite_another(tmp_path: Path) -> None:
    from PIL import Image

    def textured(colour: tuple[int, int, int], folder: Path) -> animkit.Scene:
        folder.mkdir(exist_ok=True)
        Image.new("RGB", (4, 2), colour).save(folder / "skin.png")
        scene = skinned_strip(2)
        scene.materials = [animkit.Material("m", textures={"diffuse": "skin.png"},
                                            texture_paths={"diffuse": str(folder / "skin.png")})]
        scene.meshes[0].material = 0
        return scene

    out = tmp_path / "out"
    out.mkdir()
    write_gltf(textured((200, 10, 10), tmp_path / "a"), out / "a.gltf")
    first = (out / "skin.png").read_bytes()
    write_gltf(textured((200, 10, 10), tmp_path / "b"), out / "b.gltf", overwrite=False)  # the same image: shared
    assert (out / "skin.png").read_bytes() == first and read_gltf(out / "b.gltf").materials
    write_gltf(textured((10, 200, 10), tmp_path / "c"), out / "c.gltf", overwrite=False)  # another image: a new name
    assert (out / "skin.png").read_bytes() == first
    assert json.loads((out / "c.gltf").read_text())["images"][0]["uri"] == "skin_1.png"
    with Image.open(out / "skin_1.png") as img:
        assert img.convert("RGB").getpixel((0, 0)) == (10, 200, 10)
