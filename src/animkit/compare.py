"""Memory and CPU cost of the two ways of animating a character (the study's comparison).

skeletal (implicit): store the mesh, the skin (per-vertex joints / weights and the
inverse bind matrices) and the clip; every frame samples the clip, walks the
hierarchy and skins the vertices (``animkit.Player`` on the scene).
explicit (vertex animation): store every vertex position per baked frame; every
frame lerps the two frames in play (``animkit.Player`` on the baked scene, and the
bare ``frame_lerp``).  Both are timed through the same compiled runtime, so the
ratio is the cost of the methods, not of the glue around them.

Memory is counted in bytes of array data as stored (float32 vertices, uint16
joints, uint32 indices ...).  Times are the median seconds per evaluated frame
over many calls on this machine; ratios matter more than absolute numbers.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from animkit.anim.morph import frame_lerp
from animkit.anim.player import Player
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

    ``evaluate``: ``Player.evaluate`` (sample + hierarchy + palette + skin positions
    and normals of every mesh).  ``pose``: ``Player.pose`` (sample + local -> world +
    palette).  ``skin``: ``linear_blend`` of one mesh's positions only (the palette
    given), the part that grows with the vertex count.
    """
    player = Player(scene, animation)
    node = next((n for n in scene.nodes if n.mesh is not None and n.skin is not None), None)
    if node is None or node.mesh is None or node.skin is None:
        raise ValueError("skeletal_jobs needs a node with a skinned mesh; the scene has none")
    mesh, sk = scene.meshes[node.mesh], scene.skins[node.skin]
    joints, weights = mesh.joints, mesh.weights
    assert joints is not None and weights is not None  # a skinned node's mesh
    ts = [float(t) for t in times]
    palettes = [player.plan.palettes(t, sk)[0] for t in ts]
    return {
        "evaluate": (player.evaluate, ts),
        "pose": (player.pose, ts),
        "skin": (lambda p: linear_blend(mesh.positions, joints, weights, p), palettes),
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
        jobs["evaluate"] = (Player(baked, baked.animations[0]).evaluate, ts)
    return jobs


def conclusion(memory: dict[str, int], time_us: dict[str, float]) -> dict[str, Any]:
    """The study's answer in numbers: explicit / skeletal memory and CPU per frame, and one line saying it.

    memory : {"skeletal": bytes, "explicit": bytes}; time_us : {"skeletal": us, "explicit": us}.
    """
    mem = memory["explicit"] / max(memory["skeletal"], 1)
    cpu = time_us["explicit"] / max(time_us["skeletal"], 1e-9)
    line = (f"explicit (frame) animation takes {mem:.1f}x the memory of skeletal animation and "
            f"{cpu:.2f}x its CPU time per frame: skeletal {'saves memory' if mem > 1 else 'costs memory'}, "
            f"explicit {'saves CPU' if cpu < 1 else 'costs CPU'}")
    return {"memory_ratio_explicit_to_skeletal": mem, "cpu_ratio_explicit_to_skeletal": cpu, "line": line}


def memory_rows(skeletal: dict[str, int], explicit: dict[str, int], baked_scene_bytes: int | None = None) -> list[list[Any]]:
    """Rows (method, part, bytes) for a table of the two representations.

    ``baked_scene_bytes``: ``Scene.memory_bytes()`` of the baked Scene; its weights
    channel is one-hot (the (F,) frames and times), so this is the stored frames
    plus the base pose and O(F) bytes, not an F x F matrix.
    """
    rows: list[list[Any]] = [["skeletal", part, n] for part, n in skeletal.items()]
    rows += [["explicit", part, n] for part, n in explicit.items()]
    if baked_scene_bytes is not None:
        rows.append(["explicit", "as baked Scene (morph targets + one-hot frames channel)", baked_scene_bytes])
    return rows


def _max_abs(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(np.asarray(a, np.float64) - b).max(initial=0.0))


def scene_memory(scene: Scene, animation: Animation, frames: list[BakedFrames]) -> dict[str, dict[str, int]]:
    """Bytes of both representations of a whole scene (every mesh instance).

    skeletal: each mesh used (vertex data and triangles), each skin (per-vertex
    joints and weights, inverse bind matrices) and the clip; explicit: each
    instance's baked float32 positions and normals plus its static uvs,
    colours and triangles.
    """
    meshes = sorted({f.mesh for f in frames})
    skins = sorted({s for f in frames if (s := scene.nodes[f.node].skin) is not None})
    skeletal = {
        "meshes": sum(_nbytes(scene.meshes[m].positions, scene.meshes[m].normals, scene.meshes[m].uvs,
                              scene.meshes[m].colors, scene.meshes[m].indices) for m in meshes),
        "skins": sum(_nbytes(scene.meshes[m].joints, scene.meshes[m].weights) for m in meshes)
        + sum(_nbytes(scene.skins[s].inverse_bind, scene.skins[s].joints) for s in skins),
        "clip": animation.nbytes(),
    }
    skeletal["total"] = sum(skeletal.values())
    explicit = {"frames": 0, "frame_normals": 0, "static": 0}
    for f in frames:
        part = explicit_memory(f, scene.meshes[f.mesh])
        for key in explicit:
            explicit[key] += part[key]
    explicit["total"] = sum(explicit.values())
    return {"skeletal": skeletal, "explicit": explicit}


def reduced_forms(scene: Scene, anim: Animation, baked: Scene, frames: list[BakedFrames],
                  max_error: float | None = None) -> tuple[dict[str, dict[str, int]], dict[str, Any], Player, Player]:
    """The compressed forms of both methods under one error bound (default 0.03 % of the character's size).

    skeletal: the clip through ``ops.compress.compress_clip`` (mesh and skins as they were); explicit:
    the baked frames through ``ops.frames.compress_frames``.  Returns (memory rows, what the
    reductions did, a Player of each).
    """
    from animkit.ops.compress import compress_clip
    from animkit.ops.frames import compress_frames
    from animkit.ops.pose_error import ERROR_FRACTION, skeleton_size

    bound = ERROR_FRACTION * skeleton_size(scene, anim) if max_error is None else float(max_error)
    clip, clip_report = compress_clip(scene, anim, bound, optimal=False, mesh=False)
    fewer, frame_reports = compress_frames(baked, bound)
    kept = fewer.animations[0].samplers[0].num_keys
    memory = scene_memory(scene, clip, frames)
    skeletal = dict(memory["skeletal"], clip_as_gltf=clip_report.bytes_after)
    explicit = {"frames": sum(_nbytes(m.morph_targets) for m in fewer.meshes) + kept * 8 * len(fewer.meshes),
                "frame_normals": sum(_nbytes(m.morph_normals) for m in fewer.meshes),
                "static": memory["explicit"]["static"]}
    explicit["total"] = sum(explicit.values())
    info = {"bound": bound, "clip_keys": [clip_report.keys_before, clip_report.keys_after],
            "clip_ratio_raw": clip_report.ratio, "clip_max_error": clip_report.max_error,
            "frames": [frame_reports[0].frames_before if frame_reports else 0, kept],
            "frames_max_error": max((r.max_error for r in frame_reports), default=0.0)}
    players = Player(with_clip(scene, clip), clip), Player(fewer, fewer.animations[0])
    return {"skeletal_reduced": skeletal, "explicit_reduced": explicit}, info, *players


def with_clip(scene: Scene, clip: Animation) -> Scene:
    """``scene`` (nodes, meshes, skins shared) playing ``clip`` only."""
    return Scene(scene.nodes, scene.meshes, scene.skins, [clip], scene.materials, scene.name, scene.source_format)


def compare_scene(scene: Scene, animation: Animation | str | int | None = None, fps: float = 30.0,
                  repeats: int = 5, max_times: int = 32, reduced: bool = True,
                  step: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The study's comparison on any animated scene: bake every mesh instance at ``fps``,
    then measure agreement, memory and median CPU time per frame of both methods.

    Returns a JSON-ready dict: ``animation``, ``fps``, ``num_frames``, ``num_vertices``,
    ``diagonal`` (of the first frame's bounds), ``max_distance`` (largest coordinate difference;
    ``at_frames``: skeletal vs the baked Scene played through ``evaluate`` at the frame times,
    ``between_frames``: skeletal vs frame lerp half-way between frames),
    ``memory_bytes``, ``time_per_frame_us`` (``skeletal``: ``Player.evaluate`` of the scene;
    ``explicit``: ``Player.evaluate`` of the baked scene; ``explicit_frame_lerp``: interval
    search + bare frame lerp of every instance) and ``conclusion`` (see ``conclusion``).  With
    ``reduced``, the compressed form of each method (``reduced_forms``) gets its memory and time
    rows too (``skeletal_reduced``, ``explicit_reduced``) and ``reduced`` says what was dropped.
    ``step(description)`` is called as each of the 3 stages ends (progress).
    """
    from animkit.anim.frame import resolve_animation
    from animkit.ops.bake import bake, frame_times, sample_instances

    anim = resolve_animation(scene, animation)
    if anim is None:
        raise ValueError("the scene has no animation")
    if not any(n.skin is not None and n.mesh is not None and scene.meshes[n.mesh].skinned for n in scene.nodes):
        raise ValueError("the scene has no skinned mesh (vertex-animated models such as .md2/.md3 "
                         "report their memory comparison in 'animkit info')")
    frames = sample_instances(scene, anim, frame_times(anim.start, anim.duration, fps))
    if not frames:
        raise ValueError("the scene has no mesh to animate")
    times = frames[0].times
    mid = 0.5 * (times[1:] + times[:-1]) if times.size > 1 else times
    mid = mid[:: max(1, int(np.ceil(mid.size / max_times)))]
    baked = bake(scene, anim, fps, frames=frames)  # the explicit player: morph targets + weights channel
    step = step or (lambda _description: None)
    step(f"baked {times.size} frames of {len(frames)} mesh instance(s)")
    skeletal, explicit = Player(scene, anim), Player(baked, baked.animations[0])
    at_frames = between = 0.0
    for t in times[:: max(1, int(np.ceil(times.size / max_times)))].tolist():
        live = skeletal.evaluate(t).meshes
        stored = explicit.evaluate(t).meshes
        at_frames = max([at_frames] + [_max_abs(a.positions, b.positions) for a, b in zip(live, stored, strict=True)])
    for t in mid.tolist():
        live = skeletal.evaluate(t).meshes
        between = max([between] + [_max_abs(f.at(t), mf.positions) for f, mf in zip(frames, live, strict=True)])
    step("compared the two methods' vertices")
    lo = np.min([f.positions[0].min(axis=0) for f in frames if f.positions.shape[1]], axis=0)
    hi = np.max([f.positions[0].max(axis=0) for f in frames if f.positions.shape[1]], axis=0)
    bufs = [np.empty(f.positions.shape[1:], np.float32) for f in frames]

    def lerp_all(t: float) -> None:
        i0, i1, alpha, _ = segments(times, np.array([t]))
        for f, buf in zip(frames, bufs, strict=True):
            frame_lerp(f.positions, int(i0[0]), int(i1[0]), float(alpha[0]), out=buf)

    ts = mid.tolist()
    jobs: dict[str, Job] = {"skeletal": (skeletal.evaluate, ts), "explicit": (explicit.evaluate, ts),
                            "explicit_frame_lerp": (lerp_all, ts)}
    memory = scene_memory(scene, anim, frames)
    extra: dict[str, Any] = {}
    if reduced:
        rows, extra["reduced"], small_skeletal, small_explicit = reduced_forms(scene, anim, baked, frames)
        memory.update(rows)
        jobs.update(skeletal_reduced=(small_skeletal.evaluate, ts), explicit_reduced=(small_explicit.evaluate, ts))
    sec = median_times(jobs, repeats)
    step("timed both methods")
    us = {k: v * 1e6 for k, v in sec.items()}
    return {
        "animation": anim.name, "duration_s": anim.duration, "fps": float(fps), "num_frames": int(times.size),
        "num_instances": len(frames), "num_vertices": int(sum(f.positions.shape[1] for f in frames)),
        "diagonal": float(np.linalg.norm(hi - lo)),
        "max_distance": {"at_frames": at_frames, "between_frames": between},
        "memory_bytes": memory,
        "time_per_frame_us": us,
        "conclusion": conclusion({k: memory[k]["total"] for k in ("skeletal", "explicit")}, us),
        **extra,
    }
