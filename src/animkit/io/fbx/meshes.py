"""A Model's geometry -> Scene meshes: geometric transform, material parts, skin, blend shapes.

* The geometric transform G is baked into positions (normals by its inverse transpose, blend-shape
  deltas by its 3x3 part; the winding reversed when det G < 0), never into a node [B-IMP].
* One ``Mesh`` per material slot used (``LayerElementMaterial`` indices into the Model's
  connected materials, in connection order).
* Skin [B-IMP, T-FBX]: ``Deformer "Skin"`` -> ``Cluster``s, each with its bone Model, ``Indexes``
  (control points), ``Weights`` and ``TransformLink`` (the bone's global matrix at bind time,
  column-major 4x4); ``inverse_bind = inv(TransformLink) @ global(mesh Model)``, Assimp's recipe.
  ``Transform`` is not used: exporters disagree on it (the SDK's meaning is the mesh's global
  matrix at bind time; Blender writes ``inv(TransformLink) @ global(mesh)``, as
  animation_with_skeleton.fbx shows), while the recipe holds for both when the mesh sits where it
  was bound; every influence kept (K = the most any control point has, at most ``MAX_INFLUENCES``:
  the smallest past it are dropped and counted), rows normalised (glTF's
  rule; Blender's armature deform normalises too, Assimp keeps the raw weights): the sums as
  stored are in ``mesh.extras["fbx_weight_sums"]``.  Control
  points no cluster weights get the mesh's own node as a joint, so they follow it rigidly (what
  Assimp's pose evaluation does with them).
* Blend shapes [B-IMP, T-FBX]: ``BlendShape`` -> ``BlendShapeChannel`` -> ``Shape`` (``Indexes``,
  ``Vertices`` deltas, optional ``Normals`` deltas): one morph target per shape, in-betweens
  included, each weighted by a piecewise-linear function of the channel's ``DeformPercent``
  (``inbetweens``); a channel of one shape at 100 % has default weight ``DeformPercent / 100``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit.errors import FormatError
from animkit.io.fbx.document import Document, Obj
from animkit.io.fbx.geometry import MeshData
from animkit.io.fbx.inbetweens import channel_shapes, respond, responses
from animkit.io.fbx.tree import Where, array_of
from animkit.scene.model import Mesh

MAX_INFLUENCES = 32  # a control point keeps its 32 largest weights (hostile files name thousands)
MAX_MORPH_VALUES = 1 << 25  # morph targets x control points x 3 of one geometry


@dataclass
class SkinData:
    """A mesh's skin from its clusters: bones, inverse binds, and up to K influences per control point."""

    bones: list[Any]  # Model ids
    inverse_bind: np.ndarray  # (J, 4, 4), file space
    joints: np.ndarray  # (CP, K) index into bones; len(bones) marks "the mesh node itself"
    weights: np.ndarray  # (CP, K)
    rigid: bool  # some control point has no weight: joint len(bones) is the mesh node
    sums: np.ndarray  # (CP,) the weights' sum as the file gives them (before normalising)
    dropped: int = 0  # influences past MAX_INFLUENCES of a control point (the smallest ones)


@dataclass
class MorphData:
    """A mesh's blend shapes: one delta set per shape (in-betweens included), names and default weights."""

    channels: list[Any]  # BlendShapeChannel id of each target (repeated for in-betweens)
    names: list[str]
    deltas: np.ndarray  # (M, CP, 3)
    normals: np.ndarray | None
    defaults: np.ndarray  # (M,)
    report: dict[str, int] = field(default_factory=dict)
    percents: list[float] = field(default_factory=list)  # (M,) the channel's DeformPercent
    responses: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # (M,) weight(percent) knots


def matrix16(obj: Obj, name: str, where: Where) -> np.ndarray | None:
    node = obj.node.child(name)
    if node is None:
        return None
    a = array_of(node, np.float64, where, name)
    if a.shape[0] != 16:
        raise where.error(f"{name} holds {a.shape[0]} numbers, not 16", node.where)
    return a.reshape(4, 4).T


def _clusters_at_once(doc: Document, clusters: list[tuple[Obj, Any]], num_points: int, mesh_global: np.ndarray
                      ) -> tuple[list[Any], list[np.ndarray], list[tuple[np.ndarray, np.ndarray, np.ndarray]]] | None:
    """``_clusters_one_by_one``'s (bones, inverse binds, rows) with its checks made once over all clusters (the
    index range, one stacked inverse, finiteness); None where any check fails, for it to name the cluster."""
    where = doc.where
    idxs, ws, links = [], [], []
    for cluster, _ in clusters:
        try:  # read in another order than the reference checks them: its error is the one raised
            idx = array_of(cluster.node.child("Indexes"), np.int64, where, "Indexes")
            w = array_of(cluster.node.child("Weights"), np.float64, where, "Weights")
            link = matrix16(cluster, "TransformLink", where)
        except FormatError:
            return None
        if idx.shape != w.shape:
            return None
        idxs.append(idx)
        ws.append(w)
        links.append(np.eye(4) if link is None else link)
    every = np.concatenate(idxs)
    if every.size and (every.min() < 0 or every.max() >= num_points):
        return None
    try:
        inverse = np.linalg.inv(np.array(links))  # per matrix, as one inv each computes it
    except np.linalg.LinAlgError:
        return None
    ibms = [m @ mesh_global for m in inverse]
    if not (np.abs(np.array(ibms)) < 1e30).all():
        return None
    rows = [(idx, np.full(idx.shape, bone), w) for bone, (idx, w) in enumerate(zip(idxs, ws, strict=True))]
    return [model for _, model in clusters], ibms, rows


def _clusters_one_by_one(doc: Document, clusters: list[tuple[Obj, Any]], num_points: int, mesh_global: np.ndarray
                         ) -> tuple[list[Any], list[np.ndarray], list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """(bone Model ids, inverse bind matrices, (control points, bone, weights) rows) of the clusters, each read and
    checked in turn (the reference: its errors name the cluster)."""
    where = doc.where
    bones: list[Any] = []  # Model ids
    ibms: list[np.ndarray] = []
    rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for cluster, model in clusters:
        idx = array_of(cluster.node.child("Indexes"), np.int64, where, "Indexes")
        w = array_of(cluster.node.child("Weights"), np.float64, where, "Weights")
        if idx.shape != w.shape:
            raise where.error(f"cluster {cluster.name!r}: {idx.shape[0]} indexes, {w.shape[0]} weights",
                              cluster.node.where)
        if idx.size and (idx.min() < 0 or idx.max() >= num_points):
            raise where.error(f"cluster {cluster.name!r}: index past the {num_points} control points",
                              cluster.node.where)
        link = matrix16(cluster, "TransformLink", where)
        link = np.eye(4) if link is None else link
        try:
            ibm = np.linalg.inv(link) @ mesh_global
        except np.linalg.LinAlgError:
            ibm = np.full((4, 4), np.inf)
        if not (np.abs(ibm) < 1e30).all():
            raise where.error(f"cluster {cluster.name!r}: TransformLink has no usable inverse", cluster.node.where)
        ibms.append(ibm)
        rows.append((idx, np.full(idx.shape, len(bones)), w))
        bones.append(model)
    return bones, ibms, rows


FEW_INFLUENCES = 8  # up to this many influences a control point, ``influence_slots`` ranks them without a sort


def influence_slots(cp: np.ndarray, weight: np.ndarray, most: int) -> np.ndarray | None:
    """Each influence's slot in the row of its control point ``cp`` (>= 0): its place by weight (> 0), the largest
    first and the earlier of equal weights first, as sorting them by ``np.lexsort((-weight, cp))`` places them.
    ``most``: the most influences of one control point; None past ``FEW_INFLUENCES`` (or a key past 2^62).  The
    influences grouped by control point in one sort of plain int64 keys, then each ranked against the ``most - 1``
    next ones of its group, no sort by weight."""
    n = cp.shape[0]
    if most > FEW_INFLUENCES or (n and (int(cp.max()) + 1) * n >= 1 << 62):
        return None
    order = np.sort(cp * n + np.arange(n)) % n  # by control point, in the given order within one
    c, w = cp[order], weight[order]
    rank = np.zeros(n, np.int64)
    for d in range(1, most):
        same = c[d:] == c[:-d]
        ahead = w[:-d] >= w[d:]  # the earlier of the pair goes first
        rank[d:] += same & ahead
        rank[:-d] += same & ~ahead
    slot = np.empty(n, np.int64)
    slot[order] = rank
    return slot


def read_skin(doc: Document, geo: Obj, num_points: int, mesh_global: np.ndarray) -> SkinData | None:
    clusters = []  # (cluster, its bone's Model id)
    for skin, _ in doc.kids(geo.id, "Deformer", "Skin"):
        for cluster, _ in doc.kids(skin.id, "Deformer", "Cluster"):
            models = doc.kids(cluster.id, "Model")
            if models:
                clusters.append((cluster, models[0][0].id))
    if not clusters:
        return None
    read = _clusters_at_once(doc, clusters, num_points, mesh_global)
    bones, ibms, rows = read if read is not None else _clusters_one_by_one(doc, clusters, num_points, mesh_global)
    cp = np.concatenate([r[0] for r in rows])
    joint = np.concatenate([r[1] for r in rows])
    weight = np.concatenate([r[2] for r in rows])
    keep = weight > 0
    if not keep.all():
        cp, joint, weight = cp[keep], joint[keep], weight[keep]
    counts = np.bincount(cp, minlength=num_points)
    most = int(counts.max(initial=0))
    slot = influence_slots(cp, weight, most) if most <= MAX_INFLUENCES else None
    dropped = 0
    if slot is None:  # many influences a control point: sorted, and those past MAX_INFLUENCES dropped
        order = np.lexsort((-weight, cp))  # by control point, the largest weights first
        cp, joint, weight = cp[order], joint[order], weight[order]
        slot = np.arange(cp.shape[0]) - (np.cumsum(counts) - counts)[cp]
        kept = slot < MAX_INFLUENCES
        dropped = int(cp.shape[0] - np.count_nonzero(kept))
        cp, joint, weight, slot = cp[kept], joint[kept], weight[kept], slot[kept]
    counts = np.minimum(counts, MAX_INFLUENCES)
    k = max(int(counts.max(initial=0)), 1)
    joints = np.zeros((num_points, k), np.int64)
    weights = np.zeros((num_points, k))
    at = cp * k + slot  # (each control point's slots distinct)
    joints.reshape(-1)[at], weights.reshape(-1)[at] = joint, weight
    empty = counts == 0
    joints[empty, 0], weights[empty, 0] = len(bones), 1.0
    sums = weights.sum(axis=1)
    weights /= sums[:, None]
    sums[empty] = 0.0
    return SkinData(bones, np.array(ibms), joints, weights, bool(empty.any()), sums, dropped)


def read_morphs(doc: Document, geo: Obj, num_points: int) -> MorphData | None:
    ids: list[Any] = []
    names: list[str] = []
    deltas: list[np.ndarray] = []
    normals: list[np.ndarray] = []
    defaults: list[float] = []
    percents: list[float] = []
    curves: list[tuple[np.ndarray, np.ndarray]] = []
    report = {"inbetween_shapes_dropped": 0}
    for bs, _ in doc.kids(geo.id, "Deformer", "BlendShape"):
        for channel, _ in doc.kids(bs.id, "Deformer", "BlendShapeChannel"):
            shapes, dropped = channel_shapes(doc, channel)
            report["inbetween_shapes_dropped"] += dropped
            if not shapes:
                continue
            pct = channel.prop("DeformPercent", 0.0)
            pct = float(pct) if isinstance(pct, (int, float)) else 0.0
            shape_curves = responses([f for _, f in shapes])
            for (shape, full), (knots, values) in zip(shapes, shape_curves, strict=True):
                ids.append(channel.id)
                names.append(channel.name if len(shapes) == 1 else f"{channel.name}@{full:g}")
                percents.append(pct)
                curves.append((knots, values))
                defaults.append(float(respond(np.array(pct), knots, values)))
                _shape_deltas(doc, shape, num_points, len(ids), deltas, normals)
    if not ids:
        return None
    return MorphData(ids, names, np.array(deltas), np.array(normals) if len(normals) == len(ids) else None,
                     np.array(defaults), report, percents, curves)


def _shape_deltas(doc: Document, shape: Obj, num_points: int, count: int, deltas: list[np.ndarray],
                  normals: list[np.ndarray]) -> None:
    """Append one Shape's position (and normal) deltas scattered to every control point."""
    where = doc.where
    if count * num_points * 3 > MAX_MORPH_VALUES:
        raise where.error(f"{count} blend shapes of {num_points} control points need more than "
                          f"{MAX_MORPH_VALUES} values", shape.node.where)
    idx = array_of(shape.node.child("Indexes"), np.int64, where, "Indexes")
    d = array_of(shape.node.child("Vertices"), np.float64, where, "Vertices")
    n = array_of(shape.node.child("Normals"), np.float64, where, "Normals")
    if d.shape[0] != 3 * idx.shape[0] or (idx.size and (idx.min() < 0 or idx.max() >= num_points)):
        raise where.error(f"shape {shape.name!r}: {idx.shape[0]} indexes for {d.shape[0]} numbers "
                          f"or past the {num_points} control points", shape.node.where)
    full = np.zeros((num_points, 3))
    full[idx] = d.reshape(-1, 3)
    deltas.append(full)
    if n.shape[0] == d.shape[0]:
        fn = np.zeros((num_points, 3))
        fn[idx] = n.reshape(-1, 3)
        normals.append(fn)


def _normal_matrix(g3: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.inv(g3).T
    except np.linalg.LinAlgError:
        return g3


def bake_geometric(md: MeshData, morph: MorphData | None, g: np.ndarray) -> None:
    """Apply the geometric transform G to the mesh data in place."""
    g3 = g[:3, :3]
    md.positions = md.positions @ g3.T + g[:3, 3]
    if md.normals is not None:
        n = md.normals @ _normal_matrix(g3).T
        md.normals = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    if morph is not None:
        morph.deltas = morph.deltas @ g3.T
        if morph.normals is not None:
            morph.normals = morph.normals @ _normal_matrix(g3).T
    if np.linalg.det(g3) < 0:
        md.triangles = md.triangles[:, ::-1].copy()


def mesh_parts(name: str, md: MeshData, skin: SkinData | None, morph: MorphData | None) -> list[tuple[int, Mesh]]:
    """(material slot, Mesh) for every slot the triangles use; vertices compacted per part."""
    out = []
    one = not md.material.size or bool((md.material == md.material[0]).all())
    slots = md.material[:1] if md.material.size and one else np.unique(md.material) if md.material.size \
        else np.zeros(1, np.int64)
    for slot in slots.tolist():
        tri = md.triangles if one else md.triangles[md.material == slot]
        used, local = _used(tri, md.positions.shape[0])
        pts = md.points if used is None else md.points[used]
        rows = _rows(used)
        mesh = Mesh(name if len(slots) == 1 else f"{name}_{slot}", rows(md.positions), local.reshape(-1, 3),
                    normals=None if md.normals is None else rows(md.normals),
                    uvs=rows(md.uvs[0][1]) if md.uvs else None,
                    colors=None if md.colors is None else rows(md.colors))
        if len(md.uvs) > 1:
            mesh.extras["uv_sets"] = {n or str(i): rows(uv).astype(np.float32) for i, (n, uv) in enumerate(md.uvs[1:], 1)}
        if skin is not None:
            at = _rows(pts)
            mesh.set_influences(at(skin.joints), at(skin.weights))
            mesh.extras["fbx_weight_sums"] = at(skin.sums).astype(np.float32)
        if morph is not None:
            mesh.set_morph_targets(morph.deltas.take(pts, axis=1),
                                   None if morph.normals is None else morph.normals.take(pts, axis=1), list(morph.names))
            mesh.extras["default_weights"] = morph.defaults.tolist()
        out.append((int(slot), mesh))
    return out


def _rows(index: np.ndarray | None) -> Callable[[np.ndarray], np.ndarray]:
    """``a[index]`` of arrays' first axis, by ``take`` (the same values, several times faster on 2-D rows); None:
    every row, ``a`` itself (MeshData's float64 arrays: the Mesh stores float32 copies of them, never them)."""
    if index is None:
        return lambda a: a
    return lambda a: a.take(index, axis=0)


def _used(tri: np.ndarray, count: int) -> tuple[np.ndarray | None, np.ndarray]:
    """``np.unique(tri, return_inverse=True)`` (the vertices the triangles use, and each corner's number among
    them, flat): when they use every one of the ``count`` vertices, that is arange(count), given as None, and the
    corners themselves (a view: the Mesh stores them as uint32, a copy)."""
    seen = np.zeros(count, bool)
    seen[tri.reshape(-1)] = True
    if seen.all():
        return None, tri.reshape(-1)
    used, local = np.unique(tri, return_inverse=True)
    return used, local.reshape(-1)
