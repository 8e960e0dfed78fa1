"""Conventions and pieces every Quake reader shares: axes, clips as frame ranges, one-hot frame
samplers (vertex animation as morph weights), headers, and the study's memory comparison
(file frames / float32 frames / skeleton).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.binary import read_array
from animkit.scene.model import Animation, Interpolation, Sampler

# -- conventions ---------------------------------------------------------------------------------

#: xyzw root rotation from Quake's model space (Z up, facing +X, left +Y) to glTF's
#: convention (Y up, facing +Z, left +X): -90 degrees about X (assimp's root turn, y' = z),
#: then -90 degrees about Y so the character faces +Z like every glTF asset.
QUAKE_TO_GLTF = np.array([-0.5, -0.5, -0.5, 0.5])

#: image extensions tried, in order, when a texture name's own file is missing (ioq3 R_FindImageFile).
IMAGE_EXTENSIONS = (".tga", ".jpg", ".jpeg", ".png", ".pcx", ".bmp")

#: joints assumed for the "same motion as a skeleton" figure of the memory comparison.
SKELETON_JOINTS = 20


@dataclass(frozen=True)
class Clip:
    """A named run of model frames played at a fixed rate.

    first : first model frame; count : frames (> 0); loop : frames at the end that
    loop (0 = play once, hold the last); frame_s : seconds per frame; reversed :
    played last to first (Quake 3 negative numFrames).
    """

    name: str
    first: int
    count: int
    loop: int = 0
    frame_s: float = 0.1
    reversed: bool = False
    fps: float = 10.0

    def keys(self) -> tuple[np.ndarray, np.ndarray]:
        """times (K,) seconds and model frames (K,) int64 of the clip as played.

        A looping clip gets one more key, one frame after the last, holding the
        frame the loop returns to, so keyframe lerp blends across the wrap.
        """
        steps = np.arange(self.count + (1 if self.loop > 0 else 0), dtype=np.int64)
        n = steps.copy()
        if self.loop > 0:
            n[-1] = self.count - self.loop
        frames = self.first + (self.count - 1 - n if self.reversed else n)
        return steps.astype(np.float64) * self.frame_s, frames

    def info(self) -> dict[str, Any]:
        """A row of the ``clips`` table shown by ``animkit info``."""
        return {"name": self.name, "first": self.first, "last": self.first + self.count - 1,
                "frames": self.count, "loop": self.loop, "fps": self.fps,
                "reversed": self.reversed, "duration_s": round(self.duration, 6)}

    @property
    def duration(self) -> float:
        """Seconds of the last key, ``keys()[0][-1]`` (= Animation.duration), without building the keys."""
        return float(self.count - 1 + (1 if self.loop > 0 else 0)) * self.frame_s


def weights_sampler(clip: Clip, num_targets: int, interpolation: str,
                    keys: tuple[np.ndarray, np.ndarray] | None = None) -> Sampler:
    """The one-hot ``weights`` sampler playing ``clip`` over a mesh whose targets are its frames.

    Stored compact (``Sampler.one_hot``: the (K,) model frames, no (K, M) matrix).
    STEP gives frame animation (a stored frame exactly), LINEAR keyframe lerp.
    ``keys``: ``clip.keys()`` when the caller has them already (the sampler keeps the times array).
    """
    times, frames = clip.keys() if keys is None else keys
    return Sampler.one_hot(times, frames, num_targets, cast(Interpolation, interpolation))  # Sampler checks it


def weights_samplers(clips: list[Clip], num_targets: int, interpolation: str) -> list[Sampler]:
    """``[weights_sampler(c, num_targets, interpolation) for c in clips]``, the keys of all clips made at once.

    Each sampler's times and frames are views of one (sum K,) block, equal to ``clip.keys()`` element for element
    (the same integer steps times the same ``frame_s``).
    """
    if not clips:
        return []
    count, loop, first, reverse = np.array([(c.count, c.loop, c.first, c.reversed) for c in clips], np.int64).T
    keys = count + (loop > 0)  # a looping clip's extra key returns to its loop frame
    ends = np.cumsum(keys)
    starts = ends - keys
    steps = np.arange(ends[-1]) - np.repeat(starts, keys)
    n = steps.copy()
    n[ends[loop > 0] - 1] = (count - loop)[loop > 0]
    frames = (np.repeat(first, keys) + np.where(np.repeat(reverse, keys) != 0, np.repeat(count - 1, keys) - n, n))
    frames = frames.astype(np.int32)
    times = steps.astype(np.float64) * np.repeat(np.array([c.frame_s for c in clips], np.float64), keys)
    cuts = list(zip(starts.tolist(), ends.tolist(), strict=True))
    return Sampler.one_hot_many([times[a:b] for a, b in cuts], [frames[a:b] for a, b in cuts], num_targets,
                                cast(Interpolation, interpolation))


def read_header(data: bytes, magic: bytes, header: np.dtype, what: str, path: SourcePath = None) -> np.void:
    """The fixed header record of an MD2/MD3 file, after the empty-file and magic checks."""
    if not data:
        raise FormatError("the file is empty", path, offset=0)
    if data[:4] != magic:
        raise FormatError(f"not an {what} file (magic {bytes(data[:4])!r}, expected {magic!r})", path, offset=0)
    record: np.void = read_array(data, 0, header, 1, f"{what} header", path)[0]
    return record


# -- the study's memory comparison ---------------------------------------------------------------


def memory_comparison(file_frame_bytes: int, num_frames: int, render_vertices: int,
                      joints: int = SKELETON_JOINTS) -> dict[str, Any]:
    """Bytes of the same motion three ways (the explicit-vs-skeletal study).

    file_frame_bytes : the file's own packed frames; float32 frames : positions
    and normals of every render vertex in every frame, (F, V, 6) float32; as a
    skeleton : one rotation (4 floats) and translation (3 floats) key per joint
    per frame, plus the binding (4 influences per vertex: float32 weight and
    uint16 index) and a 4x4 float32 inverse bind matrix per joint.
    """
    float_frames = num_frames * render_vertices * 6 * 4
    keys = num_frames * joints * 7 * 4
    binding = render_vertices * 4 * (4 + 2) + joints * 64
    return {
        "frames": num_frames,
        "render_vertices": render_vertices,
        "file_frames_bytes": int(file_frame_bytes),
        "float32_frames_bytes": int(float_frames),
        "skeleton_joints_assumed": joints,
        "skeleton_bytes": int(keys + binding),
        "float32_vs_file": round(float_frames / max(file_frame_bytes, 1), 2),
        "float32_vs_skeleton": round(float_frames / max(keys + binding, 1), 2),
    }


def with_interpolation(animation: Animation, interpolation: str) -> Animation:
    """A copy of ``animation`` whose samplers use ``interpolation`` (STEP = frame animation, LINEAR = lerp).

    Key times, values and frames are shared with the original (data is shared, not copied).
    """
    samplers = [s.with_interpolation(cast(Interpolation, interpolation)) for s in animation.samplers]
    return Animation(animation.name, samplers, list(animation.channels), dict(animation.extras))
