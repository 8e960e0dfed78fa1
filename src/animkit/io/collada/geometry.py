"""COLLADA primitives -> triangle meshes with one index per vertex (glTF vertices).

Every primitive element becomes one part (its ``material`` symbol is bound later):

* ``triangles``: corners in threes; ``polylist`` (``vcount``) and ``polygons`` (one ``<p>``
  per polygon; a ``<ph>`` keeps its outer ``<p>``, the holes are dropped and counted) are
  fan-triangulated; a polygon whose fan folds over itself (concave: a fan triangle faces
  against the polygon's Newell normal) is ear-clipped instead (up to ``MAX_EAR_CLIP``
  corners, ``EAR_CLIP_BUDGET`` corners a part; beyond that the fan is kept and counted);
* ``tristrips`` (every other triangle flipped so all face the same way) and ``trifans``;
* ``lines`` / ``linestrips`` carry no surface and are dropped (counted).

Vertices: each distinct tuple of the indices a corner uses becomes one vertex.  Inputs:
``VERTEX`` (the ``<vertices>`` inputs: ``POSITION`` and any per-vertex ``NORMAL`` /
``TEXCOORD`` / ``COLOR``), ``NORMAL``, ``TEXCOORD`` (the lowest set becomes ``uvs`` with
v = 1 - t, since COLLADA puts t = 0 at the image bottom; the other sets are kept in
``extras["uv_sets"]``; the first ``MAX_UV_SETS`` inputs are read), ``COLOR`` (RGB gets alpha 1).  ``TEXTANGENT`` / ``TEXBINORMAL``
are dropped.  Every index is checked against its source.  COLLADA fronts are
counter-clockwise, like glTF's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath
from animkit.io.collada.document import Geometry, Primitive
from animkit.io.collada.reader import Input, Source
from animkit.io.numtext import COMPILED

try:
    from animkit.io import _numtext
except ImportError:  # pragma: no cover - depends on the build
    _numtext = None  # type: ignore[assignment]

_FOLDED: Callable[..., bytearray | None] | None = (
    getattr(_numtext, "dae_folded", None) if COMPILED else None)
"""The compiled fold test of ``fix_concave`` (``_numtext.dae_folded``), when built and not disabled."""
_FAN: Callable[[np.ndarray, int], bytearray | None] | None = getattr(_numtext, "dae_fan", None) if COMPILED else None
"""The compiled ``_fan`` triangles (``_numtext.dae_fan``), when built and not disabled."""

MAX_EAR_CLIP = 256
MAX_UV_SETS = 8  # TEXCOORD inputs a primitive reads (in document order); further ones are not read
EAR_CLIP_BUDGET = 20_000


@dataclass
class Part:
    """One primitive as a triangle mesh.  source_vertex : (V,) the ``<vertices>`` row of each vertex."""

    material: str
    positions: np.ndarray
    indices: np.ndarray
    source_vertex: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    uv_sets: list[tuple[int, np.ndarray]] = field(default_factory=list)
    report: dict[str, int] = field(default_factory=dict)


def _corners(prim: Primitive, stride: int, path: SourcePath) -> tuple[np.ndarray, np.ndarray]:
    """(N, stride) index rows of all corners (a view of a lone <p>: no copy) and (P,) corners per <p> list."""
    sizes = []
    for p in prim.p:
        if p.shape[0] % stride:
            raise FormatError(f"{prim.where}: a <p> holds {p.shape[0]} indices, not a multiple of {stride} inputs", path)
        sizes.append(p.shape[0] // stride)
    if len(prim.p) == 1:
        rows = prim.p[0].reshape(-1, stride)
    elif prim.p:
        rows = np.concatenate(prim.p).reshape(-1, stride)
    else:
        rows = np.zeros((0, stride), np.int64)
    return rows, np.array(sizes, np.int64)


def fan_triangles(sizes: np.ndarray, total: int) -> np.ndarray | None:
    """``_fan(sizes)[0]`` by the compiled ``_numtext.dae_fan`` (int64 sizes); None where it is not built (or
    disabled) or where a size is negative or the sizes do not add up to ``total`` (the caller's checks then)."""
    if _FAN is None or sizes.dtype != np.int64 or not sizes.flags.c_contiguous:
        return None
    fan = _FAN(sizes, total)
    return None if fan is None else np.frombuffer(fan, np.int64).reshape(-1, 3)


def _fan(sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangles (T, 3) of polygons packed back to back, and the polygon of each."""
    first = np.cumsum(sizes) - sizes
    ntri = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(sizes.shape[0]), ntri)
    return _fan_rows(first, ntri, face), face


def _fan_rows(first: np.ndarray, ntri: np.ndarray, face: np.ndarray) -> np.ndarray:
    """(T, 3) fan triangles of the polygons ``face`` numbers (its first corner ``first``, ``ntri`` triangles)."""
    out = np.empty((face.shape[0], 3), np.int64)
    base = first.take(face)
    out[:, 0] = base
    j = np.arange(1, face.shape[0] + 1)  # 1, 2 ... within each polygon: less the fans before it
    j -= np.repeat(np.cumsum(ntri) - ntri, ntri)
    j += base
    out[:, 1] = j
    j += 1
    out[:, 2] = j
    return out


def _strips(sizes: np.ndarray) -> np.ndarray:
    tri, face = _fan(sizes)
    first = (np.cumsum(sizes) - sizes)[face]
    k = tri[:, 1] - first - 1  # 0, 1, 2 ... inside each strip
    out = np.stack([first + k, first + k + 1, first + k + 2], axis=1)
    odd = (k % 2) == 1
    out[odd] = out[odd][:, [1, 0, 2]]
    return out


def triangles_of(prim: Primitive, sizes: np.ndarray, total: int, path: SourcePath) -> tuple[np.ndarray, np.ndarray | None]:
    """Triangles (T, 3) as corner numbers, and for polygons the polygon sizes (for the concavity check)."""
    if prim.kind == "triangles":
        if total % 3:
            raise FormatError(f"{prim.where}: {total} corners do not make whole triangles", path)
        return np.arange(total).reshape(-1, 3), None
    if prim.kind in ("polylist", "polygons"):
        polys = sizes if prim.kind == "polygons" else prim.vcount
        if polys is None:
            raise FormatError(f"{prim.where}: a polylist has no <vcount>", path)
        fan = fan_triangles(polys, total)
        if fan is not None:
            return fan, polys
        if (polys < 0).any() or int(polys.sum()) != total:
            raise FormatError(f"{prim.where}: the vcounts add up to {int(polys.sum())} corners, <p> has {total}", path)
        return _fan(polys)[0], polys
    if prim.kind == "tristrips":
        return _strips(sizes), None
    if prim.kind == "trifans":
        fan = fan_triangles(sizes, total)
        return _fan(sizes)[0] if fan is None else fan, None
    return np.zeros((0, 3), np.int64), None


def _gather(src: Source, index: np.ndarray, where: str, path: SourcePath, single: bool = False) -> np.ndarray:
    """The source's rows ``index`` names (checked against it); with ``single``, as float32 (what the Mesh keeps: the
    rows of the source cast, the same numbers as the rows cast), the source cast first where it has fewer than twice
    as many rows (less to write than float64 rows and their cast), and no gather where ``index`` names every row
    once, in order."""
    values = src.values
    if values is None:
        raise FormatError(f"{where}: source {src.id!r} is not numbers", path)
    low, high = (int(index.min()), int(index.max())) if index.size else (0, -1)
    if low < 0 or high >= values.shape[0]:
        bad = int(index[(index < 0) | (index >= values.shape[0])][0])
        raise FormatError(f"{where}: index {bad} is outside source {src.id!r} (0..{values.shape[0] - 1})", path)
    if single and low == 0 and high == index.shape[0] - 1 == values.shape[0] - 1 and _increasing(index):
        return values.astype(np.float32)  # (every row once, in order: the rows cast, with no gather)
    if single and values.shape[0] <= 2 * index.shape[0]:
        values = values.astype(np.float32)
    picked: np.ndarray = values.take(index, axis=0)  # values[index], several times faster for rows
    return picked.astype(np.float32, copy=False) if single else picked


def expand_inputs(geom: Geometry, prim: Primitive, path: SourcePath) -> list[Input]:
    """The primitive's inputs with VERTEX replaced by the <vertices> inputs (same offset)."""
    out = []
    expanded = False
    for i in prim.inputs:
        if i.semantic == "VERTEX":
            if geom.vertices_id and i.source != geom.vertices_id:
                raise FormatError(f"{prim.where}: VERTEX names {i.source!r}, not <vertices id={geom.vertices_id!r}>",
                                  path)
            if not expanded:  # another VERTEX input would repeat every <vertices> input (inputs x inputs)
                out += [Input(v.semantic, v.source, i.offset, v.set) for v in geom.vertices]
            expanded = True
        else:
            out.append(i)
    if not any(i.semantic == "POSITION" for i in out):
        raise FormatError(f"{prim.where}: no VERTEX / POSITION input", path)
    return out


def unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first occurrence of each distinct row, row -> distinct number): one 1-D key when it fits in int64."""
    if rows.shape[0] == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    key = _row_keys(rows)
    if key is not None:
        return _unique_keys(key)
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    return first, inverse.reshape(-1)


def distinct_rows(rows: np.ndarray, used: list[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``unique_rows(rows[:, used])`` (int64 rows; ``used`` None: every column), by the compiled
    ``_fbxbin.unique_corners`` (a hash and a radix sort, reading the columns in place) where it is built; rows in
    order already (each then its own, found from their keys) give one array, ``arange(n)``, as first and inverse, so
    that the caller may skip the gathers it would do with them."""
    compiled = _compiled_unique()
    if compiled is None or rows.shape[0] == 0 or rows.dtype != np.int64:
        return unique_rows(rows if used is None else rows[:, used])
    n = rows.shape[0]
    first, inverse = np.empty(n, np.int64), np.empty(n, np.int64)
    distinct = compiled([rows[:, j] for j in (range(rows.shape[1]) if used is None else used)], first, inverse, True)
    if distinct == -2:  # (the keys strictly increasing)
        same = np.arange(n, dtype=np.intp)
        return same, same
    if distinct < 0:  # (the spans' product reaches 2**62)
        return unique_rows(rows if used is None else rows[:, used])
    return first[:distinct].copy(), inverse


_COMPILED: list[Callable[[list[np.ndarray], np.ndarray, np.ndarray, bool], int] | None] = []


def _compiled_unique() -> Callable[[list[np.ndarray], np.ndarray, np.ndarray, bool], int] | None:
    """``_fbxbin.unique_corners`` when built and not disabled (imported at first use: animkit.io.fbx imports this
    module)."""
    if not _COMPILED:
        try:
            from animkit.io.fbx._fbxbin import unique_corners
            _COMPILED.append(None if native_disabled() else unique_corners)
        except ImportError:  # pragma: no cover - depends on the build
            _COMPILED.append(None)
    return _COMPILED[0]


def _row_keys(rows: np.ndarray) -> np.ndarray | None:
    """Each (non-empty) row's key, the sum of (column - its minimum) x (product of the spans before it): exact,
    below 2**62; None where the spans' product reaches that."""
    low = rows.min(axis=0)
    span = [hi - lo + 1 for hi, lo in zip(rows.max(axis=0).tolist(), low.tolist(), strict=True)]  # exact ints
    if math.prod(span) >= 2**62:
        return None
    shifted = rows - low
    key: np.ndarray = shifted[:, 0].copy()
    base = 1
    for j in range(1, rows.shape[1]):
        base *= span[j - 1]
        key += shifted[:, j] * base
    return key


def _increasing(key: np.ndarray) -> bool:
    return key.shape[0] < 2 or bool((key[1:] > key[:-1]).all())


def _unique_keys(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(key, return_index=True, return_inverse=True)``'s index and inverse (its own steps, less its
    overhead); keys already strictly increasing (a corner per row, in order: the common case) are each their own."""
    n = key.shape[0]
    if _increasing(key):
        return np.arange(n, dtype=np.intp), np.arange(n, dtype=np.intp)
    perm = key.argsort(kind="stable")
    aux = key.take(perm)
    mask = np.empty(n, bool)
    mask[0] = True
    np.not_equal(aux[1:], aux[:-1], out=mask[1:])
    inverse = np.empty(n, np.intp)
    inverse[perm] = np.cumsum(mask) - 1
    return perm[mask], inverse


def build_part(geom: Geometry, prim: Primitive, path: SourcePath) -> Part | None:
    """One primitive -> Part (None for lines and empty primitives)."""
    if prim.kind in ("lines", "linestrips"):
        return None
    inputs = expand_inputs(geom, prim, path)
    stride = max(i.offset for i in prim.inputs) + 1 if prim.inputs else 1
    rows, sizes = _corners(prim, stride, path)
    tri, polys = triangles_of(prim, sizes, rows.shape[0], path)
    used_offsets = sorted({i.offset for i in inputs})
    first, inverse = distinct_rows(rows, used_offsets)
    in_order = first is inverse  # (distinct_rows: each row is its own vertex, in order)
    vrows = rows if in_order else rows.take(first, axis=0)
    by_semantic: dict[str, list[tuple[Input, np.ndarray]]] = {}
    for i in inputs:
        src = geom.sources.get(i.source)
        if src is None:
            raise FormatError(f"{prim.where}: input {i.semantic} names source {i.source!r}, not in the mesh", path)
        if i.semantic in ("POSITION", "NORMAL", "TEXCOORD", "COLOR"):
            kept = by_semantic.setdefault(i.semantic, [])
            # only the first POSITION / NORMAL / COLOR is used, and MAX_UV_SETS texture coordinate sets: each one
            # gathered is a copy per vertex, and an input costs the file a few bytes
            if not kept or (i.semantic == "TEXCOORD" and len(kept) < MAX_UV_SETS):
                kept.append((i, _gather(src, vrows[:, i.offset], prim.where, path, i.semantic in ("NORMAL", "POSITION"))))
    pos_input, positions = by_semantic["POSITION"][0]
    part = Part(prim.material, positions[:, :3], tri if in_order else inverse.reshape(-1)[tri],
                vrows[:, pos_input.offset])
    for semantic, least in (("POSITION", 3), ("NORMAL", 3), ("COLOR", 3)):
        for i, values in by_semantic.get(semantic, []):
            if values.shape[1] < least:
                raise FormatError(f"{prim.where}: the {semantic} input's source {i.source!r} has {values.shape[1]} "
                                  f"components a vertex, not {least}", path)
    _attributes(part, by_semantic)
    if polys is not None:  # (the fold test in float64: the source's rows, through each vertex's row)
        source = geom.sources[pos_input.source].values
        assert source is not None  # (_gather has read it)
        part.indices = fix_concave(source[:, :3], part.indices, polys, part.report, points=part.source_vertex,
                                   in_place=True)  # (part.indices: this function's own array)
    part.report.update({"triangles": int(part.indices.shape[0]), "holes_dropped": prim.holes})
    return part


def _attributes(part: Part, by_semantic: dict[str, list[tuple[Input, np.ndarray]]]) -> None:
    if "NORMAL" in by_semantic:
        part.normals = by_semantic["NORMAL"][0][1][:, :3]
    sets = by_semantic.get("TEXCOORD", [])
    if len(sets) > 1:
        sets = sorted(sets, key=lambda x: x[0].set)
    flipped = [(i.set, _flip_v(uv)) for i, uv in sets if uv.shape[1] >= 2]
    if flipped:
        part.uvs = flipped[0][1]
        part.uv_sets = flipped[1:]
    if "COLOR" in by_semantic:
        c = by_semantic["COLOR"][0][1]
        rgba = np.empty((c.shape[0], 4), c.dtype)  # (np.column_stack of RGB and A, or 1, without its overhead)
        rgba[:, :3] = c[:, :3]
        rgba[:, 3] = c[:, 3] if c.shape[1] > 3 else 1.0
        part.colors = rgba


def _flip_v(uv: np.ndarray) -> np.ndarray:
    """(V, 2) of s and 1 - t (``np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])``, without its overhead)."""
    out = np.empty((uv.shape[0], 2), uv.dtype)
    out[:, 0] = uv[:, 0]
    np.subtract(1.0, uv[:, 1], out=out[:, 1])
    return out


# -- concave polygons ---------------------------------------------------------------------------


def fix_concave(positions: np.ndarray, tri: np.ndarray, sizes: np.ndarray, report: dict[str, int],
                compiled: bool = True, points: np.ndarray | None = None, in_place: bool = False) -> np.ndarray:
    """Replace the fans (``tri``, vertex numbers, in fan order) of polygons that fold over themselves
    by ear-clipped triangles.  At most ``EAR_CLIP_BUDGET`` corners a part are ear-clipped.  The test is the
    compiled ``_numtext.dae_folded`` where built (and ``compiled``), else ``folded_polygons``, the reference.  With
    ``points``, vertex v's position is ``positions[points[v]]`` (no row gathered per vertex for the compiled test);
    with ``in_place`` (the caller's own ``tri``) the clipped triangles are written into ``tri`` (no copy)."""
    if not (sizes > 3).any():
        return tri
    folded = folded_compiled(positions, tri, sizes, points) if compiled else None
    if folded is None:
        if points is not None:  # (the reference takes each vertex's position)
            positions, points = positions.take(points, axis=0), None
        ntri = np.maximum(sizes - 2, 0)
        folded = folded_polygons(positions, tri, sizes, ntri, np.cumsum(ntri) - ntri)
    return clip_folded(positions, tri, sizes, folded, report, points, in_place)


def clip_folded(positions: np.ndarray, tri: np.ndarray, sizes: np.ndarray, folded: np.ndarray,
                report: dict[str, int], points: np.ndarray | None = None, in_place: bool = False) -> np.ndarray:
    """``fix_concave`` past its fold test: the fans of the ``folded`` polygons (increasing) replaced by ear-clipped
    triangles about their Newell normals; with ``points``, vertex v's position is ``positions[points[v]]``; with
    ``in_place``, written into ``tri`` (each polygon's fan is read before its own rows, and no other's, are
    written)."""
    if folded.size == 0:
        return tri
    budget = EAR_CLIP_BUDGET
    out = tri if in_place else tri.copy()
    ntri = np.maximum(sizes - 2, 0)
    starts = np.cumsum(ntri) - ntri
    for f in folded.tolist():
        fan = tri[starts[f]:starts[f] + ntri[f]]
        if sizes[f] > MAX_EAR_CLIP or sizes[f] > budget:
            report["concave_fans_kept"] = report.get("concave_fans_kept", 0) + 1
            continue
        budget -= int(sizes[f])
        ring = np.concatenate([fan[:1, 0], fan[:, 1], fan[-1:, 2]])  # the polygon's vertices in order
        # its Newell normal, as fan_normals over every polygon gives it (np.bincount sums each polygon's own fans)
        at_fan, at_ring = (fan, ring) if points is None else (points.take(fan), points.take(ring))
        normal = fan_normals(positions, at_fan, np.zeros(fan.shape[0], np.intp), 1)[0][0]
        out[starts[f]:starts[f] + ntri[f]] = ring[ear_clip(positions[at_ring], normal)]
        report["ear_clipped"] = report.get("ear_clipped", 0) + 1
    return out


def folded_polygons(positions: np.ndarray, tri: np.ndarray, sizes: np.ndarray, ntri: np.ndarray, starts: np.ndarray
                    ) -> np.ndarray:
    """The polygons (numbers, increasing) some fan triangle of which faces against the polygon's Newell normal."""
    if (sizes == 3).any():  # a triangle never folds (its Newell normal is its own): test the bigger polygons only
        big = np.flatnonzero(sizes > 3)
        nbig = ntri.take(big)
        face = np.repeat(big, nbig)  # their fans' rows of tri: starts[f], starts[f] + 1 ... for each f in big
        rows = np.arange(face.shape[0]) + np.repeat(starts.take(big) - (np.cumsum(nbig) - nbig), nbig)
        fans = tri.take(rows, axis=0)
    else:
        face, fans = np.repeat(np.arange(sizes.shape[0]), ntri), tri
    _, facing, scale = fan_normals(positions, fans, face, sizes.shape[0])
    marked = np.zeros(sizes.shape[0], bool)
    marked[face[facing < -1e-9 * scale]] = True
    return np.flatnonzero(marked)  # np.unique of the faces, without its sort


def folded_compiled(positions: np.ndarray, tri: np.ndarray, sizes: np.ndarray, points: np.ndarray | None = None
                     ) -> np.ndarray | None:
    """``folded_polygons`` by ``_numtext.dae_folded``; None where it is not built (or disabled) or declines.  With
    ``points`` (the FBX reader's corners' control points) ``tri`` holds corners: the test of ``positions[points]``."""
    if _FOLDED is None or tri.ndim != 2 or tri.shape[1] != 3 or positions.ndim != 2 or positions.shape[1] != 3:
        return None
    more = () if points is None else (np.ascontiguousarray(points, dtype=np.int64),)
    flags = _FOLDED(np.ascontiguousarray(positions, dtype=np.float64), np.ascontiguousarray(tri, dtype=np.int64),
                    np.ascontiguousarray(sizes, dtype=np.int64), *more)
    return None if flags is None else np.flatnonzero(np.frombuffer(flags, np.uint8))


def fan_normals(positions: np.ndarray, fans: np.ndarray, face: np.ndarray, faces: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, 3) polygon (Newell) normals, the sums of their (T, 3) fan triangles' normals; (T,) each fan normal dotted
    with its polygon's; (T,) the product of their lengths.  The values of ``cross3`` / ``norm`` over (T, 3) rows, computed
    over (T,) columns (the same operations in the same order, so the same bits, several times faster)."""
    cols = positions.take(fans.T, axis=0).astype(np.float64, copy=False).T  # (3 corners, T, 3 axes) -> by axis
    a, b, c = (np.ascontiguousarray(cols[:, :, k]) for k in range(3))
    u, v = b - a, c - a
    n0 = u[1] * v[2] - u[2] * v[1]
    n1 = u[2] * v[0] - u[0] * v[2]
    n2 = u[0] * v[1] - u[1] * v[0]
    fan_n = np.stack([n0, n1, n2], axis=1)
    face_n = np.stack([np.bincount(face, n, faces) for n in (n0, n1, n2)], axis=1)  # Newell
    face_of_fan = face_n.take(face, axis=0)
    facing = np.einsum("ij,ij->i", fan_n, face_of_fan)
    f0, f1, f2 = (face_of_fan[:, k] for k in range(3))
    scale = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2) * np.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    return face_n, facing, scale


def ear_clip(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(n - 2, 3) triangles (numbers into ``points``, (n, 3) corners of one simple polygon in order),
    counter-clockwise about ``normal``; a polygon with no ear left (self-intersecting) fans the rest.

    Each step tests every vertex of the ring at once: convex, and no other ring vertex strictly
    inside the triangle it makes with its neighbours; the first such ear is cut off.
    """
    axis = int(np.argmax(np.abs(normal)))
    uv = points[:, [a for a in range(3) if a != axis]].astype(np.float64)
    if normal[axis] * (1 if axis != 1 else -1) < 0:  # keep the projection counter-clockwise
        uv = uv[:, ::-1]
    if points.shape[0] <= SMALL_RING:
        return _ear_clip_small(uv.tolist())
    ring = np.arange(points.shape[0])
    out = []
    while ring.shape[0] > 3:
        p = uv[ring]
        step = np.arange(ring.shape[0])
        a, c = p[step - 1], p[(step + 1) % ring.shape[0]]  # np.roll(p, 1) and np.roll(p, -1), without its overhead
        convex = _side(a, p, c) > 0
        q = p[None, :, :]
        inside = (_side(a[:, None], p[:, None], q) > 0) & (_side(p[:, None], c[:, None], q) > 0) & (
            _side(c[:, None], a[:, None], q) > 0)
        ears = np.flatnonzero(convex & ~inside.any(axis=1))
        if ears.size == 0:
            break
        k = int(ears[0])
        out.append((ring[k - 1], ring[k], ring[(k + 1) % ring.shape[0]]))
        ring = np.concatenate([ring[:k], ring[k + 1:]])
    out += [(ring[0], ring[k], ring[k + 1]) for k in range(1, ring.shape[0] - 1)]
    return np.array(out, np.int64).reshape(-1, 3)


SMALL_RING = 8
"""Polygons of at most this many corners are ear-clipped in plain Python floats (``_ear_clip_small``)."""


def _ear_clip_small(uv: list[list[float]]) -> np.ndarray:
    """``ear_clip``'s loop over a small ring of projected corners in Python floats: the same products and
    differences, each rounded once as NumPy's float64 arrays round them, so the same ears in the same order."""

    def side(u: list[float], v: list[float], w: list[float]) -> float:
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])

    ring = list(range(len(uv)))
    out = []
    while len(ring) > 3:
        m = len(ring)
        p = [uv[r] for r in ring]
        ear = -1
        for i in range(m):
            a, b, c = p[i - 1], p[i], p[(i + 1) % m]
            if side(a, b, c) > 0 and not any(side(a, b, q) > 0 and side(b, c, q) > 0 and side(c, a, q) > 0 for q in p):
                ear = i
                break
        if ear < 0:
            break
        out.append((ring[ear - 1], ring[ear], ring[(ear + 1) % m]))
        del ring[ear]
    out += [(ring[0], ring[k], ring[k + 1]) for k in range(1, len(ring) - 1)]
    return np.array(out, np.int64).reshape(-1, 3)


def _side(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Twice the signed area of (u, v, w), broadcast over leading axes: > 0 when w is left of u -> v."""
    area: np.ndarray = (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
    return area


def build_parts(geom: Geometry, path: SourcePath) -> list[Part]:
    """The parts of a geometry; an error carries its primitive element as ``element`` (``from_bytes`` adds its line)."""
    parts = []
    for prim in geom.primitives:
        try:
            part = build_part(geom, prim, path)
        except FormatError as err:
            err.element = prim.element  # type: ignore[attr-defined]
            raise
        if part is not None:
            parts.append(part)
    return parts
