"""``_fbxbin.mesh_columns`` (the corner split of ``geometry.read_mesh``) against the NumPy path, and the zlib
arrays ``_fbxbin.tree`` inflates itself against ``binary._Reader.array``: on every corpus mesh and file, and on
meshes and files built here (random polygons, layers of every mapping and reference mode, indices out of range;
zlib streams whole, cut, damaged, padded, of the wrong size, past ``max_inflated_bytes``): the same MeshData or
tree, bit for bit, or the same FormatError."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io.collada.geometry import folded_compiled, unique_rows
from animkit.io.fbx import binary, geometry, parse
from animkit.io.fbx.document import Obj
from animkit.io.fbx.tree import FBXNode, Where
from helpers import corpus_dir

needs_mesh = pytest.mark.skipif(geometry._COMPILED_MESH is None, reason="animkit.io.fbx._fbxbin is not built")
WHERE = Where("m.fbx", True)
MESH_FIELDS = ("positions", "points", "triangles", "material", "normals", "colors")


def _same_mesh(a: geometry.MeshData, b: geometry.MeshData) -> None:
    for f in MESH_FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert (x is None) == (y is None), f
        if x is not None:
            assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), f
    assert (a.num_points, a.report) == (b.num_points, b.report)
    assert [n for n, _ in a.uvs] == [n for n, _ in b.uvs]
    assert all(u.dtype == v.dtype and u.tobytes() == v.tobytes() for (_, u), (_, v) in zip(a.uvs, b.uvs, strict=True))


def _outcome(geo: Obj, compiled: bool) -> geometry.MeshData | str:
    try:
        return geometry.read_mesh(geo, WHERE, compiled=compiled)
    except FormatError as exc:
        return str(exc)


@needs_mesh
def test_compiled_corner_split_equals_the_numpy_path_on_the_corpus_meshes() -> None:
    meshes = corners = 0
    for path in sorted(p for p in (corpus_dir() / "assimp" / "FBX").rglob("*") if p.suffix.lower() == ".fbx"):
        doc = parse(path.read_bytes(), path)
        for geo in doc.objects.values():
            if geo.node.child("Vertices") is None or geo.node.child("PolygonVertexIndex") is None:
                continue
            assert geometry._read_mesh_compiled(geo, doc.where) is not None, (path.name, geo.name)  # answered itself
            _same_mesh(geometry.read_mesh(geo, doc.where, compiled=True), geometry.read_mesh(geo, doc.where, compiled=False))
            meshes += 1
            corners += geo.node.child("PolygonVertexIndex").props[0].shape[0] if doc.binary else 0
    assert meshes > 40 and corners > 40000


def _element(name: str, mapping: str, reference: str, values: list[tuple[str, np.ndarray]], extra: tuple = ()) -> FBXNode:
    kids = [FBXNode("MappingInformationType", [mapping]), FBXNode("ReferenceInformationType", [reference]), *extra]
    return FBXNode(name, [0], kids + [FBXNode(n, [a]) for n, a in values])


def _random_mesh(rng: np.random.Generator) -> Obj:
    points = int(rng.integers(3, 40))
    sizes = rng.integers(1, 7, int(rng.integers(1, 30)))
    corners = int(sizes.sum())
    pvi = rng.integers(0, points, corners)
    ends = np.cumsum(sizes) - 1
    pvi[ends] = ~pvi[ends]
    if rng.random() < 0.15:
        pvi[-1] = ~pvi[-1]  # an unclosed last polygon
    if rng.random() < 0.05:
        pvi[int(rng.integers(0, corners))] = points + int(rng.integers(0, 3))  # past the control points
    kids = [FBXNode("Vertices", [rng.standard_normal(points * 3)]),
            FBXNode("PolygonVertexIndex", [pvi.astype(rng.choice([np.int32, np.int64]))])]
    polygons = sizes.shape[0]

    def mapped() -> tuple[str, int]:
        mapping = str(rng.choice(["ByPolygonVertex", "ByVertice", "ByControlPoint", "ByPolygon", "AllSame",
                                  "NoMappingInformation"] + (["ByEdge"] if rng.random() < 0.05 else [])))
        return mapping, {"ByPolygonVertex": corners, "ByPolygon": polygons, "AllSame": 1,
                         "NoMappingInformation": 1}.get(mapping, points)

    def layer(name: str, data: str, index: str, width: int) -> FBXNode:
        mapping, count = mapped()
        direct = rng.random() < 0.4
        rows = count if direct else int(rng.integers(1, 12))
        rows += int(rng.random() < 0.05)  # one row past the direct count: still in range
        values = [(data, rng.standard_normal(rows * width).round(3))]
        if not direct:
            table = rng.integers(-2 if rng.random() < 0.3 else 0, rows + (rng.random() < 0.05), count + int(rng.random() < 0.05))
            values.append((index, table.astype(np.int32)))
        elif rng.random() < 0.05:
            values[0] = (data, np.zeros(0))
        return _element(name, mapping, "Direct" if direct else "IndexToDirect", values,
                        (FBXNode("Name", [f"set{len(kids)}"]),))

    if rng.random() < 0.8:
        kids.append(layer("LayerElementNormal", "Normals", "NormalsIndex", 3))
    for _ in range(int(rng.integers(0, 3))):
        kids.append(layer("LayerElementUV", "UV", "UVIndex", 2))
    if rng.random() < 0.4:
        kids.append(layer("LayerElementColor", "Colors", "ColorIndex", 4))
    if rng.random() < 0.7:
        mapping, count = mapped()
        slots = rng.integers(-1, 4, count + int(rng.random() < 0.05) - int(rng.random() < 0.05))
        kids.append(_element("LayerElementMaterial", mapping, "IndexToDirect", [("Materials", slots.astype(np.int32))]))
    return Obj(1, "Geometry", "m", "Mesh", FBXNode("Geometry", [1, "m", "Mesh"], kids, 40), {})


@needs_mesh
def test_compiled_corner_split_equals_the_numpy_path_on_random_meshes() -> None:
    """Polygons of 1 to 6 corners (an unclosed last one), normals / UV sets / colours / materials of every mapping,
    Direct and IndexToDirect (-1 and other negative indices, an index or a value past its table): the same
    MeshData, or the same FormatError, both ways; most meshes answered by the compiled split itself."""
    rng = np.random.default_rng(24)
    errors = answered = 0
    for _ in range(600):
        geo = _random_mesh(rng)
        fast, slow = _outcome(geo, True), _outcome(geo, False)
        if isinstance(slow, str):
            errors += 1
            assert fast == slow
        else:
            assert not isinstance(fast, str)
            _same_mesh(fast, slow)
            answered += geometry._read_mesh_compiled(geo, WHERE) is not None
    assert errors > 30 and answered > 300


@needs_mesh
def test_compiled_corner_split_refuses_bad_block_and_specs() -> None:
    pvi = np.array([0, 1, ~2], np.int64)
    with pytest.raises(ValueError):
        geometry._COMPILED_MESH(pvi, 3, [], (3, None), np.empty(8 * 3, np.int64))  # one column short
    with pytest.raises(TypeError):
        geometry._COMPILED_MESH(pvi, 3, [(0, None)], (3, None), np.empty(10 * 3, np.int64))
    with pytest.raises(ValueError):
        geometry._COMPILED_MESH(pvi.astype(np.int32), 3, [], (3, None), np.empty(9 * 3, np.int64))
    assert geometry._COMPILED_MESH(pvi, 3, [(7, None, 1)], (3, None), np.empty(10 * 3, np.int64)) is None
    assert geometry._COMPILED_MESH(pvi, 2, [], (3, None), np.empty(9 * 3, np.int64)) is None  # point 2 of 2
    block = np.empty(9 * 3, np.int64)
    assert geometry._COMPILED_MESH(pvi, 3, [], (2, np.array([5], np.int64)), block) == (1, 1)
    assert block[:3].tolist() == [0, 1, 2] and block[15:18].tolist() == [0, 1, 2] and block[24:].tolist() == [5, 5, 5]
    with pytest.raises(ValueError):
        geometry._COMPILED_MESH(pvi, 3, [], (3, None), np.empty(10 * 3, np.int64), True)  # dedup: one column short
    odd = np.frombuffer(bytearray(8 * 3 * 9 + 1), np.int64, 3 * 9, 1)  # int64 values at an odd address
    assert not odd.flags.aligned
    with pytest.raises(ValueError):
        geometry._COMPILED_MESH(pvi, 3, [], (3, None), odd)
    assert geometry._COMPILED_MESH(_unaligned(pvi), 3, [], (3, None), block) is None  # not read here: the NumPy path
    assert geometry._COMPILED_MESH(pvi, 3, [(0, _unaligned(pvi * 0), 1)], (3, None), np.empty(10 * 3, np.int64)) is None
    assert geometry._COMPILED_MESH(pvi, 3, [], (2, _unaligned(np.array([5], np.int64))), block) is None


def _unaligned(values: np.ndarray) -> np.ndarray:
    """A read-only copy of ``values`` that does not start 8-byte aligned."""
    raw = bytearray(values.nbytes + 1)
    raw[1:] = values.tobytes()
    out = np.frombuffer(bytes(raw), values.dtype, values.shape[0], 1)
    assert not out.flags.aligned
    return out


@needs_mesh
def test_compiled_corner_split_dedup_equals_unique_rows_or_declines() -> None:
    """With ``dedup`` the corners' first and inverse after the columns, those of unique_rows over the columns points,
    layers, material; V = -1, nothing written there, where num_points x the layers' rows reach 2**62."""
    pvi = np.array([0, 1, ~2, 2, 1, ~0, 0, 1, ~2], np.int64)
    layers = [(1, np.array([1, 0, 1], np.int64), 2), (3, None, 3)]  # control point via a table; all the same
    block = np.full(13 * 9, 77, np.int64)
    p, t, v = geometry._COMPILED_MESH(pvi, 3, layers, (2, np.array([4, 0, 4], np.int64)), block, True)
    assert (p, t, v) == (3, 3, 6)  # the first and last polygons the same corners
    columns = [block[:9], block[8 * 9:9 * 9], block[9 * 9:10 * 9], block[10 * 9:11 * 9]]
    first, inverse = unique_rows(np.stack(columns, axis=1))
    assert block[11 * 9:11 * 9 + v].tolist() == first.tolist() and block[12 * 9:].tolist() == inverse.tolist()
    block = np.full(12 * 9, 77, np.int64)
    assert geometry._COMPILED_MESH(pvi, 2**61, [(1, None, 8)], (3, None), block, True) == (3, 3, -1)
    assert (block[10 * 9:] == 77).all()


# -- zlib arrays ------------------------------------------------------------------------------------------------


def _fbx(arrays: list[bytes]) -> bytes:
    """A binary FBX 7.4 file of one record ``A`` per array property (code + header + payload)."""
    out = bytearray(binary.MAGIC + b"\x1a\x00" + struct.pack("<I", 7400))
    for prop in arrays:
        end = len(out) + 13 + 1 + len(prop)
        out += struct.pack("<IIIB", end, 1, len(prop), 1) + b"A" + prop
    return bytes(out + bytes(13))


def _zarray(code: str, values: np.ndarray, stream: bytes | None = None, count: int | None = None) -> bytes:
    raw = values.astype(binary.ARRAYS[code]).tobytes()
    z = zlib.compress(raw) if stream is None else stream
    return code.encode() + struct.pack("<III", values.shape[0] if count is None else count, 1, len(z)) + z


def _tree(data: bytes, compiled: bool, cap: int | None = None) -> FBXNode | str:
    try:
        return binary.parse_binary(data, "z.fbx", cap, compiled=compiled)[0]
    except FormatError as exc:
        return str(exc)


def _same_tree(a: FBXNode | str, b: FBXNode | str) -> None:
    assert type(a) is type(b), (a, b)
    if isinstance(a, str):
        assert a == b
        return
    assert isinstance(b, FBXNode)
    assert [(c.name, c.where) for c in a.children] == [(c.name, c.where) for c in b.children]
    for x, y in zip(a.children, b.children, strict=True):
        (p,), (q,) = x.props, y.props
        assert p.dtype == q.dtype and p.tobytes() == q.tobytes() and p.flags.writeable == q.flags.writeable


INFLATERS = ["libdeflate", "zlib"]


def _inflater(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``binary.INFLATE`` as ``name`` says: libdeflate's (the default where the ``deflate`` package is installed:
    skipped without it) or None (zlib only)."""
    if name == "libdeflate":
        deflate = pytest.importorskip("deflate", reason="the deflate package (libdeflate) is not installed")
        assert binary.INFLATE is deflate.zlib_decompress  # installed: the default
    else:
        monkeypatch.setattr(binary, "INFLATE", None)


@pytest.mark.skipif(binary._fbxbin is None, reason="animkit.io.fbx._fbxbin is not built")
@pytest.mark.parametrize("inflater", INFLATERS)
def test_zlib_arrays_inflated_in_c_equal_the_python_reader(inflater: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Whole streams of every array type (levels 0 to 9), streams cut short or without their checksum, with bytes
    past their end, with a byte changed, raw deflate (no zlib header), a declared count above or below the
    inflated one, empty: the same arrays (read-only, same dtype and bytes) or the same FormatError, with libdeflate
    first (zlib where it refuses) and with zlib alone; and the two inflaters give the same trees too."""
    _inflater(inflater, monkeypatch)
    rng = np.random.default_rng(5)
    cases: list[bytes] = []
    for code in "fdlibc":
        values = rng.integers(-50, 50, int(rng.integers(1, 4000)))
        raw = values.astype(binary.ARRAYS[code]).tobytes()
        good = zlib.compress(raw, int(rng.integers(0, 10)))
        cases.append(_fbx([_zarray(code, values, good)]))
        cases.append(_fbx([_zarray(code, values, good + b"tail")]))  # past the stream's end: unused
        cases.append(_fbx([_zarray(code, values, good[:-4])]))  # no checksum
        cases.append(_fbx([_zarray(code, values, good[:int(rng.integers(2, len(good)))])]))
        cases.append(_fbx([_zarray(code, values, good, values.shape[0] + 1)]))
        cases.append(_fbx([_zarray(code, values, good, values.shape[0] - 1)]))
        raw_deflate = zlib.compressobj(6, zlib.DEFLATED, -15)
        cases.append(_fbx([_zarray(code, values, raw_deflate.compress(raw) + raw_deflate.flush())]))
        for _ in range(6):
            bad = bytearray(good)
            bad[int(rng.integers(0, len(bad)))] ^= 1 << int(rng.integers(0, 8))
            cases.append(_fbx([_zarray(code, values, bytes(bad))]))
    cases.append(_fbx([_zarray("d", np.zeros(0))]))
    errors = 0
    for case in cases:
        slow = _tree(case, False)
        errors += isinstance(slow, str)
        _same_tree(_tree(case, True), slow)
        with monkeypatch.context() as m:
            m.setattr(binary, "INFLATE", None)
            _same_tree(_tree(case, False), slow)
    assert errors > 40


@pytest.mark.parametrize("compiled", [True, False])
def test_libdeflate_trees_equal_zlib_trees_on_the_corpus(compiled: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every binary corpus FBX with zlib arrays: the tree with libdeflate first is the tree zlib alone reads (arrays
    bit for bit, read-only), by the compiled walk and the Python walk."""
    _inflater("libdeflate", monkeypatch)
    if compiled and binary._fbxbin is None:
        pytest.skip("animkit.io.fbx._fbxbin is not built")
    files = sorted(p for p in corpus_dir().rglob("*") if p.suffix.lower() == ".fbx" and binary.is_binary(p.read_bytes()))
    inflated = 0
    for path in files:
        data = path.read_bytes()
        fast = binary.parse_binary(data, path, compiled=compiled)[0]
        with monkeypatch.context() as m:
            m.setattr(binary, "INFLATE", None)
            slow = binary.parse_binary(data, path, compiled=compiled)[0]
        stack = [(fast, slow)]
        while stack:
            a, b = stack.pop()
            assert a.name == b.name and len(a.props) == len(b.props) and len(a.children) == len(b.children)
            for p, q in zip(a.props, b.props, strict=True):
                if isinstance(p, np.ndarray):
                    assert p.dtype == q.dtype and p.tobytes() == q.tobytes() and not p.flags.writeable
                    inflated += isinstance(p.base, memoryview) and isinstance(p.base.obj, bytearray)
                else:
                    assert p == q
            stack.extend(zip(a.children, b.children, strict=True))
    assert len(files) >= 5 and inflated > 50  # arrays libdeflate inflated (views of its bytearrays)


@pytest.mark.parametrize("compiled", [True, False])
def test_inflater_that_refuses_or_misreads_leaves_the_array_to_zlib(compiled: bool,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """An inflater that raises an Exception or gives other than the declared size is passed over (zlib reads the
    array: the same tree as zlib alone); a KeyboardInterrupt from it reaches the caller."""
    if compiled and binary._fbxbin is None:
        pytest.skip("animkit.io.fbx._fbxbin is not built")
    data = _fbx([_zarray("d", np.arange(300.0)), _zarray("i", np.arange(40))])
    monkeypatch.setattr(binary, "INFLATE", None)
    expected = _tree(data, compiled)
    assert isinstance(expected, FBXNode)
    calls: list[int] = []

    def refuses(buffer: memoryview, size: int) -> bytes:
        calls.append(size)
        raise ValueError("no")

    for fake in (refuses, lambda buffer, size: bytes(size - 1), lambda buffer, size: bytearray(size + 1), lambda b, s: 7):
        monkeypatch.setattr(binary, "INFLATE", fake)
        _same_tree(_tree(data, compiled), expected)
    assert sorted(set(calls)) == [160, 2400]  # each array asked for (twice where zlib is not compiled in)

    def interrupted(buffer: memoryview, size: int) -> bytes:
        raise KeyboardInterrupt

    monkeypatch.setattr(binary, "INFLATE", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _tree(data, compiled)


def _raw(code: str, values: np.ndarray) -> bytes:
    """A raw (encoding 0) array property of ``values``."""
    body = values.astype(binary.ARRAYS[code]).tobytes()
    return code.encode() + struct.pack("<III", values.shape[0], 0, len(body)) + body


@pytest.mark.skipif(binary._fbxbin is None, reason="animkit.io.fbx._fbxbin is not built")
def test_long_raw_arrays_are_aligned_at_every_offset_in_the_file() -> None:
    """Long raw arrays of every type at each of 8 offsets in the file: aligned (as the Python reader's copies are:
    compiled code, such as ``_numtext.dae_folded`` on an FBX mesh's Vertices, reads them as their C types), a view
    of the file's bytes where their values start aligned there, else of a copy; the same values as the Python
    reader's."""
    rng = np.random.default_rng(11)
    views = copies = 0
    for pad in range(8):
        arrays = [_raw(code, rng.integers(-9, 9, 5000 // np.dtype(binary.ARRAYS[code]).itemsize)) for code in "fdli"]
        data = _fbx([b"S" + struct.pack("<I", pad) + b"x" * pad, *arrays])
        fast, slow = _tree(data, True), _tree(data, False)
        assert isinstance(fast, FBXNode) and isinstance(slow, FBXNode)
        start = np.frombuffer(data, np.uint8).ctypes.data
        for x, y in zip(fast.children[1:], slow.children[1:], strict=True):
            (a,), (b,) = x.props, y.props
            assert a.flags.aligned and a.dtype == b.dtype and a.tobytes() == b.tobytes() and not a.flags.writeable
            at = data.find(a.tobytes()[:64], x.where)
            assert (a.base is data) == ((start + at) % a.itemsize == 0)
            views += a.base is data
            copies += a.base is not data
    assert views and copies


@pytest.mark.skipif(binary._fbxbin is None, reason="animkit.io.fbx._fbxbin is not built")
def test_short_raw_arrays_do_not_hold_the_files_bytes() -> None:
    """Raw (encoding 0) arrays of every type up to 4096 bytes view a copy of their bytes, as the Python reader's do,
    and longer ones the file's bytes in place (where their values start aligned there): the same values, read-only;
    the file's bytes are freed with the last long array (none here: with the tree)."""
    import sys

    rng = np.random.default_rng(3)
    short = [_raw(code, rng.integers(-9, 9, n)) for code in "fdlic" for n in (1, 4096 // np.dtype(binary.ARRAYS[code])
                                                                                     .itemsize)]
    data = _fbx([*short, _raw("d", rng.random(513))])  # 4104 bytes: a view, where its values start aligned
    fast, slow = _tree(data, True), _tree(data, False)
    _same_tree(fast, slow)
    assert isinstance(fast, FBXNode)
    bases = [c.props[0].base for c in fast.children]
    aligned = (np.frombuffer(data, np.uint8).ctypes.data + len(data) - 13 - 4104) % 8 == 0
    assert all(b is not data for b in bases[:-1]) and (bases[-1] is data) == aligned
    held = _fbx(short)
    before = sys.getrefcount(held)
    tree = _tree(held, True)
    assert isinstance(tree, FBXNode) and sys.getrefcount(held) == before  # no array holds the file's bytes


@pytest.mark.skipif(binary._fbxbin is None, reason="animkit.io.fbx._fbxbin is not built")
def test_zlib_arrays_inflated_in_c_draw_on_max_inflated_bytes_as_the_python_reader() -> None:
    """Three zlib arrays (one of them bool, inflated by the Python reader) under caps from 0 to past their sum:
    the same tree or the same error, at the array that passes the cap."""
    parts = [_zarray("d", np.arange(100.0)), _zarray("b", np.ones(50)), _zarray("i", np.arange(70))]
    data = _fbx(parts)
    total = 800 + 50 + 280
    outcomes = []
    for cap in (0, 799, 800, 849, 850, 851, total - 1, total, total + 1, None):
        fast, slow = _tree(data, True, cap), _tree(data, False, cap)
        _same_tree(fast, slow)
        outcomes.append(isinstance(slow, str))
    assert outcomes == [True] * 6 + [True, False, False, False]
    assert "max_inflated_bytes" in str(_tree(data, True, total - 1))


@pytest.mark.skipif(folded_compiled(np.zeros((3, 3)), np.zeros((1, 3), np.int64), np.array([3])) is None,
                    reason="animkit.io._numtext is not built")
def test_compiled_fold_test_through_the_corners_points_equals_fan_normals() -> None:
    """Random polygons of 3 to 9 corners (points random, on a plane, collinear, repeated, of tiny and huge
    magnitudes), their corners mapped to control points in random order: ``_numtext.dae_folded`` through the points
    marks the polygons ``fix_concave`` marks on the gathered positions (``fan_normals``); a corner past the points or a
    point past the positions declined (None)."""
    from animkit.io.collada.geometry import fan_normals

    rng = np.random.default_rng(9)
    marked_total = 0
    for _ in range(400):
        sizes = rng.integers(3, 10, int(rng.integers(1, 25)))
        c = geometry.corners_of(_pvi(sizes, rng), 10**6, WHERE, FBXNode("Geometry"))
        n = c.points.shape[0]
        kind = rng.integers(0, 4)
        positions = rng.standard_normal((n, 3)) * float(10.0 ** rng.integers(-30, 30))
        if kind == 1:
            positions[:, 2] = 0.5  # planar
        elif kind == 2:
            positions = np.outer(rng.standard_normal(n), [1.0, 2.0, 3.0])  # collinear
        elif kind == 3:
            positions = positions.round(0)[rng.integers(0, max(1, n // 2), n)]  # repeated points
        c.points = rng.permutation(n).astype(np.int64)
        tri, face = geometry.fan(c)
        got = folded_compiled(positions, tri, c.sizes, c.points)
        big = sizes[face] > 3
        _, facing, scale = fan_normals(positions.take(c.points, axis=0), tri[big], face[big], sizes.shape[0])
        want = np.zeros(sizes.shape[0], bool)
        want[face[big][facing < -1e-9 * scale]] = True
        assert got is not None and np.array_equal(got, np.flatnonzero(want))
        marked_total += got.shape[0]
    assert marked_total > 100
    one = np.array([4], np.int64)
    tri = np.array([[0, 1, 2], [0, 2, 3]], np.int64)
    points = np.arange(4, dtype=np.int64)
    assert folded_compiled(np.zeros((4, 3)), tri, one, points).size == 0
    assert folded_compiled(np.zeros((3, 3)), tri, one, points) is None  # a point past the positions
    assert folded_compiled(np.zeros((4, 3)), tri + 1, one, points) is None  # a corner past the points


def _pvi(sizes: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    pvi = np.arange(int(sizes.sum()), dtype=np.int64)
    ends = np.cumsum(sizes) - 1
    pvi[ends] = ~pvi[ends]
    return pvi
