"""``animkit compare``: the study's question (memory and CPU of skeletal vs baked frames) on any model."""

from __future__ import annotations

import argparse

from animkit.cli.common import UsageError, add_source, arguments, command, finite_float, open_scene, pick_animation, print_json
from animkit.cli.tables import print_table


def _compare_args(p: argparse.ArgumentParser) -> None:
    add_source(p)
    p.add_argument("--animation", help="animation name or index (default: the first)")
    p.add_argument("--legs", help="Quake 3 player: legs clip, combined with --torso")
    p.add_argument("--torso", help="Quake 3 player: torso clip, combined with --legs")
    p.add_argument("--fps", type=finite_float, default=30.0, help="rate of the baked frames (default 30)")
    p.add_argument("--repeats", type=int, default=5, help="timing rounds (default 5)")
    p.add_argument("--json", action="store_true", help="one JSON object")


@command("compare", "the study's question on any model: memory and CPU time of skeletal vs baked-frame playback")
@arguments(_compare_args)
def cmd_compare(args: argparse.Namespace) -> int:
    from animkit.compare import compare_scene

    if not args.fps > 0:
        raise UsageError(f"--fps must be positive, got {args.fps}")
    scene = open_scene(args)
    from animkit.cli.progress import steps

    with steps("compare", 3, enabled=not args.json) as step:
        report = compare_scene(scene, pick_animation(scene, args), fps=args.fps, repeats=max(1, args.repeats), step=step)
    if args.json:
        print_json(report)
        return 0
    d, mem, us = report["max_distance"], report["memory_bytes"], report["time_per_frame_us"]
    print(f"{report['animation']!r}: {report['duration_s']:.3f} s, {report['num_instances']} mesh instance(s), "
          f"{report['num_vertices']:,} vertices, baked at {report['fps']:g} fps = {report['num_frames']} frames")
    print_table("memory", ["method", "what", "bytes"],
                [[m.replace("_", " "), part, f"{n:,}"] for m in mem for part, n in mem[m].items()])
    rows = [["skeletal", "Player.evaluate: sample, hierarchy, palettes, skin every mesh", f"{us['skeletal']:.1f}"],
            ["explicit", "Player.evaluate of the baked frames: two frames in play, lerp", f"{us['explicit']:.1f}"],
            ["explicit", "  bare frame_lerp of every instance", f"{us['explicit_frame_lerp']:.1f}"]]
    if "reduced" in report:
        from animkit.cli.reduce import compare_rows

        rows += compare_rows(report)
    print_table("CPU time per frame (median)", ["method", "what", "us"], rows)
    print(f"half-way between frames the explicit frames depart from the skeleton by up to {d['between_frames']:.3g} "
          f"({d['between_frames'] / max(report['diagonal'], 1e-12):.2e} of the model's size)")
    print(f"conclusion: {report['conclusion']['line']}")
    return 0
