"""``animkit render`` and ``animkit view``: options shared by both; the work is in ``render/``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from animkit.cli.common import (
    UsageError,
    add_json,
    add_player_options,
    add_source,
    arguments,
    clip_warning,
    command,
    finite_float,
    open_scene,
    pick_animation,
    print_json,
    written,
)
from animkit.cli.progress import frames
from animkit.cli.tables import plural

if TYPE_CHECKING:
    from animkit.scene.model import Animation, Scene

def _picture_args(p: argparse.ArgumentParser, size: str, yaw: str) -> None:
    """Options shared by render and view: source, clip, Quake 3 player parts, size, camera, skinning."""
    add_source(p)
    p.add_argument("--animation", help="animation name or index (default: the first)")
    p.add_argument("--legs", help="Quake 3 player: legs clip (e.g. LEGS_RUN), combined with --torso")
    p.add_argument("--torso", help="Quake 3 player: torso clip (e.g. TORSO_ATTACK), combined with --legs")
    add_player_options(p)
    p.add_argument("--size", default=size, help=f"picture size WxH in pixels (default {size})")
    p.add_argument("--yaw", type=finite_float, metavar="DEG",
                   help=f"camera turn about the vertical axis in degrees, 0 = from the front (+Z), 90 = from +X (default {yaw})")
    p.add_argument("--pitch", type=finite_float, default=12.0, metavar="DEG",
                   help="camera height as degrees above the horizon, -89 to 89 (default 12)")
    p.add_argument("--distance", type=finite_float, metavar="M",
                   help="camera distance from the centre of the clip's bounds, in scene units (default: fitted)")
    p.add_argument("--fov", type=finite_float, default=35.0, metavar="DEG", help="vertical field of view (default 35)")
    p.add_argument("--shadow", action=argparse.BooleanOptionalAction, default=True,
                   help="a soft contact shadow on the floor under the model (default on)")
    p.add_argument("--skeleton", action="store_true", help="draw the skeleton and tags over the meshes")
    p.add_argument("--skinning", choices=["gpu", "cpu"], default="gpu",
                   help="skin and lerp frames in the vertex shader (gpu, default) or on the CPU (cpu)")
    p.add_argument("--skinning-method", choices=["lbs", "dqs"], default="lbs",
                   help="linear blend (lbs, default) or dual-quaternion skinning (dqs: no candy-wrapper collapse "
                        "on twisted joints)")
    p.add_argument("--force", action="store_true", help="overwrite the output if it exists")


def _render_args(p: argparse.ArgumentParser) -> None:
    _picture_args(p, "512x512", "0; side 90, orbit starts at 35")
    p.add_argument("-o", "--out", required=True, help="output .png (one time, or numbered frames), .gif or .mp4")
    when = p.add_mutually_exclusive_group()
    when.add_argument("--time", type=finite_float, help="one clip time in seconds")
    when.add_argument("--start", type=finite_float, help="first clip time of a range (default: clip start)")
    p.add_argument("--end", type=finite_float, help="last clip time of a range (default: clip end)")
    p.add_argument("--fps", type=finite_float, default=30.0, help="frames per second of a range / video (default 30)")
    p.add_argument("--view", choices=["front", "side", "orbit"], default="front",
                   help="camera: front (+Z), side (+X) or orbit (turns once around over a video)")
    p.add_argument("--loops", type=int, default=1, metavar="N", help="GIF / MP4: play the frames N times over (default 1)")
    p.add_argument("--background", type=colour, metavar="COLOR",
                   help="a colour name or #rrggbb, or 'transparent' (PNG: RGBA, alpha 0 where nothing is drawn; "
                        "no floor unless --ground)")
    p.add_argument("--ground", action=argparse.BooleanOptionalAction, default=None,
                   help="the checker floor (default on; off with a transparent background)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary line")
    add_json(p)


@command("render", "draw a model offscreen (EGL, no display needed) to a PNG, GIF or MP4")
@arguments(_render_args)
def cmd_render(args: argparse.Namespace) -> int:
    if args.time is not None and args.end is not None:
        raise UsageError("--time and --end do not go together (use --start/--end for a range)")
    check_camera(args)
    if args.loops < 1:
        raise UsageError(f"--loops must be 1 or more, got {args.loops}")
    return run_render(args)


def _view_args(p: argparse.ArgumentParser) -> None:
    _picture_args(p, "960x720", "20")
    p.add_argument("--background", type=opaque_colour, metavar="COLOR", help="a colour name or #rrggbb")
    p.add_argument("--speed", type=finite_float, default=1.0, help="playback speed (default 1)")
    p.add_argument("--frames", type=int, help="stop after this many frames (scripted runs, tests)")
    p.add_argument("--screenshot", help="with --frames: save the last frame to this PNG")


@command("view", "play a model's animations in a window (keys: space, N/P, +/-, arrows, S, L, C, G, H, Q)")
@arguments(_view_args)
def cmd_view(args: argparse.Namespace) -> int:
    if args.screenshot and args.frames is None:
        raise UsageError("--screenshot needs --frames N")
    check_camera(args)
    return run_view(args)


# -- camera and background -----------------------------------------------------------------------


def colour(text: str) -> tuple[float, float, float] | str:
    """An argparse type: 'transparent', or a colour name / #rrggbb as RGB in 0..1."""
    if text.strip().lower() == "transparent":
        return "transparent"
    return opaque_colour(text)


def opaque_colour(text: str) -> tuple[float, float, float]:
    """An argparse type: a colour name (white, navy ...: Pillow's table) or #rrggbb / #rgb, as RGB in 0..1."""
    import re

    spec = text.strip()
    if re.fullmatch(r"#([0-9a-fA-F]{3}|[0-9a-fA-F]{6})", spec):  # no Pillow needed
        digits = spec[1:] if len(spec) == 7 else "".join(2 * c for c in spec[1:])
        red, green, blue = (int(digits[k:k + 2], 16) / 255.0 for k in (0, 2, 4))
        return (red, green, blue)
    try:
        from PIL import ImageColor
    except ImportError:
        raise argparse.ArgumentTypeError(f"{text!r}: colour names need Pillow (pip install 'animkit[render]'); "
                                         "give #rrggbb") from None
    try:
        rgb = ImageColor.getrgb(spec)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a colour (a name such as white, or #rrggbb)") from None
    return (rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0)


def check_camera(args: argparse.Namespace) -> None:
    """--pitch, --fov and --distance within what a camera can be."""
    if not -89.0 <= args.pitch <= 89.0:
        raise UsageError(f"--pitch must be between -89 and 89 degrees, got {args.pitch:g}")
    if not 1.0 <= args.fov <= 170.0:
        raise UsageError(f"--fov must be between 1 and 170 degrees, got {args.fov:g}")
    if args.distance is not None and not args.distance > 0:
        raise UsageError(f"--distance must be positive, got {args.distance:g}")


def camera_options(args: argparse.Namespace) -> dict[str, float]:
    """``framed_camera`` keywords from --yaw / --pitch / --fov / --distance (unset ones keep the framing)."""
    options = {"elevation": args.pitch, "fov_y": args.fov}
    if args.yaw is not None:
        options["azimuth"] = args.yaw
    if args.distance is not None:
        options["distance"] = args.distance
    return options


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
    """The scene (a Quake 3 player with its --skin and --weapon) and the file it came from."""
    return open_scene(args), None if args.demo else args.file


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


def picture_options(args: argparse.Namespace, suffix: str) -> dict[str, Any]:
    """``render_to_file`` keywords for the background, floor, shadow and camera."""
    from animkit.render.renderer import BACKGROUND

    transparent = args.background == "transparent"
    if transparent and suffix != ".png":
        raise UsageError(f"--background transparent needs a .png output ({suffix} has no alpha here)")
    if args.loops > 1 and suffix == ".png":
        raise UsageError("--loops is for .gif and .mp4 outputs")
    ground = args.ground if args.ground is not None else not transparent
    background = BACKGROUND if args.background in (None, "transparent") else args.background
    return {"background": background, "transparent": transparent, "ground": ground, "shadow": args.shadow,
            "camera": camera_options(args)}


def run_render(args: argparse.Namespace) -> int:
    """``animkit render``: one PNG, numbered PNGs, a GIF or an MP4."""
    import time

    import numpy as np

    from animkit.render.video import Panel, check_output, render_to_file

    started = time.perf_counter()
    out = check_output(args.out, args.force)
    size = parse_size(args.size)
    options = picture_options(args, out.suffix.lower())
    scene, path = load_for_render(args)
    loaded = time.perf_counter()
    warn_without_skeleton(args, scene, path)
    anim = pick_animation(scene, args)
    times = np.tile(render_times(args, anim, out.suffix.lower()), args.loops)
    quiet = args.quiet or args.json
    with frames(f"rendering {out.name}", int(times.size), enabled=not quiet) as advance:
        report = render_to_file([Panel(scene, anim, model_path=path)], out, times, size=size, fps=args.fps,
                                view=args.view, skeleton=args.skeleton, skinning=args.skinning, force=args.force,
                                on_frame=advance, method=args.skinning_method, **options)
    if args.json:
        print_json(render_report(args, report, anim, times, options, (loaded - started, time.perf_counter() - started)))
    elif not args.quiet:
        clip = anim.name if anim is not None else "rest pose"
        files = report["files"]
        written = files[0] if len(files) == 1 else f"{len(files)} files {files[0]} ... {files[-1]}"
        print(f"wrote {written}: {plural(report['frames'], 'frame')} of {clip!r} at {report['size'][0]}x{report['size'][1]}, "
              f"{report['frames_per_second']:.1f} frames/s")
    return 0


def render_report(args: argparse.Namespace, report: dict[str, Any], anim: Animation | None, times: Any,
                  options: dict[str, Any], seconds: tuple[float, float]) -> dict[str, Any]:
    """The ``animkit render --json`` object: files written with their sizes, counts, camera, timings."""
    return {
        "command": "render", "source": args.file if not args.demo else "demo character",
        "files": written(report["files"]), "frames": report["frames"], "size": report["size"],
        "animation": anim.name if anim is not None else None,
        "times_s": [float(times[0]), float(times[-1])], "loops": args.loops, "fps": args.fps,
        "camera": {"view": args.view, "yaw_deg": args.yaw, "pitch_deg": args.pitch, "fov_deg": args.fov,
                   "distance": args.distance},
        "background": "transparent" if options["transparent"] else "#{:02x}{:02x}{:02x}".format(
            *(round(255 * c) for c in options["background"])),
        "ground": options["ground"], "shadow": options["shadow"],
        "seconds": {"load": round(seconds[0], 4), "render": round(report["seconds"], 4), "total": round(seconds[1], 4)},
        "frames_per_second": round(report["frames_per_second"], 2),
    }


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
                    start_index=index, speed=args.speed, method=args.skinning_method, shadow=args.shadow,
                    background=args.background, camera=camera_options(args))
    if args.skeleton:
        viewer.skeleton = True
    viewer.run(max_frames=args.frames, screenshot=args.screenshot)
    return 0
