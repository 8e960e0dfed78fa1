"""The ``animkit`` command line: ``main(argv) -> exit code``.

Errors are one clear line on stderr with exit status 2.  Every command that
reports something prints a readable table, or one JSON object with ``--json``.
"""

from __future__ import annotations

import argparse
import json
import numbers
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from animkit.errors import AnimkitError

if TYPE_CHECKING:
    from animkit.scene.model import Animation, Scene

COMMANDS: dict[str, tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]] = {}


def command(name: str, help_text: str):  # noqa: ANN201 - decorator factory
    """Register ``fn(args) -> int`` as a sub-command with its argument builder."""

    def wrap(fn: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        builder = getattr(fn, "_arguments", lambda p: None)
        COMMANDS[name] = (builder, fn)
        fn._help = help_text  # type: ignore[attr-defined]
        return fn

    return wrap


def arguments(builder: Callable[[argparse.ArgumentParser], None]):  # noqa: ANN201
    def wrap(fn: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        fn._arguments = builder  # type: ignore[attr-defined]
        return fn

    return wrap


def add_source(p: argparse.ArgumentParser) -> None:
    """FILE or --demo, shared by every command that reads a model."""
    p.add_argument("file", nargs="?", help="model file (or a Quake 3 player folder)")
    p.add_argument("--demo", action="store_true", help="use the built-in demo character instead of FILE")
    add_load_options(p)


def add_load_options(p: argparse.ArgumentParser) -> None:
    """Loader options a command passes on to ``animkit.load`` (see ``load_model``)."""
    p.add_argument("--ticks-per-second", type=finite_float, metavar="N",
                   help=".x files: ticks per second of animation sets without AnimTicksPerSecond (default 4800)")


def open_scene(args: argparse.Namespace, **options: Any):  # noqa: ANN201 - Scene
    import animkit

    if getattr(args, "demo", False):
        if args.file:
            raise UsageError(f"give FILE or --demo, not both (FILE {args.file!r} would be ignored)")
        return animkit.demo_character()
    if not args.file:
        raise UsageError("give a model FILE or --demo")
    return load_model(args.file, args, **options)


def load_model(path: str | Path, args: argparse.Namespace, **options: Any) -> Scene:
    """``animkit.load(path)`` with the command's loader options; one the file's format does not take is a UsageError."""
    import animkit
    from animkit.io.registry import detect, formats

    rate = getattr(args, "ticks_per_second", None)
    if rate is not None:
        if not rate > 0:
            raise UsageError(f"--ticks-per-second must be positive, got {rate:g}")
        fmt = detect(path) if Path(path).exists() else None
        if fmt is not None and "ticks_per_second" not in fmt.options:
            takers = ", ".join(f.extensions[0] for f in formats().values() if "ticks_per_second" in f.options)
            raise UsageError(f"{path}: --ticks-per-second is for {takers} files; this is a {fmt.name} file")
        options["ticks_per_second"] = rate
    return animkit.load(path, **options)


class OneLineParser(argparse.ArgumentParser):
    """argparse with its errors as one line (and where to find the usage), exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def finite_float(text: str) -> float:
    """An argparse type: a finite number (``nan`` and ``inf`` parse as floats, but are no times or rates)."""
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def clip_warning(animation: Any, time: float) -> None:
    """Say once (a warning) when ``time`` lies outside the clip: sampling holds the first / last key there."""
    import warnings

    if animation is None or not animation.samplers:
        return
    start, end = animation.start, animation.duration
    if time < start - 1e-9 or time > end + 1e-9:
        held = "first" if time < start else "last"
        warnings.warn(f"--time {time:g} s is outside the clip {animation.name!r} ({start:g}..{end:g} s): "
                      f"clamped, the {held} key's pose is shown", UserWarning, stacklevel=2)


class UsageError(AnimkitError):
    """A command-line mistake (exit status 2)."""


def pick_animation(scene: Scene, args: argparse.Namespace) -> Animation | None:
    """--legs/--torso (Quake 3 players), else --animation (name or index), else the first clip."""
    if getattr(args, "legs", None) or getattr(args, "torso", None):
        if "q3_player" not in scene.extras:
            raise UsageError("--legs/--torso need a Quake 3 player folder (lower/upper/head.md3 + animation.cfg)")
        from animkit.io.md3 import player_animation

        return player_animation(scene, args.legs or "LEGS_IDLE", args.torso or "TORSO_STAND")
    name: str | int | None = args.animation
    if isinstance(name, str) and name.isdigit():
        name = int(name)
    if isinstance(name, int) and not 0 <= name < len(scene.animations):
        raise UsageError(f"--animation {name}: the scene has {len(scene.animations)} animations")
    names = [a.name for a in scene.animations]
    if isinstance(name, str) and names and name not in names:
        import difflib

        by_lower = {n.lower(): n for n in reversed(names)}
        close = difflib.get_close_matches(name.lower(), list(by_lower), n=1)
        hint = f"; did you mean {by_lower[close[0]]!r}?" if close else ""
        raise UsageError(f"no animation named {name!r}{hint} (the scene has: {', '.join(names)})")
    return scene.animation(name)


def print_table(title: str, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """A table on stdout: as wide as it needs in a pipe or file, the terminal's width on one
    (headers are words, so they wrap there instead of being cut)."""
    import re

    from rich.console import Console
    from rich.measure import Measurement
    from rich.table import Table
    from rich.text import Text

    cells = [[cell_text(c) for c in r] for r in rows]
    table = Table(title=Text(title), title_justify="left")
    for i, h in enumerate(headers):  # numbers right, words left
        numeric = bool(cells) and all(re.fullmatch(r"-|[-+]?[\d,.]+(e[-+]?\d+)?", r[i]) for r in cells)
        table.add_column(Text(h.replace("_", " ")), justify="right" if numeric else "left")
    for r in cells:
        table.add_row(*map(Text, r))  # Text: a name like 'animkit[gltf]' is not markup
    console = Console()
    if not console.is_terminal:
        wide = Console(width=100_000)
        console = Console(width=Measurement.get(wide, wide.options, table).maximum)
    console.print(table)


def cell_text(value: Any) -> str:
    """Counts with thousands separators, floats to 6 significant digits, the rest as str."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):  # NumPy scalars are registered there too
        return str(value)
    if isinstance(value, numbers.Integral):
        return f"{value:,}"
    return f"{value:,.6g}" if abs(value) >= 1e-4 or value == 0 else f"{value:.3g}"


def plural(count: int, noun: str, nouns: str | None = None) -> str:
    """'1 node', '3 nodes', '1,024 nodes'; ``nouns`` where the plural is not noun + s ('meshes')."""
    return f"{count:,} {noun if count == 1 else nouns or noun + 's'}"


# -- info ---------------------------------------------------------------------------------------


@command("info", "describe a model: meshes, skeleton, animations, materials, memory")
@arguments(lambda p: (add_source(p), p.add_argument("--json", action="store_true", help="one JSON object")))
def cmd_info(args: argparse.Namespace) -> int:
    from animkit.info import describe

    scene = open_scene(args)
    info = describe(scene)
    if args.json:
        print(json.dumps(info, indent=2, default=_json_default))
        return 0
    name = "demo character" if args.demo else args.file
    joints = " + ".join(f"{s['num_joints']:,}" for s in info["skins"])
    skins = plural(len(info["skins"]), "skin") + (f" of {joints} joints" if joints else "")
    print(f"{name}: {info['format']}, {plural(info['num_nodes'], 'node')}, {skins}, "
          f"{info['memory_bytes']:,} bytes of arrays")
    if info["meshes"]:
        print_table("meshes", ["name", "vertices", "triangles", "normals", "uvs", "skinned", "morph targets"],
                    [[m["name"], m["num_vertices"], m["num_triangles"], m["has_normals"], m["has_uvs"],
                      m["skinned"], m["num_morph_targets"]] for m in info["meshes"]])
    if info["animations"]:
        print_table("animations", ["name", "duration s", "channels", "keys"],
                    [[a["name"], a["duration_s"], a["num_channels"], a["num_keys"]]
                     for a in info["animations"]])
    if info["materials"]:
        print_table("materials", ["name", "textures"],
                    [[m["name"], ", ".join(f"{k}: {v}" for k, v in m["textures"].items()) or "-"]
                     for m in info["materials"]])
    for key, value in info.get("details", {}).items():
        _print_detail(key, value)
    return 0


def _print_detail(key: str, value: Any) -> None:
    if isinstance(value, list) and value and isinstance(value[0], dict):
        headers = list(value[0].keys())
        print_table(key, headers, [[row.get(h, "") for h in headers] for row in value])
    elif isinstance(value, dict):
        print_table(key, ["what", "value"], [[k, v] for k, v in value.items()])
    else:
        print(f"{key}: {value}")


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


# -- sample -------------------------------------------------------------------------------------


def _sample_args(p: argparse.ArgumentParser) -> None:
    add_source(p)
    p.add_argument("--animation", help="animation name or index (default: the first)")
    p.add_argument("--legs", help="Quake 3 player: legs clip (e.g. LEGS_RUN), combined with --torso")
    p.add_argument("--torso", help="Quake 3 player: torso clip (e.g. TORSO_ATTACK), combined with --legs")
    p.add_argument("--time", type=finite_float, required=True, help="clip time in seconds")
    p.add_argument("-o", "--out", required=True, help="output file, written as .npz (node_world, node_names, "
                   "mesh_<i>_positions / _normals / _triangles / _name)")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    p.add_argument("--terrain", action="store_true",
                   help="walk the clip across the demo's hills, feet adapted by IK (adds terrain_heights/_extent)")


@command("sample", "evaluate a model at one time and write positions and matrices to .npz")
@arguments(_sample_args)
def cmd_sample(args: argparse.Namespace) -> int:
    import numpy as np

    from animkit.anim.evaluate import Frame, evaluate

    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    scene = open_scene(args)
    anim = pick_animation(scene, args)
    if args.terrain:  # the walk loops on across the hills: any time is inside it
        from animkit.demo.terrain import sample_terrain

        planted, meshes, terrain = sample_terrain(scene, anim, args.time)
        frame = Frame(args.time, planted.world[0], meshes)
    else:
        clip_warning(anim, args.time)
        frame = evaluate(scene, anim, args.time)
    arrays = {"node_world": frame.node_world, "node_names": np.array([n.name for n in scene.nodes], dtype=str),
              "time": np.float64(args.time)}
    if args.terrain:
        arrays.update(terrain_heights=terrain.heights, terrain_extent=np.array(terrain.extent))
    for i, mf in enumerate(frame.meshes):
        arrays[f"mesh_{i}_name"] = np.array(scene.meshes[mf.mesh].name)
        arrays[f"mesh_{i}_positions"] = mf.positions
        arrays[f"mesh_{i}_triangles"] = scene.meshes[mf.mesh].indices
        if mf.normals is not None:
            arrays[f"mesh_{i}_normals"] = mf.normals
    from animkit.io.atomic import atomic_file

    with atomic_file(out, overwrite=args.force) as tmp, open(tmp, "wb") as fh:  # np.savez would add .npz to a name
        np.savez(fh, **arrays)
    kind = "" if out.suffix.lower() == ".npz" else " (an .npz archive)"
    print(f"wrote {out}{kind}: {plural(len(frame.meshes), 'mesh', 'meshes')}, "
          f"{plural(frame.node_world.shape[0], 'node')} at t={args.time:g} s")
    return 0


# -- demo ---------------------------------------------------------------------------------------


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
    from animkit.demo.run import run_demo
    from animkit.demo.terrain import run_terrain_demo

    run = run_terrain_demo if args.terrain else run_demo
    report = run(Path(args.out), animation=args.animation, fps=args.fps, force=args.force,
                 quiet=args.json, video=args.video)
    if args.json:
        print(json.dumps(report, indent=2, default=_json_default))
    return 0


# -- convert ------------------------------------------------------------------------------------

CONVERT_PROGRESS_BYTES = 1 << 20  # show a progress bar from 1 MiB of input on


def _convert_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="IN", help="model file (or a Quake 3 player folder)")
    p.add_argument("output", metavar="OUT", help="output file: .glb (one file) or .gltf (+ .bin and textures)")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    p.add_argument("--max-influences", type=int, choices=[4], default=None,
                   help="keep the strongest 4 joint influences per vertex, renormalised (default: keep all)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show progress (default: on for inputs of 1 MiB or more)")
    add_load_options(p)


def _input_bytes(path: Path) -> int:
    if path.is_dir():
        return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    return path.stat().st_size if path.exists() else 0


@command("convert", "convert a model to glTF 2.0 (.glb / .gltf), telling what could not be carried over")
@arguments(_convert_args)
def cmd_convert(args: argparse.Namespace) -> int:
    import time
    import warnings

    from animkit.errors import LossyConversionWarning

    src, out = Path(args.input), Path(args.output)
    if out.suffix.lower() not in (".glb", ".gltf"):
        raise UsageError(f"{out}: OUT must end in .glb or .gltf")
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    if not src.exists():
        raise UsageError(f"{src}: no such file or folder")
    show = args.progress if args.progress is not None else _input_bytes(src) >= CONVERT_PROGRESS_BYTES
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LossyConversionWarning)
        report = _run_convert(src, out, args, show)
    lost = list(dict.fromkeys(str(w.message) for w in caught if issubclass(w.category, LossyConversionWarning)))
    lost += [line for line in report.lost if line not in lost]
    scene_note = f"{report.bytes:,} bytes in {time.perf_counter() - start:.2f} s"
    print(f"wrote {out}: {scene_note}")
    if lost:
        print(f"not carried over or approximated ({len(lost)}):")
        for line in lost:
            print(f"  - {line}")
    else:
        print("everything was carried over")
    return 0


def _run_convert(src: Path, out: Path, args: argparse.Namespace, show: bool):  # noqa: ANN202 - ExportReport
    from animkit.errors import UnsupportedFeatureError
    from animkit.io.gltf.writer import write_gltf

    max_influences = args.max_influences
    if not show:
        return write_gltf(load_model(src, args), out, max_influences=max_influences, source=src, overwrite=args.force)
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    columns = (TextColumn("{task.description:<12}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
               TimeElapsedColumn())
    with Progress(*columns, transient=True) as bar:
        task = bar.add_task("reading", total=1)
        scene = load_model(src, args)
        if scene is None:
            raise UnsupportedFeatureError(f"{src}: nothing to convert")
        bar.update(task, completed=1)

        def progress(stage: str, done: int, total: int) -> None:
            bar.update(task, description=stage, completed=done, total=max(total, 1))

        return write_gltf(scene, out, max_influences=max_influences, source=src, progress=progress, overwrite=args.force)


# -- render / view ------------------------------------------------------------------------------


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
    from animkit.render.commands import run_render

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
    from animkit.render.commands import run_view

    if args.screenshot and args.frames is None:
        raise UsageError("--screenshot needs --frames N")
    return run_view(args)


# -- compare ------------------------------------------------------------------------------------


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
    from animkit.progress import steps

    with steps("compare", 3, enabled=not args.json) as step:
        report = compare_scene(scene, pick_animation(scene, args), fps=args.fps, repeats=max(1, args.repeats), step=step)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    d, mem, us = report["max_distance"], report["memory_bytes"], report["time_per_frame_us"]
    print(f"{report['animation']!r}: {report['duration_s']:.3f} s, {report['num_instances']} mesh instance(s), "
          f"{report['num_vertices']:,} vertices, baked at {report['fps']:g} fps = {report['num_frames']} frames")
    print_table("memory", ["method", "what", "bytes"],
                [[m, part, f"{n:,}"] for m in ("skeletal", "explicit") for part, n in mem[m].items()])
    print_table("CPU time per frame (median)", ["method", "what", "us"], [
        ["skeletal", "Player.evaluate: sample, hierarchy, palettes, skin every mesh", f"{us['skeletal']:.1f}"],
        ["explicit", "Player.evaluate of the baked frames: two frames in play, lerp", f"{us['explicit']:.1f}"],
        ["explicit", "  bare frame_lerp of every instance", f"{us['explicit_frame_lerp']:.1f}"]])
    print(f"half-way between frames the explicit frames depart from the skeleton by up to {d['between_frames']:.3g} "
          f"({d['between_frames'] / max(report['diagonal'], 1e-12):.2e} of the model's size)")
    print(f"conclusion: {report['conclusion']['line']}")
    return 0


# -- formats ------------------------------------------------------------------------------------


@command("formats", "what reads and writes what, and the optional extra each needs")
@arguments(lambda p: p.add_argument("--json", action="store_true", help="one JSON object"))
def cmd_formats(args: argparse.Namespace) -> int:
    from animkit.io.registry import describe_formats

    rows = describe_formats()
    if args.json:
        print(json.dumps({"formats": rows, "pictures": PICTURE_OUTPUTS}, indent=2))
        return 0

    def needs(row: dict[str, Any]) -> str:
        parts = [f"{what}: animkit[{n['extra']}]" + ("" if n["installed"] else " (not installed)")
                 for what, n in (("read", row["read_needs"]), ("write", row["write_needs"])) if n]
        return ", ".join(parts) or "-"

    print_table("formats", ["format", "extensions", "reads", "writes", "needs", "load options", "what"], [
        [r["name"], " ".join(r["extensions"]) + (" or a folder" if r["reads_folders"] else ""),
         "yes" if r["reads"] else "-", "yes" if r["writes"] else "-", needs(r), ", ".join(r["options"]) or "-",
         r["description"]] for r in rows])
    for p in PICTURE_OUTPUTS:
        print(f"animkit {p['command']} writes {' '.join(p['extensions']) or 'nothing (a window)'}: "
              f"needs animkit[{p['extra']}]")
    return 0


PICTURE_OUTPUTS = [{"command": "render", "extensions": [".png", ".gif", ".mp4"], "extra": "render"},
                   {"command": "view", "extensions": [], "extra": "view"}]
"""Not formats of the registry: pictures, videos and the viewer, and their extras."""


# -- retarget -----------------------------------------------------------------------------------


def _retarget_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="MOCAP", help="the motion: a .bvh file (or any model with a clip)")
    p.add_argument("paths", nargs="+", metavar="TARGET OUT", help="the character model and the output .glb "
                   "(with --demo: OUT only)")
    p.add_argument("--demo", action="store_true", help="retarget onto the built-in demo character")
    p.add_argument("--map", help="JSON file {target joint: source joint} applied over the automatic humanoid map")
    p.add_argument("--fps", type=finite_float, help="resample at this rate (default: the mocap's own key times)")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")


@command("retarget", "play a mocap clip on another character; writes the character with that clip as .glb")
@arguments(_retarget_args)
def cmd_retarget(args: argparse.Namespace) -> int:
    import animkit
    from animkit.io.atomic import atomic_file
    from animkit.ops.retarget import read_joint_map, retarget

    if len(args.paths) != (1 if args.demo else 2):
        raise UsageError("give MOCAP TARGET OUT, or MOCAP --demo OUT")
    out = Path(args.paths[-1])
    if out.suffix.lower() != ".glb":
        raise UsageError(f"{out}: OUT must end in .glb")
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    if args.fps is not None and not args.fps > 0:
        raise UsageError(f"--fps must be positive, got {args.fps}")
    joint_map = read_joint_map(args.map) if args.map else None
    source = animkit.load(args.file)
    target = animkit.demo_character() if args.demo else animkit.load(args.paths[0])
    clip = retarget(source, None, target, joint_map, fps=args.fps)
    target.animations = [clip]
    with atomic_file(out, overwrite=args.force) as tmp:
        animkit.save(target, tmp)
    info = clip.extras["retarget"]
    print(f"wrote {out}: {clip.name!r}, {clip.duration:.2f} s, {clip.samplers[0].num_keys} keys, "
          f"{len(info['joint_map'])} joints mapped, root scale {info['scale']:.4g}")
    return 0


# -- main ---------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    from animkit import __version__

    parser = OneLineParser(prog="animkit", description="game-character animation toolkit")
    parser.add_argument("--version", action="version", version=f"animkit {__version__}")
    parser.add_argument("--debug", action="store_true", help="on an error, show its traceback too")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (builder, fn) in COMMANDS.items():
        p = sub.add_parser(name, help=fn._help, description=fn._help)  # type: ignore[attr-defined]
        builder(p)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="on an error, show its traceback too")
        p.set_defaults(func=fn)
    return parser


def _one_line(text: object, limit: int = 300) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _show_warning(command: str) -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints ``animkit COMMAND: warning: message`` as one line on stderr."""

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None,
             line: str | None = None) -> None:
        print(f"animkit {command}: warning: {_one_line(message, 2000)}", file=file or sys.stderr)

    return show


def _unexpected(args: argparse.Namespace, exc: Exception) -> str:
    """One line for an exception no command expected: the model, the exception, where in animkit it was raised."""
    import traceback

    import animkit

    subject = getattr(args, "file", None) or getattr(args, "input", None)
    if not subject:
        subject = "the demo character" if getattr(args, "demo", False) or args.command == "demo" else "no model"
    kind = type(exc).__qualname__ if type(exc).__module__ == "builtins" else f"{type(exc).__module__}.{type(exc).__qualname__}"
    what = f"{kind}: {_one_line(exc)}" if str(exc).strip() else kind
    package = Path(animkit.__file__).resolve().parent
    ours = [f for f in traceback.extract_tb(exc.__traceback__) if Path(f.filename).resolve().is_relative_to(package)]
    f = ours[-1]  # never empty: main() itself is in the package
    where = f"{Path(f.filename).resolve().relative_to(package.parent).as_posix()}:{f.lineno} in {f.name}"
    return f"animkit {args.command}: unexpected error on {subject}: {what} (at {where}; --debug shows the traceback)"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 unexpected failure, 2 error).

    Every failure is one line on stderr (``--debug`` prints the traceback before it);
    warnings are one ``animkit COMMAND: warning: ...`` line each.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its one line
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    import traceback
    import warnings

    debug = getattr(args, "debug", False)
    with warnings.catch_warnings():  # restores showwarning afterwards
        warnings.showwarning = _show_warning(args.command)
        try:
            return int(args.func(args))
        except (AnimkitError, OSError, KeyError, ValueError) as exc:
            if debug:
                traceback.print_exc()
            message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
            print(f"animkit {args.command}: error: {message}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("animkit: interrupted", file=sys.stderr)
            return 130
        except Exception as exc:  # noqa: BLE001 - a bug: one line and status 1, the traceback with --debug
            if debug:
                traceback.print_exc()
            print(_unexpected(args, exc), file=sys.stderr)
            return 1
