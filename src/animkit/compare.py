"""Memory and CPU cost of the two ways of animating a character (the study's comparison).

skeletal (implicit): store the mesh, the skin (per-vertex joints / weights and the
inverse bind matrices) and the clip; every frame samples the clip, walks the
hierarchy and skins the vertices (``animkit.evaluate``, ``linear_blend``).
explicit (vertex animation): store every vertex position per baked frame; every
frame lerps the two frames in play (``frame_lerp``).

Memory is counted in bytes of array data as stored (float32 vertices, uint16
joints, uint32 indices ...).  Times are the median seconds per evaluated frame
over many calls on this machine; ratios matter more than absolute numbers.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from animkit.anim.evaluate import evaluate
from animkit.anim.morph import frame_lerp
from animkit.anim.pose import PosePlan
from animkit.anim.sampling import segments
from animkit.anim.skinning import linear_blend
from animkit.ops.bake import BakedFrames
from animkit.scene.model import Animation, Mesh, Scene


def _nbytes(*arrays: np.ndarray | None) -> int:
    return int(sum(a.nbytes for a in arrays if a is not None))


def skeletal_memory(scene: Scene, animation: Animation, mesh: int = 0, skin: int = 0) -> dict[str, int]:
    """Bytes of the skeletal representation: mesh + skin + clip (and their total)."""
    m = scene.meshes[mesh]
    sk = scene.skins[skin]
    out = {
        "mesh": _nbytes(m.positions, m.normals, m.uvs, m.colors, m.indices),
        "skin": _nbytes(m.joints, m.weights, sk.inverse_bind, sk.joints),
        "clip": animation.nbytes(),
    }
    out["total"] = sum(out.values())
    return out


def explicit_memory(frames: BakedFrames, mesh: Mesh, normals: bool = True) -> dict[str, int]:
    """Bytes of the explicit representation: baked float32 frames + what is stored once.

    frames : (F, V, 3) float32 positions (and normals when ``normals``) plus the
    (F,) frame times; static : uvs, colours and triangle indices, kept once.
    """
    out = {
        "frames": _nbytes(frames.positions, frames.times),
        "frame_normals": _nbytes(frames.normals) if normals else 0,
        "static": _nbytes(mesh.uvs, mesh.colors, mesh.indices),
    }
    out["total"] = sum(out.values())
    return out


Job = tuple[Callable[[Any], object], Sequence[Any]]  # fn and the arguments of its calls


def median_times(jobs: dict[str, Job], repeats: int = 5) -> dict[str, float]:
    """Median wall-clock seconds of one call of each job.

    The jobs run interleaved, one pass over each job's arguments per round, for
    ``repeats`` rounds, so that noise from other processes falls on all alike.
    """
    samples: dict[str, list[float]] = {name: [] for name in jobs}
    for fn, args in jobs.values():
        fn(args[0])  # warm-up: first-call compilation, allocations and caches
    for _ in range(repeats):
        for name, (fn, args) in jobs.items():
            for a in args:
                t0 = time.perf_counter()
                fn(a)
                samples[name].append(time.perf_counter() - t0)
    return {name: float(np.median(v)) for name, v in samples.items()}


def skeletal_jobs(scene: Scene, animation: Animation, times: np.ndarray) -> dict[str, Job]:
    """Timing jobs of the skeletal method, one call per clip time.

    ``evaluate``: sample + hierarchy + palette + skin positions and normals.
    ``pose``: sample + local -> world + palette.  ``skin``: ``linear_blend`` of
    positions only (the palette given), the part that grows with the vertex count.
    """
    plan = PosePlan(scene, animation)
    node = next(i for i, n in enumerate(scene.nodes) if n.mesh is not None and n.skin is not None)
    mesh, sk = scene.meshes[scene.nodes[node].mesh], scene.skins[scene.nodes[node].skin]
    ts = [float(t) for t in times]

    def pose(t: float) -> np.ndarray:
        return plan.palettes(t, sk)[0]  # one compiled kernel when Numba is there

    return {
        "evaluate": (lambda t: evaluate(scene, animation, t, plan), ts),
        "pose": (pose, ts),
        "skin": (lambda p: linear_blend(mesh.positions, mesh.joints, mesh.weights, p), [pose(t) for t in ts]),
    }


def explicit_jobs(frames: BakedFrames, baked: Scene | None, times: np.ndarray) -> dict[str, Job]:
    """Timing jobs of the explicit method: ``frame_lerp`` of the raw frames (with the interval
    search) and, given the baked Scene, its full ``evaluate`` (weights channel + morph)."""
    out_buf = np.empty(frames.positions.shape[1:], np.float32)
    ts = [float(t) for t in times]

    def lerp(t: float) -> np.ndarray:
        i0, i1, alpha, _ = segments(frames.times, np.array([t]))
        return frame_lerp(frames.positions, int(i0[0]), int(i1[0]), float(alpha[0]), out=out_buf)

    jobs: dict[str, Job] = {"frame_lerp": (lerp, ts)}
    if baked is not None:
        anim = baked.animations[0]
        plan = PosePlan(baked, anim)
        jobs["evaluate"] = (lambda t: evaluate(baked, anim, t, plan), ts)
    return jobs


def memory_rows(skeletal: dict[str, int], explicit: dict[str, int], baked_scene_bytes: int | None = None) -> list[list[Any]]:
    """Rows (method, part, bytes) for a table of the two representations."""
    rows: list[list[Any]] = [["skeletal", part, n] for part, n in skeletal.items()]
    rows += [["explicit", part, n] for part, n in explicit.items()]
    if baked_scene_bytes is not None:
        rows.append(["explicit", "as baked Scene (morph targets + one-hot weights channel)", baked_scene_bytes])
    return rows
