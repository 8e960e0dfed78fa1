"""Any animated Scene baked into Quake terms, for the MD2 and MD3 writers.

Every clip (skeletal, keyframe or vertex animation) is evaluated at ``fps``
(``animkit.ops.bake.sample_instances``: skinned, morphed and rigid meshes in
world space), and its frames are laid one after another, named ``<clip><n>``
so that the readers' frame-name grouping (``md2.clip_base``) gives the clips
back.  Positions and normals turn from the Scene's +Y up into Quake's Z up
(the inverse of the readers' root rotation ``QUAKE_TO_GLTF``) and are scaled by
``scale``; triangles turn clockwise.  Attachment nodes (named ``tag_*``, or
``extras["kind"] == "md3_tag"`` from an .md3) become tags: their world origin
and orthonormalised axes per frame, in the same Quake space.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from animkit.anim.pose import PosePlan
from animkit.io.quake.common import QUAKE_TO_GLTF
from animkit.ops.bake import frame_times, sample_instances
from animkit.scene.model import Animation, Scene
from animkit.scene.transforms import quat_to_matrix3

#: world (Y up) -> Quake (Z up): the transpose of the readers' root rotation
TO_QUAKE = quat_to_matrix3(QUAKE_TO_GLTF).T
NAME_CHARS = 15  # char[16] frame names, NUL-terminated


@dataclass
class Surface:
    """One mesh instance baked: positions / normals (F, V, 3) float64 in Quake space, triangles (T, 3)
    clockwise, uvs (V, 2) (v = 0 at the top) or None, and the texture it names (may be "")."""

    name: str
    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    uvs: np.ndarray | None
    texture: str = ""


@dataclass
class QuakeBake:
    """Frames of every clip, in Quake space; ``clips`` are (name, first frame, frame count)."""

    surfaces: list[Surface]
    frame_names: list[str]
    clips: list[tuple[str, int, int]]
    tags: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)  # name -> origins (F,3), axes (F,3,3)
    fps: float = 10.0

    @property
    def num_frames(self) -> int:
        return len(self.frame_names)


def clip_stem(name: str, taken: set[str]) -> str:
    """A frame-name stem for a clip: letters, digits and _, not ending in a digit, unique, short enough."""
    stem = re.sub(r"[^A-Za-z0-9_]", "_", name).strip("_") or "frame"
    stem = stem.rstrip("0123456789").rstrip("_") or "frame"
    stem = stem[:NAME_CHARS - 4]
    base, n = stem, 1
    while stem.lower() in taken:
        n += 1
        stem = f"{base[:NAME_CHARS - 6]}_{chr(96 + n) if n < 27 else n}"
    taken.add(stem.lower())
    return stem


def frame_names(stem: str, count: int) -> list[str]:
    """``stem01`` .. (two digits, Quake 2's habit) or ``stem0001`` .. past 99 frames (never three digits,
    which the readers take as a sequence digit and a frame number)."""
    width = 2 if count <= 99 else 4
    return [f"{stem}{i + 1:0{width}d}" for i in range(count)]


def tag_nodes(scene: Scene, extra: dict[str, str] | None = None) -> dict[str, int]:
    """Tag name -> node: nodes named ``tag_*`` or marked as MD3 tags, plus ``extra`` (node name -> tag name)."""
    out: dict[str, int] = {}
    for i, node in enumerate(scene.nodes):
        kind = node.extras.get("kind")
        name = node.extras.get("tag") if kind == "md3_tag" else None
        short = node.name.rsplit(":", 1)[-1]
        if name is None and short.lower().startswith("tag_"):
            name = short
        if name and name not in out:
            out[name] = i
    for node_name, tag in (extra or {}).items():
        out[tag] = scene.node_index(node_name)
    return out


def _texture(scene: Scene, mesh_index: int) -> str:
    mat = scene.meshes[mesh_index].material
    if mat is None or mat >= len(scene.materials):
        return ""
    return scene.materials[mat].textures.get("diffuse", "")


def _clips(scene: Scene, animations: list[str] | None) -> list[Animation | None]:
    if not scene.animations:
        return [None]
    if animations is None:
        return list(scene.animations)
    return [scene.animation(a) for a in animations]


def bake_quake(scene: Scene, fps: float = 10.0, animations: list[str] | None = None, scale: float = 1.0,
               tags: dict[str, str] | None = None) -> QuakeBake:
    """Every clip of ``scene`` (or those named) baked at ``fps`` into Quake space (see the module docstring)."""
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    to_quake = TO_QUAKE * float(scale)
    taken: set[str] = set()
    names: list[str] = []
    clips: list[tuple[str, int, int]] = []
    per_clip = []
    tag_index = tag_nodes(scene, tags)
    tag_parts: dict[str, list[np.ndarray]] = {name: [] for name in tag_index}
    for anim in _clips(scene, animations):
        times = frame_times(0.0, 0.0 if anim is None else anim.duration, fps)
        stem = clip_stem("base" if anim is None else anim.name or "clip", taken)
        clips.append((stem, len(names), times.shape[0]))
        names += frame_names(stem, times.shape[0])
        per_clip.append(sample_instances(scene, anim, times))
        if tag_index:
            plan = PosePlan(scene, anim)
            world = plan.world(plan.sample(times))
            for name, node in tag_index.items():
                tag_parts[name].append(world[:, node])
    surfaces = []
    for k, first in enumerate(per_clip[0]):
        pos = np.concatenate([clip[k].positions for clip in per_clip]).astype(np.float64) @ to_quake.T
        nrm = [clip[k].normals for clip in per_clip]
        have = [n for n in nrm if n is not None]
        normals = np.concatenate(have).astype(np.float64) @ TO_QUAKE.T if len(have) == len(nrm) else None
        mesh = scene.meshes[first.mesh]
        surfaces.append(Surface(mesh.name or scene.nodes[first.node].name or f"surface{k}", pos,
                                _unit(normals, pos.shape), mesh.indices[:, [0, 2, 1]].astype(np.int64),
                                mesh.uvs, _texture(scene, first.mesh)))
    baked_tags = {name: _tag(np.concatenate(parts), to_quake) for name, parts in tag_parts.items()}
    return QuakeBake(surfaces, names, clips, baked_tags, float(fps))


def _unit(normals: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray:
    """Unit normals; +Z (Quake up) where a mesh has none or a normal is zero."""
    if normals is None:
        return np.broadcast_to([0.0, 0.0, 1.0], shape).copy()
    length = np.linalg.norm(normals, axis=-1, keepdims=True)
    return np.where(length > 1e-12, normals / np.where(length > 1e-12, length, 1.0), [0.0, 0.0, 1.0])


def _tag(world: np.ndarray, to_quake: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, 3) origins and (F, 3, 3) axis rows of a tag from its (F, 4, 4) world matrices (scale removed)."""
    origins = world[:, :3, 3] @ to_quake.T
    rot = TO_QUAKE @ world[:, :3, :3]
    u, _, vt = np.linalg.svd(rot)
    rot = u @ vt
    return origins, np.swapaxes(rot, -1, -2)  # rows of the axis array are the rotation's columns
