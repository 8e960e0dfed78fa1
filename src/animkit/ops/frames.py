"""Explicit (vertex) animation compressed: stored frames that lerp reproduces are dropped.

A vertex-animated clip (MD2 / MD3 frames, a baked skeletal clip) is a one-hot
``weights`` sampler over a mesh whose morph targets are the stored frames: key
k shows frame ``frames[k]``, LINEAR lerps the two frames in play (STEP holds
one).  ``compress_frames`` drops the keys whose frame the lerp of the kept
neighbours reproduces within ``max_error`` at every vertex, in object space (the
vertex displacement times the largest stretch of the mesh node's world matrix),
with Ramer-Douglas-Peucker over keys (``reduce.keep_by_error``); a frame no clip
still shows is removed from the mesh (targets, normals and names), and the
clips' frame indices are renumbered.  Checking at the original key times is
enough for LINEAR: between two original keys both the original and the
approximation are linear in time, so their difference is largest at a key.

The memory the study worries about is measured before and after: bytes of the
stored frames (float32 positions and normals of every morph target).

``compress_scene`` applies this and ``compress.compress_clip`` (skeletal
clips) to a whole Scene.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace
from typing import Any, cast

import numpy as np

from animkit.anim.pose import PosePlan
from animkit.ops.pose_error import ERROR_FRACTION, skeleton_size
from animkit.ops.reduce import keep_by_error, segment_alpha
from animkit.scene.model import Animation, Mesh, Sampler, Scene


@dataclass
class FrameReport:
    """One morphing mesh: stored frames and their bytes (float32 positions + normals) before and after.

    max_error : the largest vertex displacement (scene units) at any original key
    of any clip showing the mesh.
    """

    mesh: str
    frames_before: int
    frames_after: int
    bytes_before: int
    bytes_after: int
    bound: float
    max_error: float = 0.0

    @property
    def ratio(self) -> float:
        return self.bytes_before / max(self.bytes_after, 1)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__, ratio=self.ratio)


@dataclass
class SceneReport:
    """``compress_scene``'s reports: one ClipReport per skeletal clip, one FrameReport per morphing mesh."""

    clips: list[Any] = field(default_factory=list)  # compress.ClipReport
    frames: list[FrameReport] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"clips": [c.as_dict() for c in self.clips], "frames": [f.as_dict() for f in self.frames]}


def _frame_bytes(mesh: Mesh) -> int:
    return int(sum(a.nbytes for a in (mesh.morph_targets, mesh.morph_normals) if a is not None))


def _stretch(scene: Scene, nodes: list[int]) -> float:
    """Largest singular value of the nodes' rest world matrices (a local displacement's worst growth)."""
    plan = PosePlan(scene, None)
    world = plan.world(plan.sample(0.0))
    return float(max(np.linalg.svd(world[n, :3, :3], compute_uv=False)[0] for n in nodes))


def frame_errors(frames_pos: list[np.ndarray], frames: np.ndarray, times: np.ndarray, left: np.ndarray,
                 right: np.ndarray, step: bool) -> np.ndarray:
    """(K,) largest vertex distance of every key's frame from its rebuild out of keys ``left`` / ``right``.

    frames_pos : (M, V, 3) float32 absolute frame positions per driven mesh (already scaled to object space).
    """
    alpha = np.zeros(times.shape[0]) if step else segment_alpha(times, left, right)
    worst = np.zeros(times.shape[0])
    for pos in frames_pos:
        a, b, k = pos[frames[left]], pos[frames[right]], pos[frames]
        approx = a + (b - a) * alpha[:, None, None].astype(np.float32)
        worst = np.maximum(worst, np.linalg.norm(approx - k, axis=-1).max(axis=1, initial=0.0))
    return worst


def _drivers(scene: Scene) -> dict[int, list[tuple[int, int]]]:
    """mesh index -> [(animation, sampler)] of the one-hot weights samplers that drive it."""
    out: dict[int, list[tuple[int, int]]] = {}
    for a, anim in enumerate(scene.animations):
        for ch in anim.channels:
            node = scene.nodes[ch.node]
            smp = anim.samplers[ch.sampler]
            if ch.path == "weights" and node.mesh is not None and smp.frames is not None:
                out.setdefault(node.mesh, [])
                if (a, ch.sampler) not in out[node.mesh]:
                    out[node.mesh].append((a, ch.sampler))
    return out


def _groups(scene: Scene, drivers: dict[int, list[tuple[int, int]]]) -> list[list[int]]:
    """Meshes joined (transitively) by a sampler they share: their frames are kept or dropped together."""
    owner = {m: m for m in drivers}

    def root(m: int) -> int:
        while owner[m] != m:
            m = owner[m]
        return m

    by_sampler: dict[tuple[int, int], int] = {}
    for mesh, samplers in drivers.items():
        for key in samplers:
            if key in by_sampler:
                owner[root(mesh)] = root(by_sampler[key])
            else:
                by_sampler[key] = mesh
    groups: dict[int, list[int]] = {}
    for mesh in sorted(drivers):
        groups.setdefault(root(mesh), []).append(mesh)
    return list(groups.values())


def _neighbours(mask: np.ndarray, step: bool) -> tuple[np.ndarray, np.ndarray]:
    """(K,) the kept keys around every key (STEP: the held key on both sides)."""
    kept = np.flatnonzero(mask)
    k = mask.shape[0]
    if step or len(kept) < 2:
        left = kept[np.searchsorted(kept, np.arange(k), side="right") - 1]
        return left, left
    seg = np.clip(np.searchsorted(kept, np.arange(k), side="right") - 1, 0, len(kept) - 2)
    return kept[seg], kept[seg + 1]


def _positions(scene: Scene, anim: Animation, s: int, meshes: list[int]) -> list[np.ndarray]:
    """(M, V, 3) frame positions of every mesh sampler ``s`` drives, scaled by its nodes' stretch."""
    out = []
    for m in meshes:
        nodes = [c.node for c in anim.channels if c.sampler == s and c.path == "weights" and scene.nodes[c.node].mesh == m]
        if nodes:
            mesh = scene.meshes[m]
            out.append((mesh.positions[None] + mesh.morph_targets) * np.float32(_stretch(scene, nodes)))
    return out


KeptFrames = dict[tuple[int, int], tuple[np.ndarray, float]]
"""Per (animation, sampler): the frames' key mask and the error measured with it."""


def _keep_frames(scene: Scene, group: list[int], samplers: list[tuple[int, int]], bound: float) -> KeptFrames:
    """Per sampler of the group: (key mask, measured error) within ``bound``."""
    out: KeptFrames = {}
    for a, s in samplers:
        anim = scene.animations[a]
        smp = anim.samplers[s]
        pos = _positions(scene, anim, s, group)
        step = smp.interpolation == "STEP"

        def errors(left: np.ndarray, right: np.ndarray, st: bool, smp: Sampler = smp, pos: list[np.ndarray] = pos) -> np.ndarray:
            assert smp.frames is not None  # a driver is one-hot
            return frame_errors(pos, smp.frames, smp.times, left, right, st)

        mask = keep_by_error(smp.num_keys, errors, bound, step) if smp.num_keys > 2 else np.ones(smp.num_keys, bool)
        left, right = _neighbours(mask, step)
        out[(a, s)] = (mask, float(errors(left, right, step).max(initial=0.0)))
    return out


def _subset_mesh(mesh: Mesh, needed: np.ndarray) -> Mesh:
    """``mesh`` keeping only the morph targets ``needed`` (a sorted index array), names and extras with them."""
    extras = dict(mesh.extras)
    for key in ("baked_times", "default_weights"):
        value = extras.get(key)
        if value is not None and len(value) == mesh.num_morph_targets:
            extras[key] = np.asarray(value)[needed]
    names = [mesh.target_names[i] for i in needed] if len(mesh.target_names) == mesh.num_morph_targets else []
    assert mesh.morph_targets is not None  # a driven mesh has targets
    return replace(mesh, morph_targets=mesh.morph_targets[needed],
                   morph_normals=None if mesh.morph_normals is None else mesh.morph_normals[needed],
                   target_names=names, extras=extras)


def compress_frames(scene: Scene, max_error: float | None = None) -> tuple[Scene, list[FrameReport]]:
    """A copy of ``scene`` whose vertex animation keeps only the frames lerp needs (see the module docstring).

    max_error : scene units (default 0.03 % of ``pose_error.skeleton_size``, which
    counts mesh vertices).  Meshes that share a sampler with meshes of another
    frame count are left as they are.
    """
    bound = ERROR_FRACTION * skeleton_size(scene, scene.animation()) if max_error is None else float(max_error)
    drivers = _drivers(scene)
    out = replace(scene, meshes=list(scene.meshes), animations=[copy.copy(a) for a in scene.animations],
                  runtime_cache={})
    for anim in out.animations:
        anim.samplers = list(anim.samplers)
    reports = []
    for group in _groups(scene, drivers):
        counts = {scene.meshes[m].num_morph_targets for m in group}
        samplers = sorted({key for m in group for key in drivers[m]})
        if len(counts) != 1 or any(scene.animations[a].samplers[s].num_targets not in counts for a, s in samplers):
            continue
        kept = _keep_frames(scene, group, samplers, bound)
        needed = np.unique(np.concatenate([cast(np.ndarray, scene.animations[a].samplers[s].frames)[kept[(a, s)][0]]
                                           for a, s in samplers]))  # drivers are one-hot: they have frames
        remap = np.full(counts.pop(), -1, dtype=np.int64)
        remap[needed] = np.arange(needed.size)
        for (a, s), (mask, _) in kept.items():
            smp = scene.animations[a].samplers[s]
            assert smp.frames is not None  # a driver is one-hot
            out.animations[a].samplers[s] = Sampler.one_hot(smp.times[mask], remap[smp.frames[mask]], needed.size,
                                                            smp.interpolation)
        error = max(e for _, e in kept.values())
        for m in group:
            mesh = scene.meshes[m]
            out.meshes[m] = _subset_mesh(mesh, needed)
            reports.append(FrameReport(mesh.name or f"mesh {m}", mesh.num_morph_targets, int(needed.size),
                                       _frame_bytes(mesh), _frame_bytes(out.meshes[m]), bound, error))
    return out, reports


def compress_scene(scene: Scene, max_error: float | None = None, **options: Any) -> tuple[Scene, SceneReport]:
    """Every skeletal clip (``compress.compress_clip``) and every frame set (``compress_frames``) of ``scene``.

    max_error : scene units, one bound for both (default 0.03 % of
    ``skeleton_size``); options go to ``compress_clip`` (shell_distance,
    quantize, refine, optimal, mesh).
    """
    from animkit.ops.compress import compress_animations

    bound = ERROR_FRACTION * skeleton_size(scene, scene.animation()) if max_error is None else float(max_error)
    skeletal, clips = compress_animations(scene, bound, **options)
    explicit, frames = compress_frames(skeletal, bound)
    return explicit, SceneReport(clips, frames)
