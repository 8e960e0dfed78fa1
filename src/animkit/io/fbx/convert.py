"""FBX ``Document`` -> ``Scene``.

Node 0, ``RootNode`` (Assimp's name), holds the axis and unit conversion of ``GlobalSettings``
[A-FBXCONV, B-IMP]: the basis ``A`` whose rows are ``CoordAxisSign e[CoordAxis]`` (right),
``UpAxisSign e[UpAxis]`` and ``FrontAxisSign e[FrontAxis]``, so that ``p_gltf = A p_file``
(+Y up, +Z front, right-handed when det A = 1; a left-handed file keeps det A = -1 as a mirror),
times ``UnitScaleFactor / 100`` (the factor is centimetres per file unit: the result is metres).
Absent axes are Assimp's defaults (Y up, Z front, X right); an axis triple that is not a basis is
replaced by those and reported, as is a UnitScaleFactor that is not a positive number (1 used).
Everything below ``RootNode`` stays in the file's units and axes, so skins, animation and
pivots need no conversion.

Below it one node per ``Model`` (named without its ``Model::`` class), parented by its ``OO``
connection (a Model or the scene root), local transform from ``transform.ModelTransform``
decomposed into T R S (exact: pivots only move the translation).  ``InheritType`` 0 and 2 (parent
scale applied differently) are read as 1, the plain matrix product, and counted when a parent
scales non-uniformly.  Meshes, skins and blend shapes: ``meshes``; materials: ``materials``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import FormatError, ValidationError
from animkit.io.fbx.animation import Targets, build_animations
from animkit.io.fbx.document import Document, Obj
from animkit.io.fbx.geometry import MeshData, read_mesh
from animkit.io.fbx.materials import make_material
from animkit.io.fbx.meshes import bake_geometric, mesh_parts, read_morphs, read_skin
from animkit.io.fbx.takes import add_takes
from animkit.io.fbx.transform import ModelTransform, rest_locals
from animkit.io.paths import Listings
from animkit.scene.model import Node, Scene, Skin
from animkit.scene.normalize import sort_nodes
from animkit.scene.transforms import decompose

MAX_VERTICES = 1 << 26  # all meshes together
INSTANCE_BASE = 1 << 20  # the meshes' vertices may reach this plus INSTANCE_FACTOR x the control points of the
INSTANCE_FACTOR = 16  # geometries read so far: instancing one small geometry many times stays in proportion to it


def axis_basis(doc: Document, report: dict[str, Any]) -> np.ndarray:
    """(3, 3) A with p_gltf = A p_file, from GlobalSettings (Assimp's defaults where absent)."""
    def axis(name: str, default: int) -> tuple[int, float]:
        a, s = doc.setting(name, default), doc.setting(name + "Sign", 1)
        a = int(a) if isinstance(a, (int, float)) and a in (0, 1, 2) else -1
        return a, (-1.0 if isinstance(s, (int, float)) and s < 0 else 1.0)

    rows = [axis("CoordAxis", 0), axis("UpAxis", 1), axis("FrontAxis", 2)]
    if sorted(a for a, _ in rows) != [0, 1, 2]:
        report["axes_replaced"] = 1
        return np.eye(3)
    basis = np.zeros((3, 3))
    for i, (a, s) in enumerate(rows):
        basis[i, a] = s
    return basis


def unit_scale(doc: Document, report: dict[str, Any]) -> float:
    f = doc.setting("UnitScaleFactor", 1.0)
    if not isinstance(f, (int, float)) or not np.isfinite(f) or f <= 0:
        report["unit_scale_replaced"] = 1
        return 0.01
    return float(f) / 100.0


_EYE4 = np.eye(4)
_ROOTS: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
"""``decompose`` of the root node's matrices met, by their bytes (``Builder.add_root``)."""


class Builder:
    """Turns an FBX Document into a Scene: nodes with their full transforms, meshes, skins, morphs and clips."""

    def __init__(self, doc: Document, folder: Path | None) -> None:
        self.doc, self.folder = doc, folder
        self.scene = Scene(source_format="fbx")
        self.report: dict[str, Any] = {"inherit_type_approximated": 0, "dropped_polygons": 0, "ear_clipped": 0,
                                       "inbetween_shapes_dropped": 0, "influences_dropped": 0}
        self.node_of: dict[Any, int] = {}
        self.transforms: dict[Any, ModelTransform] = {}
        self.rest: dict[Any, np.ndarray] = {}
        self.globals: dict[Any, np.ndarray] = {}
        self.parents: dict[Any, Any] = {}  # Model id -> its parent's (``parent_of``), by add_models
        self.material_of: dict[Any, int] = {}
        self.morph_targets: dict[Any, list[tuple[int, int, np.ndarray]]] = {}
        self.morph_responses: dict[tuple[int, int], tuple[float, np.ndarray, np.ndarray]] = {}
        self.mesh_cache: dict[Any, MeshData] = {}
        self.listings = Listings()  # the texture folders, read once a load
        self.vertices = 0
        self.stored = 0  # control points of the distinct geometries read

    def parent_of(self, model: Obj) -> Any:
        for pid, prop in self.doc.owners(model.id):
            if prop is None and (pid == 0 or (pid in self.doc.objects and self.doc.objects[pid].cls == "Model")):
                return pid
        return 0

    def add_root(self) -> None:
        basis = axis_basis(self.doc, self.report) * unit_scale(self.doc, self.report)
        m = _EYE4.copy()
        m[:3, :3] = basis
        key = m.tobytes()
        found = _ROOTS.get(key)  # (a few axis and unit settings recur: each decomposed once, its arrays copied)
        if found is None:
            found = decompose(m)
            if len(_ROOTS) >= 64:
                _ROOTS.clear()
            _ROOTS[key] = found
        t, r, s = (a.copy() for a in found)
        self.scene.nodes.append(Node("RootNode", -1, t, r, s, extras={"kind": "fbx_root"}))
        self.node_of[0] = 0
        self.globals[0] = _EYE4.copy()

    def add_models(self) -> None:
        objects = self.doc.objects
        models = [objects[i] for i in self.doc.order if objects[i].cls == "Model" and i != 0]
        mts = [ModelTransform.of(model) for model in models]
        locals_ = rest_locals(mts) if mts else np.zeros((0, 4, 4))
        t, r, s = decompose(locals_)
        first = len(self.scene.nodes)  # the nodes' transforms views of the decomposition's rows
        self.scene.nodes += Node.from_blocks([model.name for model in models], [-1] * len(models), t, r, s, [
            {"kind": "fbx_model", "fbx_id": model.id, "fbx_type": model.kind} for model in models])
        for k, (model, mt) in enumerate(zip(models, mts, strict=True)):
            self.transforms[model.id] = mt
            self.rest[model.id] = locals_[k]
            self.node_of[model.id] = first + k
            self.parents[model.id] = self.parent_of(model)
        for model in models:
            self.scene.nodes[self.node_of[model.id]].parent = self.node_of.get(self.parents[model.id], 0)
        for model in models:
            self.global_of(model.id)
            self.check_inherit(model)

    def global_of(self, mid: Any) -> np.ndarray:
        chain: list[Any] = []
        while mid not in self.globals:
            if len(chain) > len(self.transforms):
                model = self.doc.objects[mid]
                raise self.doc.where.error(f"Model {model.name!r} is its own ancestor", model.node.where)
            chain.append(mid)
            mid = self.parents[mid]
        for cid in reversed(chain):
            self.globals[cid] = self.globals[mid] @ self.rest[cid]
            mid = cid
        return self.globals[chain[0]] if chain else self.globals[mid]

    def check_inherit(self, model: Obj) -> None:
        pid = self.parents[model.id]
        if self.transforms[model.id].inherit != 1 and pid in self.transforms:
            s = np.abs(self.transforms[pid].scaling)
            if s.max() - s.min() > 1e-6 * max(s.max(), 1e-30):
                self.report["inherit_type_approximated"] += 1

    def material(self, m: Obj) -> int:
        if m.id not in self.material_of:
            self.material_of[m.id] = len(self.scene.materials)
            self.scene.materials.append(make_material(self.doc, m, self.folder, self.listings))
        return self.material_of[m.id]

    def add_meshes(self) -> None:
        for mid, node_index in list(self.node_of.items()):
            if mid == 0:
                continue
            model = self.doc.objects[mid]
            geos = [g for g, _ in self.doc.kids(mid, "Geometry") if g.kind in ("Mesh", "")]
            if not geos and model.node.child("Vertices") is not None:
                geos = [model]  # FBX 6.x: the Model holds its mesh
            mats = [m for m, _ in self.doc.kids(mid, "Material")]
            for geo in geos[:1]:
                self.add_mesh(model, node_index, geo, mats)

    def add_mesh(self, model: Obj, node_index: int, geo: Obj, mats: list[Obj]) -> None:
        if geo.id not in self.mesh_cache:  # a geometry instanced by many Models is read once
            self.mesh_cache[geo.id] = read_mesh(geo, self.doc.where)
            self.stored += self.mesh_cache[geo.id].points.shape[0]
            for key in ("dropped_polygons", "ear_clipped"):
                self.report[key] += self.mesh_cache[geo.id].report.get(key, 0)
        md = self.mesh_cache[geo.id]
        self.vertices += md.points.shape[0]
        allowed = min(MAX_VERTICES, INSTANCE_BASE + INSTANCE_FACTOR * self.stored)
        if self.vertices > allowed:
            raise self.doc.where.error(f"Model {model.name!r}: the meshes hold more than {allowed} vertices in all, "
                                       f"{INSTANCE_FACTOR} x the geometries' {self.stored} plus {INSTANCE_BASE} "
                                       "(instanced geometry?)", model.node.where)
        skin = read_skin(self.doc, geo, md.num_points, self.globals[model.id])
        if skin is not None:
            self.report["influences_dropped"] += skin.dropped
        morph = read_morphs(self.doc, geo, md.num_points)
        if morph is not None:
            self.report["inbetween_shapes_dropped"] += morph.report["inbetween_shapes_dropped"]
        mt = self.transforms[model.id]
        if mt.has_geometric():
            md = replace(md)  # baking reassigns fields, never writes into the cached arrays
            bake_geometric(md, morph, mt.geometric())
        parts = mesh_parts(geo.name or model.name, md, skin, morph)
        skin_index = None
        if skin is not None:
            joints = [self.node_of.get(b, 0) for b in skin.bones]
            ibm = list(skin.inverse_bind)
            if skin.rigid:
                joints.append(node_index)
                ibm.append(np.eye(4))
            skin_index = len(self.scene.skins)
            self.scene.skins.append(Skin(np.array(joints, np.int64), np.array(ibm), name=geo.name))
        for slot, mesh in parts:
            if slot < len(mats):
                mesh.material = self.material(mats[slot])
            target = node_index
            if len(parts) > 1:
                target = len(self.scene.nodes)
                self.scene.nodes.append(Node(mesh.name, node_index, extras={"kind": "fbx_mesh_part"}))
            self.scene.nodes[target].mesh = len(self.scene.meshes)
            self.scene.nodes[target].skin = skin_index
            self.scene.meshes.append(mesh)
            if morph is not None:
                for m, channel in enumerate(morph.channels):
                    self.morph_targets.setdefault(channel, []).append((target, m, morph.defaults))
                    self.morph_responses[(target, m)] = (morph.percents[m], *morph.responses[m])


def build_scene(doc: Document, folder: Path | None, tolerance: float) -> tuple[Scene, dict[str, Any]]:
    b = Builder(doc, folder)
    b.add_root()
    b.add_models()
    b.add_meshes()
    dropped: list[str] = []
    add_takes(doc, dropped)  # 6.x: the Takes section as stacks
    targets = Targets(b.node_of, b.transforms, b.morph_targets, b.morph_responses)
    b.scene.animations, anim_report = build_animations(doc, targets, tolerance, dropped)
    try:
        sort_nodes(b.scene)
    except ValidationError as exc:
        raise FormatError(f"the Model hierarchy is not a tree: {exc}", doc.where.path) from None
    return b.scene, {**b.report, **anim_report}
