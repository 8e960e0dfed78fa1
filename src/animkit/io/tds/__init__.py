"""3D Studio ``.3ds`` reader: the chunk tree, the 3D editor data and the keyframer.

Spec: lib3ds (chunk ids, key layout, TCB set-up, node matrices), assimp's 3DS
loader and Blender's importer; the format page is docs/formats/3ds.md.

Supported
    * every chunk length checked against its parent; unknown chunks skipped;
    * triangle objects: vertices, faces with their flags, texture coordinates,
      per-face materials (one Scene mesh per material), smoothing groups (mesh
      extras), the mesh matrix (vertices are brought from world space into the
      node's space with its inverse, then the node's pivot is subtracted);
    * materials: ambient / diffuse / specular colours (float, byte and linear
      chunk forms), shininess, shininess strength, transparency (alpha),
      self-illumination, two-sided, texture / opacity / bump / specular /
      shininess / self-illumination / reflection maps with file names and UV
      parameters; names resolved inside the model's folder (case-insensitive);
    * master scale (stored in the root node's extras, not applied), cameras and
      lights as nodes (spotlights and cameras aimed at their target nodes);
    * the keyframer: header, segment, current frame; object, dummy
      (``$$$DUMMY`` + instance name), camera, target, light and spotlight nodes;
      parents by node id (NODE_ID, else order), 0xFFFF = root, cycles rejected;
      instances (the same object named by several nodes); position, rotation
      (relative angle-axis keys, accumulated, negated angle) and scale tracks
      with tension / continuity / bias / ease: exact Kochanek-Bartels splines and
      squad rotations (``animkit.anim.tcb``); FOV, roll, colour, hotspot,
      falloff, morph and hide tracks kept in node extras (roll also drives the
      camera's aim; ``hide_times`` toggles visibility, first key hides).

Not supported
    normals (3DS stores smoothing groups, not normals), morph-track evaluation,
    the repeat (loop) track flag at sampling time (listed in the animation's
    extras), procedural and shape chunks, .prj / .mli roots other than their
    3D editor data.

Time: integer frames / ``fps``; the file stores no rate, the default is
30 frames per second (3D Studio's usual setting; ``animkit.load(p, fps=25)``).
Axes: the root node turns 3DS's Z-up into +Y up.
"""

from __future__ import annotations

import os

import numpy as np

from animkit.errors import FormatError
from animkit.io.paths import as_path
from animkit.io.registry import Format
from animkit.io.report import TDSReport
from animkit.io.tds import chunks as c
from animkit.io.tds.convert import DEFAULT_FPS, to_scene
from animkit.io.tds.editor import EditorData, read_editor
from animkit.io.tds.keyframer import Keyframer, read_keyframer
from animkit.scene.model import Node, Scene

ROOTS = (c.M3DMAGIC, c.MLIBMAGIC, c.CMAGIC)
SECOND_LEVEL = (c.M3D_VERSION, c.MDATA, c.KFDATA, c.MAT_ENTRY, 0x0001)


def sniff(head: bytes) -> bool:
    """A 0x4D4D main chunk whose first child is a version, editor or keyframer chunk."""
    if len(head) < 8:
        return False
    return int.from_bytes(head[0:2], "little") == c.M3DMAGIC and int.from_bytes(head[6:8], "little") in SECOND_LEVEL


def parse(data: bytes, path: str | os.PathLike[str] | None = None) -> tuple[EditorData, Keyframer | None, int]:
    """Bytes -> (editor data, keyframer or None, file version).  Raises FormatError for malformed input."""
    if not data:
        raise FormatError("the file is empty", path, offset=0)
    root = next(c.children(data, 0, len(data), path))
    if root.id not in ROOTS and root.id != c.MDATA:
        raise FormatError(f"not a 3DS file: the first chunk is 0x{root.id:04X}, not 0x4D4D", path, offset=0)
    editor, kf, version = EditorData(), None, 0
    inner = [root] if root.id == c.MDATA else list(c.children(data, root.body, root.end, path))
    for ch in inner:
        if ch.id == c.MDATA:
            editor = read_editor(data, ch, path)
        elif ch.id == c.KFDATA:
            kf = read_keyframer(data, ch, path)
        elif ch.id == c.M3D_VERSION:
            version = c.unpack("I", data, ch, ch.body, "file version", path)[0]
    return editor, kf, version


def load(path: str | os.PathLike[str], fps: float = DEFAULT_FPS) -> Scene:
    """Load a .3ds file.  ``fps``: frames per second for the keyframer's frame numbers (default 30)."""
    p = as_path(path)
    data = p.read_bytes()
    with np.errstate(all="ignore"):  # non-finite file numbers are reported by to_scene, not as warnings
        editor, kf, version = parse(data, p)
        scene = to_scene(editor, kf, fps=fps, folder=p.parent, path=p)
    scene.name = p.stem
    if isinstance(scene.source, TDSReport):
        scene.source.version = version
    return scene


def is_hidden(node: Node, time: float) -> bool:
    """Visibility from a 3DS hide track (``node.extras["hide_times"]``, seconds): each key toggles, the object
    starts visible, so it is hidden after an odd number of keys at or before ``time`` (exact 3D Studio
    semantics are UNCONFIRMED; lib3ds's evaluator is buggy there)."""
    times = node.extras.get("hide_times") or []
    return bool(np.searchsorted(np.asarray(times, np.float64), time, side="right") % 2)


FORMAT = Format(
    name="3ds",
    extensions=(".3ds",),
    sniff=sniff,
    load=load,
    description="3D Studio mesh and keyframer (.3ds)",
    options={"fps": "frames per second of the keyframer (default 30)"},
    checks_finite=True,  # convert.check_finite runs validate (non-finite numbers first) on every array the registry checks
)
