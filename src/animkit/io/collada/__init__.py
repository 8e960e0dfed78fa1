"""COLLADA 1.4 / 1.5: ``.dae`` documents and ``.zae`` zip archives.

Spec: the COLLADA 1.4.1 / 1.5 schema as Assimp's ColladaParser / ColladaLoader and
three.js's ColladaLoader read it; the format page is ``docs/formats/collada.md``.
Python's expat reads the XML; a ``<!DOCTYPE`` is refused (so no entity can be
declared), and a ``.zae`` is inflated with a size cap (``xmlsafe``).

Supported
    * geometry: ``<mesh>`` sources through their accessors, ``<vertices>``, ``triangles``,
      ``polylist``, ``polygons`` (holes dropped), ``tristrips``, ``trifans``; concave
      polygons ear-clipped; normals, every ``TEXCOORD`` set (the lowest is ``uvs``, v = 1 - t),
      colours (``geometry``);
    * controllers: ``<skin>`` (bind shape matrix folded into the inverse binds, joints by
      ``Name_array`` sid under the ``<skeleton>`` roots or by id, any number of influences) and
      ``<morph>`` (NORMALIZED and RELATIVE targets as morph targets), a skin over a morph too
      (``convert``);
    * visual scenes: ``matrix``, ``translate``, ``rotate``, ``scale``, ``lookat`` stacks in
      document order, ``instance_node``, ``instance_geometry`` / ``instance_controller``
      with ``bind_material``, JOINT and NODE nodes; ``up_axis`` and ``unit`` on the root node,
      as Assimp does (``convert``);
    * animations: nested ``<animation>``, whole-element, component (``rotateX.ANGLE``,
      ``translate.X``) and matrix-element targets, LINEAR / STEP / BEZIER / HERMITE keys,
      baked per node to T R S keys: exact where the stack allows, else resampled within
      ``tolerance`` (``animation``); morph weight channels; ``<animation_clip>`` as named clips
      with their start / end (``clips``);
    * materials: ``profile_COMMON`` colours and the diffuse texture, resolved inside the
      model's folder or taken from the ``.zae`` (``materials``).

Dropped, and counted in ``scene.source`` (an ``io.report.ColladaReport``): cameras and lights (their nodes
stay), ``lines`` / ``linestrips``, polygon holes, ``<skew>``, shear, animation targets on
anything but node transforms and morph weights, other effect profiles, physics, kinematics.

Options: ``tolerance`` (default 1e-5) of the resampling; ``node_names`` ``"id"`` (Assimp's
choice, default) or ``"name"``.

Pipeline: ``xmlsafe.parse_document(bytes) -> Element`` (long number runs cut out first, read from the bytes),
``document.read_document -> Document``
(the file's terms), ``convert`` + ``clips`` -> Scene.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from animkit.errors import FormatError, SourcePath
from animkit.io.collada.animation import TOLERANCE
from animkit.io.collada.clips import build_animations
from animkit.io.collada.convert import build_scene, warn
from animkit.io.collada.document import Document, read_document
from animkit.io.collada.reader import element_line, named_element
from animkit.io.collada.xmlsafe import parse_document, read_zae
from animkit.io.registry import Format
from animkit.io.report import COLLADA_CHANGES, ColladaReport, changes_from_counts
from animkit.scene.model import Scene

__all__ = ["FORMAT", "Document", "from_bytes", "load", "read_document", "sniff"]

ZIP_MAGIC = b"PK\x03\x04"


def sniff(head: bytes) -> bool:
    """An XML document whose first element is ``<COLLADA`` (any encoding a BOM or declaration gives)."""
    text = head.decode("utf-16", "ignore") if head[:2] in (b"\xff\xfe", b"\xfe\xff") else head.decode("latin-1")
    text = text.lstrip("\ufeff\xef\xbb\xbf \t\r\n")
    if text.startswith("<?xml"):
        text = text[text.find("?>") + 2:].lstrip() if "?>" in text else ""
    while text.startswith("<!--") and "-->" in text:
        text = text[text.find("-->") + 3:].lstrip()
    return text.startswith("<COLLADA")


def _info(doc: Document, b: Any, anim_report: dict[str, int], name: str, path: SourcePath = None) -> ColladaReport:
    return ColladaReport(file="" if path is None else str(path), version=doc.version, document=name,
                         up_axis=doc.up_axis, meter=doc.meter, geometries=len(doc.geometries), skins=len(doc.skins),
                         morphs=len(doc.morphs), clips=len(doc.clips), library_cameras=len(doc.cameras),
                         library_lights=len(doc.lights), changes=changes_from_counts({**b.report, **anim_report},
                                                                                     COLLADA_CHANGES))


def from_bytes(data: bytes, path: str | os.PathLike[str] | None = None, tolerance: float = TOLERANCE,
               node_names: str = "id") -> Scene:
    """A Scene from .dae or .zae bytes; ``path`` names the file in errors and locates its textures."""
    if not data:
        raise FormatError("the file is empty", path, offset=0)
    if node_names not in ("id", "name"):
        raise ValueError(f"node_names is 'id' or 'name', not {node_names!r}")
    archive = None
    name = Path(path).name if path is not None else ""
    if data[:4] == ZIP_MAGIC:
        data, name, archive = read_zae(data, path)
    root, cut = parse_document(data, path)
    doc = read_document(root, path, data, cut)
    breaks = b""
    if cut is not None:  # every number is read: the file's bytes are let go (where no one else holds them), so the
        data, breaks = cut.stripped, cut.breaks  # build reuses that memory in place of growing the heap; the lines
        del cut  # of errors are then found in the document expat read (``element_line``)
    folder = Path(path).parent if path is not None else None
    try:
        b, scene = build_scene(doc, path, folder, archive, node_names)
        scene.animations, anim_report = build_animations(b, tolerance)
    except FormatError as err:  # found after reading: the element it names, when it carries one, gives the line
        element = getattr(err, "element", None)
        if element is None and err.line is None and err.offset is None:
            element = named_element(root, err.reason)
        if err.line is None and err.offset is None and element is not None:
            err.line = element_line(root, element, data, breaks)
        raise
    except RecursionError:  # pragma: no cover - everything is iterative
        raise FormatError("the document nests too deeply", path) from None
    except MemoryError:  # pragma: no cover
        raise FormatError("the document's counts need more memory than is available", path) from None
    scene.source = _info(doc, b, anim_report, name, path)
    lost = {c.what: list(c.names) if c.names else c.count for c in scene.source.changes
            if c.what not in ("cameras", "lights", "keys_added_by_resampling", "ear_clipped", "cubic_translations")}
    if lost:
        warn(path, "not carried over: " + ", ".join(f"{k} {v}" for k, v in lost.items()))
    return scene


def load(path: str | os.PathLike[str], tolerance: float = TOLERANCE, node_names: str = "id") -> Scene:
    """Load a .dae or .zae file."""
    p = Path(path)
    scene = from_bytes(p.read_bytes(), p, tolerance, node_names)
    scene.name = p.stem
    return scene


FORMAT = Format(
    "collada",
    (".dae", ".zae"),
    sniff=sniff,
    load=load,
    description="COLLADA 1.4 / 1.5 (.dae, zipped .zae): meshes, skins, morphs, node animation, clips",
    options={"tolerance": "largest matrix error of resampled animation (default 1e-5)",
             "node_names": "name nodes by their 'id' (default, as Assimp) or 'name'"},
)
