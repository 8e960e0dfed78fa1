"""Offscreen rendering speed: frames per second of the demo character, GPU vs CPU skinning; MP4 writing time.

Each frame is a full offscreen frame as ``animkit render`` makes it: pose (CPU),
skinning (vertex shader, or NumPy/Numba on the CPU then upload), draw, 4x MSAA
resolve, read back to a NumPy image.  Also without MSAA, and the baked (vertex
animation) version of the same walk: GPU frame lerp of the two frames in play
vs CPU morph.  Finally the wall time to write a 5-second MP4 (30 fps, H.264)
with ``render_to_file``.  On a machine without a GPU this is Mesa's llvmpipe
(a CPU rasteriser), so "GPU" work also runs on the CPU cores.

    python benchmarks/bench_render.py [--size 512] [--frames 60] [--seconds 5]

Prints a table and writes benchmarks/results/render.json.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import table, write_json
from animkit import demo_character
from animkit.ops.bake import bake
from animkit.render.camera import animation_bounds, framed_camera
from animkit.render.context import describe, offscreen_context
from animkit.render.renderer import Renderer
from animkit.render.video import Panel, clip_times, render_to_file
from animkit.scene.model import Mesh, Scene


def frames_per_second(ctx: object, scene: object, clip: object, size: int, frames: int, skinning: str,
                      samples: int) -> dict[str, float]:
    """Median-based fps of full offscreen frames (pose + skin + draw + read back) over ``frames`` clip times."""
    r = Renderer(scene, (size, size), skinning=skinning, ctx=ctx, samples=samples)
    bounds = animation_bounds(scene, clip, samples=16)
    cam = framed_camera(*bounds, "orbit", 1.0)
    times = np.linspace(0.0, clip.duration, frames, endpoint=False)
    for t in times[:3]:
        r.render(r.frame(clip, float(t)), cam, bounds=bounds)  # warm-up: shader compile, Numba
    per_frame = []
    for t in times:
        t0 = time.perf_counter()
        r.render(r.frame(clip, float(t)), cam, bounds=bounds)
        per_frame.append(time.perf_counter() - t0)
    r.release()
    med, best = float(np.median(per_frame)), float(np.min(per_frame))
    return {"fps_median": 1.0 / med, "fps_best": 1.0 / best, "ms_median": med * 1e3}


def crowd(scene: Scene, copies: int) -> Scene:
    """The demo character's mesh repeated ``copies`` times side by side on one skin (one big skinned mesh)."""
    m = scene.meshes[0]
    v = m.num_vertices
    side = int(np.ceil(np.sqrt(copies)))
    offsets = np.array([[0.7 * (k % side), 0.0, -0.7 * (k // side)] for k in range(copies)], np.float32)
    # a copy shifted by an offset in bind space stays shifted when skinned: the palettes are affine
    big = Mesh("crowd", (m.positions[None] + offsets[:, None]).reshape(-1, 3),
               (m.indices[None] + (np.arange(copies) * v)[:, None, None]).reshape(-1, 3),
               normals=np.tile(m.normals, (copies, 1)), colors=None if m.colors is None else np.tile(m.colors, (copies, 1)),
               joints=np.tile(m.joints, (copies, 1)), weights=np.tile(m.weights, (copies, 1)), material=m.material)
    return Scene(scene.nodes, [big], scene.skins, scene.animations, scene.materials, name="crowd")


def mp4_time(scene: object, clip: object, size: int, seconds: float) -> dict[str, float]:
    """Wall seconds to write a ``seconds`` long 30 fps MP4 of the looping clip (set-up included)."""
    fps = 30.0
    times = np.mod(clip_times(None, fps, 0.0, seconds - 1.0 / fps), clip.duration)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = render_to_file([Panel(scene, clip)], Path(tmp) / "bench.mp4", times, size=(size, size), fps=fps,
                                view="orbit")
        wall = time.perf_counter() - t0
        size_bytes = (Path(tmp) / "bench.mp4").stat().st_size
    return {"seconds": wall, "frames": report["frames"], "frames_per_second": report["frames"] / wall,
            "bytes": size_bytes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--crowd", type=int, default=25, help="copies of the character in the vertex-bound case")
    args = parser.parse_args()
    scene = demo_character()
    walk = scene.animation("walk")
    baked = bake(scene, walk, 30.0)
    ctx = offscreen_context()
    device = describe(ctx)
    results: dict[str, dict[str, float]] = {}
    for samples in (4, 0):
        for label, sc, clip in (("skeletal", scene, walk), ("baked", baked, baked.animations[0])):
            for skinning in ("gpu", "cpu"):
                results[f"{label}_{skinning}_msaa{samples}"] = frames_per_second(ctx, sc, clip, args.size, args.frames,
                                                                                  skinning, samples)
    big = crowd(scene, args.crowd)
    for skinning in ("gpu", "cpu"):
        results[f"crowd{big.meshes[0].num_vertices}_{skinning}_msaa0"] = frames_per_second(
            ctx, big, walk, args.size, args.frames, skinning, 0)
    ctx.release()
    mp4 = mp4_time(scene, walk, args.size, args.seconds)
    mesh = scene.meshes[0]
    print(f"{device}; demo character {mesh.num_vertices:,} vertices, {mesh.num_triangles:,} triangles, "
          f"{scene.skins[0].num_joints} joints; {args.size}x{args.size}, {args.frames} frames per case")
    rows = [["case", "fps (median)", "fps (best)", "ms/frame"]]
    for key, r in results.items():
        rows.append([key, f"{r['fps_median']:.1f}", f"{r['fps_best']:.1f}", f"{r['ms_median']:.1f}"])
    print(table(rows))
    print(f"{args.seconds:g} s MP4 ({mp4['frames']} frames, {args.size}x{args.size}, H.264): {mp4['seconds']:.2f} s "
          f"({mp4['frames_per_second']:.1f} frames/s, {mp4['bytes']:,} bytes)")
    path = write_json("render", {"device": device, "size": args.size, "frames": args.frames,
                                 "num_vertices": mesh.num_vertices, "fps": results, "mp4": mp4})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
