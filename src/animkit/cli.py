"""The ``animkit`` command line: ``main(argv) -> exit code``.

Errors are one clear line on stderr with exit status 2.  Every command that
reports something prints a readable table, or one JSON object with ``--json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import AnimkitError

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


def open_scene(args: argparse.Namespace, **options: Any):  # noqa: ANN201 - Scene
    import animkit

    if getattr(args, "demo", False):
        return animkit.demo_character()
    if not args.file:
        raise UsageError("give a model FILE or --demo")
    return animkit.load(args.file, **options)


class UsageError(AnimkitError):
    """A command-line mistake (exit status 2)."""


def print_table(title: str, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, title_justify="left")
    for h in headers:
        table.add_column(h, justify="left" if h in ("name", "mesh", "animation", "method", "what") else "right")
    for r in rows:
        table.add_row(*[str(c) for c in r])
    Console(width=120).print(table)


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
    print(f"{name}: {info['format']}, {info['num_nodes']} nodes, {len(info['skins'])} skins, "
          f"{info['memory_bytes']:,} bytes of arrays")
    print_table("meshes", ["name", "vertices", "triangles", "normals", "uvs", "skinned", "morph targets"],
                [[m["name"], m["num_vertices"], m["num_triangles"], m["has_normals"], m["has_uvs"],
                  m["skinned"], m["num_morph_targets"]] for m in info["meshes"]])
    if info["animations"]:
        print_table("animations", ["name", "duration s", "channels", "keys"],
                    [[a["name"], f"{a['duration_s']:.3f}", a["num_channels"], a["num_keys"]]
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
    p.add_argument("--time", type=float, required=True, help="clip time in seconds")
    p.add_argument("-o", "--out", required=True, help="output .npz")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")


@command("sample", "evaluate a model at one time and write positions and matrices to .npz")
@arguments(_sample_args)
def cmd_sample(args: argparse.Namespace) -> int:
    from animkit.anim.evaluate import evaluate

    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    scene = open_scene(args)
    anim: str | int | None = args.animation
    if anim is not None and anim.isdigit():
        anim = int(anim)
    frame = evaluate(scene, anim, args.time)
    arrays = {"node_world": frame.node_world, "time": np.float64(args.time)}
    for i, mf in enumerate(frame.meshes):
        arrays[f"mesh_{i}_positions"] = mf.positions
        if mf.normals is not None:
            arrays[f"mesh_{i}_normals"] = mf.normals
    np.savez(out, **arrays)
    print(f"wrote {out}: {len(frame.meshes)} meshes, {frame.node_world.shape[0]} nodes at t={args.time:g} s")
    return 0


# -- demo ---------------------------------------------------------------------------------------


def _demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="demo-out", help="folder for the frames (default: demo-out)")
    p.add_argument("--animation", default="walk", help="clip to play (walk or wave)")
    p.add_argument("--fps", type=float, default=30.0, help="baking and playback rate")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--force", action="store_true", help="overwrite files already in --out")


@command("demo", "the main job: play the demo character skeletally and as baked frames, compare the costs")
@arguments(_demo_args)
def cmd_demo(args: argparse.Namespace) -> int:
    from animkit.demo.run import run_demo

    report = run_demo(Path(args.out), animation=args.animation, fps=args.fps, force=args.force,
                      quiet=args.json)
    if args.json:
        print(json.dumps(report, indent=2, default=_json_default))
    return 0


# -- main ---------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    from animkit import __version__

    parser = argparse.ArgumentParser(prog="animkit", description="game-character animation toolkit")
    parser.add_argument("--version", action="version", version=f"animkit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (builder, fn) in COMMANDS.items():
        p = sub.add_parser(name, help=fn._help, description=fn._help)  # type: ignore[attr-defined]
        builder(p)
        p.set_defaults(func=fn)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its one line
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except (AnimkitError, OSError, KeyError, ValueError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"animkit {args.command}: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("animkit: interrupted", file=sys.stderr)
        return 130
