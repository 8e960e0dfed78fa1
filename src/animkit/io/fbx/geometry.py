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
from animkit.io.collada.geometry import fix_concave, unique_rows
from animkit.io.fbx.document import Obj
from animkit.io.fbx.tree import FBXNode, Where, array_of

_COMPILED_UNIQUE: Callable[[list[np.ndarray], np.ndarray, np.ndarray], int] | None
try:  # the compiled corner dedup, beside the binary record walk
    from animkit.io.fbx._fbxbin import unique_corners as _compiled_unique
    _COMPILED_UNIQUE = None if native_disabled() else _compiled_unique
except ImportError:  # pragma: no cover - depends on the build
    _COMPILED_UNIQUE = None

MAPPINGS = {"ByPolygonVertex": "corner", "ByVertice": "point", "ByVertex": "point", "ByControlPoint": "point",
            "ByPolygon": "polygon", "AllSame": "all", "NoMappingInformation": "all", "ByEdge": "edge"}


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


def _layer(le: FBXNode, c: Corners, names: tuple[str, ...], width: int,
           where: Where) -> tuple[np.ndarray, np.ndarray] | None:
    """(data (D + 1, width) with a zero row last, index (C,) into it) of one layer element; None when it has no data."""
    data_node = next((le.child(n) for n in names[:-2] if le.child(n) is not None), None)
    data = array_of(data_node, np.float64, where, le.name)
    if data.size == 0:
        return None
    if data.shape[0] % width:
        raise where.error(f"{le.name}: {data.shape[0]} values are not rows of {width}", le.where)
    data = np.concatenate([data.reshape(-1, width), np.zeros((1, width))])
    mapping = MAPPINGS.get(str(_text(le, "MappingInformationType")), None)
    if mapping is None or mapping == "edge":
        raise where.error(f"{le.name}: mapping {_text(le, 'MappingInformationType')!r} is not supported", le.where)
    n = c.points.shape[0]
    m = c.points if mapping == "point" else c.polygon if mapping == "polygon" else np.arange(n) if mapping == "corner" \
        else np.zeros(n, np.int64)
    index_node = next((le.child(n) for n in names[-2:] if le.child(n) is not None), None)
    if str(_text(le, "ReferenceInformationType")).startswith("Index") and index_node is not None:
        table = array_of(index_node, np.int64, where, le.name)
        m = _take(table, m, le, where, "index")
    if m.size and int(m.max()) >= data.shape[0] - 1:
        raise where.error(f"{le.name}: value {int(m.max())} past its {data.shape[0] - 1} entries", le.where)
    return data, np.where(m >= 0, m, data.shape[0] - 1)  # _take of arange(D): m itself, D (the zero row) for -1


def _take(table: np.ndarray, m: np.ndarray, le: FBXNode, where: Where, what: str, missing: int = -1) -> np.ndarray:
    """table[m] with m checked; a negative m gives ``missing``."""
    if m.size and int(m.max(initial=-1)) >= table.shape[0]:
        raise where.error(f"{le.name}: {what} {int(m.max())} past its {table.shape[0]} entries", le.where)
    return np.where(m >= 0, table[np.maximum(m, 0)] if table.size else missing, missing)


def _text(node: FBXNode, name: str) -> Any:
    c = node.child(name)
    return c.scalar("") if c is not None else ""


def read_mesh(geo: Obj, where: Where) -> MeshData:
    node = geo.node
    positions = array_of(node.child("Vertices"), np.float64, where, "Vertices")
    if positions.shape[0] % 3:
        raise where.error(f"Vertices holds {positions.shape[0]} numbers, not xyz triples", node.where)
    positions = positions.reshape(-1, 3)
    c = corners_of(array_of(node.child("PolygonVertexIndex"), np.int64, where, "PolygonVertexIndex"),
                   positions.shape[0], where, node)
    columns = [c.points]
    normal, col = node.child("LayerElementNormal"), node.child("LayerElementColor")
    normals = _layer(normal, c, ("Normals", "Normal", "NormalsIndex", "NormalIndex"), 3, where) if normal else None
    color = _layer(col, c, ("Colors", "ColorIndex", "ColorsIndex"), 4, where) if col else None
    uv_sets = []
    for le in node.all("LayerElementUV"):
        uv = _layer(le, c, ("UV", "UVIndex", "UVIndices"), 2, where)
        if uv is not None:
            uv_sets.append((str(_text(le, "Name")), uv))
    for layer in [normals, *(uv for _, uv in uv_sets), color]:
        if layer is not None:
            columns.append(layer[1])
    material = _materials(node, c, where)
    columns.append(material)
    tri, face = fan(c)
    report: dict[str, int] = {}
    if (c.sizes > 3).any():  # (fix_concave returns the fans of triangles alone as they are)
        tri = fix_concave(positions[c.points], tri, c.sizes, report)
    first, inverse = unique_corners(columns)
    report["dropped_polygons"] = int(np.count_nonzero(c.sizes < 3))
    out = MeshData(positions[c.points[first]], c.points[first], inverse[tri], material[c.starts[face]] if face.size
                   else np.zeros(0, np.int64), num_points=positions.shape[0], report=report)
    if normals is not None:
        out.normals = normals[0][normals[1][first]]
    for name, (data, index) in uv_sets:
        uv = data[index[first]]
        out.uvs.append((name, np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1)))
    if color is not None:
        out.colors = color[0][color[1][first]]
    return out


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


def _materials(node: FBXNode, c: Corners, where: Where) -> np.ndarray:
    """(C,) material slot of each corner (its polygon's), 0 without a material layer."""
    le = node.child("LayerElementMaterial")
    n = c.points.shape[0]
    if le is None:
        return np.zeros(n, np.int64)
    table = array_of(le.child("Materials"), np.int64, where, "Materials")
    mapping = MAPPINGS.get(str(_text(le, "MappingInformationType")), "all")
    if table.size == 0 or mapping == "all":
        return np.full(n, max(int(table[0]), 0) if table.size else 0, np.int64)
    m = {"polygon": c.polygon, "corner": np.arange(n), "point": c.points}.get(mapping, c.polygon)
    if m.size and int(m.max()) >= table.shape[0]:
        raise where.error(f"Materials: {table.shape[0]} entries for {int(m.max()) + 1} {mapping}s", le.where)
    per_corner = np.maximum(table[m], 0)
    out: np.ndarray = per_corner[c.starts[c.polygon]]
    return out
