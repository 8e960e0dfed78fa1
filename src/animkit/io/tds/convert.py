"""EditorData + Keyframer -> Scene.

* Node 0 is a root that turns 3DS's Z-up into glTF's Y-up (-90 degrees about
  X, as assimp does); every 3DS node hangs below it.
* Parents by node id (NODE_ID, else the running order), 0xFFFF = root; a parent
  id that names no node is a root too (warning); cycles are a FormatError.
* Object nodes: T(pos) R(rot) S(scl) with relative rotation keys accumulated
  (``animkit.anim.tcb.accumulate_rotations``); the pivot goes into the mesh.
* Camera and spotlight nodes: T(pos) and an orientation aimed at their target
  node (camera looks down local -Z, local Y up, world Z up; then the roll about
  the view axis).  Children of a camera live in that aimed frame: the corpus's
  CameraRollAnimWithChildObject.3ds mesh matrix confirms it to 1e-5.  The aim
  is baked at every integer frame (LINEAR) since no TRS channel can express a
  look-at; positions stay exact TCB.  Past ``MAX_BAKED_FRAMES`` frames, or
  ``AIM_BUDGET`` node-frames of the nodes that place the aims, the key frames
  and an even spread are baked instead, so a file's frame numbers cannot make
  the load take more time or memory than its size allows.
* An object named by keyframer nodes of different pivots is built once per pivot (the pivot goes into its
  vertices); past ``INSTANCE_BASE`` + ``INSTANCE_FACTOR`` x the vertices the file stores, the file is refused
  before any is built, so a small object's many pivots cannot make memory grow past the file's size.
* Frames -> seconds at ``fps`` (default 30, 3D Studio's usual rate; the file
  stores none).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.report import TDSCamera, TDSLight, TDSReport
from animkit.io.tds.editor import EditorData
from animkit.io.tds.keyframer import REPEAT, SMOOTH, Keyframer, KfNode, Track
from animkit.io.tds.meshes import convert_material, object_meshes, with_normals
from animkit.scene.model import Animation, Channel, ChannelPath, Node, Sampler, Scene
from animkit.scene.transforms import matrix3_to_quat

DEFAULT_FPS = 30.0
ROOT_ROTATION = np.array([-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])  # Z up -> Y up
MAX_BAKED_FRAMES = 20000
AIM_BUDGET = 1 << 18  # node-frames of world matrices an aim bake may compute (time and memory)
AIM_CHUNK = 1 << 15  # node-frames per batch (a (T, N, 4, 4) float64 batch is 4 MiB)
AIMED = {"camera": "camera_target", "spotlight": "light_target"}
_NO_PIVOT = np.zeros(3)
INSTANCE_BASE = 1 << 20  # vertices the objects' copies at their keyframer pivots may hold whatever the file's size
INSTANCE_FACTOR = 16  # ... plus this many times the vertices the file's objects store
"""The pivot of an object no keyframer node names (read only: meshes keep its values, not the array)."""


def aim_rotation(position: np.ndarray, target: np.ndarray, roll_deg: np.ndarray) -> np.ndarray:
    """(T, 3, 3) frames of aimed nodes in 3DS world (Z up): columns right, up, back.

    Forward = target - position; world Z is the up reference (X when looking
    straight along Z, lib3ds_matrix_camera); then a rotation of ``roll_deg``
    about the local Z axis (lib3ds's sign).
    """
    f = np.asarray(target, np.float64) - np.asarray(position, np.float64)
    f = f / np.maximum(np.linalg.norm(f, axis=-1, keepdims=True), 1e-300)
    vertical = np.hypot(f[..., 0], f[..., 1]) < 1e-12
    up = np.where(vertical[..., None], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    x = np.cross(f, up)
    x /= np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-300)
    y = np.cross(x, f)
    r = np.stack([x, y, -f], axis=-1)
    a = np.radians(np.asarray(roll_deg, np.float64))
    rz = np.zeros(a.shape + (3, 3))
    rz[..., 0, 0] = rz[..., 1, 1] = np.cos(a)
    rz[..., 0, 1], rz[..., 1, 0] = -np.sin(a), np.sin(a)
    rz[..., 2, 2] = 1.0
    return r @ rz


def resolve_parents(nodes: list[KfNode], warnings: list[str], path: SourcePath) -> list[int]:
    """Parent position (index into ``nodes``) of each node, -1 for top level; cycles raise FormatError."""
    by_id: dict[int, int] = {}
    for i, n in enumerate(nodes):
        by_id.setdefault(n.node_id, i)
    parents = []
    for n in nodes:
        if n.parent_id == 0xFFFF:
            parents.append(-1)
        elif n.parent_id in by_id:
            parents.append(by_id[n.parent_id])
        else:
            warnings.append(f"node {n.name!r} names parent id {n.parent_id}, which no node has; made a root")
            parents.append(-1)
    state = [0] * len(nodes)  # 0 unvisited, 1 on the current chain, 2 known to reach a root
    for start in range(len(nodes)):
        chain, i = [], start
        while i >= 0 and state[i] == 0:
            state[i] = 1
            chain.append(i)
            i = parents[i]
        if i >= 0 and state[i] == 1:
            raise FormatError(f"keyframer node {nodes[i].name!r} (id {nodes[i].node_id}) is part of a parent cycle",
                              path, offset=nodes[i].offset)
        for j in chain:
            state[j] = 2
    return parents


def _times(track: Track, fps: float) -> np.ndarray:
    return track.frames.astype(np.float64) / fps


def track_sampler(track: Track, kind: str, fps: float) -> Sampler:
    """A sampler for a position / scale / roll track of two or more keys."""
    from animkit.anim import tcb  # here: animkit.anim imports the whole runtime, which loading a file does not need

    return tcb.make_vector_sampler(_times(track, fps), track.values, track.tcb, bool(track.flags & SMOOTH))


def rotation_sampler(track: Track, fps: float) -> tuple[Sampler, np.ndarray]:
    """Accumulated absolute quaternions and their (squad) sampler."""
    from animkit.anim import tcb

    quats = tcb.accumulate_rotations(track.values[:, 0], track.values[:, 1:4])
    return tcb.make_rotation_sampler(_times(track, fps), quats, track.values[:, 0], track.tcb,
                                     bool(track.flags & SMOOTH)), quats


def _rounded(pivot: np.ndarray) -> tuple[float, ...]:
    """``tuple(np.round(pivot, 9).tolist())`` up to the sign of zero (which a dict key does not see): x * 1e9
    rounded half to even, / 1e9, in Python floats (np.round's steps; a NumPy call costs more than the key)."""
    values = np.asarray(pivot, np.float64).tolist()
    if not all(math.isfinite(v * 1e9) for v in values):
        return tuple(np.round(np.asarray(pivot, np.float64), 9).tolist())
    return tuple(round(v * 1e9) / 1e9 for v in values)


class Builder:
    """Collects nodes, meshes and channels while the keyframer nodes are converted."""

    def __init__(self, editor: EditorData, fps: float, folder: Path | None, path: SourcePath) -> None:
        self.editor, self.fps, self.path = editor, fps, path
        self.warnings: list[str] = []
        self.scene = Scene(source_format="3ds")
        self.scene.materials = [convert_material(m, folder) for m in editor.materials]
        self.material_index = {m.name: i for i, m in enumerate(editor.materials)}
        self.objects = {o.name: o for o in reversed(editor.objects)}
        self.cameras = {o.name: o for o in reversed(editor.cameras)}
        self.lights = {o.name: o for o in reversed(editor.lights)}
        self.anim = Animation(name="3DS keyframer")
        self.mesh_cache: dict[tuple[Any, ...], list[int]] = {}
        self.used_objects: set[str] = set()
        self.signs: dict[int, float] = {}  # chain_sign of the nodes asked so far
        self.scene.nodes.append(Node(name="3DS root", rotation=ROOT_ROTATION,
                                     extras={"kind": "3ds_root", "master_scale": editor.master_scale}))

    def add_node(self, node: Node) -> int:
        self.scene.nodes.append(node)
        return len(self.scene.nodes) - 1

    def channel(self, sampler: Sampler, node: int, path: ChannelPath) -> None:
        self.anim.samplers.append(sampler)
        self.anim.channels.append(Channel(len(self.anim.samplers) - 1, node, path))

    def attach_meshes(self, index: int, obj_name: str, pivot: np.ndarray, world_space: bool = False,
                      mirror_x: bool = False) -> None:
        """Give node ``index`` the meshes of object ``obj_name`` (cached per pivot); extra materials as children."""
        obj = self.objects[obj_name]
        self.used_objects.add(obj_name)
        key = (obj_name, *_rounded(pivot), world_space, mirror_x)
        if key not in self.mesh_cache:
            meshes = object_meshes(obj, pivot, self.material_index, self.warnings, world_space, mirror_x)
            first = len(self.scene.meshes)
            self.scene.meshes.extend(meshes)
            self.mesh_cache[key] = list(range(first, first + len(meshes)))
        ids = self.mesh_cache[key]
        self.scene.nodes[index].mesh = ids[0]
        for m in ids[1:]:
            self.add_node(Node(name=f"{self.scene.nodes[index].name}#{self.scene.meshes[m].name}", parent=index,
                               mesh=m, extras={"kind": "3ds_submesh"}))

    def apply_tracks(self, index: int, kf: KfNode) -> None:
        """Rest TRS from the first key; a channel for every track with two or more keys."""
        node = self.scene.nodes[index]
        pos, rot, scl = kf.tracks.get("position"), kf.tracks.get("rotation"), kf.tracks.get("scale")
        if pos is not None and pos.num_keys:
            node.translation = pos.values[0]
            if pos.num_keys > 1:
                self.channel(track_sampler(pos, "position", self.fps), index, "translation")
        if rot is not None and rot.num_keys and kf.kind == "object":
            sampler, quats = rotation_sampler(rot, self.fps)
            node.rotation = quats[0]
            if rot.num_keys > 1:
                self.channel(sampler, index, "rotation")
        if scl is not None and scl.num_keys and kf.kind == "object":
            node.scale = scl.values[0]
            if scl.num_keys > 1:
                self.channel(track_sampler(scl, "scale", self.fps), index, "scale")
        for name in ("hide", "fov", "roll", "color", "hotspot", "falloff", "morph"):
            track = kf.tracks.get(name)
            if track is not None and track.num_keys:
                node.extras[f"{name}_track"] = {"frames": track.frames.tolist(), "times": _times(track, self.fps).tolist(),
                                                "values": track.values.tolist(), "tcb": track.tcb.tolist(),
                                                "flags": track.flags, **({"names": track.names} if track.names else {})}
                if name == "hide":
                    node.extras["hide_times"] = _times(track, self.fps).tolist()
        for name, track in kf.tracks.items():
            if track.flags & REPEAT:
                self.anim.extras.setdefault("repeat", []).append({"node": node.name, "track": name})

    def node_name(self, kf: KfNode, seen: dict[str, int]) -> str:
        """Display name: dummies take their instance name; repeated mesh nodes ``name.instance`` or ``name_inst_<n>``."""
        if kf.kind in ("camera_target", "light_target"):
            return f"{kf.name}.Target"
        if kf.kind == "object" and kf.name == "$$$DUMMY":
            return kf.instance or kf.name
        count = seen.get(kf.name, 0)
        seen[kf.name] = count + 1
        if count == 0:
            return kf.name
        return f"{kf.name}.{kf.instance}" if kf.instance else f"{kf.name}_inst_{count + 1}"

    def from_keyframer(self, kf: Keyframer) -> dict[int, tuple[Node, Node | None, str]]:
        """Nodes for every keyframer node but ambient ones; returns the aimed nodes (camera / spot -> target)."""
        kept = [n for n in kf.nodes if n.kind != "ambient"]
        for n in kf.nodes:
            if n.kind == "ambient" and "color" in n.tracks:
                self.scene.extras["ambient_track"] = n.tracks["color"].values.tolist()
        parents = resolve_parents(kept, self.warnings, self.path)
        seen: dict[str, int] = {}
        first = len(self.scene.nodes)
        for kfn in kept:
            extras = {"kind": f"3ds_{kfn.kind}", "node_id": kfn.node_id, "pivot": kfn.pivot.tolist(),
                      "flags": [kfn.flags1, kfn.flags2]}
            if kfn.instance is not None:
                extras["instance_name"] = kfn.instance
            if kfn.kind == "object" and kfn.name == "$$$DUMMY":
                extras["kind"] = "3ds_dummy"
            if kfn.bbox is not None:
                extras["bbox"] = [kfn.bbox[0].tolist(), kfn.bbox[1].tolist()]
            self.add_node(Node(name=self.node_name(kfn, seen), extras=extras))
        for i, (kfn, p) in enumerate(zip(kept, parents, strict=True)):
            index = first + i
            self.scene.nodes[index].parent = 0 if p < 0 else first + p
            self.apply_tracks(index, kfn)
            self.static_defaults(index, kfn)
        self.check_instances(kept)
        for i, kfn in enumerate(kept):
            if kfn.kind == "object" and kfn.name in self.objects:
                mirror = self.mirror_missing(first + i, kfn.name)
                self.attach_meshes(first + i, kfn.name, kfn.pivot, mirror_x=mirror)
        return self.aim_pairs(kept, first)

    def check_instances(self, kept: list[KfNode]) -> None:
        """FormatError when the objects' copies at the nodes' distinct pivots hold more vertices than
        ``INSTANCE_BASE`` + ``INSTANCE_FACTOR`` x the stored ones (mirrored copies can at most double them)."""
        allowed = INSTANCE_BASE + INSTANCE_FACTOR * sum(o.vertices.shape[0] for o in self.editor.objects)
        pivots: set[tuple[Any, ...]] = set()
        total = 0
        for kfn in kept:
            obj = self.objects.get(kfn.name) if kfn.kind == "object" else None
            key = (kfn.name, *_rounded(kfn.pivot))
            if obj is None or key in pivots:
                continue
            pivots.add(key)
            total += obj.vertices.shape[0]
            if total > allowed:
                raise FormatError(f"keyframer node {kfn.name!r} (id {kfn.node_id}): the objects at {len(pivots)} "
                                  f"distinct pivots need more than {allowed} vertices, {INSTANCE_FACTOR} x the "
                                  f"file's plus {INSTANCE_BASE}", self.path, offset=kfn.offset)

    def mirror_missing(self, index: int, obj_name: str) -> bool:
        """True when the mesh matrix mirrors (det < 0) but the node chain's rest scales do not: then the
        keyframer lacks the mirror and local X is flipped (assimp's rule), so that the rest pose still puts
        every vertex where the file stored it."""
        if np.linalg.det(self.objects[obj_name].matrix[:3, :3]) >= 0:
            return False
        sign = self.chain_sign(index)
        if sign > 0:
            self.warnings.append(f"object {obj_name!r}: mirrored mesh matrix, local X flipped")
        return sign > 0

    def chain_sign(self, index: int) -> float:
        """Sign of the product of the rest scales from ``index`` up to (not including) the root node 0.

        Each node's sign is kept once known, so asking for every node of a deep
        chain costs the chain's length, not its square.
        """
        path, i = [], index
        while i > 0 and i not in self.signs:
            path.append(i)
            i = self.scene.nodes[i].parent
        sign = self.signs.get(i, 1.0)
        for j in reversed(path):
            sign *= float(np.sign(np.prod(self.scene.nodes[j].scale)) or 1.0)
            self.signs[j] = sign
        return sign

    def static_defaults(self, index: int, kfn: KfNode) -> None:
        """Camera / light nodes without a position key take the editor chunk's position."""
        node = self.scene.nodes[index]
        has_pos = "position" in kfn.tracks and kfn.tracks["position"].num_keys
        cam, light = self.cameras.get(kfn.name), self.lights.get(kfn.name)
        if kfn.kind == "camera" and cam is not None:
            node.extras.update(lens=cam.lens, fov_deg=cam.fov_deg, roll_deg=cam.roll_deg, ranges=cam.ranges)
            node.translation = node.translation if has_pos else cam.position
        elif kfn.kind == "camera_target" and cam is not None and not has_pos:
            node.translation = cam.target
        elif kfn.kind in ("light", "spotlight") and light is not None:
            node.translation = node.translation if has_pos else light.position
            node.extras.update(color=None if light.color is None else light.color.tolist(),
                               hotspot_deg=light.hotspot_deg, falloff_deg=light.falloff_deg)
        elif kfn.kind == "light_target" and light is not None and light.spot_target is not None and not has_pos:
            node.translation = light.spot_target

    def aim_pairs(self, kept: list[KfNode], first: int) -> dict[int, tuple[Node, Node | None, str]]:
        """Aimed node -> (node, its target node or None, name) matched by kind and name."""
        out: dict[int, tuple[Node, Node | None, str]] = {}
        targets: dict[tuple[str, str], int] = {}
        for j, t in enumerate(kept):
            targets.setdefault((t.kind, t.name), first + j)
        for i, kfn in enumerate(kept):
            if kfn.kind not in AIMED:
                continue
            target = targets.get((AIMED[kfn.kind], kfn.name))
            out[first + i] = (self.scene.nodes[first + i], None if target is None else self.scene.nodes[target], kfn.name)
            self.scene.nodes[first + i].extras["roll"] = kfn.tracks.get("roll")
        return out

    def unreferenced(self) -> dict[int, tuple[Node, Node | None, str]]:
        """Nodes for objects, cameras and lights no keyframer node names (all of them without a keyframer)."""
        aimed: dict[int, tuple[Node, Node | None, str]] = {}
        taken = {n.name for n in self.scene.nodes}
        for obj in self.editor.objects:
            if obj.name not in self.used_objects:
                index = self.add_node(Node(name=obj.name, parent=0, extras={"kind": "3ds_object", "no_keyframer_node": True}))
                self.attach_meshes(index, obj.name, _NO_PIVOT, world_space=True)
        for cam in self.editor.cameras:
            if cam.name not in taken:
                node = Node(name=cam.name, parent=0, translation=cam.position,
                            extras={"kind": "3ds_camera", "lens": cam.lens, "fov_deg": cam.fov_deg,
                                    "roll_deg": cam.roll_deg, "ranges": cam.ranges})
                target = Node(name=f"{cam.name}.Target", parent=0, translation=cam.target, extras={"kind": "3ds_camera_target"})
                aimed[self.add_node(node)] = (node, target, cam.name)
                self.add_node(target)
        for light in self.editor.lights:
            if light.name not in taken:
                node = Node(name=light.name, parent=0, translation=light.position, extras={"kind": "3ds_light"})
                self.add_node(node)
        return aimed


def frame_grid(kf: Keyframer | None, limit: int = MAX_BAKED_FRAMES) -> np.ndarray:
    """Integer frames at which look-at orientations are baked: every frame from the first key to the last
    (key frames plus an even spread of ``limit`` when there are more)."""
    keys = [t.frames for n in (kf.nodes if kf else []) for t in n.tracks.values() if t.num_keys]
    if not keys:
        return np.zeros(1)
    allk = np.unique(np.concatenate(keys))
    lo, hi = int(allk[0]), int(allk[-1])
    if hi - lo + 1 <= limit:
        return np.arange(lo, hi + 1, dtype=np.float64)
    return np.unique(np.concatenate([allk, np.linspace(lo, hi, limit)])).astype(np.float64)


def _roll_degrees(node: Node, times: np.ndarray, fps: float) -> np.ndarray:
    track = node.extras.pop("roll", None)
    if isinstance(track, Track) and track.num_keys > 1:
        from animkit.anim.sampling import sample

        return sample(track_sampler(track, "roll", fps), times)[:, 0]
    if isinstance(track, Track) and track.num_keys == 1:
        return np.full(times.shape, track.values[0, 0])
    return np.full(times.shape, float(node.extras.get("roll_deg", 0.0) or 0.0))


def _aim_plan(scene: Scene, anim: Animation, nodes: list[int]) -> tuple[Any, dict[int, int]]:
    """A PosePlan of only ``nodes``, node 0 and their ancestors (the rest of the scene cannot move them),
    and the map from Scene node index to the plan's."""
    from animkit.anim.pose import PosePlan

    keep = {0}
    for i in nodes:
        while i >= 0 and i not in keep:
            keep.add(i)
            i = scene.nodes[i].parent
    order = sorted(keep)  # parents come before children in the Scene, so also in the sub-scene
    new = {old: k for k, old in enumerate(order)}
    sub = Scene(nodes=[replace(scene.nodes[i], parent=new.get(scene.nodes[i].parent, -1), mesh=None, skin=None)
                       for i in order])
    channels = [Channel(c.sampler, new[c.node], c.path) for c in anim.channels if c.node in new and c.path != "weights"]
    return PosePlan(sub, Animation(anim.name, anim.samplers, channels) if channels else None), new


def bake_aims(scene: Scene, anim: Animation, aimed: dict[int, tuple[Node, Node | None, str]],
              kf: Keyframer | None, fps: float) -> None:
    """Orient every camera / spotlight towards its target at the ``frame_grid``; a LINEAR rotation channel when
    it moves.  World matrices are computed for the nodes that place the aims only, at most ``AIM_BUDGET``
    node-frames in all and ``AIM_CHUNK`` at a time, whatever frame numbers and node counts the file gives."""
    index = {id(n): i for i, n in enumerate(scene.nodes)}
    pairs = [(node, index[id(node)], index[id(target)]) for node, target, _name in aimed.values() if target is not None]
    if not pairs:
        return
    plan, new = _aim_plan(scene, anim, [j for _, i, t in pairs for j in (i, t)])
    times = frame_grid(kf, max(1, min(MAX_BAKED_FRAMES, AIM_BUDGET // plan.num_nodes))) / fps
    rolls = np.stack([_roll_degrees(node, times, fps) for node, _, _ in pairs], axis=1)  # (T, P)
    me, them, up = (np.array([new[j] for j in js]) for js in zip(*[(i, t, n.parent) for n, i, t in pairs], strict=True))
    q = np.empty((times.shape[0], len(pairs), 4))
    still = np.ones(len(pairs), bool)
    step = max(1, AIM_CHUNK // plan.num_nodes)
    for s in range(0, times.shape[0], step):
        world = plan.world(plan.sample(times[s:s + step]))
        rel = np.linalg.inv(world[:, :1]) @ world  # relative to the Z-up root
        pos, tgt = rel[:, me][..., :3, 3], rel[:, them][..., :3, 3]  # (t, P, 3)
        still &= np.isclose(pos, tgt).all(axis=(0, 2))
        basis = rel[:, up, :3, :3]
        basis = basis / np.maximum(np.linalg.norm(basis, axis=-2, keepdims=True), 1e-300)
        q[s:s + step] = matrix3_to_quat(np.swapaxes(basis, -1, -2) @ aim_rotation(pos, tgt, rolls[s:s + step]))
    q = np.swapaxes(q, 0, 1)
    for k, (node, i, t) in enumerate(pairs):
        if still[k]:
            continue
        flips = np.concatenate([[1.0], np.cumprod(np.where(np.sum(q[k, 1:] * q[k, :-1], axis=1) < 0, -1.0, 1.0))])
        qk = q[k] * flips[:, None]
        node.rotation = qk[0]
        node.extras["target_node"] = t
        if qk.shape[0] > 1 and np.max(np.ptp(qk, axis=0)) > 1e-9:
            anim.samplers.append(Sampler(times, qk, "LINEAR"))
            anim.channels.append(Channel(len(anim.samplers) - 1, i, "rotation"))
            node.extras["aim_baked_per_frame"] = True


def check_finite(scene: Scene, path: SourcePath) -> None:
    """Non-finite or degenerate numbers from the file are a FormatError, not a later ValidationError."""
    from animkit.scene.validate import validate

    findings = validate(scene, raise_errors=False)
    if findings:
        raise FormatError(f"the file's data breaks scene invariants: {findings[0]}"
                          + (f" (and {len(findings) - 1} more)" if len(findings) > 1 else ""), path)


def to_scene(editor: EditorData, kf: Keyframer | None, fps: float = DEFAULT_FPS, folder: Path | None = None,
             path: SourcePath = None) -> Scene:
    """The Scene for one .3ds file (see the module docstring for the rules)."""
    from animkit.errors import ValidationError
    from animkit.scene.normalize import sort_nodes

    if not (fps > 0 and np.isfinite(fps)):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    b = Builder(editor, fps, folder, path)
    aimed = b.from_keyframer(kf) if kf is not None and kf.nodes else {}
    aimed.update(b.unreferenced())
    scene = b.scene
    scene.meshes = with_normals(scene.meshes, b.objects, path)
    scene.animations = [b.anim]
    try:
        sort_nodes(scene)
    except ValidationError as exc:  # a malformed hierarchy
        raise FormatError(f"node hierarchy: {exc}", path) from exc
    check_finite(scene, path)
    bake_aims(scene, b.anim, aimed, kf, fps)
    for node in scene.nodes:
        node.extras.pop("roll", None)
    if not b.anim.channels:
        scene.animations = []
    b.anim.extras.update(fps=fps, frame_grid="integer frames / fps")
    if kf is not None:
        b.anim.name = kf.scene_name or b.anim.name
        b.anim.extras.update(num_frames=kf.num_frames, segment=kf.segment, current_frame=kf.current_frame)
    scene.extras["warnings"] = b.warnings
    scene.source = describe_3ds(scene, editor, kf, fps, path)
    if any(target is not None for _, target, _ in aimed.values()):  # bake_aims added keys: check them too
        check_finite(scene, path)
    return scene


def describe_3ds(scene: Scene, editor: EditorData, kf: Keyframer | None, fps: float,
                 path: SourcePath = None) -> TDSReport:
    """Format facts for ``animkit info`` (``scene.source``)."""
    def rounded(value: float | None) -> float | None:  # float32 in the file: 53.33333206176758 is 53.3333
        return None if value is None else round(float(value), 4)

    def name(index: int | None) -> str | None:
        return None if index is None else scene.nodes[index].name

    cams = [TDSCamera(n.name, rounded(n.extras.get("lens")), rounded(n.extras.get("fov_deg")),
                      name(n.extras.get("target_node")))
            for n in scene.nodes if n.extras.get("kind") == "3ds_camera"]
    lights = [TDSLight(n.name, n.extras["kind"][4:]) for n in scene.nodes
              if n.extras.get("kind") in ("3ds_light", "3ds_spotlight")]
    return TDSReport(file="" if path is None else str(path), fps=fps, master_scale=editor.master_scale,
                     objects=len(editor.objects), keyframer_nodes=0 if kf is None else len(kf.nodes),
                     frames=None if kf is None else kf.num_frames,
                     segment=None if kf is None or kf.segment is None else f"{kf.segment[0]}..{kf.segment[1]}",
                     cameras=cams, lights=lights)
