"""Keyframe compression: time per clip and bytes per second of animation, before and after.

    python benchmarks/bench_reduce.py [--corpus ../shared/corpus] [--out benchmarks/results/reduce.json]
                                      [--curve] [--repeats 1]

Skeletal clips (CMU motion capture, the .x characters, the demo character) go through
``ops.compress.compress_clip`` at its default bound (0.03 % of the skeleton's size); vertex
animation (sydney.md2, the baked demo walk) through ``ops.frames.compress_frames``.  Per clip:
wall and CPU seconds of the reduction (median of ``--repeats``; the machine is shared, so CPU
seconds are the steadier figure), keys, bytes per second of animation as raw float32 keys, as
glTF before and after, the ratio, the max / p99 error as a fraction of the size, and RDP's keys
against the exact optimum, and where the bytes go (times, rotations, translations).  ``--curve``
adds the ratio of 01_01.bvh at looser bounds (the optimum skipped there: it is the slow part when
segments get long); ``--compensate`` a row per CMU clip with ``compensate=True``; ``--floor`` the
single-track floor of 01_01.bvh: per track, the keys it needs when it alone is reduced and has the
whole bound to itself (every other track exact), summed -- no allocation of the bound among the
tracks can need fewer, so keys x 8 bytes (a 16-bit quaternion) bounds the ratio from above.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

import animkit
from _common import corpus, machine
from animkit.ops.bake import bake
from animkit.ops.compress import Search, _kept, compress_clip, make_tracks, raw_bytes, resampled
from animkit.ops.frames import compress_frames
from animkit.ops.pose_error import ERROR_FRACTION, ErrorMeter, skeleton_size

CLIPS = [("assimp/BVH/01_01.bvh", None), ("assimp/BVH/Boxing_Toes.bvh", None),
         ("assimp/X/Testwuson.X", "Wuson_Walk"), ("assimp/X/BCN_Epileptic.X", None)]


def timed(fn: Any, repeats: int) -> tuple[Any, dict[str, float]]:
    """fn()'s last result and the median wall / CPU seconds over ``repeats`` calls."""
    wall, cpu, out = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return out, {"wall_s": float(np.median(wall)), "cpu_s": float(np.median(cpu))}


def reloaded(scene: animkit.Scene, reduced: animkit.Animation, references: dict[str, animkit.Animation],
             size: float) -> dict[str, Any]:
    """The written .glb loaded back and measured against each reference clip: max / p99 as fractions."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "clip.glb"
        animkit.save(animkit.Scene(scene.nodes, animations=[reduced]), path)
        back = animkit.load(path)
        out: dict[str, Any] = {"glb_bytes": path.stat().st_size}
    for name, ref in references.items():
        err = ErrorMeter(back, ref).measure(back.animations[0])
        out[name] = {"max_error_fraction": err.max / size, "p99_error_fraction": err.p99 / size}
    return out


def clip_row(scene: animkit.Scene, anim: animkit.Animation, repeats: int, check: bool = False,
             **options: Any) -> dict[str, Any]:
    (reduced, report), seconds = timed(lambda: compress_clip(scene, anim, **options), repeats)
    duration = max(anim.duration, 1e-9)
    extra: dict[str, Any] = {}
    if report.fps is not None:
        extra = {"fps": report.fps, "ratio_over_raw_as_loaded": report.ratio_source,
                 "raw_bytes_resampled": report.raw_bytes, "raw_bytes_as_loaded": report.raw_bytes_source,
                 "error_against_as_loaded": {"max_fraction": report.source_error[0] / report.size,
                                             "p99_fraction": report.source_error[1] / report.size}}
    if report.tracks_fitted:
        extra["tracks_fitted"] = report.tracks_fitted
    if check:
        refs = {"against_source": anim}
        if report.fps is not None:
            refs["against_resampled"] = resampled(anim, report.fps)
        extra["reloaded"] = reloaded(scene, reduced, refs, report.size)
    return {**extra,
        **seconds, "duration_s": anim.duration, "keys": [report.keys_before, report.keys_after],
        "bytes_per_second": {"raw_float32": report.raw_bytes / duration, "gltf_before": report.bytes_before / duration,
                             "gltf_after": report.bytes_after / duration},
        "ratio_raw": report.ratio, "ratio_acl_qvv": report.ratio_qvv,
        "max_error_fraction": report.max_error / report.size, "p99_error_fraction": report.p99_error / report.size,
        "keys_rdp": report.keys_rdp, "keys_optimal": report.keys_optimal, "gap_to_optimal": report.gap_to_optimal,
        "tracks_dense": report.tracks_dense, "tracks": report.tracks, "evaluations": report.evaluations,
        "bytes_by_kind": report.bytes_by_kind, "tracks_rest_dropped": report.tracks_rest,
        "compensated": report.compensated, "keys_by_path": report.by_path,
    }


def single_track_floor(scene: animkit.Scene, anim: animkit.Animation, steps: int = 12) -> dict[str, Any]:
    """Per track, the most keys it can drop alone within the bound (bisection on its tolerance, the
    others exact, measured through the hierarchy); the sum and the ratio it caps."""
    meter = ErrorMeter(scene, anim)
    bound = ERROR_FRACTION * meter.size
    tracks = make_tracks(scene, anim, meter, True)
    search = Search(anim, tracks, meter, bound, True)
    full = [np.ones(t.keys.num_keys, bool) for t in tracks]
    keys, floor_bytes = [], 0
    for i, track in enumerate(tracks):
        lo, hi, best = 0.0, (10.0 if track.rotation else 10 * bound), full[i]
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            masks = list(full)
            masks[i] = _kept(track, mid)
            if meter.measure(search.build((tracks, masks))[0]).max <= bound:
                lo, best = mid, masks[i]
            else:
                hi = mid
        keys.append(int(best.sum()))
        floor_bytes += keys[-1] * track.value_bytes(quantize=True)

    return {"keys": sum(keys), "keys_per_track": keys, "value_bytes": floor_bytes,
            "ratio_cap": raw_bytes(anim) / max(floor_bytes, 1)}


def frames_row(scene: animkit.Scene, bound: float, repeats: int) -> dict[str, Any]:
    (_, reports), seconds = timed(lambda: compress_frames(scene, bound), repeats)
    duration = max(max(a.duration for a in scene.animations), 1e-9)
    before, after = sum(r.bytes_before for r in reports), sum(r.bytes_after for r in reports)
    return {**seconds, "bound_fraction": bound / skeleton_size(scene, scene.animation()),
            "frames": [sum(r.frames_before for r in reports), sum(r.frames_after for r in reports)],
            "bytes_per_second": {"before": before / duration, "after": after / duration},
            "ratio": before / max(after, 1), "max_error": max(r.max_error for r in reports)}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", default=str(corpus()))
    parser.add_argument("--out", help="write the JSON report here too")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--curve", action="store_true", help="01_01.bvh at looser bounds as well")
    parser.add_argument("--compensate", action="store_true", help="CMU clips with compensate=True as well")
    parser.add_argument("--floor", action="store_true", help="the single-track floor of 01_01.bvh")
    parser.add_argument("--only-bvh", action="store_true", help="the CMU clips only")
    parser.add_argument("--fit", action="store_true", help="CMU clips with fitted keys (fit=True) as well")
    parser.add_argument("--fps", type=float, help="CMU clips resampled to this rate first as well (e.g. 24)")
    args = parser.parse_args(argv)
    root = Path(args.corpus)
    report: dict[str, Any] = {"machine": machine(), "skeletal": {}, "frames": {}}
    warnings.simplefilter("ignore")
    for rel, name in CLIPS[:2] if args.only_bvh else CLIPS:
        scene = animkit.load(root / rel)
        anim = scene.animation(name)
        report["skeletal"][f"{Path(rel).name}:{anim.name}"] = clip_row(scene, anim, args.repeats)
        if args.fit and rel.endswith(".bvh"):
            report["skeletal"][f"{Path(rel).name}:{anim.name} fit"] = \
                clip_row(scene, anim, args.repeats, check=True, fit=True)
        for fit in ((False, True) if args.fit else (False,)) if args.fps and rel.endswith(".bvh") else ():
            report["skeletal"][f"{Path(rel).name}:{anim.name} at {args.fps:g} fps" + (" fit" if fit else "")] = \
                clip_row(scene, anim, args.repeats, check=True, fps=args.fps, fit=fit)
        if args.compensate and rel.endswith(".bvh"):
            report["skeletal"][f"{Path(rel).name}:{anim.name} compensated"] = \
                clip_row(scene, anim, args.repeats, compensate=True)
    if args.floor:
        scene = animkit.load(root / "assimp" / "BVH" / "01_01.bvh")
        report["floor_01_01"] = single_track_floor(scene, scene.animations[0])
    if args.curve:
        scene = animkit.load(root / "assimp" / "BVH" / "01_01.bvh")
        size = skeleton_size(scene, scene.animations[0])
        report["curve_01_01"] = {f"{100 * f:g} %": clip_row(scene, scene.animations[0], 1, max_error=f * size,
                                                           optimal=False)
                                 for f in (1e-3, 3e-3, 1e-2, 3e-2)}
    if args.only_bvh:
        return finish(report, args)
    demo = animkit.demo_character()
    for anim in demo.animations:
        report["skeletal"][f"demo:{anim.name}"] = clip_row(demo, anim, args.repeats)
    sydney = animkit.load(root / "assimp" / "MD2" / "sydney.md2")
    for fraction in (ERROR_FRACTION, 0.01):
        row = frames_row(sydney, fraction * skeleton_size(sydney), args.repeats)
        report["frames"][f"sydney.md2 at {100 * fraction:g} %"] = row
    walk = bake(demo, "walk", fps=30)
    for fraction in (ERROR_FRACTION, 3e-3):
        report["frames"][f"demo walk baked at 30 fps, {100 * fraction:g} %"] = \
            frames_row(walk, fraction * skeleton_size(demo), args.repeats)
    return finish(report, args)


def finish(report: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")
    return report


if __name__ == "__main__":
    main()
