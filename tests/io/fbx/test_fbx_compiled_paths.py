"""The compiled pieces of the FBX reader added for load speed (issue 17) against their Python references:
``_fbxbin.objects`` / ``connections`` against ``document.python_objects`` / ``python_connections`` and
``_fbxbin.unique_corners`` against ``collada.geometry.unique_rows``, on every corpus FBX (binary and ASCII) and
on inputs built here, and the Curve copy of ``animation._decoded`` against ``dataclasses.replace``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from animkit.io.collada.geometry import unique_rows
from animkit.io.fbx import animation, binary, document, geometry, parse
from animkit.io.fbx.text import is_ascii_fbx, parse_text
from animkit.io.fbx.tree import FBXNode, flat
from helpers import corpus_dir

needs_fbxbin = pytest.mark.skipif(not binary.COMPILED, reason="animkit.io.fbx._fbxbin is not built, or ANIMKIT_NO_NATIVE is set")


def _corpus_roots() -> list[tuple[str, FBXNode]]:
    out = []
    for path in sorted(p for p in (corpus_dir() / "assimp" / "FBX").rglob("*") if p.suffix.lower() == ".fbx"):
        data = path.read_bytes()
        if binary.is_binary(data[:32]):
            out.append((path.name, binary.parse_binary(data)[0]))
        elif is_ascii_fbx(data[:4096]):
            out.append((path.name, parse_text(data)[0]))
    return out


def _both(records: list[FBXNode]) -> tuple[tuple[dict, dict], tuple[dict, dict]]:
    compiled: tuple[dict, dict] = ({}, {})
    binary._fbxbin.connections(records, document.SCENE_ROOT_6, *compiled, np.ndarray, flat)
    python: tuple[dict, dict] = ({}, {})
    document.python_connections(records, *python)
    return compiled, python


def _same(a: tuple[dict, dict], b: tuple[dict, dict]) -> bool:
    """Equal dicts in the same key order, lists of equal pairs of the same types."""
    return all(list(x.keys()) == list(y.keys()) and all(
        [(type(c), c, type(p), p) for c, p in x[k]] == [(type(c), c, type(p), p) for c, p in y[k]] for k in x)
        for x, y in zip(a, b, strict=True))


@needs_fbxbin
def test_compiled_connections_equal_the_python_walk_on_the_corpus() -> None:
    links = 0
    for name, root in _corpus_roots():
        conns = root.child("Connections")
        if conns is None:
            continue
        compiled, python = _both(conns.children)
        assert _same(compiled, python), name
        links += sum(len(v) for v in python[0].values())
    assert links > 500


@needs_fbxbin
def test_compiled_connections_equal_the_python_walk_on_made_records() -> None:
    """OO, OP (property kept), PP (skipped), a property on an OO link (dropped), too few values, a first value
    that is not a str, the 6.x scene root in both spellings on either end (0), ASCII number runs (flattened),
    ids of mixed types, repeated links, and an unhashable id (TypeError from both)."""
    records = [FBXNode("C", ["OO", 5, 0]), FBXNode("C", ["OP", 6, 5, "DiffuseColor"]), FBXNode("C", ["PP", 7, 8, "x"]),
               FBXNode("C", ["OO", 9, 5, "ignored"]), FBXNode("C", ["OO", 1]), FBXNode("C", [3, 4, 5]),
               FBXNode("Connect", ["OO", "Model::Box", "Model::Scene"]),
               FBXNode("Connect", ["OO", "Scene\x00\x01Model", "Model::Box"]),
               FBXNode("C", ["OO", np.array([11, 12], np.int64)]), FBXNode("C", ["OP", np.array([13, 14]), 7]),
               FBXNode("C", ["OO", 2.5, "name"]), FBXNode("C", ["OO", 5, 0]), FBXNode("C", ["OP", 6, 5, 3]),
               FBXNode("C", ("OO", 15, 16)), FBXNode("C", [])]
    compiled, python = _both(records)
    assert _same(compiled, python)
    assert python[0][0] == [(5, None), ("Model::Box", None), (5, None)]
    assert python[1]["Model::Box"] == [(0, None)] == python[0]["Model::Box"]
    assert python[0][5] == [(6, "DiffuseColor"), (9, None), (6, None)] and 7 not in python[1]
    assert python[0][12] == [(11, None)] and python[0][14] == [(13, None)]
    unhashable = [FBXNode("C", ["OO", 1, 2]), FBXNode("C", ["OO", np.arange(100), 2])]
    for walk in (lambda c, p: binary._fbxbin.connections(unhashable, document.SCENE_ROOT_6, c, p, np.ndarray, flat),
                 lambda c, p: document.python_connections(unhashable, c, p)):
        with pytest.raises(TypeError):
            walk({}, {})


def _same_value(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_same_value(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and (a == b or a != a)


def _objects_both(records: list[FBXNode], templates: dict) -> None:
    """Both object walks over ``records``: the same ids in the same order, objects field by field (the same node,
    equal properties in the same order), the same GlobalSettings record."""
    compiled: tuple[dict, list] = ({}, [])
    got = binary._fbxbin.objects(records, templates, document.Obj, document.SCENE_ROOT_6, np.ndarray, flat, *compiled)
    python: tuple[dict, list] = ({}, [])
    want = document.python_objects(records, templates, *python)
    assert got is want
    assert compiled[1] == python[1] and [type(i) for i in compiled[1]] == [type(i) for i in python[1]]
    assert list(compiled[0]) == list(python[0])
    for oid, b in python[0].items():
        a = compiled[0][oid]
        assert type(a) is document.Obj and vars(a).keys() == vars(b).keys()
        assert _same_value([a.id, a.cls, a.name, a.kind], [b.id, b.cls, b.name, b.kind]) and a.node is b.node
        assert list(a.props) == list(b.props) and all(_same_value(a.props[k], b.props[k]) for k in b.props)


@needs_fbxbin
def test_compiled_objects_equal_the_python_walk_on_the_corpus() -> None:
    count = 0
    for _, root in _corpus_roots():
        objects = root.child("Objects")
        if objects is not None:
            _objects_both(objects.children, document._templates(root))
            count += len(objects.children)
    assert count > 400


@needs_fbxbin
def test_compiled_objects_equal_the_python_walk_on_made_records() -> None:
    """7.x ids with binary and ASCII names, 6.x names, a raw name that is not a str, a subtype that is not one, too
    few values, a bool or an array first (skipped), GlobalSettings twice (the last kept), the scene root in both
    spellings, a repeated id (listed once, the last kept), properties over a template and without one."""
    p70 = FBXNode("Properties70", [], [FBXNode("P", ["Lcl Translation", "t", "", "A", 1.0, 2.0, 3.0]),
                                       FBXNode("P", ["Visibility", "b", "", "", 0])])
    records = [FBXNode("Model", [10, "Box\x00\x01Model", "Mesh"], [p70]), FBXNode("Model", [11, "Model::Cone", 5]),
               FBXNode("Geometry", [12.5]), FBXNode("Material", ["Material::Red"]),
               FBXNode("Model", ["Model::Scene", "Null"]), FBXNode("Model", ["Scene\x00\x01Model"]),
               FBXNode("GlobalSettings", [], [p70]), FBXNode("Deformer", [True, "x", "y"]), FBXNode("Pose", []),
               FBXNode("Video", [np.arange(3), "v"]), FBXNode("NodeAttribute", [13, 77, ("t",)]),
               FBXNode("Model", [10, "Again", "Null"], [p70]), FBXNode("GlobalSettings", [1]),
               FBXNode("Texture", [14, "a::b::c"]), FBXNode("Texture", [15, "plain"])]
    templates = {"Model": {"Visibility": [1], "Lcl Scaling": [1.0, 1.0, 1.0]}, "Geometry": {}}
    _objects_both(records, templates)
    objects: dict = {}
    order: list = []
    assert document.python_objects(records, templates, objects, order) is records[12]
    assert order == [10, 11, 12.5, "Material::Red", 0, 13, 14, 15] and objects[10].name == "Again"
    assert list(objects[10].props) == ["Visibility", "Lcl Scaling", "Lcl Translation"] and objects[10].props["Visibility"] == [0]
    assert objects[11].kind == "" and objects[13].name == "77" and objects[14].name == "b::c" and objects[15].name == "plain"


def test_curve_copy_is_dataclasses_replace() -> None:
    """Every field of the copy is the original's (the same objects), for curves with and without weights and with
    ``cubic_segments`` found; the copy lists every field of Curve (a new field would need adding there)."""
    base = animation.Curve(np.array([0.0, 1.0, 2.0]), np.array([1.0, 2.0, 2.0]), np.array([2, 1, 1]),
                           np.zeros(3, bool), np.zeros((3, 2)))
    weighted = dataclasses.replace(base, weights=np.full((3, 2), 0.25), cubic_segments=True)
    for curve in (base, weighted):
        copied, want = animation._copy(curve), dataclasses.replace(curve)
        assert copied is not curve
        assert all(getattr(copied, f.name) is getattr(want, f.name) or getattr(copied, f.name) == getattr(want, f.name)
                   for f in dataclasses.fields(animation.Curve))
        assert vars(copied).keys() == vars(want).keys()
    assert len(dataclasses.fields(animation.Curve)) == 10


_UNIQUE_CORNERS = geometry.unique_corners


def _same_unique(columns: list[np.ndarray]) -> bool:
    got, want = _UNIQUE_CORNERS(columns, compiled=True), unique_rows(np.stack(columns, axis=1))
    return all(np.array_equal(a, b) and a.dtype == b.dtype for a, b in zip(got, want, strict=True))


@needs_fbxbin
def test_compiled_unique_corners_equal_unique_rows_on_random_columns() -> None:
    """1 to 6 int64 columns of 1 to 3000 rows, spans from 1 to the whole int64 range (past 2**62 in all: the
    compiled walk declines and unique_rows sorts the rows), negative and huge minimums, many repeats: the same
    first rows and inverse, bit for bit; where the spans allow, the compiled path answered itself."""
    rng = np.random.default_rng(17)
    answered = 0
    for _ in range(1500):
        n, m = int(rng.integers(1, 3000)), int(rng.integers(1, 7))
        columns = []
        for span in (int(rng.choice([1, 2, 5, 100, 5000, 2**20, 2**40, 2**62, 2**63])) for _ in range(m)):
            if span == 2**63:
                col = rng.integers(-2**63, 2**63 - 1, n, dtype=np.int64)
            else:
                low = int(rng.integers(-2**62, 2**62)) if rng.random() < 0.2 else int(rng.integers(-3, 3))
                col = rng.integers(0, min(span, 2**62), n, dtype=np.int64) + low
            columns.append(col[rng.integers(0, max(1, n // 4), n)] if rng.random() < 0.5 else col)
        assert _same_unique(columns)
        first, inverse = np.empty(n, np.int64), np.empty(n, np.int64)
        answered += binary._fbxbin.unique_corners(columns, first, inverse) >= 0
    assert answered > 300


@needs_fbxbin
def test_compiled_unique_corners_refuses_unaligned_outputs() -> None:
    """``first`` or ``inverse`` buffers that do not start 8-byte aligned (written as int64 there): ValueError."""
    columns = [np.array([2, 0, 2, 1], np.int64)]
    first, inverse = np.empty(4, np.int64), np.empty(4, np.int64)
    assert binary._fbxbin.unique_corners(columns, first, inverse) == 3 and inverse.tolist() == [2, 0, 2, 1]
    odd = np.frombuffer(bytearray(8 * 4 + 1), np.int64, 4, 1)
    assert not odd.flags.aligned and odd.flags.writeable
    for outputs in ((odd, inverse), (first, odd)):
        with pytest.raises(ValueError):
            binary._fbxbin.unique_corners(columns, *outputs)


@needs_fbxbin
def test_compiled_unique_corners_equal_unique_rows_on_the_corpus_meshes(monkeypatch) -> None:
    """The corner keys of every mesh of every corpus FBX (control point, normal, UV sets, colour, material): the
    compiled unique_corners, and the first and inverse ``_fbxbin.mesh_columns`` finds itself (over its own bounds in
    place of the columns' spans), both equal unique_rows'."""
    seen: list[tuple[list[np.ndarray], tuple[np.ndarray, np.ndarray] | None]] = []
    split = geometry._split

    def spy(positions, c, layers, columns, material, tri, face, compiled=False, unique=None):
        seen.append(([*columns, material], unique))
        return split(positions, c, layers, columns, material, tri, face, compiled, unique)

    monkeypatch.setattr(geometry, "_split", spy)
    for path in sorted(p for p in (corpus_dir() / "assimp" / "FBX").rglob("*") if p.suffix.lower() == ".fbx"):
        doc = parse(path.read_bytes(), path)
        for geo in (o for o in doc.objects.values() if o.cls == "Geometry" and o.kind in ("Mesh", "")):
            if geo.node.child("Vertices") is not None:
                geometry.read_mesh(geo, doc.where)
    assert len(seen) > 30 and sum(c[0].shape[0] for c, _ in seen) > 50000
    assert all(_same_unique(columns) for columns, _ in seen)
    found = [(columns, unique) for columns, unique in seen if unique is not None]
    assert len(found) > 30
    for columns, (first, inverse) in found:
        want = unique_rows(np.stack(columns, axis=1))
        assert np.array_equal(first, want[0]) and np.array_equal(inverse, want[1])


def _curves_of(root: FBXNode) -> list[document.Obj]:
    objects = root.child("Objects")
    return [document.Obj(i, "AnimationCurve", "", "", n, {})
            for i, n in enumerate(objects.children if objects is not None else []) if n.name == "AnimationCurve"]


def _same_raw(objs: list[document.Obj]) -> bool:
    got, want = animation._raw_curve_arrays(objs, compiled=True), animation._raw_curve_arrays(objs, compiled=False)
    if got is None or want is None:
        return got is want
    return len(got) == len(want) and all(a is b or (a is not None and b is not None and all(
        x is y or _same_value(x, y) for x, y in zip(a, b, strict=True))) for a, b in zip(got, want, strict=True))


@needs_fbxbin
def test_compiled_curve_fields_equal_the_python_search_on_the_corpus_and_odd_records() -> None:
    """Every corpus file's AnimationCurves (binary: read by the compiled search; ASCII: ``a:`` children, left to the
    reference), and curves whose fields hold big-endian, uint64, 2-D, bool or object arrays, tuples of one array,
    scalars, two values or children, repeated fields, no keys: the same arrays (the very objects) or None."""
    decided = 0
    for _, root in _corpus_roots():
        objs = _curves_of(root)
        assert _same_raw(objs)
        nodes = [o.node for o in objs]
        decided += binary._fbxbin.curve_fields(nodes, animation._KEY_FIELDS, animation._FAST_DTYPES, np.ndarray) \
            is not None and len(nodes) > 0
    assert decided >= 2
    ticks = np.array([0, 10, 20], np.int64)

    def curve(*fields: FBXNode) -> document.Obj:
        return document.Obj(1, "AnimationCurve", "", "", FBXNode("AnimationCurve", [], list(fields)), {})

    good = [FBXNode("KeyTime", [ticks]), FBXNode("KeyValueFloat", [np.array([1, 2, 3], np.float32)]),
            FBXNode("KeyAttrFlags", [np.array([8], np.int32)]), FBXNode("KeyAttrRefCount", [np.array([3], np.int32)]),
            FBXNode("KeyAttrDataFloat", [np.zeros(4, np.float32)]), FBXNode("Other", [np.zeros(2, bool)])]
    odd = [[ticks.astype(">i8")], [ticks.astype(np.uint64)], [ticks.reshape(1, 3)], [ticks.astype(bool)],
           [ticks.astype(object)], (ticks,), [5], [ticks, ticks], [ticks.astype(np.float64)], [ticks.astype(np.uint32)],
           [ticks.astype(np.int8)], [ticks[::-1]], [np.zeros(0, np.int64)]]
    cases = [[curve(*good)], [curve(*good[1:])], [curve(*good, FBXNode("KeyTime", [np.zeros(2)]))],
             [curve(*good), curve(FBXNode("KeyTime", [ticks], [FBXNode("a", [1])]), *good[1:])],
             [curve(FBXNode("KeyTime", [ticks]), FBXNode("KeyValueDouble", [np.ones(3)]))],
             [curve(FBXNode("KeyTime", [ticks[:2]]), *good[1:])]]
    cases += [[curve(*good), curve(FBXNode("KeyTime", props), *good[1:])] for props in odd]
    cases += [[curve(FBXNode("KeyTime", [ticks]), FBXNode("KeyValueFloat", props))] for props in odd]
    for objs in cases:
        assert _same_raw(objs)
    assert animation._raw_curve_arrays(cases[0], compiled=True)[0][0] is ticks


@needs_fbxbin
def test_compiled_properties_flatten_number_runs_as_flat_does() -> None:
    """P records whose values hold arrays (ASCII number runs): 1-D runs of up to 64 values spread into their
    Python numbers (an empty one into none), longer and 2-D ones kept as arrays, an ndarray subclass as an ndarray,
    int and float runs; a record whose name is a run is dropped by both."""
    from animkit.io.fbx import tree

    class Sub(np.ndarray):
        pass

    records = [FBXNode("P", ["a", "t", "", "A", np.arange(3)]), FBXNode("P", ["b", "t", "", "", np.arange(64.0), "x"]),
               FBXNode("P", ["c", "t", "", "", np.arange(65)]), FBXNode("P", ["d", "", "", "", np.zeros((2, 2))]),
               FBXNode("P", ["e", "", "", "", np.zeros(0), 7, np.arange(2).view(Sub)]), FBXNode("P", [np.arange(2), "f"]),
               FBXNode("P", ["g", np.array([1.5]), "", "", np.array([2.5, 3.5])])]
    node = FBXNode("Model", [], [FBXNode("Properties70", [], records)])
    got, want = tree._fbxbin_properties(node), tree.python_properties(node)
    assert list(got) == list(want) == ["a", "b", "c", "d", "e", "g"]
    assert all(_same_value(got[k], want[k]) for k in want)
    assert want["a"] == [0, 1, 2] and type(want["a"][0]) is int and len(want["b"]) == 65 and want["g"] == [2.5, 3.5]
    assert isinstance(want["c"][0], np.ndarray) and isinstance(want["d"][0], np.ndarray) and want["e"] == [7, 0, 1]


@needs_fbxbin
def test_compiled_node_reads_leave_other_node_classes_to_getattr() -> None:
    """_fbxbin reads an FBXNode's name, props and children straight from its slots; a subclass whose ``props`` is a
    property, and a plain namespace, are read by getattr, as ``tree.python_properties`` reads them, and so are the
    objects and connections of such records."""
    import types

    from animkit.io.fbx import tree

    class Shown(FBXNode):
        @property  # type: ignore[override]
        def props(self) -> list[object]:
            return ["a", "t", "", "", 5]

        @props.setter
        def props(self, value: list[object]) -> None:
            pass

    block = FBXNode("Properties70", [], [Shown("P", ["no", "t", "", "", 1]),
                                         types.SimpleNamespace(name="P", props=["b", "t", "", "", 2.5], children=[])])
    node = types.SimpleNamespace(name="Model", props=[1, "M\x00\x01Model", "Mesh"], children=[block])
    assert tree._fbxbin_properties(node) == tree.python_properties(node) == {"a": [5], "b": [2.5]}  # type: ignore[arg-type]
    got: dict[object, document.Obj] = {}
    binary._fbxbin.objects([node], {}, document.Obj, document.SCENE_ROOT_6, np.ndarray, flat, got, [])
    assert got[1].name == "M" and got[1].props == {"a": [5], "b": [2.5]}
    links = types.SimpleNamespace(name="C", props=["OO", 1, 0], children=[])
    children: document.Links = {}
    parents: document.Links = {}
    binary._fbxbin.connections([links], document.SCENE_ROOT_6, children, parents, np.ndarray, flat)
    assert children == {0: [(1, None)]} and parents == {1: [(0, None)]}


def _same_concatenated(objs: list[document.Obj]) -> bool:
    """``_fbxbin.curve_arrays`` gives None or, as ``_concatenated`` of the reference's raw arrays does, the same
    dtypes and bits; None only where the reference would leave the curves to ``_curve_arrays`` or the C reader
    declines an odd dtype (float16, a strided or big-endian array)."""
    got = animation._compiled_arrays(objs, compiled=True)
    raw = animation._raw_curve_arrays(objs, compiled=False)
    if got is None:
        return True
    want = animation._concatenated(raw) if raw is not None else None
    return want is not None and all(a.dtype == b.dtype and a.tobytes() == b.tobytes() for a, b in zip(got, want, strict=True))


@needs_fbxbin
def test_compiled_curve_arrays_equal_the_concatenated_python_reads() -> None:
    """``_fbxbin.curve_arrays`` (every curve's fields found and concatenated in one pass) against ``_concatenated`` of
    ``_raw_curve_arrays``' Python search: every corpus file's AnimationCurves, and curves with odd fields (other
    dtypes, shapes, children, no keys, key and value counts that differ, missing flags, refs of another count);
    wrong argument types raise TypeError / ValueError."""
    decided = 0
    for _, root in _corpus_roots():
        objs = _curves_of(root)
        assert _same_concatenated(objs)
        decided += animation._compiled_arrays(objs, compiled=True) is not None and len(objs) > 0
    assert decided >= 2
    ticks = np.array([0, 10, 20], np.int64)

    def curve(*fields: FBXNode) -> document.Obj:
        return document.Obj(1, "AnimationCurve", "", "", FBXNode("AnimationCurve", [], list(fields)), {})

    good = [FBXNode("KeyTime", [ticks]), FBXNode("KeyValueFloat", [np.array([1, 2, 3], np.float32)]),
            FBXNode("KeyAttrFlags", [np.array([8, 4], np.int32)]), FBXNode("KeyAttrRefCount", [np.array([1, 2], np.int32)]),
            FBXNode("KeyAttrDataFloat", [np.arange(8, dtype=np.float32)])]
    odd = [[ticks.astype(">i8")], [ticks.astype(np.uint64)], [ticks.reshape(1, 3)], [ticks.astype(bool)],
           [ticks.astype(np.float64)], [ticks.astype(np.uint32)], [ticks.astype(np.int8)], [ticks.astype(np.int16)],
           [ticks.astype(np.uint8)], [ticks[::-1]], [ticks[::2]], [np.zeros(0, np.int64)], [5], [ticks, ticks]]
    values = [[np.array([1, 2, 3], np.float16)], [np.array([1, 2, 3], np.float64)], [np.array([1, np.nan, 3])],
              [np.array([1.0, 2.0])], [np.array([1, 2, 3], ">f4")], [np.zeros(0)]]
    cases = [[curve(*good)], [curve(*good[:2])], [curve(*good[:3])], [curve(*good[:2], good[3])],
             [curve(good[0], FBXNode("KeyValueDouble", [np.ones(3)]), *good[2:])], [curve(*good), curve()],
             [curve(*good, FBXNode("KeyAttrFlags", [np.zeros(2)]))], [curve(*good[:2], FBXNode("KeyAttrFlags", [ticks[:0]]))],
             [curve(*good), curve(good[0], FBXNode("KeyValueFloat", [np.ones(3)]), good[4]), curve(*good[:2])], []]
    cases += [[curve(*good), curve(FBXNode("KeyTime", props), *good[1:])] for props in odd]
    cases += [[curve(good[0], FBXNode("KeyValueFloat", props), *good[2:])] for props in values]
    cases += [[curve(*good[:4], FBXNode("KeyAttrDataFloat", props))] for props in values]
    cases += [[curve(*good[:2], FBXNode("KeyAttrRefCount", props), good[2])] for props in odd]
    for objs in cases:
        assert _same_concatenated(objs)
    flat_good = animation._compiled_arrays(cases[0], compiled=True)
    assert flat_good is not None and flat_good[2].tolist() == [0, 10, 20] and flat_good[6].tolist() == [1, 2]
    assert animation._compiled_arrays(cases[2], compiled=True)[6].tolist() == [3, 3]  # refs of another count: k each
    assert animation._compiled_arrays(cases[1], compiled=True)[4].tolist() == [4]  # no flags: one 4
    nodes = [o.node for o in cases[0]]
    for args in [(5, animation._KEY_FIELDS, animation._FAST_DTYPES, np.ndarray), (nodes, [], animation._FAST_DTYPES, np.ndarray),
                 (nodes, animation._KEY_FIELDS, (), np.ndarray), (nodes, {"KeyTime": 9}, animation._FAST_DTYPES, np.ndarray),
                 (nodes, animation._KEY_FIELDS), ([5], animation._KEY_FIELDS, animation._FAST_DTYPES, np.ndarray)]:
        with pytest.raises((TypeError, ValueError, AttributeError)):
            binary._fbxbin.curve_arrays(*args)


@needs_fbxbin
def test_compiled_bezier_gives_the_numpy_steps_bits(monkeypatch) -> None:
    """``_fbxbin.bezier`` against ``animation.bezier``'s NumPy steps (``_COMPILED_BEZIER`` unset): the same bits for
    weights in and out of the SDK's range, right + left past 1, NaN and infinite inputs, none and many samples;
    wrong arrays raise TypeError / ValueError."""
    rng = np.random.default_rng(17)
    compiled = animation._COMPILED_BEZIER
    for trial in range(120):
        n = int(rng.integers(0, 300))
        v0, v1, m0, m1 = (rng.standard_normal(n) * 10 for _ in range(4))
        right, left, s = rng.uniform(-0.2, 1.2, n), rng.uniform(-0.2, 1.2, n), rng.uniform(-0.1, 1.1, n)
        if trial % 3 == 0:
            for x in (right, left, s, v0):
                x[rng.random(n) < 0.05] = np.nan
            right[rng.random(n) < 0.05] = np.inf
        elif trial % 3 == 1:
            right, left = rng.uniform(1 / 9999, 0.99, n), rng.uniform(1 / 9999, 0.99, n)
        got = animation.bezier(v0, v1, m0, m1, right, left, s)
        monkeypatch.setattr(animation, "_COMPILED_BEZIER", None)
        with np.errstate(all="ignore"):
            want = animation.bezier(v0, v1, m0, m1, right, left, s)
        monkeypatch.setattr(animation, "_COMPILED_BEZIER", compiled)
        assert got.dtype == want.dtype and got.tobytes() == want.tobytes()
    a, out = np.zeros(3), np.zeros(3)
    for args in [(a,) * 7 + (out, "x"), (a,) * 6 + (np.zeros(2), out, 9), (a,) * 7 + (np.zeros(3, np.float32), 9),
                 (a,) * 6 + (np.zeros((3, 1)), out, 9), (a,) * 7 + (a.copy().__array__().view(np.int64), 9),
                 (a,) * 6 + (5, out, 9), (a,) * 7 + (b"abcdefgh" * 3, 9), (a,) * 7]:
        with pytest.raises((TypeError, ValueError, BufferError)):
            binary._fbxbin.bezier(*args)
    readonly = np.zeros(3)
    readonly.flags.writeable = False
    with pytest.raises((TypeError, ValueError, BufferError)):
        binary._fbxbin.bezier(*(a,) * 7, readonly, 9)
