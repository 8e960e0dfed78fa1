"""Bad .3ds input raises animkit.FormatError (chunk offset and reason), never another exception or a hang."""

from __future__ import annotations

import struct
import time

import numpy as np
import pytest

import animkit
import tds_writer as w
from animkit.io.tds import load as tds_load
from animkit.io.tds import parse
from helpers import corpus_dir, fuzz_examples

SMALL = w.file([w.cube("Cube")], [w.node("Cube", w.pos_track([(0, (0, 0, 0)), (30, (1, 2, 3))]),
                                          w.rot_track([(0, 0.0, (0, 0, 1)), (30, 1.0, (0, 0, 1))]), node_id=0)])


def load_bytes(tmp_path, data: bytes, name: str = "bad.3ds") -> animkit.Scene:
    p = tmp_path / name
    p.write_bytes(data)
    return tds_load(p)


def test_empty_file(tmp_path):
    with pytest.raises(animkit.FormatError, match="empty") as err:
        load_bytes(tmp_path, b"")
    assert err.value.offset == 0
    with pytest.raises(animkit.FormatError):
        animkit.load(corpus_dir() / "assimp" / "3DS" / "invalid" / "empty.3ds")


def test_truncation_at_every_byte():
    """The root chunk claims the whole file: every cut is an error at a byte the cut still holds."""
    for cut in range(len(SMALL)):
        with pytest.raises(animkit.FormatError) as err:
            parse(SMALL[:cut])
        assert err.value.offset is not None and 0 <= err.value.offset <= cut, cut


def top_level_chunks(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, id, end) of the chunks directly inside the 0x4D4D root, read with struct alone."""
    out, at = [], 6
    while at + 6 <= len(data):
        cid, length = struct.unpack_from("<HI", data, at)
        out.append((at, cid, at + length))
        at += length
    return out


def test_truncation_with_a_consistent_root_length(tmp_path):
    """Cut the file and fix the root length: a cut between the root's chunks is a smaller valid file,
    one inside a chunk leaves it running past its parent (an error at that chunk's offset)."""
    chunks = top_level_chunks(SMALL)
    assert [cid for _, cid, _ in chunks] == [0x0002, 0x3D3D, 0xB000]  # version, editor, keyframer
    assert chunks[-1][2] == len(SMALL)
    loaded = {}
    for cut in range(8, len(SMALL)):
        data = bytearray(SMALL[:cut])
        data[2:6] = struct.pack("<I", cut)
        try:
            loaded[cut] = load_bytes(tmp_path, bytes(data))
        except animkit.FormatError as exc:
            inside = next(start for start, _, end in chunks if start <= cut < end)
            assert exc.offset is not None and inside <= exc.offset < cut, (cut, exc.offset)
            assert "past its parent" in exc.reason or "header" in exc.reason, exc.reason
    version_end, editor_end = chunks[0][2], chunks[1][2]
    assert sorted(loaded) == [version_end, editor_end]
    for scene in loaded.values():
        animkit.validate(scene)
        assert scene.animations == []  # the keyframer is the last chunk: never in a prefix
    assert loaded[version_end].meshes == []
    (cube,) = loaded[editor_end].meshes  # the editor chunk holds the one cube, flat-shaded:
    corners_per_vertex = 3  # each corner is split once per face it touches (three normals differ)
    assert (cube.num_vertices, cube.num_triangles) == (corners_per_vertex * len(w.CUBE_VERTICES), len(w.CUBE_FACES))
    full = load_bytes(tmp_path, SMALL)
    assert len(full.meshes) == 1 and len(full.animations) == 1


def test_chunk_longer_than_its_parent(tmp_path):
    obj = w.cube("Cube")
    data = bytearray(w.file([obj]))
    at = data.find(struct.pack("<H", 0x4110))  # the vertex list
    data[at + 2:at + 6] = struct.pack("<I", 10_000)
    with pytest.raises(animkit.FormatError, match="past its parent") as err:
        load_bytes(tmp_path, bytes(data))
    assert err.value.offset == at


def test_zero_length_chunk(tmp_path):
    data = w.file([w.chunk(0x1234)[:2] + struct.pack("<I", 0)], None)
    with pytest.raises(animkit.FormatError, match="shorter than its 6-byte header"):
        load_bytes(tmp_path, data)


def test_key_count_far_larger_than_the_chunk(tmp_path):
    huge = w.track(0xB020, [w.key(0, (0, 0, 0))], count=2**31)
    data = w.file([w.cube("Cube")], [w.node("Cube", huge, node_id=0)])
    start = time.perf_counter()
    with pytest.raises(animkit.FormatError, match="claims 2147483648 keys"):
        load_bytes(tmp_path, data)
    assert time.perf_counter() - start < 5.0  # a hang guard, not a speed target


def test_parent_ids_forming_a_cycle(tmp_path):
    nodes = [w.node("A", node_id=0, parent=1), w.node("B", node_id=1, parent=0)]
    with pytest.raises(animkit.FormatError, match="parent cycle"):
        load_bytes(tmp_path, w.file([w.cube("A"), w.cube("B")], nodes))
    with pytest.raises(animkit.FormatError, match="parent cycle"):
        load_bytes(tmp_path, w.file([w.cube("A")], [w.node("A", node_id=3, parent=3)]))


def test_face_index_past_the_vertex_count(tmp_path):
    obj = w.tri_object("Tri", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 3)])
    with pytest.raises(animkit.FormatError, match="face index 3 past its 3 vertices"):
        load_bytes(tmp_path, w.file([obj]))


@pytest.mark.parametrize("compiled", [True, False])
def test_a_vertex_with_a_smoothing_mask_per_face_is_refused(tmp_path, monkeypatch, compiled):
    """A fan whose every face has its own mask: vertex 0's 3,999 masks pair up 16 million times, past the file's
    budget (2^20 steps for its 12,030 smoothed corners), refused before the normals' C or NumPy code runs, naming
    the object, its 0x4100 chunk and the vertex; 65,533 faces (4.3e9 steps) are refused as soon."""
    from animkit.ops import normals

    monkeypatch.setattr(normals, "COMPILED", compiled and normals.COMPILED)

    def never(*args: object, **kwargs: object) -> None:  # 18 s in C, about 20 min in NumPy before the budget
        raise AssertionError("the normals ran before the budget refused them")

    monkeypatch.setattr(normals, "split_normals", never)
    monkeypatch.setattr(normals, "compute_normals", never)
    data = w.file([w.cube("Box01"), w.fan("Fan", 4000, smoothing=np.arange(1, 4000))])
    with pytest.raises(animkit.FormatError) as err:
        load_bytes(tmp_path, data)
    assert err.value.reason == ("object 'Fan': vertex 0 has 3,999 different smoothing masks among its faces; the "
                                "normals would take 1.6e7 steps (at most 1.0e6 for this file)")
    assert err.value.offset == data.index(b"Fan\0") + 4  # the 0x4100 chunk after the 0x4000 chunk's name
    assert data[err.value.offset:err.value.offset + 2] == b"\x00\x41"
    with pytest.raises(animkit.FormatError, match="vertex 0 has 65,532 different .* take 4.3e9 steps .* 1.3e7 for"):
        load_bytes(tmp_path, w.file([w.fan("Fan", 65_533, smoothing=np.arange(1, 65_533))]))


def test_the_refused_vertex_is_numbered_as_its_object_numbers_it(tmp_path):
    """The masks' vertex in a mesh of some of an object's faces (one material's, its vertices renumbered): the
    message gives the object's vertex (the hub, its last)."""
    n = 3000
    ring = [(np.cos(a), np.sin(a), 0.0) for a in np.linspace(0, 6.0, n + 1)]
    faces = [(i, i + 1, n + 1) for i in range(n)]
    obj = w.tri_object("Two", ring + [(0, 0, 1)], faces, smoothing=list(range(1, n + 1)),
                       groups=[("a", list(range(10))), ("b", list(range(10, n)))])
    with pytest.raises(animkit.FormatError, match=f"object 'Two': vertex {n + 1} has 2,990 different smoothing"):
        load_bytes(tmp_path, w.file([w.material("a"), w.material("b"), obj]))


def test_an_object_without_vertices_or_faces_loads(tmp_path):
    """Empty vertex and face lists (counts of 0; a fuzzer's find: the finite check once raised ValueError)."""
    scene = load_bytes(tmp_path, w.file([w.tri_object("Empty", [], [])]))
    assert [(m.name, m.num_vertices, m.num_triangles) for m in scene.meshes] == [("Empty", 0, 0)]


def test_not_a_3ds_file(tmp_path):
    with pytest.raises(animkit.FormatError, match="not a 3DS file"):
        parse(w.chunk(0x1234, b"abcd"))


def test_sniff_by_content(tmp_path):
    p = tmp_path / "model.bin"
    p.write_bytes(SMALL)
    assert animkit.load(p).source_format == "3ds"


def _mutations(data: bytes, rng: np.random.Generator) -> bytes:
    buf = bytearray(data)
    kind = rng.integers(4)
    if kind == 0:  # flip random bytes
        for pos in rng.integers(0, len(buf), rng.integers(1, 8)):
            buf[pos] ^= int(rng.integers(1, 256))
    elif kind == 1:  # overwrite a u32 with a big or small number (lengths, counts)
        pos = int(rng.integers(0, len(buf) - 4))
        buf[pos:pos + 4] = struct.pack("<I", int(rng.choice([0, 1, 5, 6, 0xFFFF, 0x7FFFFFFF, 0xFFFFFFFF])))
    elif kind == 2:  # truncate
        buf = buf[: int(rng.integers(0, len(buf)))]
    else:  # duplicate a slice into another place
        a, b = sorted(rng.integers(0, len(buf), 2).tolist())
        pos = int(rng.integers(0, len(buf)))
        buf[pos:pos] = buf[a:b][:256]
    return bytes(buf)


def test_fuzz_mutated_corpus_files(tmp_path):
    """Each mutated file loads or raises FormatError; ANIMKIT_FUZZ_EXAMPLES scales the run (default 150)."""
    root = corpus_dir() / "assimp" / "3DS"
    sources = [p.read_bytes() for p in sorted(root.glob("*.3ds")) + sorted(root.glob("*.3DS"))]
    rng = np.random.default_rng(1234)
    target = tmp_path / "fuzz.3ds"
    for i in range(fuzz_examples(150)):
        data = _mutations(sources[i % len(sources)], rng)
        target.write_bytes(data)
        start = time.perf_counter()
        try:
            tds_load(target)  # the loader itself, not the registry's safety net
        except animkit.FormatError:
            pass
        assert time.perf_counter() - start < 5.0, f"example {i} took too long"


def test_an_object_with_no_vertices_loads_as_an_empty_mesh(tmp_path):
    # found by the 3ds fuzz harness: a 0-record float array was reshaped to (0, -1) in the finiteness check
    path = tmp_path / "empty.3ds"
    path.write_bytes(w.file([w.tri_object("e", [], []), w.cube("c")]))
    scene = animkit.load(path)
    assert [(m.num_vertices, m.num_triangles) for m in scene.meshes] == [(0, 0), (24, 12)]
