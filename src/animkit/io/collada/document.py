"""A COLLADA document in its own terms: geometries, controllers, nodes, materials and the rest.

``read_document(root)`` walks the namespace-free element tree once per library and
returns plain dataclasses; references stay as the file's ids (``#`` stripped), resolved
later by ``convert``.  Index lists are checked against their declared counts, skin
indices against the sources they index.  Problems raise ``FormatError`` naming the file
and the element.  Nothing recurses in Python: nested nodes are walked with an explicit
stack (animations likewise, in ``animdefs``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.etree.ElementTree import Element

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.collada.animdefs import AnimationDef, Clip, read_animations, read_clips
from animkit.io.collada.materials import EffectDef, read_effect, read_image
from animkit.io.collada.reader import (
    ARRAYS,
    Input,
    Reader,
    Source,
    child,
    children,
    count_hint,
    read_inputs,
    read_source,
    source_map,
)
from animkit.io.collada.xmlsafe import Cut, describe

PRIMITIVES = ("triangles", "polylist", "polygons", "tristrips", "trifans", "lines", "linestrips")
TRANSFORMS = ("matrix", "translate", "rotate", "scale", "lookat", "skew")
TRANSFORM_SIZES = {"matrix": 16, "translate": 3, "rotate": 4, "scale": 3, "lookat": 9, "skew": 7}


@dataclass
class Primitive:
    """One primitive element: ``p`` the index lists (one for triangles / polylist, one per
    polygon, strip or fan otherwise), ``vcount`` corners per polygon (polylist)."""

    kind: str
    material: str
    count: int
    inputs: list[Input]
    p: list[np.ndarray]
    vcount: np.ndarray | None
    holes: int
    where: str
    element: Element | None = None  # for the line of an error found later (``geometry``)


@dataclass
class Geometry:
    """One ``<geometry><mesh>``: its sources, the ``<vertices>`` inputs and its primitives."""

    id: str
    name: str
    sources: dict[str, Source]
    vertices: list[Input]
    primitives: list[Primitive]
    vertices_id: str = ""


@dataclass
class SkinDef:
    """``<skin>``: influences as flat (vertex, joint, weight) triples; joints by name (``Name_array``) or id."""

    id: str
    name: str
    source: str
    bind_shape: np.ndarray
    joints: list[str]
    joints_by_id: bool
    inverse_binds: np.ndarray
    vertex: np.ndarray
    joint: np.ndarray
    weight: np.ndarray
    num_vertices: int


@dataclass
class MorphDef:
    """One ``<morph>`` controller: base mesh, method (NORMALIZED / RELATIVE), target meshes and weights."""

    id: str
    name: str
    source: str
    method: str
    targets: list[str]
    weights: np.ndarray
    weight_ids: tuple[str, ...] = ()


@dataclass
class Transform:
    """One transform element of a node (matrix, translate, rotate, scale, lookat, skew) in document order."""

    kind: str
    sid: str
    values: np.ndarray


@dataclass
class Instance:
    """An ``instance_geometry`` / ``instance_controller`` / ``instance_node`` of a node, with its bindings."""

    kind: str
    url: str
    name: str = ""
    skeletons: list[str] = field(default_factory=list)
    materials: dict[str, str] = field(default_factory=dict)


@dataclass
class NodeDef:
    """One ``<node>`` of a visual scene: ids, type (NODE / JOINT), transforms, instances, children."""

    id: str
    sid: str
    name: str
    type: str
    transforms: list[Transform]
    instances: list[Instance]
    children: list[NodeDef] = field(default_factory=list)


@dataclass
class Document:
    """Every library of a COLLADA document in the file's terms (units, axes, geometries, controllers, scenes, animations)."""

    meter: float = 1.0
    up_axis: str = "Y_UP"
    geometries: dict[str, Geometry] = field(default_factory=dict)
    skins: dict[str, SkinDef] = field(default_factory=dict)
    morphs: dict[str, MorphDef] = field(default_factory=dict)
    visual_scenes: list[tuple[str, str, list[NodeDef]]] = field(default_factory=list)
    scene_url: str = ""
    nodes_by_id: dict[str, NodeDef] = field(default_factory=dict)
    all_nodes: list[NodeDef] = field(default_factory=list)  # every <node> read, in document order
    animations: list[AnimationDef] = field(default_factory=list)
    animations_by_id: dict[str, AnimationDef] = field(default_factory=dict)
    clips: list[Clip] = field(default_factory=list)
    materials: dict[str, tuple[str, str]] = field(default_factory=dict)
    effects: dict[str, EffectDef] = field(default_factory=dict)
    images: dict[str, str] = field(default_factory=dict)
    cameras: set[str] = field(default_factory=set)
    lights: set[str] = field(default_factory=set)
    version: str = ""
    size: int = 0  # bytes of the XML (what ``cap`` scales with)

    def cap(self, base: int, bytes_per: int, most: int | None = None) -> int:
        """A count the document may reach: ``base`` + one a ``bytes_per`` bytes of its XML, at most ``most`` (the
        node and vertex caps of ``convert``, the clip channels of ``clips``), so memory stays in proportion to the
        file however its instances and clips multiply what it holds."""
        allowed = base + self.size // bytes_per
        return allowed if most is None else min(most, allowed)


# -- geometry ---------------------------------------------------------------------------------


def read_primitive(r: Reader, el: Element) -> Primitive:
    inputs = read_inputs(r, el)
    count = r.integer(el, "count", 0)
    holes = 0
    if el.tag in ("triangles", "polylist", "lines"):
        corners = {"triangles": 3, "lines": 2}.get(el.tag, 0)  # (a polylist's: the sum of its vcount)
        hint = count_hint(el, corners * (max((i.offset for i in inputs), default=0) + 1)) if corners else -1
        p = [r.ints(x, hint) for x in children(el, "p")[:1]] or [np.zeros(0, np.int64)]
    elif el.tag == "polygons":
        p = [r.ints(x) for x in children(el, "p")]
        for ph in children(el, "ph"):
            outer = child(ph, "p")
            if outer is not None:
                p.append(r.ints(outer))
            holes += len(children(ph, "h"))
    else:
        p = [r.ints(x) for x in children(el, "p")]
    vc = child(el, "vcount")
    vcount = r.ints(vc, count_hint(el)) if vc is not None else None
    return Primitive(el.tag, el.get("material", ""), count, inputs, p, vcount, holes, describe(el), el)


def read_geometry(r: Reader, el: Element) -> Geometry | None:
    mesh = child(el, "mesh")
    if mesh is None:
        return None  # convex_mesh, spline, brep: not meshes animkit reads
    sources = {s.id: s for s in (read_source(r, x) for x in children(mesh, "source"))}
    vert = child(mesh, "vertices")
    vertices = read_inputs(r, vert) if vert is not None else []
    prims = [read_primitive(r, x) for x in mesh if x.tag in PRIMITIVES]
    return Geometry(el.get("id", ""), el.get("name", "") or el.get("id", ""), sources, vertices, prims,
                    vert.get("id", "") if vert is not None else "")


# -- controllers ------------------------------------------------------------------------------


def _semantic(r: Reader, el: Element, inputs: list[Input], semantic: str, sources: dict[str, Source]) -> Source:
    for i in inputs:
        if i.semantic == semantic:
            if i.source not in sources:
                raise r.error(el, f"input {semantic} names source {i.source!r}, which the controller lacks")
            return sources[i.source]
    raise r.error(el, f"has no {semantic} input")


def read_skin(r: Reader, ctrl: Element, el: Element) -> SkinDef:
    sources = source_map(r, el)
    bsm_el = child(el, "bind_shape_matrix")
    bsm = r.floats(bsm_el, 16).reshape(4, 4) if bsm_el is not None else np.eye(4)
    joints_el, vw = child(el, "joints"), child(el, "vertex_weights")
    if joints_el is None or vw is None:
        raise r.error(el, "needs <joints> and <vertex_weights>")
    jin = read_inputs(r, joints_el)
    names = _semantic(r, joints_el, jin, "JOINT", sources)
    ibm = _semantic(r, joints_el, jin, "INV_BIND_MATRIX", sources)
    if names.names is None or ibm.values is None or ibm.values.shape[1] != 16:
        raise r.error(joints_el, "JOINT must be names and INV_BIND_MATRIX 16 numbers a joint")
    if ibm.values.shape[0] != len(names.names):
        raise r.error(joints_el, f"{len(names.names)} joints but {ibm.values.shape[0]} inverse bind matrices")
    win = read_inputs(r, vw)
    weights = _semantic(r, vw, win, "WEIGHT", sources)
    if weights.values is None:
        raise r.error(vw, "the WEIGHT source is not numbers")
    stride = max((i.offset for i in win), default=0) + 1
    joint_off = next(i.offset for i in win if i.semantic == "JOINT") if any(i.semantic == "JOINT" for i in win) else 0
    weight_off = next(i.offset for i in win if i.semantic == "WEIGHT")
    nv = r.integer(vw, "count")
    vc_el, v_el = child(vw, "vcount"), child(vw, "v")
    vcount = r.ints(vc_el) if vc_el is not None else np.zeros(0, np.int64)
    v = r.ints(v_el) if v_el is not None else np.zeros(0, np.int64)
    if vcount.shape[0] != nv or (vcount < 0).any():
        raise r.error(vw, f"count={nv} but <vcount> has {vcount.shape[0]} entries (or a negative one)")
    if v.shape[0] != int(vcount.sum()) * stride:
        raise r.error(vw, f"<v> has {v.shape[0]} indices, the vcounts need {int(vcount.sum()) * stride}")
    pairs = v.reshape(-1, stride)
    joint, widx = pairs[:, joint_off], pairs[:, weight_off]
    if joint.size and (joint.min() < -1 or joint.max() >= len(names.names)):
        raise r.error(vw, f"a joint index is outside -1..{len(names.names) - 1}")
    if widx.size and (widx.min() < 0 or widx.max() >= weights.values.shape[0]):
        raise r.error(vw, f"a weight index is outside 0..{weights.values.shape[0] - 1}")
    if widx.size and weights.values[widx, 0].min() < 0:
        raise r.error(vw, "a skin weight is negative")
    vertex = np.repeat(np.arange(nv), vcount)
    return SkinDef(ctrl.get("id", ""), ctrl.get("name", "") or ctrl.get("id", ""), r.ref(el.get("source"), el), bsm,
                   list(names.names), names.kind == "idref", ibm.values.reshape(-1, 4, 4), vertex, joint,
                   weights.values[widx, 0], nv)


def read_morph(r: Reader, ctrl: Element, el: Element) -> MorphDef:
    sources = source_map(r, el)
    targets_el = child(el, "targets")
    if targets_el is None:
        raise r.error(el, "has no <targets>")
    tin = read_inputs(r, targets_el)
    names = _semantic(r, targets_el, tin, "MORPH_TARGET", sources)
    weights = _semantic(r, targets_el, tin, "MORPH_WEIGHT", sources)
    if names.names is None or weights.values is None or weights.values.shape[0] != len(names.names):
        raise r.error(targets_el, "MORPH_TARGET ids and MORPH_WEIGHT numbers must pair up")
    wsrc = next(x for x in children(el, "source") if x.get("id") == weights.id)
    array = next((c for c in wsrc if c.tag in ARRAYS), None)
    array_id = array.get("id") if array is not None else None
    ids = (weights.id,) + ((array_id,) if array_id else ())
    return MorphDef(ctrl.get("id", ""), ctrl.get("name", "") or ctrl.get("id", ""), r.ref(el.get("source"), el),
                    el.get("method", "NORMALIZED").upper(), list(names.names), weights.values[:, 0], ids)


# -- nodes ------------------------------------------------------------------------------------


def _instances(r: Reader, el: Element) -> list[Instance]:
    out = []
    for c in el:
        if not c.tag.startswith("instance_"):
            continue
        inst = Instance(c.tag[len("instance_"):], r.ref(c.get("url"), c), c.get("name", ""))
        inst.skeletons = [r.ref(s.text, s) for s in children(c, "skeleton") if (s.text or "").strip()]
        for m in (m for b in c if b.tag == "bind_material" for t in b if t.tag == "technique_common" for m in t
                  if m.tag == "instance_material"):  # (c.iterfind("bind_material/technique_common/instance_material"))
            inst.materials[m.get("symbol", "")] = r.ref(m.get("target"), m)
        out.append(inst)
    return out


def read_nodes(r: Reader, parent: Element, index: dict[str, NodeDef], every: list[NodeDef] | None = None
               ) -> list[NodeDef]:
    """The ``<node>`` children of ``parent`` and their subtrees (explicit stack); ids go into ``index``, every node
    read onto ``every``."""
    top: list[NodeDef] = []
    stack = [(el, top) for el in reversed(children(parent, "node"))]
    pending: list[tuple[list[Transform], Element]] = []  # every transform element, in document order: read at the end
    while stack:
        el, siblings = stack.pop()
        transforms: list[Transform] = []
        for t in el:
            if t.tag in TRANSFORMS:
                pending.append((transforms, t))
        try:
            instances = _instances(r, el)
        except FormatError:
            _read_transforms(r, pending)  # (a transform read before this node's instances is the first error)
            raise
        node = NodeDef(el.get("id", ""), el.get("sid", ""), el.get("name", "") or el.get("id", ""),
                       el.get("type", "NODE").upper(), transforms, instances)
        siblings.append(node)
        if every is not None:
            every.append(node)
        if node.id:
            index.setdefault(node.id, node)
        stack.extend((c, node.children) for c in reversed(children(el, "node")))
    _read_transforms(r, pending)
    return top


def _read_transforms(r: Reader, pending: list[tuple[list[Transform], Element]]) -> None:
    """Each transform element's Transform onto its node's list, their numbers read in one pass (``Reader.floats_of``)."""
    els = [t for _, t in pending]
    values = r.floats_of(els, [TRANSFORM_SIZES[t.tag] for t in els])
    for (transforms, t), v in zip(pending, values, strict=True):
        transforms.append(Transform(t.tag, t.get("sid", ""), v))


# -- the document -----------------------------------------------------------------------------


def _asset(r: Reader, doc: Document) -> None:
    asset = child(r.root, "asset")
    if asset is None:
        return
    unit = child(asset, "unit")
    meter = unit.get("meter") if unit is not None else None
    if unit is not None and meter:
        try:
            doc.meter = float(meter.strip())
        except ValueError:
            raise r.error(unit, f"meter={meter[:40]!r} is not a number") from None
        if not (np.isfinite(doc.meter) and doc.meter > 0):
            raise r.error(unit, f"meter={doc.meter} is not a positive size")
    up = child(asset, "up_axis")
    axis = (up.text or "").strip().upper() if up is not None else ""
    if axis in ("X_UP", "Z_UP"):
        doc.up_axis = axis


def _controllers(r: Reader, doc: Document, library: Element) -> None:
    for ctrl in children(library, "controller"):
        skin, morph = child(ctrl, "skin"), child(ctrl, "morph")
        if skin is not None:
            doc.skins[ctrl.get("id", "")] = read_skin(r, ctrl, skin)
        elif morph is not None:
            doc.morphs[ctrl.get("id", "")] = read_morph(r, ctrl, morph)


def read_document(root: Element, path: SourcePath = None, data: bytes | None = None, cut: Cut | None = None
                  ) -> Document:
    """Every library of a COLLADA document (a ``<COLLADA>`` root) in the file's terms; ``data``, the bytes it was
    parsed from, gives the document's size (``Document.cap``) and lets errors name the element's line; ``cut``, the
    number runs ``xmlsafe.parse_document`` cut out of it, gives their elements' texts."""
    if root.tag != "COLLADA":
        raise FormatError(f"the root element is <{root.tag}>, not <COLLADA>", path)
    r = Reader(root, path, data, cut)
    doc = Document(version=root.get("version", ""), size=0 if data is None else len(data))
    _asset(r, doc)
    for library in root:
        tag = library.tag
        if tag == "library_geometries":
            for g in children(library, "geometry"):
                geom = read_geometry(r, g)
                if geom is not None:
                    doc.geometries[geom.id] = geom
        elif tag == "library_controllers":
            _controllers(r, doc, library)
        elif tag == "library_visual_scenes":
            for vs in children(library, "visual_scene"):
                doc.visual_scenes.append((vs.get("id", ""), vs.get("name", "") or vs.get("id", ""),
                                          read_nodes(r, vs, doc.nodes_by_id, doc.all_nodes)))
        elif tag == "library_nodes":
            read_nodes(r, library, doc.nodes_by_id, doc.all_nodes)
        elif tag == "library_animations":
            doc.animations += read_animations(r, library, doc.animations_by_id)
        elif tag == "library_animation_clips":
            doc.clips += read_clips(r, library)
        elif tag == "library_materials":
            for m in children(library, "material"):
                effect = m.find("instance_effect")
                doc.materials[m.get("id", "")] = (m.get("name", "") or m.get("id", ""),
                                                  r.ref(effect.get("url"), effect) if effect is not None else "")
        elif tag == "library_effects":
            for e in children(library, "effect"):
                doc.effects[e.get("id", "")] = read_effect(r, e)
        elif tag == "library_images":
            doc.images.update(read_image(r, i) for i in children(library, "image"))
        elif tag == "library_cameras":
            doc.cameras.update(c.get("id", "") for c in children(library, "camera"))
        elif tag == "library_lights":
            doc.lights.update(c.get("id", "") for c in children(library, "light"))
        elif tag == "scene":
            instance = child(library, "instance_visual_scene")
            doc.scene_url = r.ref(instance.get("url"), instance) if instance is not None else ""
    return doc
