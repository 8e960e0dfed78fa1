"""FBX ``Geometry "Mesh"`` -> glTF-style vertices and triangles [A-FBXMESH, T-FBX].

Polygons: ``PolygonVertexIndex``, a negative entry ``~v`` closing each polygon (an unclosed last
polygon is closed); polygons fanned into triangles, the ones that fold over themselves
ear-clipped (the COLLADA reader's ``fix_concave``); polygons of one or two corners dropped.
Layer elements (the first ``LayerElementNormal`` / ``LayerElementColor`` / ``LayerElementMaterial``,
every ``LayerElementUV``): mapping ``ByPolygonVertex``, ``ByVertice`` / ``ByVertex`` /
``ByControlPoint``, ``ByPolygon``, ``AllSame`` (and ``NoMappingInformation`` as AllSame);
reference ``Direct`` or ``IndexToDirect`` (``Index`` too; no index array: Direct, as Assimp does);
an index of -1 gives a zero value.  Each face corner gets a key (control point, normal, every UV
set, colour, material) and equal keys share one vertex.  UV v is flipped (glTF: v = 0 at the top).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError
from animkit.io.collada.geometry import clip_folded, fix_concave, folded_compiled, unique_rows
from animkit.io.fbx.document import Obj
from animkit.io.fbx.tree import FBXNode, Where, array_of

_COMPILED_UNIQUE: Callable[[list[np.ndarray], np.ndarray, np.ndarray], int] | None
_COMPILED_MESH: Callable[..., tuple[int, ...] | None] | None
try:  # the compiled corner dedup and corner split, beside the binary record walk
    from animkit.io.fbx._fbxbin import mesh_columns as _compiled_mesh
    from animkit.io.fbx._fbxbin import unique_corners as _compiled_unique
    _COMPILED_UNIQUE = None if native_disabled() else _compiled_unique
    _COMPILED_MESH = None if native_disabled() else _compiled_mesh
except ImportError:  # pragma: no cover - depends on the build
    _COMPILED_UNIQUE = _COMPILED_MESH = None

MAPPINGS = {"ByPolygonVertex": "corner", "ByVertice": "point", "ByVertex": "point", "ByControlPoint": "point",
            "ByPolygon": "polygon", "AllSame": "all", "NoMappingInformation": "all", "ByEdge": "edge"}
_CODES = {"corner": 0, "point": 1, "polygon": 2, "all": 3}
"""A mapping's number in ``_fbxbin.mesh_columns``."""


@dataclass
class MeshData:
    """One geometry split into vertices: ``points`` (V,) control point of each vertex."""

    positions: np.ndarray
    points: np.ndarray
    triangles: np.ndarray
    material: np.ndarray
    normals: np.ndarray | None = None
    uvs: list[tuple[str, np.ndarray]] = field(default_factory=list)
    colors: np.ndarray | None = None
    num_points: int = 0
    report: dict[str, int] = field(default_factory=dict)


@dataclass
class Corners:
    """The polygon-vertex corners of a mesh: each corner's control point and polygon, polygon sizes and starts."""

    points: np.ndarray  # (C,) control point of each corner
    polygon: np.ndarray  # (C,) polygon of each corner
    sizes: np.ndarray  # (P,)
    starts: np.ndarray  # (P,)


def corners_of(pvi: np.ndarray, num_points: int, where: Where, node: FBXNode) -> Corners:
    pvi = pvi.astype(np.int64, copy=False)
    negative = pvi < 0  # a polygon's last corner is stored as ~index
    ends = negative
    if pvi.size and not ends[-1]:  # an unterminated last polygon ends at the array's end; its index is stored plain
        ends = ends.copy()
        ends[-1] = True
    points = np.where(negative, ~pvi, pvi)
    if points.size and int(points.max()) >= num_points:
        bad = int(np.argmax(points >= num_points))
        raise where.error(f"PolygonVertexIndex[{bad}] = {int(points[bad])} past the {num_points} vertices", node.where)
    polygon = np.cumsum(ends, dtype=np.int64) - ends  # the polygon ends before each corner
    stops = np.flatnonzero(ends) + 1
    starts = np.concatenate([[0], stops[:-1]]).astype(np.int64) if stops.size else np.zeros(0, np.int64)
    return Corners(points, polygon, stops - starts, starts)


def fan(c: Corners) -> tuple[np.ndarray, np.ndarray]:
    """(T, 3) corner numbers of every polygon fanned from its first corner, (T,) polygon of each."""
    ntri = np.maximum(c.sizes - 2, 0)
    face = np.repeat(np.arange(c.sizes.shape[0]), ntri)
    k = np.arange(face.shape[0]) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
    first = c.starts[face]
    return np.stack([first, first + k, first + k + 1], axis=1), face


@dataclass
class LayerSpec:
    """One layer element's values: ``data`` (D, width), its mapping, its index table; row D (one past the last)
    stands for a missing value, zero (``_values``)."""

    data: np.ndarray
    mapping: str
    table: np.ndarray | None


def _layer_spec(le: FBXNode, names: tuple[str, ...], width: int, where: Where) -> LayerSpec | None:
    """The values, mapping and index table of one layer element; None when it has no data."""
    kids: dict[str, FBXNode] = {}  # the first child of each name (``le.child``'s), found in one pass
    for k in le.children:
        if k.name not in kids:
            kids[k.name] = k
    data_node = next((kids[n] for n in names[:-2] if n in kids), None)
    data = array_of(data_node, np.float64, where, le.name)
    if data.size == 0:
        return None
    if data.shape[0] % width:
        raise where.error(f"{le.name}: {data.shape[0]} values are not rows of {width}", le.where)
    data = data.reshape(-1, width)
    mapping_node = kids.get("MappingInformationType")
    given = mapping_node.scalar("") if mapping_node is not None else ""  # (_text's)
    mapping = MAPPINGS.get(str(given), None)
    if mapping is None or mapping == "edge":
        raise where.error(f"{le.name}: mapping {given!r} is not supported", le.where)
    index_node = next((kids[n] for n in names[-2:] if n in kids), None)
    reference = kids.get("ReferenceInformationType")
    table = None
    if str(reference.scalar("") if reference is not None else "").startswith("Index") and index_node is not None:
        table = array_of(index_node, np.int64, where, le.name)
    return LayerSpec(data, mapping, table)


def _layer_index(spec: LayerSpec, le: FBXNode, c: Corners, where: Where) -> np.ndarray:
    """(C,) the value row (into ``spec.data``) of each corner: the reference of ``_fbxbin.mesh_columns``'s."""
    n = c.points.shape[0]
    mapping, data = spec.mapping, spec.data
    m = c.points if mapping == "point" else c.polygon if mapping == "polygon" else np.arange(n) if mapping == "corner" \
        else np.zeros(n, np.int64)
    if spec.table is not None:
        m = _take(spec.table, m, le, where, "index")
    if m.size and int(m.max()) >= data.shape[0]:
        raise where.error(f"{le.name}: value {int(m.max())} past its {data.shape[0]} entries", le.where)
    return np.where(m >= 0, m, data.shape[0])  # _take of arange(D): m itself, D (the zero row) for -1


def _values(data: np.ndarray, rows: np.ndarray, indexed: bool = True) -> np.ndarray:
    """``data`` (D, width) rows ``rows``, row D a zero row (the data copied with one only where a row asks for it:
    only an index table's -1 does, so never where the layer is not ``indexed``)."""
    if indexed and rows.size and int(rows.max()) >= data.shape[0]:
        data = np.concatenate([data, np.zeros((1, data.shape[1]))])
    return data.take(rows, axis=0)


def _take(table: np.ndarray, m: np.ndarray, le: FBXNode, where: Where, what: str, missing: int = -1) -> np.ndarray:
    """table[m] with m checked; a negative m gives ``missing``."""
    if m.size and int(m.max(initial=-1)) >= table.shape[0]:
        raise where.error(f"{le.name}: {what} {int(m.max())} past its {table.shape[0]} entries", le.where)
    return np.where(m >= 0, table[np.maximum(m, 0)] if table.size else missing, missing)


def _text(node: FBXNode, name: str) -> Any:
    c = node.child(name)
    return c.scalar("") if c is not None else ""


_Layers = list[tuple[str, FBXNode, LayerSpec, np.ndarray | None]]


def _layers(node: FBXNode, where: Where, c: Corners | None = None) -> _Layers:
    """("normal" / "uv" / "color", element, values, index column) of the mesh's layers with data, in the order of
    their columns: the first normal element, every UV set, the first colour element.  The index columns (given
    ``c``; else None) are each found right after its element is read, the first error raised as the reference's."""
    found: dict[str, list[tuple[str, FBXNode, LayerSpec, np.ndarray | None]]] = {"normal": [], "uv": [], "color": []}

    def read(kind: str, le: FBXNode, names: tuple[str, ...], width: int) -> None:
        spec = _layer_spec(le, names, width, where)
        if spec is not None:
            found[kind].append((kind, le, spec, None if c is None else _layer_index(spec, le, c, where)))

    normal, col = node.child("LayerElementNormal"), node.child("LayerElementColor")
    if normal:
        read("normal", normal, ("Normals", "Normal", "NormalsIndex", "NormalIndex"), 3)
    if col:
        read("color", col, ("Colors", "ColorIndex", "ColorsIndex"), 4)
    for le in node.all("LayerElementUV"):
        read("uv", le, ("UV", "UVIndex", "UVIndices"), 2)
    return found["normal"] + found["uv"] + found["color"]


def read_mesh(geo: Obj, where: Where, compiled: bool | None = None) -> MeshData:
    """The mesh of a Geometry split into vertices; the corner split by ``_fbxbin.mesh_columns`` (``compiled`` None:
    where built; False: the NumPy path, the reference, which also gives every FormatError)."""
    use = _COMPILED_MESH is not None if compiled is None else compiled
    if use:
        if _COMPILED_MESH is None:
            raise ImportError("animkit.io.fbx._fbxbin is not built (it is compiled when animkit is installed)")
        try:
            out = _read_mesh_compiled(geo, where)
        except FormatError:  # the reference finds the file's first error
            out = None
        if out is not None:
            return out
    return _read_mesh_python(geo, where)


def _positions(node: FBXNode, where: Where) -> np.ndarray:
    positions = array_of(node.child("Vertices"), np.float64, where, "Vertices")
    if positions.shape[0] % 3:
        raise where.error(f"Vertices holds {positions.shape[0]} numbers, not xyz triples", node.where)
    return positions.reshape(-1, 3)


def _read_mesh_python(geo: Obj, where: Where) -> MeshData:
    node = geo.node
    positions = _positions(node, where)
    c = corners_of(array_of(node.child("PolygonVertexIndex"), np.int64, where, "PolygonVertexIndex"),
                   positions.shape[0], where, node)
    layers = _layers(node, where, c)
    columns = [c.points] + [index for *_, index in layers if index is not None]
    material = _material_index(_material_spec(node, where), c, node, where)
    tri, face = fan(c)
    return _split(positions, c, layers, columns, material, tri, face)


def _read_mesh_compiled(geo: Obj, where: Where) -> MeshData | None:
    """``_read_mesh_python`` with the corners, fans and index columns from ``_fbxbin.mesh_columns``; None where the
    reference must read the mesh (an index out of range, an empty polygon list)."""
    assert _COMPILED_MESH is not None
    node = geo.node
    positions = _positions(node, where)
    pvi = array_of(node.child("PolygonVertexIndex"), np.int64, where, "PolygonVertexIndex")
    layers = _layers(node, where)
    mat = _material_spec(node, where)
    n, k = pvi.shape[0], len(layers)
    if n == 0:
        return None
    block = np.empty((11 + k) * n, np.int64)
    got = _COMPILED_MESH(np.ascontiguousarray(pvi), positions.shape[0],
                         [(_CODES[spec.mapping], spec.table, spec.data.shape[0]) for _, _, spec, _ in layers],
                         (3, None) if mat is None else (_CODES.get(mat[0], 2), mat[1]), block, True)
    if got is None:
        return None
    p, t, v = got
    c = Corners(block[:n], block[n:2 * n], block[3 * n:3 * n + p], block[2 * n:2 * n + p])
    columns = [c.points] + [block[(8 + j) * n:(9 + j) * n] for j in range(k)]
    tri = block[5 * n:5 * n + 3 * t].reshape(t, 3)
    at = (9 + k) * n  # first and inverse of the distinct corners, unless v = -1 (unique_corners then finds them)
    unique = (block[at:at + v], block[at + n:at + 2 * n]) if v >= 0 else None
    return _split(positions, c, layers, columns, block[(8 + k) * n:at], tri, block[4 * n:4 * n + t], True, unique)


def _split(positions: np.ndarray, c: Corners, layers: _Layers, columns: list[np.ndarray], material: np.ndarray,
           tri: np.ndarray, face: np.ndarray, compiled: bool = False,
           unique: tuple[np.ndarray, np.ndarray] | None = None) -> MeshData:
    """The vertices (distinct corner keys) and triangles of a mesh from its corner columns (the fold test of
    ``fix_concave`` compiled where ``compiled``: ``concave_fixed``); ``unique``: ``unique_corners`` of the columns
    and ``material``, where found already."""
    columns = [*columns, material]
    report: dict[str, int] = {}
    dropped = int(np.count_nonzero(c.sizes < 3))
    # a polygon past 3 corners fans into 2 or more triangles, one of 3 into one, the dropped ones into none: one
    # past 3 exists where the fans are not one triangle a kept polygon (fix_concave returns triangles as they are)
    if tri.shape[0] != c.sizes.shape[0] - dropped:
        tri = concave_fixed(positions, c, tri, report, compiled)
    first, inverse = unique_corners(columns) if unique is None else unique
    report["dropped_polygons"] = dropped
    # (gathers by take: the values of fancy indexing, several times faster)
    points = c.points.take(first)
    out = MeshData(positions.take(points, axis=0), points, inverse.take(tri), material.take(c.starts.take(face))
                   if face.size else np.zeros(0, np.int64), num_points=positions.shape[0], report=report)
    for (kind, le, spec, _), index in zip(layers, columns[1:], strict=False):
        values = _values(spec.data, index.take(first), spec.table is not None)
        if kind == "normal":
            out.normals = values
        elif kind == "uv":  # v flipped in place: ``values`` is the take's own array
            values[:, 1] = 1.0 - values[:, 1]
            out.uvs.append((str(_text(le, "Name")), values))
        else:
            out.colors = values
    return out


def concave_fixed(positions: np.ndarray, c: Corners, tri: np.ndarray, report: dict[str, int], compiled: bool
                  ) -> np.ndarray:
    """``fix_concave(positions[c.points], tri, c.sizes, report)``, its fold test compiled where ``compiled`` (and
    built: ``_numtext.dae_folded`` through the corners' points): only the folded polygons' corner positions gathered."""
    folded = folded_compiled(positions, tri, c.sizes, c.points) if compiled else None
    if folded is not None:
        return tri if folded.size == 0 else clip_folded(positions, tri, c.sizes, folded, report, c.points)
    return fix_concave(positions.take(c.points, axis=0), tri, c.sizes, report)


def unique_corners(columns: list[np.ndarray], compiled: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``unique_rows(np.stack(columns, axis=1))``: (first corner of each distinct key, corner -> its number), by
    ``_fbxbin.unique_corners`` (``compiled`` None: where built; False: the NumPy path) for int64 columns."""
    n = columns[0].shape[0]
    use = _COMPILED_UNIQUE is not None if compiled is None else compiled
    if use and n and all(c.dtype == np.int64 and c.ndim == 1 and c.shape[0] == n for c in columns):
        if _COMPILED_UNIQUE is None:
            raise ImportError("animkit.io.fbx._fbxbin is not built (it is compiled when animkit is installed)")
        first, inverse = np.empty(n, np.int64), np.empty(n, np.int64)
        distinct = _COMPILED_UNIQUE([np.ascontiguousarray(c) for c in columns], first, inverse)
        if distinct >= 0:
            return first[:distinct].copy(), inverse
    return unique_rows(np.stack(columns, axis=1))


def _material_spec(node: FBXNode, where: Where) -> tuple[str, np.ndarray] | None:
    """(mapping, slot table) of the mesh's material layer; None without one."""
    le = node.child("LayerElementMaterial")
    if le is None:
        return None
    table = array_of(le.child("Materials"), np.int64, where, "Materials")
    mapping = MAPPINGS.get(str(_text(le, "MappingInformationType")), "all")
    return mapping, table


def _material_index(spec: tuple[str, np.ndarray] | None, c: Corners, node: FBXNode, where: Where) -> np.ndarray:
    """(C,) material slot of each corner (its polygon's), 0 without a material layer: the reference of
    ``_fbxbin.mesh_columns``'s."""
    n = c.points.shape[0]
    if spec is None:
        return np.zeros(n, np.int64)
    mapping, table = spec
    if table.size == 0 or mapping == "all":
        return np.full(n, max(int(table[0]), 0) if table.size else 0, np.int64)
    m = {"polygon": c.polygon, "corner": np.arange(n), "point": c.points}.get(mapping, c.polygon)
    if m.size and int(m.max()) >= table.shape[0]:
        le = node.child("LayerElementMaterial")
        raise where.error(f"Materials: {table.shape[0]} entries for {int(m.max()) + 1} {mapping}s",
                          le.where if le is not None else node.where)
    per_corner = np.maximum(table[m], 0)
    out: np.ndarray = per_corner[c.starts[c.polygon]]
    return out
