"""COLLADA ``Document`` -> ``Scene``: nodes, meshes, skins, morph targets, materials.

Nodes: node 0 is the visual scene (named by its id, as Assimp names it), holding the
asset's unit and up axis exactly as Assimp does: scale ``meter`` (metres per unit), then
for Z_UP rows (1, 0, 0), (0, 0, 1), (0, -1, 0), i.e. ``(x, y, z) -> (x, z, -y)``, and for
X_UP ``(x, y, z) -> (-y, x, z)``.  Below it the visual scene's nodes in document order,
each named by its id (else its name, else its sid; ``node_names="name"`` prefers names),
local transform = the product of its transform elements, decomposed to T R S (a shear,
from ``<skew>`` or a sheared ``<matrix>``, cannot be held and is reported).
``<instance_node>`` copies the named subtree (cycles refused; at most ``MAX_NODES`` nodes, and fewer for a
small document: ``NODES_BASE`` + one a ``BYTES_PER_NODE`` bytes of XML, so that memory stays in proportion to the
file however the instances nest).

Meshes: one per primitive element (``geometry``), material bound through the instance's
``<bind_material>`` symbol.  A node holding one mesh holds it itself; a node holding several
gets one child node per mesh (``extras["kind"] == "collada_mesh_part"``).

Skins (``instance_controller`` of a ``<skin>``): joints found by ``Name_array`` sid under the
``<skeleton>`` roots, then by sid, id and name anywhere (``IDREF_array``: by id); inverse
binds ``INV_BIND_MATRIX @ bind_shape_matrix`` (the bind shape folded in, as Assimp does;
positions stay as the geometry has them); per-vertex influences as the ``<vertex_weights>``
give them (any count), normalised.  Joint index -1 (the bind shape itself) is dropped and
reported; a vertex left without influences follows the instance node rigidly.  A joint that
names no node gets a root node at its bind pose (reported).
Morphs: targets (geometries with the base's vertex count) become morph targets: NORMALIZED
``target - base``, RELATIVE the target as given; the default weights are the node's weights.
Cameras and lights are kept as plain nodes; their optics are dropped (counted in the report).
"""

from __future__ import annotations

import warnings
from bisect import bisect_left
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import FormatError, LossyConversionWarning, SourcePath
from animkit.io.collada.animation import element_matrices
from animkit.io.collada.document import Document, Instance, NodeDef, SkinDef
from animkit.io.collada.geometry import Part, build_parts
from animkit.io.collada.materials import make_material, member_names
from animkit.scene.model import Material, Mesh, Node, Scene, Skin
from animkit.scene.transforms import IDENTITY_QUAT, compose, decompose, identities, quat_from_axis_angle

MAX_NODES = 200_000
_LEAVE = -2
"""The parent of ``walk``'s stack entry that marks a NodeDef's subtree done (real parents are -1 or an index)."""
MAX_VERTICES = 1 << 26  # all meshes together: instancing a big controller many times must not exhaust memory
# The caps for a document of n bytes (``Document.cap``): min(MAX, BASE + n // BYTES_PER) -- a node costs about
# 1.5 KB, a vertex about 50 bytes, while nested instance_node / instance_controller copies cost the file a few
# bytes each.
NODES_BASE, BYTES_PER_NODE = 16_384, 64
VERTICES_BASE, BYTES_PER_VERTEX = 1 << 19, 2
JOINT_KEYS = ("collada_sid", "collada_id", "collada_name")  # how a skin's Name_array finds its joints, in turn
UP_AXES = {"Y_UP": np.array([0.0, 0.0, 0.0, 1.0]),
           "Z_UP": quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), -np.pi / 2),
           "X_UP": quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.pi / 2)}


def warn(path: SourcePath, what: str) -> None:
    warnings.warn(f"{path}: {what}" if path else what, LossyConversionWarning, stacklevel=4)


def local_matrices(nodes: list[NodeDef]) -> np.ndarray:
    """(N, 4, 4) local matrices of the nodes, each the product of its transform elements in document order
    (``M = E1 E2 ...``), every node at once: one ``element_matrices`` call per element kind, then one batched
    product per stack depth over the nodes that deep (nodes sorted by depth: a prefix, so the work is the number
    of elements, however the depths are spread)."""
    flat = [t for nd in nodes for t in nd.transforms]
    lengths = np.array([len(nd.transforms) for nd in nodes], np.int64)
    elements = np.empty((len(flat), 4, 4))
    kinds: dict[str, list[int]] = {}
    for i, t in enumerate(flat):
        kinds.setdefault(t.kind, []).append(i)
    for kind, at in kinds.items():
        elements[at] = element_matrices(kind, np.array([flat[i].values for i in at]))
    m = identities((len(nodes),))
    if not flat:
        return m
    order = np.argsort(-lengths, kind="stable")
    first = (np.cumsum(lengths) - lengths)[order]
    deep = np.searchsorted(-lengths[order], -np.arange(int(lengths.max())), side="left")  # nodes deeper than p
    for p, count in enumerate(deep.tolist()):  # (m in the sorted order: the nodes this deep are a prefix of it)
        m[:count] = m[:count] @ elements.take(first[:count] + p, axis=0)
    out = np.empty_like(m)
    out[order] = m
    return out


def local_trs(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """T, R, S of (N, 4, 4) local matrices, and (N,) whether each has a shear they cannot hold."""
    t, r, s = decompose(matrices)
    error = np.abs(compose(t, r, s) - matrices).max(axis=(1, 2), initial=0.0)
    return t, r, s, error > 1e-5 * np.maximum(1.0, np.abs(matrices).max(axis=(1, 2), initial=0.0))


class Builder:
    """The Scene being built, with the lookups animation and skinning need."""

    def __init__(self, doc: Document, path: SourcePath, folder: Path | None, archive: dict[str, bytes] | None,
                 node_names: str) -> None:
        self.doc, self.path, self.folder, self.archive = doc, path, folder, archive
        self.member_names = member_names(archive) if archive is not None else {}
        self.node_names = node_names
        self.nodes: list[Node] = []
        self.meshes: list[Mesh] = []
        self.skins: list[Skin] = []
        self.materials: list[Material] = []
        self.material_index: dict[str, int] = {}
        self.instances_of: dict[int, list[int]] = {}  # id(NodeDef) -> scene node indices
        self.by_id: dict[str, list[int]] = {}
        self.children: list[list[int]] = []
        self.pending: list[tuple[int, Instance]] = []
        self.parts_cache: dict[str, list[Part]] = {}
        self.shared: dict[tuple[Any, ...], list[int]] = {}
        self.vertices = 0
        self.max_nodes = doc.cap(NODES_BASE, BYTES_PER_NODE, MAX_NODES)
        self.max_vertices = doc.cap(VERTICES_BASE, BYTES_PER_VERTEX, MAX_VERTICES)
        self.local_trs: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, bool]] = {}  # id(NodeDef) -> T, R, S, shear
        self.joint_index: tuple[Any, ...] = ()  # see _index
        self.morph_nodes: dict[str, list[tuple[int, int]]] = {}  # morph id -> (node, mesh)
        self.report: dict[str, Any] = {"shear_dropped": 0, "skew_ignored": 0, "holes_dropped": 0,
                                       "lines_dropped": 0, "ear_clipped": 0, "missing_joints": [],
                                       "bind_shape_influences_dropped": 0, "cameras": 0, "lights": 0,
                                       "unresolved_instances": 0, "unresolved_materials": 0}

    # -- nodes ----------------------------------------------------------------------------

    def decompose_nodes(self, nodes: list[NodeDef]) -> None:
        """The local T, R, S of every NodeDef in one batch (``local_matrices``, ``local_trs``), for ``add_node``."""
        if nodes:
            t, r, s, sheared = local_trs(local_matrices(nodes))
            self.local_trs.update((id(nd), (tk, rk, sk, hk)) for nd, tk, rk, sk, hk in zip(
                nodes, t, r, s, sheared.tolist(), strict=True))

    def add_node(self, name: str, parent: int, matrix: np.ndarray | NodeDef | None, extras: dict[str, Any]) -> int:
        """A node with the local ``matrix`` (None: the identity; a NodeDef: its own, decomposed once however often
        it is instanced)."""
        if len(self.nodes) >= self.max_nodes:
            raise FormatError(f"the scene has more than {self.max_nodes} nodes for a document of {self.doc.size} "
                              "bytes (instance_node loops?)", self.path)
        if matrix is None:
            t, r, s, sheared = np.zeros(3), IDENTITY_QUAT.copy(), np.ones(3), False
        elif isinstance(matrix, NodeDef):
            if id(matrix) not in self.local_trs:
                self.decompose_nodes([matrix])
            t, r, s, sheared = self.local_trs[id(matrix)]
            t, r, s = t.copy(), r.copy(), s.copy()
        else:
            (t,), (r,), (s,), (sheared,) = local_trs(matrix[None])
        self.report["shear_dropped"] += int(sheared)
        self.nodes.append(Node(name, parent, t, r, s, extras=extras))
        self.children.append([])
        if parent >= 0:
            self.children[parent].append(len(self.nodes) - 1)
        return len(self.nodes) - 1

    def node_name(self, nd: NodeDef) -> str:
        first = (nd.name, nd.id) if self.node_names == "name" else (nd.id, nd.name)
        return first[0] or first[1] or nd.sid

    def walk(self, top: list[NodeDef], root: int) -> None:
        """Create the nodes of ``top`` under ``root`` (explicit stack; instance_node expanded, cycles refused).

        The NodeDefs on the path from the top to the node being made are a set, each taken out again when its
        subtree is done (a ``None`` entry after its children): the check is O(1) a node, however deep the nesting.
        """
        stack: list[tuple[NodeDef, int]] = [(nd, root) for nd in reversed(top)]
        on_path: set[int] = set()
        while stack:
            nd, parent = stack.pop()
            if parent == _LEAVE:
                on_path.discard(id(nd))
                continue
            if id(nd) in on_path:
                raise FormatError(f"<node id={nd.id!r}> instantiates itself (instance_node cycle)", self.path)
            self.report["skew_ignored"] += sum(t.kind == "skew" for t in nd.transforms)
            extras = {"kind": "collada_node", "collada_id": nd.id, "collada_sid": nd.sid, "collada_name": nd.name,
                      "collada_type": nd.type}
            index = self.add_node(self.node_name(nd), parent, nd, extras)
            self.instances_of.setdefault(id(nd), []).append(index)
            if nd.id:
                self.by_id.setdefault(nd.id, []).append(index)
            later: list[NodeDef] = []
            for inst in nd.instances:
                if inst.kind == "node":
                    target = self.doc.nodes_by_id.get(inst.url)
                    if target is None:
                        raise FormatError(f"<instance_node url='#{inst.url}'> names no node", self.path)
                    later.append(target)
                elif inst.kind in ("geometry", "controller"):
                    self.pending.append((index, inst))
                elif inst.kind in ("camera", "light"):
                    known = self.doc.cameras if inst.kind == "camera" else self.doc.lights
                    self.report[inst.kind + "s" if inst.url in known else "unresolved_instances"] += 1
                    self.nodes[index].extras[f"collada_{inst.kind}"] = inst.url
            on_path.add(id(nd))
            stack.append((nd, _LEAVE))
            stack.extend((child_nd, index) for child_nd in reversed(nd.children + later))

    # -- meshes ---------------------------------------------------------------------------

    def parts(self, geometry_id: str, named_by: str) -> list[Part]:
        """The mesh parts of ``<geometry id=geometry_id>``; ``named_by``: the element that names it, as ``describe``
        writes it (an error starts with it, so the loader finds its line)."""
        if geometry_id not in self.parts_cache:
            geom = self.doc.geometries.get(geometry_id)
            if geom is None:
                raise FormatError(f"{named_by} names <geometry id={geometry_id!r}>, which is not in the file",
                                  self.path)
            self.parts_cache[geometry_id] = build_parts(geom, self.path)
            prims = geom.primitives
            self.report["lines_dropped"] += sum(p.kind in ("lines", "linestrips") for p in prims)
            for part in self.parts_cache[geometry_id]:
                self.report["holes_dropped"] += part.report.get("holes_dropped", 0)
                self.report["ear_clipped"] += part.report.get("ear_clipped", 0)
        return self.parts_cache[geometry_id]

    def material(self, symbol: str, inst: Instance) -> int | None:
        """The Scene material a primitive's symbol is bound to (None when it names no library material)."""
        target = inst.materials.get(symbol) or symbol
        if target not in self.doc.materials:
            self.report["unresolved_materials"] += bool(symbol)
            return None
        if target not in self.material_index:
            name, effect = self.doc.materials[target]
            self.material_index[target] = len(self.materials)
            self.materials.append(make_material(name, self.doc.effects.get(effect), self.doc.images, self.folder,
                                                self.archive, self.member_names))
        return self.material_index[target]

    def mesh(self, name: str, part: Part, inst: Instance) -> Mesh:
        extras: dict[str, Any] = {"source_vertex": part.source_vertex}
        if part.uv_sets:
            extras["uv_sets"] = {s: uv.astype(np.float32) for s, uv in part.uv_sets}
        return Mesh(name, part.positions, part.indices, normals=part.normals, uvs=part.uvs, colors=part.colors,
                    material=self.material(part.material, inst), extras=extras)

    def place(self, node: int, meshes: list[int], skin: int | None) -> list[int]:
        """Put ``meshes`` on ``node`` (one) or on child nodes of it (several); returns the holding nodes."""
        if len(meshes) == 1 and self.nodes[node].mesh is None:
            self.nodes[node].mesh, self.nodes[node].skin = meshes[0], skin
            return [node]
        holders = []
        for k, m in enumerate(meshes):
            child = self.add_node(f"{self.nodes[node].name}_mesh{k}", node, None, {"kind": "collada_mesh_part"})
            self.nodes[child].mesh, self.nodes[child].skin = m, skin
            holders.append(child)
        return holders

    def instantiate(self, node: int, inst: Instance) -> None:
        if inst.kind == "geometry":
            key = (inst.url, tuple(sorted(inst.materials.items())))
            if key not in self.shared:  # the same geometry and binding: the same meshes
                named_by = f"<instance_geometry url={'#' + inst.url!r}>"
                self.shared[key] = [self.add_mesh(self.mesh(inst.url, p, inst)) for p in self.parts(inst.url, named_by)]
            self.place(node, self.shared[key], None)
            return
        skin = self.doc.skins.get(inst.url)
        morph_id = skin.source if skin is not None and skin.source in self.doc.morphs else (
            inst.url if inst.url in self.doc.morphs else None)
        base = self.doc.morphs[morph_id].source if morph_id is not None else (skin.source if skin else None)
        if base is None:
            raise FormatError(f"<instance_controller url='#{inst.url}'> names no skin or morph controller", self.path)
        meshes = []
        for part in self.parts(base, f"<controller id={inst.url if morph_id is None else morph_id!r}>"):
            mesh = self.mesh(self.doc.geometries[base].id, part, inst)
            if morph_id is not None:
                self.add_morph(mesh, part, morph_id)
            meshes.append(self.add_mesh(mesh))
        skin_index = self.add_skin(skin, inst, node, [self.meshes[m] for m in meshes]) if skin is not None else None
        holders = self.place(node, meshes, skin_index)
        if morph_id is not None:
            self.morph_nodes.setdefault(morph_id, []).extend(zip(holders, meshes, strict=True))

    def add_mesh(self, mesh: Mesh) -> int:
        self.vertices += mesh.num_vertices * (1 + mesh.num_morph_targets)
        if self.vertices > self.max_vertices:
            raise FormatError(f"the meshes need more than {self.max_vertices} vertices for a document of "
                              f"{self.doc.size} bytes (a controller instanced too often?)", self.path)
        self.meshes.append(mesh)
        return len(self.meshes) - 1

    def add_morph(self, mesh: Mesh, part: Part, morph_id: str) -> None:
        morph = self.doc.morphs[morph_id]
        base_geom = self.doc.geometries[morph.source]
        base = _positions(base_geom, self.path)
        deltas = []
        for target in morph.targets:
            geom = self.doc.geometries.get(target)
            if geom is None:
                raise FormatError(f"<controller id={morph.id!r}>: the morph names target geometry {target!r}, which "
                                  "the file lacks", self.path)
            pos = _positions(geom, self.path)
            if pos.shape != base.shape:
                raise FormatError(f"<controller id={morph.id!r}>: morph target {target!r} has {pos.shape[0]} positions, "
                                  f"the base {base.shape[0]}",
                                  self.path)
            d = pos - base if morph.method == "NORMALIZED" else pos
            deltas.append(d[part.source_vertex])
        mesh.set_morph_targets(np.asarray(deltas, np.float32).reshape(len(deltas), part.source_vertex.shape[0], 3), None,
                               list(morph.targets))
        mesh.extras["default_weights"] = morph.weights.tolist()
        mesh.extras["morph_method"] = morph.method

    # -- skins ----------------------------------------------------------------------------

    def subtree(self, index: int) -> list[int]:
        out, stack = [], [index]
        while stack:
            i = stack.pop()
            out.append(i)
            stack.extend(self.children[i])
        return out

    def _index(self) -> tuple[dict[tuple[int, str], list[int]], list[int], list[int], list[int], list[dict[str, int]]]:
        """Built once: by (key number in JOINT_KEYS, value), the DFS positions (``subtree``'s order from node 0) of the
        nodes holding it; each node's DFS position and subtree size; and the first node by index per key and value.
        A subtree is a run of DFS positions, so a joint under a skeleton root is found by bisection, not by walking
        the root's subtree for every root set (which grew as instances x nodes)."""
        if not self.joint_index:
            order = self.subtree(0)
            pos, size = [0] * len(self.nodes), [1] * len(self.nodes)
            for k, i in enumerate(order):
                pos[i] = k
            for i in reversed(order):
                if self.nodes[i].parent >= 0:
                    size[self.nodes[i].parent] += size[i]
            by_value: dict[tuple[int, str], list[int]] = {}
            anywhere: list[dict[str, int]] = [{}, {}, {}]
            for k, key in enumerate(JOINT_KEYS):
                for i in order:
                    value = self.nodes[i].extras.get(key)
                    if value:
                        by_value.setdefault((k, value), []).append(pos[i])
                for i, node in enumerate(self.nodes):
                    value = node.extras.get(key)
                    if value:
                        anywhere[k].setdefault(value, i)
            self.joint_index = (by_value, pos, size, order, anywhere)
        return self.joint_index

    def find_joint(self, name: str, by_id: bool, skeletons: list[str]) -> int | None:
        """The joint a skin names: by id (IDREF_array), else by sid, id, name under the skeleton roots (the first
        root's subtree first, each in DFS order), then anywhere (the first node)."""
        if by_id:
            found = self.by_id.get(name)
            return found[0] if found else None
        by_value, pos, size, order, anywhere = self._index()
        roots = [i for s in skeletons for i in self.by_id.get(s, [])]
        for k in range(len(JOINT_KEYS)):
            held = by_value.get((k, name), [])
            for r in roots:
                at = bisect_left(held, pos[r])
                if at < len(held) and held[at] < pos[r] + size[r]:
                    return order[held[at]]
        return next((t[name] for t in anywhere if name in t), None)

    def add_skin(self, skin: SkinDef, inst: Instance, node: int, meshes: list[Mesh]) -> int:
        joints, ibm = [], skin.inverse_binds @ skin.bind_shape
        for j, name in enumerate(skin.joints):
            found = self.find_joint(name, skin.joints_by_id, inst.skeletons)
            if found is None:
                self.report["missing_joints"].append(name)
                try:
                    bind = np.linalg.inv(skin.inverse_binds[j])
                except np.linalg.LinAlgError:
                    raise FormatError(f"<controller id={skin.id!r}>: joint {name[:60]!r} names no node, and its inverse "
                                      "bind matrix is singular (no bind pose to put it at)", self.path) from None
                found = self.add_node(name, 0, bind, {"kind": "collada_missing_joint"})
            joints.append(found)
        table_j, table_w, dropped = influence_tables(skin, len(joints))
        self.report["bind_shape_influences_dropped"] += dropped
        if (table_j == len(joints)).any():  # vertices without influences follow the instance node
            joints.append(node)
            ibm = np.concatenate([ibm, skin.bind_shape[None]])
        for mesh in meshes:
            rows = mesh.extras["source_vertex"]
            if rows.size and rows.max() >= table_j.shape[0]:
                raise FormatError(f"<controller id={skin.id!r}>: the skin weighs {table_j.shape[0]} vertices, the mesh "
                                  "has more", self.path)
            mesh.set_influences(table_j[rows], table_w[rows])
        self.skins.append(Skin(np.array(joints), ibm, name=skin.name, skeleton=0))
        return len(self.skins) - 1


def _positions(geom: Any, path: SourcePath) -> np.ndarray:
    src = next((geom.sources.get(i.source) for i in geom.vertices if i.semantic == "POSITION"), None)
    if src is None or src.values is None:
        raise FormatError(f"<geometry id={geom.id!r}>: has no POSITION source", path)
    positions: np.ndarray = src.values[:, :3]
    return positions


def influence_tables(skin: SkinDef, rigid_joint: int) -> tuple[np.ndarray, np.ndarray, int]:
    """(P, K) joints and normalised weights per ``<vertices>`` row; a row with no influence gets
    weight 1 on ``rigid_joint``.  Returns the number of bind-shape (-1) influences dropped."""
    keep = skin.joint >= 0
    vertex, joint, weight = skin.vertex[keep], skin.joint[keep], skin.weight[keep]
    counts = np.bincount(vertex, minlength=skin.num_vertices)
    k = max(int(counts.max(initial=0)), 1)
    order = np.argsort(vertex, kind="stable")
    rank = np.arange(order.shape[0]) - np.repeat(np.cumsum(counts) - counts, counts)
    joints = np.zeros((skin.num_vertices, k), np.int64)
    weights = np.zeros((skin.num_vertices, k))
    joints[vertex[order], rank] = joint[order]
    weights[vertex[order], rank] = weight[order]
    total = weights.sum(axis=1, keepdims=True)
    empty = total[:, 0] <= 0
    weights = np.where(total > 0, weights / np.where(total > 0, total, 1.0), 0.0)
    joints[empty, 0], weights[empty, 0] = rigid_joint, 1.0
    return joints, weights, int((~keep).sum())


def build_scene(doc: Document, path: SourcePath, folder: Path | None, archive: dict[str, bytes] | None = None,
                node_names: str = "id") -> tuple[Builder, Scene]:
    """The Scene (no animations yet) and the builder holding its lookups."""
    b = Builder(doc, path, folder, archive, node_names)
    chosen = next((vs for vs in doc.visual_scenes if vs[0] == doc.scene_url), None) or (
        doc.visual_scenes[0] if doc.visual_scenes else ("", "", []))
    vid, vname, top = chosen
    b.decompose_nodes(doc.all_nodes)
    root = b.add_node(vid or vname or "collada_root", -1, None, {"kind": "collada_root",
                                                                 "up_axis": doc.up_axis, "meter": doc.meter})
    b.nodes[root].rotation = UP_AXES[doc.up_axis].copy()
    b.nodes[root].scale = np.full(3, doc.meter)
    b.walk(top, root)
    for node, inst in b.pending:
        b.instantiate(node, inst)
    scene = Scene(b.nodes, b.meshes, b.skins, [], b.materials, source_format="collada")
    return b, scene
