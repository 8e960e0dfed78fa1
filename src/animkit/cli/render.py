"""``animkit render`` and ``animkit view``: options shared by both; the work is in ``render/``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from animkit.cli.common import UsageError, add_source, arguments, clip_warning, command, finite_float, open_scene, pick_animation
from animkit.cli.progress import frames
from animkit.cli.tables import plural
from animkit.errors import AnimkitError

if TYPE_CHECKING:
    from animkit.scene.model import Animation, Scene

def _picture_args(p: argparse.ArgumentParser, size: str) -> None:
    """Options shared by render and view: source, clip, Quake 3 player parts, size, skinning."""
    add_source(p)
    p.add_argument("--animation", help="animation name or index (default: the first)")
    p.add_argument("--legs", help="Quake 3 player: legs clip (e.g. LEGS_RUN), combined with --torso")
    p.add_argument("--torso", help="Quake 3 player: torso clip (e.g. TORSO_ATTACK), combined with --legs")
    p.add_argument("--weapon", help="Quake 3 player: an .md3 weapon to attach at tag_weapon")
    p.add_argument("--size", default=size, help=f"picture size WxH in pixels (default {size})")
    p.add_argument("--skeleton", action="store_true", help="draw the skeleton and tags over the meshes")
    p.add_argument("--skinning", choices=["gpu", "cpu"], default="gpu",
                   help="skin and lerp frames in the vertex shader (gpu, default) or on the CPU (cpu)")
    p.add_argument("--skinning-method", choices=["lbs", "dqs"], default="lbs",
                   help="linear blend (lbs, default) or dual-quaternion skinning (dqs: no candy-wrapper collapse "
                        "on twisted joints)")
    p.add_argument("--force", action="store_true", help="overwrite the output if it exists")


def _render_args(p: argparse.ArgumentParser) -> None:
    _picture_args(p, "512x512")
    p.add_argument("-o", "--out", required=True, help="output .png (one time, or numbered frames), .gif or .mp4")
    when = p.add_mutually_exclusive_group()
    when.add_argument("--time", type=finite_float, help="one clip time in seconds")
    when.add_argument("--start", type=finite_float, help="first clip time of a range (default: clip start)")
    p.add_argument("--end", type=finite_float, help="last clip time of a range (default: clip end)")
    p.add_argument("--fps", type=finite_float, default=30.0, help="frames per second of a range / video (default 30)")
    p.add_argument("--view", choices=["front", "side", "orbit"], default="front",
                   help="camera: front (+Z), side (+X) or orbit (turns once around over a video)")
    p.add_argument("--no-ground", action="store_true", help="no checker floor")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary line")


@command("render", "draw a model offscreen (EGL, no display needed) to a PNG, GIF or MP4")
@arguments(_render_args)
def cmd_render(args: argparse.Namespace) -> int:
    if args.time is not None and args.end is not None:
        raise UsageError("--time and --end do not go together (use --start/--end for a range)")
    return run_render(args)


def _view_args(p: argparse.ArgumentParser) -> None:
    _picture_args(p, "960x720")
    p.add_argument("--speed", type=finite_float, default=1.0, help="playback speed (default 1)")
    p.add_argument("--frames", type=int, help="stop after this many frames (scripted runs, tests)")
    p.add_argument("--screenshot", help="with --frames: save the last frame to this PNG")


@command("view", "play a model's animations in a window (keys: space, N/P, +/-, arrows, S, L, C, G, H, Q)")
@arguments(_view_args)
def cmd_view(args: argparse.Namespace) -> int:
    if args.screenshot and args.frames is None:
        raise UsageError("--screenshot needs --frames N")
    return run_view(args)


# -- the work ---------------------------------------------------------------------------------

STILL_VIDEO_SECONDS = 4.0


def parse_size(text: str) -> tuple[int, int]:
    """'640x480' -> (640, 480); both between 16 and 8192."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"--size must look like 640x480, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise ValueError(f"--size {text}: width and height must be between 16 and 8192")
    return w, h


def load_for_render(args: argparse.Namespace) -> tuple[Scene, str | None]:
    """The scene (with --weapon attached to a Quake 3 player) and the file it came from."""
    options: dict[str, Any] = {}
    if getattr(args, "weapon", None) and not args.demo:
        options["weapon"] = args.weapon
    try:
        return open_scene(args, **options), None if args.demo else args.file
    except TypeError as exc:  # an option this format does not take (e.g. --weapon on one .md3 file)
        raise AnimkitError(f"{args.file}: {exc}") from None


def warn_without_skeleton(args: argparse.Namespace, scene: Scene, path: str | None) -> None:
    """--skeleton on a model with no bones or tags to draw says so (it would draw nothing silently)."""
    import warnings

    from animkit.render.renderer import has_skeleton

    if args.skeleton and not has_skeleton(scene):
        warnings.warn(f"--skeleton: {path or 'the model'} has no skeleton or tags to draw", stacklevel=2)


def render_times(args: argparse.Namespace, animation: Animation | None, suffix: str) -> Any:
    """The clip times to draw: --time, else --start/--end at --fps (default the whole clip for videos;
    4 s of the rest pose for a model without animation)."""
    import numpy as np

    from animkit.render.video import clip_times

    if args.time is not None:
        clip_warning(animation, args.time)
        return np.array([args.time])
    start = animation.start if animation is not None else 0.0
    if args.start is None and args.end is None:
        if suffix == ".png":
            return np.array([start])
        if animation is None or animation.duration <= start:  # a still model: 4 s (a turntable with --view orbit)
            return np.full(int(round(STILL_VIDEO_SECONDS * args.fps)), start)
    return clip_times(animation, args.fps, args.start, args.end)


def run_render(args: argparse.Namespace) -> int:
    """``animkit render``: one PNG, numbered PNGs, a GIF or an MP4."""
    from animkit.render.video import Panel, check_output, render_to_file

    out = check_output(args.out, args.force)
    size = parse_size(args.size)
    scene, path = load_for_render(args)
    warn_without_skeleton(args, scene, path)
    anim = pick_animation(scene, args)
    times = render_times(args, anim, out.suffix.lower())
    with frames(f"rendering {out.name}", int(times.size), enabled=not args.quiet) as advance:
        report = render_to_file([Panel(scene, anim, model_path=path)], out, times, size=size, fps=args.fps,
                                view=args.view, skeleton=args.skeleton, skinning=args.skinning,
                                ground=not args.no_ground, force=args.force, on_frame=advance,
                                method=args.skinning_method)
    if not args.quiet:
        clip = anim.name if anim is not None else "rest pose"
        files = report["files"]
        written = files[0] if len(files) == 1 else f"{len(files)} files {files[0]} ... {files[-1]}"
        print(f"wrote {written}: {plural(report['frames'], 'frame')} of {clip!r} at {report['size'][0]}x{report['size'][1]}, "
              f"{report['frames_per_second']:.1f} frames/s")
    return 0


def run_view(args: argparse.Namespace) -> int:
    """``animkit view``: the interactive window (``--frames N --screenshot PNG`` for a scripted run)."""
    from animkit.render.textures import load_textures
    from animkit.render.viewer import Viewer

    size = parse_size(args.size)
    if args.screenshot and Path(args.screenshot).exists() and not args.force:
        raise FileExistsError(f"{args.screenshot} exists; pass --force to overwrite it")
    scene, path = load_for_render(args)
    warn_without_skeleton(args, scene, path)
    first = pick_animation(scene, args)
    clips = list(scene.animations)
    if first is not None and all(first is not a for a in clips):
        clips.insert(0, first)
    index = next((i for i, a in enumerate(clips) if a is first), 0)
    title = f"animkit view - {Path(path).name if path else 'demo character'}"
    viewer = Viewer(scene, clips, size, skinning=args.skinning, textures=load_textures(scene, path), title=title,
                    start_index=index, speed=args.speed, method=args.skinning_method)
    if args.skeleton:
        viewer.skeleton = True
    viewer.run(max_frames=args.frames, screenshot=args.screenshot)
    return 0
