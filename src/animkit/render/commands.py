"""What ``animkit render`` and ``animkit view`` do, given their parsed arguments (see ``animkit.cli``).

Kept out of ``cli.py`` so the command line stays a thin table of options; every
problem is raised as an ``AnimkitError`` / ``OSError`` / ``ValueError`` that the
CLI prints as one line with exit status 2.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from animkit.cli import open_scene, pick_animation, plural
from animkit.errors import AnimkitError
from animkit.scene.model import Animation, Scene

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
        from animkit.cli import clip_warning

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
    report = render_to_file([Panel(scene, anim, model_path=path)], out, times, size=size, fps=args.fps,
                            view=args.view, skeleton=args.skeleton, skinning=args.skinning, ground=not args.no_ground,
                            force=args.force, progress=not args.quiet, method=args.skinning_method)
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
