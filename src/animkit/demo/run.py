"""``animkit demo``: the demo character animated both ways the study compares.

skeletal (implicit): sample the clip and skin the mesh at every evaluated frame.
explicit: the same motion baked at ``fps`` into stored per-frame vertex positions,
played back by frame lerp (``animkit.ops.bake``).

The report gives the largest vertex distance between the two (at the baked frame
times, where they must agree to float32 rounding, and half-way between frames,
where frame lerp departs from the skeleton's slerp), the memory bytes of each
representation and the median CPU time per evaluated frame of each method.

Files written to ``out_dir`` (an existing file is never replaced unless
``force``): ``skeletal.npz`` (``times`` (T,) at the 60 Hz playback clock,
``positions`` (T, V, 3) float32, ``indices``), ``baked.npz`` (the stored frames:
``times`` (F,), ``positions`` / ``normals`` (F, V, 3) float32, their frame-lerp
playback ``play_times`` / ``play_positions``, ``indices``, ``uvs``, ``colors``) and
``report.json``; and ``skeletal_vs_baked.mp4`` when rendering is available
(``write_video``; skipped with ``video=False`` / ``--no-video``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from animkit.anim.evaluate import evaluate
from animkit.anim.pose import PosePlan
from animkit.compare import (
    conclusion,
    explicit_jobs,
    explicit_memory,
    median_times,
    skeletal_jobs,
    skeletal_memory,
)
from animkit.demo.character import build_character
from animkit.io.atomic import Outputs
from animkit.ops.bake import BakedFrames, bake, frame_times, sample_instances
from animkit.scene.model import Animation, Mesh, Scene

OUTPUTS = ("skeletal.npz", "baked.npz", "report.json")
VIDEO = "skeletal_vs_baked.mp4"
PLAYBACK_HZ = 60.0  # the display rate at which both methods are played, timed and written
TIMED_TIMES = 32  # clip times per timing pass (each timed ``repeats`` times)


def check_outputs(out_dir: Path, names: tuple[str, ...], force: bool) -> None:
    """Refuse (FileExistsError) when any output already exists and ``force`` is not set."""
    existing = [str(out_dir / n) for n in names if (out_dir / n).exists()]
    if existing and not force:
        raise FileExistsError(f"{', '.join(existing)} already exist; pass --force to overwrite")


def max_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Largest per-vertex Euclidean distance between two (..., V, 3) position arrays."""
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    return float(np.sqrt(np.max(np.einsum("...i,...i->...", d, d)))) if d.size else 0.0


def skeletal_positions(scene: Scene, anim: Animation, times: np.ndarray) -> np.ndarray:
    """(T, V, 3) float32 skinned positions of the first mesh instance at each time."""
    plan = PosePlan(scene, anim)
    return np.stack([evaluate(scene, anim, float(t), plan).meshes[0].positions for t in times])


def lerp_positions(frames: BakedFrames, times: np.ndarray) -> np.ndarray:
    """(T, V, 3) float32 frame-lerp playback of the stored frames at each time."""
    return np.stack([frames.at(float(t)) for t in times])


def baked_positions(baked: Scene, times: np.ndarray) -> np.ndarray:
    """(T, V, 3) float32 playback of the baked Scene through ``animkit.evaluate`` (weights + morph)."""
    anim = baked.animations[0]
    plan = PosePlan(baked, anim)
    return np.stack([evaluate(baked, anim, float(t), plan).meshes[0].positions for t in times])


def skeletal_at(scene: Scene, anim: Animation, *time_sets: np.ndarray) -> list[np.ndarray]:
    """Skeletal positions (T_i, V, 3) for each set of times, evaluating each distinct time once."""
    union = np.unique(np.concatenate([np.asarray(t, np.float64).reshape(-1) for t in time_sets]))
    positions = skeletal_positions(scene, anim, union)
    return [positions[np.searchsorted(union, t)] for t in time_sets]


def agreement(frames: BakedFrames, baked: Scene, skeletal_frames: np.ndarray, mid: np.ndarray,
              skeletal_mid: np.ndarray) -> dict[str, float]:
    """Largest vertex distances (metres) between skeletal and explicit playback.

    at_frames: a fresh skeletal evaluation vs the baked Scene at the frame times;
    between_frames: skeletal vs frame lerp at the times ``mid`` half-way between
    frames (the worst case of lerp against slerp); baked_scene_vs_frame_lerp:
    the two explicit players against each other at ``mid``.
    """
    between_lerp = lerp_positions(frames, mid)
    return {
        "at_frames_m": max_distance(skeletal_frames, baked_positions(baked, frames.times)),
        "between_frames_m": max_distance(skeletal_mid, between_lerp),
        "baked_scene_vs_frame_lerp_m": max_distance(baked_positions(baked, mid), between_lerp),
        "num_frame_times": int(frames.times.size),
        "num_between_times": int(mid.size),
    }


def write_video(out_dir: Path, baked: Scene, frames: BakedFrames, force: bool,
                scene: Scene | None = None, anim: Animation | None = None) -> Path | None:
    """Write ``skeletal_vs_baked.mp4`` into ``out_dir``: skeletal playback and the baked frames side by side.

    Returns the path, or None (with a warning) when rendering is not available
    here (no ``animkit[render]`` or no OpenGL); ``run_demo`` records it as ``report["video"]``.
    """
    if scene is None or anim is None:
        return None
    from animkit.render.video import write_demo_video

    return write_demo_video(out_dir, scene, anim, baked, fps=30.0, force=force, name=VIDEO)


def write_frames(out_dir: Path, mesh: Mesh, frames: BakedFrames, play: np.ndarray, skeletal_play: np.ndarray,
                 outputs: Outputs) -> dict[str, str]:
    """Write skeletal.npz (skeletal playback at the times ``play``) and baked.npz (stored frames + their lerp playback)."""
    with open(outputs.reserve(out_dir / "skeletal.npz"), "wb") as fh:
        np.savez(fh, times=play, positions=skeletal_play, indices=mesh.indices)
    with open(outputs.reserve(out_dir / "baked.npz"), "wb") as fh:
        arrays: dict[str, Any] = {"times": frames.times, "positions": frames.positions, "normals": frames.normals,
                                  "play_times": play, "play_positions": lerp_positions(frames, play),
                                  "indices": mesh.indices, "uvs": mesh.uvs, "colors": mesh.colors}
        np.savez(fh, **arrays)
    return {"skeletal": str(out_dir / "skeletal.npz"), "baked": str(out_dir / "baked.npz")}


def measure(scene: Scene, anim: Animation, frames: BakedFrames, baked: Scene, repeats: int) -> dict[str, Any]:
    """Memory bytes and median microseconds per frame of both representations."""
    clock = frame_times(0.0, anim.duration, PLAYBACK_HZ)
    between = clock[:-1] + 0.5 / PLAYBACK_HZ if clock.size > 1 else clock  # never on a baked frame at 30 fps
    play = between[:: max(1, int(np.ceil(between.size / TIMED_TIMES)))]
    jobs = {f"skeletal_{k}": job for k, job in skeletal_jobs(scene, anim, play).items()}
    jobs.update({f"explicit_{k}": job for k, job in explicit_jobs(frames, baked, play).items()})
    sec = median_times(jobs, repeats)
    us = 1e6
    skeletal, explicit = skeletal_memory(scene, anim), explicit_memory(frames, scene.meshes[frames.mesh])
    return {
        "conclusion": conclusion({"skeletal": skeletal["total"], "explicit": explicit["total"]},
                                 {"skeletal": sec["skeletal_evaluate"] * us, "explicit": sec["explicit_evaluate"] * us}),
        "memory_bytes": {
            "skeletal": skeletal,
            "explicit": explicit,
            "explicit_positions_only": explicit_memory(frames, scene.meshes[frames.mesh], normals=False)["total"],
            "baked_scene": baked.memory_bytes(),
        },
        "time_per_frame_us": {
            "skeletal_evaluate": sec["skeletal_evaluate"] * us,
            "skeletal_pose": sec["skeletal_pose"] * us,
            "skeletal_skin_positions": sec["skeletal_skin"] * us,
            "explicit_frame_lerp": sec["explicit_frame_lerp"] * us,
            "explicit_evaluate": sec["explicit_evaluate"] * us,
        },
        "timed_frames": int(play.size) * repeats,
        "timed_clip_times": int(play.size),
    }


def run_demo(
    out_dir: Path | str = "demo-out",
    animation: str = "walk",
    fps: float = 30.0,
    force: bool = False,
    repeats: int = 5,
    video: bool = True,
    step: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Animate the demo character skeletally and as baked frames; compare; write the frames.

    Returns the report (also written as ``report.json``): sizes, ``max_distance``
    (metres), ``memory_bytes``, ``time_per_frame_us``, ``files``, ``video``.
    ``repeats``: timing rounds; ``video=False`` skips the video (``--no-video``).
    ``step(description)`` is called as each stage ends (``stages(video)`` of them: progress).
    """
    started = time.perf_counter()
    out_dir = Path(out_dir)
    check_outputs(out_dir, OUTPUTS + ((VIDEO,) if video else ()), force)  # before anything is written
    return _run(out_dir, animation, fps, force, repeats, video, step or (lambda _stage: None), started)


def stages(video: bool = True) -> int:
    """How many times ``run_demo`` calls ``step``."""
    return 5 + int(video)


def _run(out_dir: Path, animation: str, fps: float, force: bool, repeats: int, video: bool,
         step: Callable[[str], None], started: float) -> dict[str, Any]:
    """The demo's stages, each reported to ``step`` as it ends."""
    scene = build_character()
    anim = scene.animation(animation)
    assert anim is not None  # the character has clips; a name it lacks raised KeyError
    step(f"built the character and its {anim.name!r} clip")
    frames = sample_instances(scene, anim, frame_times(0.0, anim.duration, fps))[0]
    baked = bake(scene, anim, fps, frames=[frames])
    step(f"baked {frames.num_frames} frames at {fps:g} fps")
    mid = 0.5 * (frames.times[1:] + frames.times[:-1]) if frames.num_frames > 1 else frames.times
    play = frame_times(0.0, anim.duration, PLAYBACK_HZ)
    skeletal_frames, skeletal_mid, skeletal_play = skeletal_at(scene, anim, frames.times, mid, play)
    mesh = scene.meshes[0]
    height = float(np.ptp(mesh.positions[:, 1]))
    report: dict[str, Any] = {
        "animation": anim.name, "duration_s": anim.duration, "fps": float(fps), "num_frames": frames.num_frames,
        "playback_hz": PLAYBACK_HZ,
        "num_vertices": mesh.num_vertices, "num_triangles": mesh.num_triangles,
        "num_joints": scene.skins[0].num_joints, "height_m": height,
        "max_distance": agreement(frames, baked, skeletal_frames, mid, skeletal_mid),
    }
    step("compared the two methods' vertices")
    report.update(measure(scene, anim, frames, baked, repeats))
    step("timed both methods")
    with Outputs(overwrite=force) as outputs:  # the folder's files appear together, or (error, Ctrl-C) not at all
        report_tmp = outputs.reserve(out_dir / "report.json")  # reserved first: moved into place last
        report["files"] = write_frames(out_dir, mesh, frames, play, skeletal_play, outputs)
        step("wrote the frames")
        video_path = write_video(out_dir, baked, frames, force, scene, anim) if video else None
        if video:
            step("rendered the video" if video_path else "no video (rendering is not available here)")
        report["video"] = None if video_path is None else str(video_path)
        report["files"]["report"] = str(out_dir / "report.json")
        report["elapsed_s"] = time.perf_counter() - started
        report_tmp.write_text(json.dumps(report, indent=2) + "\n")
    return report
