"""Limb slicing: remove the vertices a bone subtree drives and cap the hole.

The study's *Amputate*: mark every vertex whose total weight on the cut joint
and its descendants exceeds a threshold, delete those vertices and every
triangle that uses one, then close each hole left behind with a star
(fan) triangulation around one new vertex placed at the cut joint's pivot
(its bind-pose position).  The new cap vertices are skinned to the cut joint's
parent, so the stump moves with the body.  Morph targets, uvs, normals and
colours are carried over; the skeleton is kept (the animation still drives the
removed joints, which no longer move any vertex).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit.scene.model import Mesh, Scene


@dataclass
class SliceReport:
    """What slicing removed and added, per mesh index."""

    joint: int
    removed_vertices: dict[int, int] = field(default_factory=dict)
    removed_triangles: dict[int, int] = field(default_factory=dict)
    cap_triangles: dict[int, int] = field(default_factory=dict)
    holes: dict[int, int] = field(default_factory=dict)


def subtree(parents: np.ndarray, root: int) -> np.ndarray:
    """(N,) bool: ``root`` and all its descendants (parents before children)."""
    parents = np.asarray(parents)
    inside = np.zeros(parents.shape[0], dtype=bool)
    inside[root] = True
    for i in range(root + 1, parents.shape[0]):  # once per skeleton, not per vertex
        inside[i] = parents[i] >= 0 and inside[parents[i]]
    return inside


def hole_edges(indices: np.ndarray, keep_tri: np.ndarray) -> np.ndarray:
    """(E, 2) directed edges of kept triangles that bordered a removed triangle."""
    tri = indices.astype(np.int64)
    edges = np.stack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]], axis=1)  # (F, 3, 2)
    key = np.sort(edges, axis=2)
    flat = key.reshape(-1, 2)
    _, inverse = np.unique(flat, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    kept_edge = np.repeat(keep_tri, 3)
    removed_count = np.bincount(inverse[~kept_edge], minlength=inverse.max() + 1 if inverse.size else 0)
    kept_count = np.bincount(inverse[kept_edge], minlength=removed_count.shape[0])
    border = (kept_count[inverse] == 1) & (removed_count[inverse] >= 1) & kept_edge
    result: np.ndarray = edges.reshape(-1, 2)[border]
    return result


def edge_components(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices of the edges and the connected-component label of each edge."""
    verts, inv = np.unique(edges, return_inverse=True)
    inv = inv.reshape(-1, 2)
    label = np.arange(verts.shape[0])
    while True:  # min-label propagation; iterations ~ the loop length, each vectorised
        low = np.minimum(label[inv[:, 0]], label[inv[:, 1]])
        new = label.copy()
        np.minimum.at(new, inv[:, 0], low)
        np.minimum.at(new, inv[:, 1], low)
        new = new[new]
        if np.array_equal(new, label):
            break
        label = new
    return verts, label[inv[:, 0]]


def _carry(mesh: Mesh, keep_v: np.ndarray, extra: int) -> dict[str, Any]:
    """Vertex attributes of the kept vertices, with ``extra`` rows appended (filled later); None where the mesh has
    none (``Mesh`` keyword arguments, so typed Any)."""
    out: dict[str, Any] = {}
    for name in ("positions", "normals", "uvs", "colors", "joints", "weights"):
        a = getattr(mesh, name)
        if a is None:
            out[name] = None
            continue
        kept = a[keep_v]
        out[name] = np.concatenate([kept, np.zeros((extra,) + a.shape[1:], a.dtype)])
    for name in ("morph_targets", "morph_normals"):
        a = getattr(mesh, name)
        out[name] = None if a is None else np.concatenate([a[:, keep_v], np.zeros((a.shape[0], extra, 3), a.dtype)], axis=1)
    return out


def slice_mesh(mesh: Mesh, removed: np.ndarray, pivot: np.ndarray, parent_joint: int,
               outward: np.ndarray) -> tuple[Mesh, int, int, int]:
    """Remove vertices, cap each hole around ``pivot``; returns the mesh, triangles removed, cap triangles, holes."""
    keep_tri = ~removed[mesh.indices].any(axis=1)
    border = hole_edges(mesh.indices, keep_tri)
    comp = edge_components(border)[1] if border.size else np.zeros(0, np.int64)
    labels, comp = np.unique(comp, return_inverse=True)
    holes = labels.shape[0]
    keep_v = ~removed
    new_index = np.cumsum(keep_v) - 1
    kept = int(keep_v.sum())
    attrs = _carry(mesh, keep_v, holes)
    centers = kept + np.arange(holes)
    positions = attrs["positions"]
    positions[kept:] = pivot
    if attrs["normals"] is not None:
        attrs["normals"][kept:] = outward
    if mesh.uvs is not None and border.size:  # attrs["uvs"] too
        uv = mesh.uvs[border[:, 0]]
        sums = np.zeros((holes, 2))
        np.add.at(sums, comp, uv)
        attrs["uvs"][kept:] = sums / np.bincount(comp, minlength=holes)[:, None]
    if attrs["colors"] is not None:
        attrs["colors"][kept:] = 1.0
    if attrs["joints"] is not None:
        attrs["joints"][kept:] = 0
        attrs["joints"][kept:, 0] = parent_joint
        attrs["weights"][kept:] = 0.0
        attrs["weights"][kept:, 0] = 1.0
    # a cap triangle runs against its border edge so the winding matches the kept side
    cap = np.stack([new_index[border[:, 1]], new_index[border[:, 0]], centers[comp]], axis=1) if border.size else \
        np.zeros((0, 3), np.int64)
    indices = np.concatenate([new_index[mesh.indices[keep_tri].astype(np.int64)], cap])
    out = Mesh(mesh.name, indices=indices, material=mesh.material, target_names=list(mesh.target_names),
               extras=dict(mesh.extras), **attrs)
    return out, int((~keep_tri).sum()), int(cap.shape[0]), holes


def slice_limb(scene: Scene, joint: int | str, threshold: float = 0.5) -> tuple[Scene, SliceReport]:
    """A copy of ``scene`` with the limb from ``joint`` (a node index or name) down removed and capped."""
    if isinstance(joint, str):
        joint = scene.node_index(joint)
    if not 0 <= joint < len(scene.nodes):
        raise ValueError(f"slice_limb: node {joint} is not in the scene ({len(scene.nodes)} nodes)")
    inside = subtree(scene.parents, joint)
    report = SliceReport(joint)
    meshes = list(scene.meshes)
    for node in scene.nodes:
        if node.mesh is None or node.skin is None or not scene.meshes[node.mesh].skinned:
            continue
        mesh, skin = scene.meshes[node.mesh], scene.skins[node.skin]
        assert mesh.joints is not None and mesh.weights is not None  # mesh.skinned
        in_limb = inside[skin.joints]
        limb_weight = np.where(in_limb[mesh.joints], mesh.weights, 0.0).sum(axis=1)
        removed = limb_weight > threshold
        if not removed.any():
            continue
        parent = scene.nodes[joint].parent
        parent_joint = np.flatnonzero(skin.joints == parent)
        cut = np.flatnonzero(skin.joints == joint)
        bind = np.linalg.inv(skin.inverse_bind[cut[0]].astype(np.float64)) if cut.size else np.eye(4)
        pivot = bind[:3, 3]
        if parent_joint.size:
            parent_pos = np.linalg.inv(skin.inverse_bind[parent_joint[0]].astype(np.float64))[:3, 3]
            outward = pivot - parent_pos
        else:  # the cut joint's parent is no joint of this skin: the stump follows the heaviest remaining joint
            parent_joint = np.array([int(np.bincount(mesh.joints[~removed, 0]).argmax())])
            outward = pivot - mesh.positions[~removed].mean(axis=0)
        outward = outward / max(float(np.linalg.norm(outward)), 1e-12)
        new, gone_tri, cap, holes = slice_mesh(mesh, removed, pivot, int(parent_joint[0]), outward)
        meshes[node.mesh] = new
        report.removed_vertices[node.mesh] = int(removed.sum())
        report.removed_triangles[node.mesh] = gone_tri
        report.cap_triangles[node.mesh] = cap
        report.holes[node.mesh] = holes
    out = Scene(scene.nodes, meshes, scene.skins, scene.animations, scene.materials, scene.name,
                scene.source_format, dict(scene.extras), scene.source)
    return out, report
