"""Local TRS of every node at a time, batched over many times at once.

``PosePlan`` resolves a (scene, animation) pair once — parents, depth levels,
rest transforms, channels by path — so that one clip can drive any number of
characters: ``plan.sample(times)`` with ``times`` of shape (T,) returns arrays
of shape (T, N, ...) without a Python loop per character or per channel (channels
of one kind are sampled together, animkit.anim.grouped).  ``plan.world_batch(times)`` and ``plan.palettes(times,
skin)`` go further for crowds: the clip's keys are packed once into flat arrays
and one compiled kernel (animkit.anim.kernels) samples, poses and skins the
palettes of every character, on several threads; without the compiled extension
they run the NumPy path above, with the same numbers.  ``animkit.anim.player``
binds all of this once for a character that plays every frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from animkit.anim import kernels
from animkit.anim.grouped import TrackGroup, group_channels
from animkit.anim.hierarchy import depth_levels, world_matrices
from animkit.anim.sampling import sample
from animkit.anim.skinning import skin_palette
from animkit.scene.model import Animation, ChannelPath, Sampler, Scene, Skin
from animkit.scene.transforms import compose


@dataclass
class Pose:
    """Local transforms of all N nodes, with optional leading batch axes.

    translation : (..., N, 3); rotation : (..., N, 4) xyzw; scale : (..., N, 3);
    weights : node index -> (..., M) morph weights of that node's mesh.
    """

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray
    weights: dict[int, np.ndarray] = field(default_factory=dict)

    def local_matrices(self) -> np.ndarray:
        """(..., N, 4, 4) T @ R @ S."""
        return compose(self.translation, self.rotation, self.scale)


class PosePlan:
    """Everything about (scene, animation) that does not change per frame."""

    def __init__(self, scene: Scene, animation: Animation | None) -> None:
        self.scene = scene
        self.animation = animation
        self.parents = scene.parents
        self.levels = depth_levels(self.parents)
        self.rest_t, self.rest_r, self.rest_s = scene.rest_trs()
        self.channels = [] if animation is None else [
            (animation.samplers[ch.sampler], ch.node, ch.path) for ch in animation.channels
        ]
        self.default_weights: dict[int, np.ndarray] = {}
        for i, node in enumerate(scene.nodes):
            if node.mesh is not None and scene.meshes[node.mesh].num_morph_targets:
                mesh = scene.meshes[node.mesh]
                default = mesh.extras.get("default_weights")
                w = np.zeros(mesh.num_morph_targets) if default is None else np.asarray(default, np.float64)
                self.default_weights[i] = w

    @property
    def num_nodes(self) -> int:
        return int(self.parents.shape[0])

    def sample(self, t: np.ndarray | float) -> Pose:
        """Local pose at clip time(s) ``t`` (seconds): scalar -> (N, ...), (T,) -> (T, N, ...)."""
        times = np.asarray(t, dtype=np.float64)
        scalar = times.ndim == 0
        times = times.reshape(-1)
        batch = times.shape[0]
        tr = np.broadcast_to(self.rest_t, (batch,) + self.rest_t.shape).copy()
        rot = np.broadcast_to(self.rest_r, (batch,) + self.rest_r.shape).copy()
        sc = np.broadcast_to(self.rest_s, (batch,) + self.rest_s.shape).copy()
        weights = {i: np.broadcast_to(w, (batch,) + w.shape).copy() for i, w in self.default_weights.items()}
        target = {"translation": tr, "rotation": rot, "scale": sc}
        groups, rest = self.grouped
        for group, nodes, path in groups:
            target[path][:, nodes] = group.sample(times)
        for smp, node, path in rest:
            if path == "translation":
                tr[:, node] = sample(smp, times)
            elif path == "rotation":
                rot[:, node] = sample(smp, times, rotation=True)
            elif path == "scale":
                sc[:, node] = sample(smp, times)
            elif path == "weights" and node in weights:
                weights[node] = sample(smp, times)
        if scalar:
            return Pose(tr[0], rot[0], sc[0], {i: w[0] for i, w in weights.items()})
        return Pose(tr, rot, sc, weights)

    def sample_weights(self, t: float) -> dict[int, np.ndarray]:
        """Morph weights of every morphing node at clip time ``t``: node -> (M,) float64.

        Samples only the weights channels (the rest of the pose comes from ``world_batch``).
        """
        times = np.asarray([t], dtype=np.float64)
        weights = dict(self.default_weights)
        for smp, node, path in self.channels:
            if path == "weights" and node in weights:
                weights[node] = sample(smp, times)[0]
        return weights

    @cached_property
    def grouped(self) -> tuple[list[tuple[TrackGroup, np.ndarray, ChannelPath]], list[tuple[Sampler, int, ChannelPath]]]:
        """The clip's channels packed by kind for the NumPy path (see animkit.anim.grouped); built once."""
        return group_channels(self.channels)

    def world(self, pose: Pose) -> np.ndarray:
        """(..., N, 4, 4) world matrices of a pose."""
        return world_matrices(pose.local_matrices(), self.parents, self.levels)

    def packed(self) -> tuple[Any, ...] | None:
        """The clip's TRS keys packed into flat arrays for the compiled kernel (None: NumPy only).

        Packed on first use and kept: make a new PosePlan after editing the clip's keys.
        """
        return self._packed

    @cached_property
    def _packed(self) -> tuple[Any, ...] | None:
        return kernels.pack_clip(self.channels, (self.rest_t, self.rest_r, self.rest_s), self.parents)

    def world_batch(self, times: np.ndarray | float, out: np.ndarray | None = None, *, backend: str = "auto") -> np.ndarray:
        """World matrices of C characters, each at its own clip time: (C, N, 4, 4) float64.

        times : (C,) seconds (a scalar gives C = 1).  The compiled path samples,
        composes and walks the hierarchy in one threaded kernel over characters;
        the NumPy path is ``world(sample(times))`` (same numbers).
        """
        return self._batch(times, None, out, backend)

    def palettes(
        self, times: np.ndarray | float, skin: Skin | int = 0, out: np.ndarray | None = None, *, backend: str = "auto"
    ) -> np.ndarray:
        """Skin palettes of C characters: (C, J, 4, 4) float64, world[joints[j]] @ inverse_bind[j].

        times : (C,) clip seconds; ``skin`` is a Skin or an index into scene.skins.
        """
        skin = self.scene.skins[skin] if isinstance(skin, int | np.integer) else skin
        return self._batch(times, skin, out, backend)

    def _batch(self, times: np.ndarray | float, skin: Skin | None, out: np.ndarray | None, backend: str) -> np.ndarray:
        """world_batch (skin None) or palettes: the compiled kernel when selected and possible, else NumPy."""
        times = np.ascontiguousarray(np.asarray(times, dtype=np.float64).reshape(-1))
        rows = self.num_nodes if skin is None else skin.num_joints
        shape = (times.shape[0], rows, 4, 4)
        if out is not None and out.shape != shape:
            raise ValueError(f"out must have shape {shape}, got {out.shape}")
        compiled = kernels.select(backend)
        packed = None if compiled is None else self.packed()
        if compiled is None or packed is None or (out is not None and (out.dtype != np.float64
                                                                       or not out.flags.c_contiguous)):
            if skin is not None and skin.num_joints and not 0 <= skin.joints.min() <= skin.joints.max() < self.num_nodes:
                raise ValueError(f"palettes: skin joints must index the {self.num_nodes} nodes")
            world = self.world(self.sample(times))  # the NumPy path (it also reports invalid clips)
            result = world if skin is None else skin_palette(world, skin.joints, skin.inverse_bind)
            if out is None:
                return result
            out[...] = result
            return out
        result = out if out is not None else np.empty(shape)
        threads = compiled.threads_for(times.shape[0], compiled.PARALLEL_MIN_CHARACTERS)
        if skin is None:
            job = compiled.pose_job(packed, times, result, None, None, None, None, threads)
        else:  # the C side checks the joints against the nodes (ValueError naming it)
            joints = np.ascontiguousarray(skin.joints, dtype=np.int64)
            ibind = np.ascontiguousarray(skin.inverse_bind, dtype=np.float64)
            job = compiled.pose_job(packed, times, None, joints, ibind, None, result, threads)
        job.run(threads)
        return result


def sample_pose(scene: Scene, animation: Animation | None, t: np.ndarray | float) -> Pose:
    """Local pose of every node at clip time(s) ``t``; see ``PosePlan.sample``."""
    return PosePlan(scene, animation).sample(t)
