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
square of the number of *distinct* masks at a vertex (1 to 3 in real files,
at most 32 for one-bit masks), done in blocks of ``BLOCK_ELEMENTS``.
"""

from __future__ import annotations

import dataclasses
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
_ROUND = 1e5
"""Corner normals equal after rounding to 1e-5 are one vertex normal (the split rule)."""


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
    starts = np.flatnonzero(np.concatenate([[True], vertex[1:] != vertex[:-1]]))
    runs = np.diff(np.append(starts, p))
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


def corner_normals(positions: np.ndarray, indices: np.ndarray, groups: np.ndarray | None = None) -> np.ndarray:
    """(F, 3, 3) unit normal of every face corner; ``groups`` (F,) smoothing masks (32 bits) or None."""
    indices = np.asarray(indices, np.int64)
    f = indices.shape[0]
    fn = face_normals(positions, indices)
    vertex = indices.reshape(-1)
    corner_fn = np.repeat(fn, 3, axis=0)
    if groups is None:
        out = _sum_rows(vertex, corner_fn, int(positions.shape[0]))[vertex]
    else:
        mask = np.repeat(np.asarray(groups, np.int64).reshape(-1) & 0xFFFFFFFF, 3)
        pairs, pair_of = np.unique(vertex << 32 | mask, return_inverse=True)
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


def split_normals(positions: np.ndarray, vertex: np.ndarray, groups: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The split of the triangles ``vertex.reshape(-1, 3)`` (``vertex`` (C,) int64, C > 0) by their corner normals:
    the new vertices' unit normals (N, 3) float64 and source vertices (N,), ordered by source vertex then by
    rounded normal, and ``inverse`` (C,) each corner's new vertex (compiled where built, the same numbers)."""
    done = compiled_split(positions, vertex, groups)
    if done is not None:
        return done
    normals = corner_normals(positions, vertex.reshape(-1, 3), groups).reshape(-1, 3)
    if np.isfinite(normals).all():
        first, inverse = _split(vertex, normals)
    else:  # NaN / infinite positions: the general (slower) row comparison
        key = np.column_stack([vertex, np.round(normals * _ROUND).astype(np.int64)])
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return normals[first], vertex[first], inverse


def compute_normals(mesh: Mesh, smoothing_groups: np.ndarray | None = None) -> Mesh:
    """A copy of ``mesh`` with normals; vertices are split where their corners' normals differ.

    Per-vertex attributes (uvs, colours, joints, weights, morph targets) follow
    the split; ``extras["source_vertex"]`` maps each new vertex to the old one.
    New vertices are ordered by source vertex, then by normal.
    """
    if mesh.num_triangles == 0:
        return dataclasses.replace(mesh, normals=np.zeros((mesh.num_vertices, 3), np.float32))
    vertex = mesh.indices.reshape(-1).astype(np.int64)
    normals, src, inverse = split_normals(mesh.positions, vertex, smoothing_groups)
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
