"""Vertex normals for meshes that come without them, honouring smoothing groups.

``compute_normals(mesh, smoothing_groups)``: each face corner gets the
area-weighted sum of the normals of the faces around its vertex that share a
smoothing group bit with the corner's own face (3D Studio's rule, as lib3ds
computes it); a face in no group (0) stays flat.  Without groups every face is
smooth with its neighbours.  Vertices whose corners end up with different
normals are split, so the result is a mesh with one normal per vertex.

Vectorised, in time linear in the corners for any valence: face normals are
summed per (vertex, group mask) pair, and each pair adds the sums of the pairs
at its vertex whose masks share a bit with its own.  That last step costs the
square of the number of *distinct* masks at a vertex (1 to 4 in real files,
at most 33 for one-bit masks and 0), done in blocks of ``BLOCK_ELEMENTS``.

That pair work, the sum over vertices of d^2 for d distinct masks at a vertex,
is known from the corners before any is done, and is bounded: past
``max_steps`` (by default ``step_budget(corners)``: 64 a corner, at least
2^20) ``SmoothingCostError`` is raised instead.  A vertex where 65,535 faces
each bring their own mask is 4.3e9 steps.  No exact method is bounded better:
the subset-sum (zeta) transform over the k bits used at a vertex is k 2^k
(1.4e11 steps and 2^32 sums at 32 bits), inclusion-exclusion over a face's bits
2^popcount, and with masks of 16 of the 32 bits every choice costs 65,536 steps
a face (it is the orthogonal-vectors problem, with no known subquadratic method
at 32 bits for 65,535 masks); none adds the sums in this order either.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.scene.model import Mesh

try:
    from animkit import _native as _built
except ImportError:  # not built (no compiler at install time): the NumPy path runs
    _built = None
_native: Any = _built
COMPILED = _native is not None and not native_disabled() and hasattr(_native, "smooth_normals")
"""Whether ``compute_normals`` asks ``_native.smooth_normals`` first (built, and ANIMKIT_NO_NATIVE unset)."""

BLOCK_ELEMENTS = 4_000_000
"""(pair, pair) combinations of one vertex's distinct masks handled at once."""
STEPS_PER_CORNER = 64
"""Pair steps allowed a face corner: a mesh whose every vertex has at most 64 distinct masks among its faces stays
under it (the sum of d^2 is at most the largest d times the sum of d, and d counts corners)."""
STEPS_FLOOR = 1 << 20
"""Pair steps always allowed (small meshes): about 1 ms compiled, 60 ms in NumPy."""
_ROUND = 1e5
"""Corner normals equal after rounding to 1e-5 are one vertex normal (the split rule)."""


class SmoothingCostError(ValueError):
    """Smoothing-group normals whose pair work passes its limit: ``vertex`` is the vertex with the most distinct masks
    among its faces, ``masks`` their number, ``steps`` the work of the whole call (the sum over vertices of the
    square of their distinct masks), ``limit`` the steps allowed."""

    def __init__(self, vertex: int, masks: int, steps: int, limit: float) -> None:
        self.vertex, self.masks, self.steps, self.limit = vertex, masks, steps, limit
        super().__init__(f"vertex {vertex} has {masks:,} different smoothing masks among its faces; the normals would "
                         f"take {short_count(steps)} steps (at most {short_count(limit)})")


def short_count(steps: float) -> str:
    """A step count for a message: '4.3e9' (two digits) from 1e5 on, else the integer with commas ('1,024')."""
    if steps < 1e5:
        return f"{int(steps):,}"
    mantissa, exponent = f"{steps:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def step_budget(corners: int, max_steps: float | None = None) -> float:
    """``max_steps``, or where None the pair steps ``compute_normals`` allows by default for ``corners`` face corners
    (``STEPS_PER_CORNER`` each, at least ``STEPS_FLOOR``)."""
    return max(STEPS_FLOOR, STEPS_PER_CORNER * int(corners)) if max_steps is None else max_steps


def _runs(pair_vertex: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first pair of each vertex's run in ``pair_vertex`` (P,) (grouped by vertex) and the runs' lengths."""
    starts = np.flatnonzero(np.concatenate([[True], pair_vertex[1:] != pair_vertex[:-1]]))
    return starts, np.diff(np.append(starts, pair_vertex.shape[0]))


def _check_runs(pair_vertex: np.ndarray, limit: float) -> None:
    """SmoothingCostError where the distinct (vertex, mask) pairs, their vertices ``pair_vertex`` sorted, cost more
    than ``limit`` pair steps."""
    starts, runs = _runs(pair_vertex)
    steps = int(np.dot(runs, runs))
    if steps > limit:
        worst = int(np.argmax(runs))
        raise SmoothingCostError(int(pair_vertex[starts[worst]]), int(runs[worst]), steps, limit)


def _pair_keys(vertex: np.ndarray, groups: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each corner's (vertex, mask) pair as one key (vertex << 32 | mask), for the corners ``vertex`` (C,) int64 with
    their faces' ``groups`` (C / 3,), and each corner's mask."""
    mask = np.repeat(np.asarray(groups, np.int64).reshape(-1) & 0xFFFFFFFF, 3)
    return vertex << 32 | mask, mask


def check_steps(vertex: np.ndarray, groups: np.ndarray, max_steps: float | None = None,
                vertices: int | None = None) -> None:
    """Raise ``SmoothingCostError`` where the normals of the corners ``vertex`` (C,) int64 with their faces' smoothing
    masks ``groups`` (C / 3,) would take more than ``max_steps`` pair steps (None: ``step_budget(C)``).

    Linear in the corners where the corners per vertex already bound the work (the sum of their squares, with
    ``vertices`` the vertex count when known), else one sort of the (vertex, mask) pairs.
    """
    vertex = np.asarray(vertex, np.int64)
    corners = vertex.shape[0]
    limit = step_budget(corners, max_steps)
    if corners * corners <= limit:
        return
    if vertices is not None and int(vertex.min()) >= 0 and int(vertex.max()) < vertices:
        per_vertex = np.bincount(vertex)
        if int(np.dot(per_vertex, per_vertex)) <= limit:
            return
    keys = np.sort(_pair_keys(vertex, groups)[0])  # np.unique without its inverse hashes: slower here than a sort
    _check_runs(keys[np.concatenate([[True], keys[1:] != keys[:-1]])] >> 32, limit)


def face_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(F, 3) float64 normals scaled by twice the face area (counter-clockwise front)."""
    p = np.asarray(positions, np.float64)[np.asarray(indices, np.int64)]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    out = np.empty_like(a)  # the cross product written out: np.cross costs more than the arithmetic here
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _sum_rows(index: np.ndarray, rows: np.ndarray, count: int) -> np.ndarray:
    """(count, 3): the sum of ``rows`` (N, 3) by ``index`` (N,) (bincount per column: faster than np.add.at)."""
    out = np.empty((count, 3))
    for k in range(3):
        out[:, k] = np.bincount(index, weights=rows[:, k], minlength=count)
    return out


def _shared_sums(vertex: np.ndarray, mask: np.ndarray, sums: np.ndarray) -> np.ndarray:
    """For each (vertex, mask) pair, sorted by vertex: the sum of ``sums`` over the pairs at its vertex sharing a bit.

    vertex, mask : (P,) of the distinct pairs, grouped by vertex; sums : (P, 3).
    Pairs with mask 0 get their own sum only (never shared).
    """
    p = vertex.shape[0]
    starts, runs = _runs(vertex)
    first = np.repeat(starts, runs)  # the first pair at each pair's vertex
    width = np.repeat(runs, runs)  # how many pairs share that vertex
    out = np.zeros((p, 3))
    done = np.concatenate([[0], np.cumsum(width)])  # combinations before each pair
    lo = 0
    while lo < p:  # blocks of pairs whose combinations fit in BLOCK_ELEMENTS
        hi = max(lo + 1, int(np.searchsorted(done, done[lo] + BLOCK_ELEMENTS, side="right")) - 1)
        mine = np.repeat(np.arange(lo, hi), width[lo:hi])
        other = first[mine] + np.arange(mine.shape[0]) - np.repeat(np.cumsum(width[lo:hi]) - width[lo:hi], width[lo:hi])
        share = ((mask[mine] & mask[other]) != 0) | (mine == other)
        out[lo:hi] = _sum_rows(mine[share] - lo, sums[other[share]], hi - lo)
        lo = hi
    return out


def corner_normals(positions: np.ndarray, indices: np.ndarray, groups: np.ndarray | None = None,
                   max_steps: float | None = None) -> np.ndarray:
    """(F, 3, 3) unit normal of every face corner; ``groups`` (F,) smoothing masks (32 bits) or None.

    ``SmoothingCostError`` where the groups' pair work passes ``max_steps`` (None: ``step_budget`` of the corners).
    """
    indices = np.asarray(indices, np.int64)
    f = indices.shape[0]
    fn = face_normals(positions, indices)
    vertex = indices.reshape(-1)
    corner_fn = np.repeat(fn, 3, axis=0)
    if groups is None:
        out = _sum_rows(vertex, corner_fn, int(positions.shape[0]))[vertex]
    else:
        keys, mask = _pair_keys(vertex, groups)
        pairs, pair_of = np.unique(keys, return_inverse=True)
        _check_runs(pairs >> 32, step_budget(vertex.shape[0], max_steps))
        shared = _shared_sums(pairs >> 32, pairs & 0xFFFFFFFF, _sum_rows(pair_of, corner_fn, pairs.shape[0]))
        out = np.where((mask == 0)[:, None], corner_fn, shared[pair_of])
    x, y, z = out[:, 0], out[:, 1], out[:, 2]
    # the squared length summed as (x x + z z) + y y, each step rounded: einsum's order here, written out so that
    # the compiled smooth_normals gives these bits on any machine (einsum's order is its SIMD loop's to choose)
    length = np.sqrt((x * x + z * z) + y * y)[:, None]
    out /= np.where(length > 0, length, 1.0)
    result: np.ndarray = out.reshape(f, 3, 3)
    return result


def _split(vertex: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique`` of the rows (vertex, round(normal * 1e5)) with return_index and return_inverse, in one sort.

    The rounded components of unit normals fit 18 bits each, so a row is two
    int64 keys and one stable lexsort orders them as np.unique's row sort would.
    """
    rounded = np.round(normals * _ROUND).astype(np.int64) + int(_ROUND)  # each in 0 .. 2e5 < 2**18
    packed = (rounded[:, 0] << 36) | (rounded[:, 1] << 18) | rounded[:, 2]
    order = np.lexsort((packed, vertex))
    v, n = vertex[order], packed[order]
    new = np.ones(order.shape[0], bool)
    new[1:] = (v[1:] != v[:-1]) | (n[1:] != n[:-1])
    inverse = np.empty(order.shape[0], np.int64)
    inverse[order] = np.cumsum(new) - 1
    return order[new], inverse


def compiled_split(positions: np.ndarray, vertex: np.ndarray, groups: np.ndarray | None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``split_normals`` in one compiled call (``_native.smooth_normals``), the same numbers; None where NumPy is
    to answer (not built, unusual shapes or types, an index out of range, a normal that is not finite)."""
    if not COMPILED:
        return None
    p = np.asarray(positions)  # float32 as it is (the C code widens it, exactly), anything else as float64
    p = np.ascontiguousarray(p, np.float32 if p.dtype == np.float32 else np.float64)
    if groups is not None:
        groups = np.ascontiguousarray(groups, np.int64).reshape(-1)
    if vertex.dtype != np.int64 or vertex.ndim != 1:  # smooth_normals takes (C,) int64 only: NumPy answers
        return None
    if p.ndim != 2 or p.shape[1] != 3 or vertex.shape[0] % 3 or (groups is not None and 3 * groups.shape[0] != vertex.shape[0]):
        return None
    corners = vertex.shape[0]
    normals, source, inverse = np.empty((corners, 3)), np.empty(corners, np.int64), np.empty(corners, np.int64)
    count = _native.smooth_normals(p, np.ascontiguousarray(vertex), groups, normals, source, inverse)
    return None if count < 0 else (normals[:count], source[:count], inverse)


def split_normals(positions: np.ndarray, vertex: np.ndarray, groups: np.ndarray | None = None,
                  max_steps: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The split of the triangles ``vertex.reshape(-1, 3)`` (``vertex`` (C,) int64, C > 0) by their corner normals:
    the new vertices' unit normals (N, 3) float64 and source vertices (N,), ordered by source vertex then by
    rounded normal, and ``inverse`` (C,) each corner's new vertex (compiled where built, the same numbers).
    ``SmoothingCostError`` (before either path runs) where the groups' pair work passes ``max_steps`` (None:
    ``step_budget`` of the corners; ``math.inf``: no limit)."""
    if groups is not None:
        check_steps(vertex, groups, max_steps, int(np.shape(positions)[0]))
    done = compiled_split(positions, vertex, groups)
    if done is not None:
        return done
    normals = corner_normals(positions, vertex.reshape(-1, 3), groups, math.inf).reshape(-1, 3)
    if np.isfinite(normals).all():
        first, inverse = _split(vertex, normals)
    else:  # NaN / infinite positions: the general (slower) row comparison
        key = np.column_stack([vertex, np.round(normals * _ROUND).astype(np.int64)])
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return normals[first], vertex[first], inverse


def compute_normals(mesh: Mesh, smoothing_groups: np.ndarray | None = None, max_steps: float | None = None) -> Mesh:
    """A copy of ``mesh`` with normals; vertices are split where their corners' normals differ.

    ``smoothing_groups`` (F,) 32-bit masks: the pair work they take (the sum over vertices of the square of the
    number of distinct masks among a vertex's faces) is checked first; past ``max_steps`` (None: ``step_budget``
    of the corners, 64 a corner and at least 2^20; ``math.inf``: no limit) ``SmoothingCostError`` (a ValueError)
    is raised naming the vertex with the most masks.

    Per-vertex attributes (uvs, colours, joints, weights, morph targets) follow
    the split; ``extras["source_vertex"]`` maps each new vertex to the old one.
    New vertices are ordered by source vertex, then by normal.
    """
    if mesh.num_triangles == 0:
        return dataclasses.replace(mesh, normals=np.zeros((mesh.num_vertices, 3), np.float32))
    vertex = mesh.indices.reshape(-1).astype(np.int64)
    normals, src, inverse = split_normals(mesh.positions, vertex, smoothing_groups, max_steps)
    changes: dict[str, Any] = {"positions": mesh.positions[src], "normals": normals,
                               "indices": inverse.reshape(-1, 3)}
    for name in ("uvs", "colors", "joints", "weights"):
        a = getattr(mesh, name)
        if a is not None:
            changes[name] = a[src]
    for name in ("morph_targets", "morph_normals"):
        a = getattr(mesh, name)
        if a is not None:
            changes[name] = a[:, src]
    changes["extras"] = {**mesh.extras, "source_vertex": src}
    return dataclasses.replace(mesh, **changes)
