"""The FBX object graph: ``Objects`` by id, ``Connections`` both ways, ``Definitions`` templates,
``GlobalSettings`` and the time base.

7.x objects are ``Class: id, "Name\\x00\\x01Class" | "Class::Name", "SubType"``; 6.x objects have
no id (``Model: "Model::Box", "Mesh"``) and are keyed by their full name, the scene root
``Model::Scene`` being id 0 as in 7.x.  Connections (``C:`` in 7.x, ``Connect:`` in 6.x) are
``type, child, parent[, property]``: ``OO`` object to object, ``OP`` object to a property of the
parent [A-FBXDOC].  An object's properties are its ``Properties70`` / ``Properties60`` over the
``PropertyTemplate`` of its class in ``Definitions`` (exporters leave out what equals the template).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import SourcePath
from animkit.io.fbx.tree import FBXNode, Where, flat, properties, split_name

_COMPILED_CONNECTIONS: Callable[..., None] | None
_COMPILED_OBJECTS: Callable[..., FBXNode | None] | None
try:  # the compiled object and connection walks, beside the binary record walk
    from animkit.io.fbx._fbxbin import connections as _compiled_connections
    from animkit.io.fbx._fbxbin import objects as _compiled_objects
    _COMPILED_CONNECTIONS = None if native_disabled() else _compiled_connections
    _COMPILED_OBJECTS = None if native_disabled() else _compiled_objects
except ImportError:  # pragma: no cover - depends on the build
    _COMPILED_CONNECTIONS = _COMPILED_OBJECTS = None

TICKS_PER_SECOND = 46186158000
TICKS_PER_SECOND_8000 = 141120000
SCENE_ROOT_6 = ("Model::Scene", "Scene\x00\x01Model")  # ASCII and binary spellings


@dataclass
class Obj:
    """One object of ``Objects``: ``cls`` is the record name (Model, Geometry ...), ``kind`` the subtype."""

    id: Any
    cls: str
    name: str
    kind: str
    node: FBXNode
    props: dict[str, list[Any]]

    def prop(self, name: str, default: Any = None) -> Any:
        vals = self.props.get(name)
        if not vals:
            return default
        return vals[0] if len(vals) == 1 else vals


@dataclass
class Document:
    """An FBX file's node tree with its objects by id and the connection graph (children and parents)."""

    version: int
    binary: bool
    where: Where
    root: FBXNode
    objects: dict[Any, Obj] = field(default_factory=dict)
    order: list[Any] = field(default_factory=list)
    children: dict[Any, list[tuple[Any, str | None]]] = field(default_factory=dict)
    parents: dict[Any, list[tuple[Any, str | None]]] = field(default_factory=dict)
    settings: dict[str, list[Any]] = field(default_factory=dict)
    ticks_per_second: int = TICKS_PER_SECOND
    curves: dict[Any, Any] = field(default_factory=dict)  # AnimationCurve id -> Curve, by animation.build_animations
    contents: dict[Any, bytes | None] = field(default_factory=dict)  # Video id -> its Content, by materials._attach

    def kids(self, parent: Any, cls: str | None = None, kind: str | None = None) -> list[tuple[Obj, str | None]]:
        """Objects connected into ``parent`` (in connection order), optionally of a class / subtype."""
        out = []
        for cid, prop in self.children.get(parent, []):
            o = self.objects.get(cid)
            if o is not None and (cls is None or o.cls == cls) and (kind is None or o.kind == kind):
                out.append((o, prop))
        return out

    def owners(self, child: Any, cls: str | None = None) -> list[tuple[Any, str | None]]:
        return [(pid, prop) for pid, prop in self.parents.get(child, [])
                if cls is None or (pid in self.objects and self.objects[pid].cls == cls)]

    def setting(self, name: str, default: Any) -> Any:
        vals = self.settings.get(name)
        return vals[0] if vals else default


def _templates(root: FBXNode) -> dict[str, dict[str, list[Any]]]:
    out: dict[str, dict[str, list[Any]]] = {}
    defs = root.child("Definitions")
    for ot in defs.all("ObjectType") if defs is not None else []:
        name = ot.scalar()
        template = ot.child("PropertyTemplate")
        if isinstance(name, str) and template is not None:
            out[name] = properties(template)
    return out


def _object(node: FBXNode, templates: dict[str, dict[str, list[Any]]]) -> Obj | None:
    vals = flat(node.props)
    if not vals:
        return None
    oid: int | float | str
    if isinstance(vals[0], (int, float)) and not isinstance(vals[0], bool):
        oid, raw, kind = vals[0], vals[1] if len(vals) > 1 else "", vals[2] if len(vals) > 2 else ""
    elif isinstance(vals[0], str):
        oid, raw, kind = vals[0], vals[0], vals[1] if len(vals) > 1 else ""
    else:
        return None
    _, name = split_name(raw)
    own = properties(node)
    props = {**templates.get(node.name, {}), **own} if node.name in templates else own
    return Obj(oid, node.name, name, kind if isinstance(kind, str) else "", node, props)


def python_objects(records: list[FBXNode], templates: dict[str, dict[str, list[Any]]], objects: dict[Any, Obj],
                   order: list[Any]) -> FBXNode | None:
    """The objects of the ``Objects`` records into ``objects`` (by id, the 6.x scene root as 0) and ``order`` (ids
    in file order, each once); the last GlobalSettings record there (6.x), or None.  The reference of
    ``_fbxbin.objects``."""
    settings = None
    for node in records:
        if node.name == "GlobalSettings":
            settings = node
            continue
        o = _object(node, templates)
        if o is None:
            continue
        if o.id in SCENE_ROOT_6:
            o.id = 0
        if o.id not in objects:
            order.append(o.id)
        objects[o.id] = o
    return settings


def _time_base(root: FBXNode, version: int) -> int:
    head = root.child("FBXHeaderExtension")
    other = head.child("OtherFlags") if head is not None else None
    tc = other.child("TCDefinition") if other is not None else None
    if version >= 8000 or (tc is not None and tc.scalar() == 0):
        return TICKS_PER_SECOND_8000
    return TICKS_PER_SECOND


def read_document(root: FBXNode, version: int, binary: bool, path: SourcePath) -> Document:
    doc = Document(version, binary, Where(path, binary), root)
    templates = _templates(root)
    objects = root.child("Objects")
    if objects is not None:
        if _COMPILED_OBJECTS is not None:
            inner = _COMPILED_OBJECTS(objects.children, templates, Obj, SCENE_ROOT_6, np.ndarray, flat, doc.objects,
                                      doc.order)
        else:
            inner = python_objects(objects.children, templates, doc.objects, doc.order)
        if inner is not None:  # 6.x keeps GlobalSettings among the objects
            doc.settings = properties(inner)
    settings = root.child("GlobalSettings")
    if settings is not None:
        doc.settings = properties(settings)
    conns = root.child("Connections")
    if conns is not None:
        if _COMPILED_CONNECTIONS is not None:
            _COMPILED_CONNECTIONS(conns.children, SCENE_ROOT_6, doc.children, doc.parents, np.ndarray, flat)
        else:
            python_connections(conns.children, doc.children, doc.parents)
    doc.ticks_per_second = _time_base(root, version)
    return doc


Links = dict[Any, list[tuple[Any, str | None]]]


def python_connections(records: list[FBXNode], children: Links, parents: Links) -> None:
    """The ``OO`` / ``OP`` links of the ``Connections`` records into ``children`` and ``parents`` (the reference of
    ``_fbxbin.connections``): ``type, child, parent[, property]``, the 6.x scene root read as 0, ``PP`` skipped."""
    for c in records:
        vals = flat(c.props)
        if len(vals) < 3 or not isinstance(vals[0], str):
            continue
        child, parent = (0 if isinstance(v, str) and v in SCENE_ROOT_6 else v for v in vals[1:3])
        prop = vals[3] if len(vals) > 3 and isinstance(vals[3], str) else None
        if vals[0] == "PP":
            continue
        children.setdefault(parent, []).append((child, prop if vals[0] == "OP" else None))
        parents.setdefault(child, []).append((parent, prop if vals[0] == "OP" else None))
