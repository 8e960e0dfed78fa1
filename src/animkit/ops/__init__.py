"""Offline Scene -> Scene operations.  Each is called explicitly and says what it drops."""

from animkit.ops.bake import BakedFrames, bake, bake_frames, frame_times, sample_instances
from animkit.ops.compress import ClipReport, compress_animations, compress_clip
from animkit.ops.humanoid import auto_joint_map, humanoid_roles
from animkit.ops.normals import SmoothingCostError, compute_normals
from animkit.ops.reduce import ReductionReport, reduce_animation, reduce_sampler
from animkit.ops.retarget import retarget
from animkit.ops.slice import SliceReport, slice_limb
from animkit.ops.weights import (
    apply_auto_weights,
    auto_weights,
    bone_radii,
    bone_segments,
    segment_distances,
    top_k_weights,
)

__all__ = [
    "BakedFrames",
    "ClipReport",
    "ReductionReport",
    "SliceReport",
    "SmoothingCostError",
    "apply_auto_weights",
    "auto_joint_map",
    "auto_weights",
    "bake",
    "bake_frames",
    "bone_radii",
    "bone_segments",
    "compress_animations",
    "compress_clip",
    "compute_normals",
    "frame_times",
    "humanoid_roles",
    "reduce_animation",
    "reduce_sampler",
    "retarget",
    "sample_instances",
    "segment_distances",
    "slice_limb",
    "top_k_weights",
]
