"""Offline Scene -> Scene operations.  Each is called explicitly and says what it drops."""

from animkit.ops.bake import BakedFrames, bake, bake_frames, frame_times, sample_instances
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
    "apply_auto_weights",
    "auto_weights",
    "bake",
    "bake_frames",
    "bone_radii",
    "bone_segments",
    "frame_times",
    "sample_instances",
    "segment_distances",
    "top_k_weights",
]
