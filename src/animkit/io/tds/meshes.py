"""Editor objects and materials -> Scene meshes and materials.

A 3DS vertex is stored in world space; the node-local vertex is
``T(-pivot) @ inverse(MESH_MATRIX) @ v`` (lib3ds client rule; assimp does the
same).  Faces are split by material (a Scene mesh has one material), the
texture V axis is flipped to glTF's (v = 0 at the image top).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.paths import resolve_inside
from animkit.io.tds.editor import MaterialEntry, TriObject
from animkit.scene.model import Material, Mesh, instances


def convert_material(entry: MaterialEntry, folder: Path | None) -> Material:
    """MaterialEntry -> Material; texture names kept as stored, resolved inside ``folder``."""
    alpha = 1.0 - (entry.transparency or 0.0)
    rgb = entry.diffuse if entry.diffuse is not None else np.full(3, 0.8)
    mat = Material(name=entry.name, base_color=_rgba(rgb, alpha), double_sided=entry.two_sided)
    mat.ambient = None if entry.ambient is None else _rgba(entry.ambient, 1.0)
    mat.specular = None if entry.specular is None else _rgba(entry.specular, 1.0)
    mat.shininess = entry.shininess
    for slot, params in entry.maps.items():
        name = params.get("file")
        if not name:
            continue
        mat.textures[slot] = name
        found = resolve_inside(folder, name) if folder is not None else None
        if found is not None:
            mat.texture_paths[slot] = str(found)
    mat.extras = {
        "shin_strength": entry.shin_strength, "transparency": entry.transparency, "self_illum": entry.self_illum,
        "maps": {slot: dict(p) for slot, p in entry.maps.items()},
    }
    return mat


def _rgba(rgb: np.ndarray, alpha: float) -> np.ndarray:
    """``np.append(rgb, alpha)`` of a (3,) float64 colour: (4,) float64 (one array made from the numbers)."""
    return np.array([*rgb.tolist(), alpha], np.float64)


def local_vertices(obj: TriObject, pivot: np.ndarray, warnings: list[str], world_space: bool = False,
                   mirror_x: bool = False) -> np.ndarray:
    """(V, 3) float64 node-local vertices: inverse(mesh matrix) @ v (X negated when ``mirror_x``) - pivot;
    as stored when ``world_space``."""
    if world_space:
        return obj.vertices.astype(np.float64)
    m = obj.matrix
    det = np.linalg.det(m[:3, :3])
    if not np.isfinite(det) or abs(det) < 1e-12:
        warnings.append(f"object {obj.name!r}: singular mesh matrix, vertices kept in world space")
        inv = np.eye(4)
    else:
        inv = np.linalg.inv(m)
    local = obj.vertices.astype(np.float64) @ inv[:3, :3].T + inv[:3, 3]
    if mirror_x:
        local[:, 0] *= -1.0
    return local - np.asarray(pivot, np.float64)


def face_materials(obj: TriObject, material_index: dict[str, int], warnings: list[str]) -> np.ndarray:
    """(F,) int64 material index per face, -1 where no group names one (later groups win)."""
    out = np.full(obj.faces.shape[0], -1, np.int64)
    for name, faces in obj.groups:
        index = material_index.get(name)
        if index is None:
            warnings.append(f"object {obj.name!r}: material {name!r} is not defined")
            continue
        out[faces] = index
    return out


_STORED = dict.fromkeys(vars(Mesh()))
"""Every field a Mesh stores (in ``__dict__``), None unless set: the template of ``_stored``."""
_MADE = ("name", "positions", "indices", "normals", "uvs", "target_names", "material", "extras")


def _stored(columns: tuple[list[Any], ...]) -> list[Mesh]:
    """Meshes of the ``_MADE`` columns, each array already as ``Mesh.__init__`` stores it (float32 / uint32,
    C-contiguous, (n, 3) / (n, 2)): made without ``__init__``'s conversions (``model.instances``)."""
    return instances(Mesh, _STORED, _MADE, columns)


def _mesh(obj: TriObject, positions: np.ndarray, uvs: np.ndarray | None, faces: np.ndarray, keep: np.ndarray | None,
          material: int, label: str, extras: dict[str, Any]) -> Mesh:
    """The Mesh of ``faces`` (ascending) of ``obj``: only the vertices ``keep`` (sorted, unique) renumbered, or
    (``keep`` None, ``faces`` every face in order) all of them."""
    indices = obj.faces[faces] if keep is not None else obj.faces  # all faces in order: the array itself
    if keep is not None:  # cost of this part only (no array of all the object's vertices per material)
        positions, indices = positions[keep], np.searchsorted(keep, indices)
        uvs = None if uvs is None else uvs[keep]
    # all faces: the object's own arrays (nothing writes to them; the file's objects are dropped after the load)
    more = {"face_flags": obj.face_flags[faces] if keep is not None else obj.face_flags, "faces": faces}
    if obj.smoothing is not None and obj.smoothing.shape[0] == obj.faces.shape[0]:
        more["smoothing_groups"] = obj.smoothing[faces] if keep is not None else obj.smoothing
    # normals (from the smoothing groups; vertices split where their faces' groups differ) come later, for
    # all the file's meshes at once: with_normals
    return _stored(([label], [np.ascontiguousarray(positions, np.float32)], [indices.astype(np.uint32)], [None],
                    [None if uvs is None else np.ascontiguousarray(uvs, np.float32)], [[]],
                    [None if material < 0 else int(material)], [{**extras, **more}]))[0]


def _groups(mesh: Mesh) -> np.ndarray:
    """(F,) smoothing masks of a mesh from ``_mesh``: every face flat (0) without a smoothing chunk, as in 3D
    Studio."""
    groups = mesh.extras.get("smoothing_groups")
    return np.zeros(mesh.num_triangles, np.int64) if groups is None else groups


def _uniform(groups: np.ndarray) -> bool:
    """Every face in one and the same smoothing group mask, not 0: then each vertex's corners share it.  The masks
    (integers) compared as bytes: the first mask's bytes, not all zero, repeated over the whole array."""
    if not groups.size:
        return False
    raw = groups.tobytes()
    first = raw[:groups.itemsize]
    return first != bytes(groups.itemsize) and raw == first * groups.size


def with_normals(meshes: list[Mesh], objects: Mapping[str, TriObject] | None = None,
                 path: SourcePath = None) -> list[Mesh]:
    """``compute_normals(mesh, smoothing groups)`` of every mesh from ``object_meshes``, in two calls for all.

    The meshes are laid end to end (indices offset) and split again: no vertex is shared between them,
    and ``split_normals`` orders new vertices by source vertex, so each mesh's vertices and faces are
    one contiguous run of the result, with the same numbers as a call per mesh (each vertex's sums add
    the same corners in the same order).  Meshes whose faces all carry one nonzero mask (the usual
    case) go in a call without groups: every corner of a vertex then shares its group, the same sums.
    Meshes without faces, or with non-finite positions (the general path, and a FormatError later),
    get a call of their own.  Before any of it, the pair work of every mesh's groups is checked against
    one budget for the file (``_check_masks``; ``objects``: the file's objects by name, to name the one
    refused).
    """
    from animkit.ops.normals import compute_normals  # here: animkit.ops imports the runtime, info needs neither
    from animkit.scene.validate import finite_arrays

    out = list(meshes)
    usual = [i for i, m in enumerate(meshes) if m.num_triangles]
    if not finite_arrays([meshes[i].positions for i in usual]):  # one check for all, each only when one fails
        usual = [i for i in usual if np.isfinite(meshes[i].positions).all()]
    alone = sorted(set(range(len(meshes))) - set(usual))
    smooth = [i for i in usual if _uniform(_groups(meshes[i]))]
    mixed = sorted(set(usual) - set(smooth))
    checked = [meshes[i] for i in mixed + alone]  # the mixed first: their rows of the laid-out arrays come first
    if checked:
        laid = _end_to_end(checked, True)
        _check_masks(checked, laid, objects or {}, path)
    for i in alone:
        out[i] = compute_normals(meshes[i], _groups(meshes[i]), math.inf)  # checked above
    if smooth:
        batch = [meshes[i] for i in smooth]
        for i, mesh in zip(smooth, _split_batch(batch, _end_to_end(batch, False)), strict=True):
            out[i] = mesh
    if mixed:
        if alone:  # the mixed meshes' rows only
            vertex, v0, nf, groups = laid
            f = sum(nf[:len(mixed)])
            laid = vertex[:3 * f], v0[:len(mixed) + 1], nf[:len(mixed)], None if groups is None else groups[:f]
        for i, mesh in zip(mixed, _split_batch([meshes[i] for i in mixed], laid), strict=True):
            out[i] = mesh
    return out


_Laid = tuple[np.ndarray, np.ndarray, list[int], np.ndarray | None]
"""Meshes laid end to end (``_end_to_end``): corners' vertices, first vertices, face counts, smoothing masks."""


def _end_to_end(meshes: list[Mesh], grouped: bool) -> _Laid:
    """The corners' vertices (C,) int64 of the meshes laid end to end (each mesh's offset by the vertices before it),
    the first vertex of each mesh and one past the last (M + 1,), each mesh's face count, and (``grouped``) the
    faces' smoothing masks (F,), else None."""
    nv, nf = [m.num_vertices for m in meshes], [m.num_triangles for m in meshes]
    v0 = np.concatenate([[0], np.cumsum(nv)]).astype(np.int64)
    vertex = np.concatenate([m.indices.reshape(-1) for m in meshes]) + np.repeat(v0[:-1], 3 * np.array(nf))
    return vertex, v0, nf, np.concatenate([_groups(m) for m in meshes]) if grouped else None


def _check_masks(meshes: list[Mesh], laid: _Laid, objects: Mapping[str, TriObject], path: SourcePath) -> None:
    """FormatError where the smoothing groups of ``meshes`` (``laid`` end to end) would take more pair steps
    (``ops.normals.check_steps``) than ``step_budget`` of all their corners allows, naming the object, its chunk and
    its vertex with the most distinct masks (the mesh's own name and vertex where ``objects`` does not hold it)."""
    from animkit.ops.normals import SmoothingCostError, check_steps, short_count

    vertex, v0, _, groups = laid
    if groups is None:  # no masks: no pairs of them
        return
    try:
        check_steps(vertex, groups, None, int(v0[-1]))
    except SmoothingCostError as exc:
        k = int(np.searchsorted(v0, exc.vertex, side="right")) - 1
        mesh, where = meshes[k], exc.vertex - int(v0[k])
        name = mesh.extras.get("object", mesh.name)
        obj = objects.get(name)
        if obj is not None:  # the vertex as the object numbers it (a mesh of some of its faces renumbers them)
            corner = int(np.flatnonzero(mesh.indices.reshape(-1) == where)[0])
            where = int(obj.faces[mesh.extras["faces"][corner // 3], corner % 3])
        raise FormatError(f"object {name!r}: vertex {where} has {exc.masks:,} different smoothing masks among its "
                          f"faces; the normals would take {short_count(exc.steps)} steps (at most "
                          f"{short_count(exc.limit)} for this file)", path,
                          offset=None if obj is None else obj.offset) from None


def _split_batch(meshes: list[Mesh], laid: _Laid) -> list[Mesh]:
    """The meshes, ``laid`` end to end, their normals in one ``split_normals`` call (with their smoothing groups
    where ``laid`` holds them), and apart again: what ``compute_normals`` gives for each, each array a run of rows
    of one array for all (gathered, offset and converted once)."""
    from animkit.ops.normals import split_normals

    vertex, v0, nf, groups = laid
    positions = np.concatenate([m.positions for m in meshes])
    normals, src, inverse = split_normals(positions, vertex, groups, math.inf)  # checked: with_normals
    cut = np.searchsorted(src, v0)  # new vertices of mesh k: cut[k] .. cut[k + 1]
    mine = src - np.repeat(v0[:-1], np.diff(cut))  # each new vertex's vertex in its own mesh
    indices = (inverse - np.repeat(cut[:-1], 3 * np.array(nf))).astype(np.uint32).reshape(-1, 3)
    unit, moved = normals.astype(np.float32), positions.take(src, axis=0)
    every_uv = all(m.uvs is not None for m in meshes)
    uvs = np.concatenate([m.uvs for m in meshes]).take(src, axis=0) if every_uv else None
    cut_list, f0 = cut.tolist(), np.concatenate([[0], np.cumsum(nf)]).tolist()
    columns: tuple[list[Any], ...] = tuple([] for _ in _MADE)
    for k, mesh in enumerate(meshes):
        lo, hi = cut_list[k], cut_list[k + 1]
        uv = uvs[lo:hi] if uvs is not None else None if mesh.uvs is None else mesh.uvs.take(mine[lo:hi], axis=0)
        row = (mesh.name, moved[lo:hi], indices[f0[k]:f0[k + 1]], unit[lo:hi], uv, list(mesh.target_names),
               mesh.material, {**mesh.extras, "source_vertex": mine[lo:hi]})
        for column, value in zip(columns, row, strict=True):
            column.append(value)
    return _stored(columns)


def object_meshes(obj: TriObject, pivot: np.ndarray, material_index: dict[str, int],
                  warnings: list[str], world_space: bool = False, mirror_x: bool = False) -> list[Mesh]:
    """One Mesh per material used by ``obj`` (all vertices kept when it uses one material)."""
    if obj.uvs is not None and obj.uvs.shape[0] != obj.vertices.shape[0]:
        warnings.append(f"object {obj.name!r}: {obj.uvs.shape[0]} texture coordinates for "
                        f"{obj.vertices.shape[0]} vertices, dropped")
    # as stored (float32) in world space: what the float64 copy would give once stored as float32
    positions = obj.vertices if world_space else local_vertices(obj, pivot, warnings, world_space, mirror_x)
    per_face = face_materials(obj, material_index, warnings)
    extras = {"kind": "3ds_object", "object": obj.name, "mesh_matrix": obj.matrix.tolist(),
              "pivot": np.asarray(pivot, np.float64).tolist(), "world_space": world_space, "mirror_x": mirror_x}
    uvs = None
    if obj.uvs is not None and obj.uvs.shape[0] == obj.vertices.shape[0]:
        uvs = obj.uvs.copy()  # v flipped in float32: 1 - v rounded once, as the float64 difference stored as float32
        np.subtract(1.0, uvs[:, 1], out=uvs[:, 1])
    if not per_face.size or (per_face == per_face[0]).all():  # one material (or none): every face, every vertex
        material = int(per_face[0]) if per_face.size else -1
        return [_mesh(obj, positions, uvs, np.arange(per_face.shape[0]), None, material, obj.name, extras)]
    used = np.unique(per_face)
    order = np.argsort(per_face, kind="stable")  # the faces of each material together, each run ascending
    bounds = np.searchsorted(per_face[order], used, side="right").tolist()
    out = []
    for m, lo, hi in zip(used.tolist(), [0] + bounds[:-1], bounds, strict=True):
        faces = order[lo:hi]
        keep = np.unique(obj.faces[faces].reshape(-1)).astype(np.int64)
        out.append(_mesh(obj, positions, uvs, faces, keep, m, f"{obj.name}#{m}", extras))
    return out
