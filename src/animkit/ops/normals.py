"""Vertex normals for meshes that come without them, honouring smoothing groups.

``compute_normals(mesh, smoothing_groups)``: each face corner gets the
area-weighted sum of the normals of the faces around its vertex that share a
smoothing group bit with the corner's own face (3D Studio's rule, as lib3ds
computes it); a face in no group (0) stays flat.  Without groups every face is
smooth with its neighbours.  Vertices whose corners end up with different
normals are split, so the result is a mesh with one normal per vertex.
Vectorised over corners: the faces around each vertex are gathered into a
padded (corners, max valence) table, processed in blocks that bound memory.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from animkit.scene.model import Mesh

BLOCK_ELEMENTS = 4_000_000  # corners x valence handled at once


def face_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(F, 3) float64 normals scaled by twice the face area (counter-clockwise front)."""
    p = np.asarray(positions, np.float64)[np.asarray(indices, np.int64)]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def _faces_around(vertex: np.ndarray, num_vertices: int) -> np.ndarray:
    """(V, valence) face indices around each vertex, -1 padded; ``vertex`` is the (F*3,) corner vertex."""
    order = np.argsort(vertex, kind="stable")
    counts = np.bincount(vertex, minlength=num_vertices)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.arange(order.shape[0]) - np.repeat(starts, counts)
    table = np.full((num_vertices, max(int(counts.max(initial=0)), 1)), -1, np.int64)
    table[vertex[order], rank] = order // 3
    return table


def corner_normals(positions: np.ndarray, indices: np.ndarray, groups: np.ndarray | None = None) -> np.ndarray:
    """(F, 3, 3) unit normal of every face corner."""
    indices = np.asarray(indices, np.int64)
    f = indices.shape[0]
    fn = face_normals(positions, indices)
    vertex = indices.reshape(-1)
    own = np.repeat(np.arange(f), 3)
    table = _faces_around(vertex, positions.shape[0])
    g = None if groups is None else np.asarray(groups, np.int64).reshape(-1)
    out = np.empty((f * 3, 3))
    block = max(1, BLOCK_ELEMENTS // table.shape[1])
    for lo in range(0, f * 3, block):  # a few blocks for big meshes; each is fully vectorised
        hi = min(lo + block, f * 3)
        cand = table[vertex[lo:hi]]
        use = cand >= 0
        if g is not None:
            mine = g[own[lo:hi], None]
            use &= ((g[np.maximum(cand, 0)] & mine) != 0) & (mine != 0)
        use |= cand == own[lo:hi, None]
        out[lo:hi] = np.einsum("cv,cvk->ck", use.astype(np.float64), fn[np.maximum(cand, 0)])
    length = np.linalg.norm(out, axis=1, keepdims=True)
    out /= np.where(length > 0, length, 1.0)
    return out.reshape(f, 3, 3)


def compute_normals(mesh: Mesh, smoothing_groups: np.ndarray | None = None) -> Mesh:
    """A copy of ``mesh`` with normals; vertices are split where their corners' normals differ.

    Per-vertex attributes (uvs, colours, joints, weights, morph targets) follow
    the split; ``extras["source_vertex"]`` maps each new vertex to the old one.
    """
    if mesh.num_triangles == 0:
        return dataclasses.replace(mesh, normals=np.zeros((mesh.num_vertices, 3), np.float32))
    normals = corner_normals(mesh.positions, mesh.indices, smoothing_groups).reshape(-1, 3)
    vertex = mesh.indices.reshape(-1).astype(np.int64)
    key = np.column_stack([vertex, np.round(normals * 1e5).astype(np.int64)])
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    src = vertex[first]
    changes: dict[str, object] = {"positions": mesh.positions[src], "normals": normals[first],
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
