"""``animkit demo``: the main job on the built-in character (``demo/`` does the work, this prints it)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from animkit.cli.common import arguments, command, finite_float, print_json
from animkit.cli.progress import steps
from animkit.cli.tables import print_table


def _demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="demo-out", help="folder for the frames (default: demo-out)")
    p.add_argument("--animation", default="walk", help="clip to play (walk or wave)")
    p.add_argument("--fps", type=finite_float, default=30.0, help="baking and playback rate")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--force", action="store_true", help="overwrite files already in --out")
    p.add_argument("--no-video", dest="video", action="store_false", help="skip the video (faster)")
    p.add_argument("--terrain", action="store_true",
                   help="walk across rolling hills: feet adapted by IK beside the baked frames, sole-ground gaps")


@command("demo", "the main job: play the demo character skeletally and as baked frames, compare the costs")
@arguments(_demo_args)
def cmd_demo(args: argparse.Namespace) -> int:
    from animkit.demo.run import run_demo, stages
    from animkit.demo.terrain import run_terrain_demo, terrain_stages

    run, total, show = ((run_terrain_demo, terrain_stages, print_terrain_report) if args.terrain
                        else (run_demo, stages, print_report))
    with steps("demo --terrain" if args.terrain else "demo", total(args.video), enabled=not args.json) as step:
        report = run(Path(args.out), animation=args.animation, fps=args.fps, force=args.force, video=args.video,
                     step=step)
    if args.json:
        print_json(report)
    else:
        show(report)
    return 0


def print_report(report: dict[str, Any]) -> None:
    """Readable tables of the report (rich)."""
    d, mem, us = report["max_distance"], report["memory_bytes"], report["time_per_frame_us"]
    h = report["height_m"]
    print(f"demo character: {report['num_vertices']:,} vertices, {report['num_triangles']:,} triangles, "
          f"{report['num_joints']} joints, {h:.2f} m; animation {report['animation']!r} "
          f"{report['duration_s']:.2f} s baked at {report['fps']:g} fps = {report['num_frames']} frames")
    print_table("skeletal vs explicit: largest vertex distance", ["what", "metres", "of height"], [
        ["at the baked frame times", f"{d['at_frames_m']:.3g}", f"{d['at_frames_m'] / h:.2e}"],
        ["half-way between frames (frame lerp)", f"{d['between_frames_m']:.3g}", f"{d['between_frames_m'] / h:.2e}"],
        ["baked Scene vs raw frame lerp", f"{d['baked_scene_vs_frame_lerp_m']:.3g}",
         f"{d['baked_scene_vs_frame_lerp_m'] / h:.2e}"]])
    from animkit.compare import memory_rows

    rows = memory_rows(mem["skeletal"], mem["explicit"], mem["baked_scene"])
    print_table("memory", ["method", "what", "bytes"], [[m, w, f"{b:,}"] for m, w, b in rows])
    print_table(f"CPU time per evaluated frame (median of {report['timed_frames']})", ["method", "what", "us"], [
        ["skeletal", "Player.evaluate (sample + hierarchy + skin positions and normals)", f"{us['skeletal_evaluate']:.1f}"],
        ["skeletal", "  pose only (sample + hierarchy + palette)", f"{us['skeletal_pose']:.1f}"],
        ["skeletal", "  linear_blend positions only", f"{us['skeletal_skin_positions']:.1f}"],
        ["explicit", "frame_lerp positions (interval search + lerp of 2 frames)", f"{us['explicit_frame_lerp']:.1f}"],
        ["explicit", "Player.evaluate of the baked Scene (weights + morph)", f"{us['explicit_evaluate']:.1f}"]])
    print(f"conclusion: {report['conclusion']['line']}")
    files = ", ".join(report["files"].values())
    print(f"wrote {files}" + (f", video {report['video']}" if report["video"]
                              else " (no video: --no-video, or rendering is not available here)"))




def print_terrain_report(report: dict[str, Any]) -> None:
    """The report as tables (rich)."""
    t = report["terrain"]
    print(f"demo character walking {report['seconds']:g} s at {report['walk_speed_m_s']:.2f} m/s across hills of "
          f"+-{100 * t['amplitude_m']:.0f} cm ({t['wavelength_m'][1]:g} m apart), {report['frames']} frames at "
          f"{report['fps']:g} fps")
    gap, legs = report["gap_cm"], list(report["stance_frames"])
    print_table("largest sole-ground gap in stance (cm)",
                ["method", *legs], [["adapted (skeletal + foot IK)", *(f"{gap['adapted'][k]:.3f}" for k in legs)],
                                    ["baked frames (moved as a whole)", *(f"{gap['baked'][k]:.1f}" for k in legs)],
                                    ["  of which sunk in", *(f"{report['baked_sinks_cm'][k]:.1f}" for k in legs)],
                                    ["  of which floating", *(f"{report['baked_floats_cm'][k]:.1f}" for k in legs)],
                                    ["the walk on its own flat floor", *(f"{gap['clip_on_flat'][k]:.1f}" for k in legs)],
                                    ["stance frames", *(str(report["stance_frames"][k]) for k in legs)]])
    knee = report["knee_max_deg"]
    print(f"knees: largest interior angle {knee['adapted']:.1f} deg adapted, {knee['baked']:.1f} deg baked "
          "(180 = straight, never past it); pelvis moved "
          f"{100 * report['pelvis_offset_m'][0]:+.1f} to {100 * report['pelvis_offset_m'][1]:+.1f} cm; "
          f"foot IK {report['ik_time_per_frame_us']:.0f} us per frame")
    print(f"wrote {', '.join(report['files'].values())}" + (f", video {report['video']}" if report["video"]
                                                             else " (no video: --no-video, or no rendering here)"))

