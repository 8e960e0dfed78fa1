"""What every ``animkit`` command shares: the command table, model loading, argument types, errors, JSON."""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from animkit.errors import AnimkitError

if TYPE_CHECKING:
    from animkit.io.registry import Format
    from animkit.scene.model import Animation, Scene

#: a sub-command: ``fn(args) -> exit status``
CommandFn = Callable[[argparse.Namespace], int]
COMMANDS: dict[str, tuple[Callable[[argparse.ArgumentParser], object], CommandFn]] = {}


def command(name: str, help_text: str) -> Callable[[CommandFn], CommandFn]:
    """Register ``fn(args) -> int`` as a sub-command with its argument builder."""

    def wrap(fn: CommandFn) -> CommandFn:
        builder = getattr(fn, "_arguments", lambda p: None)
        COMMANDS[name] = (builder, fn)
        fn._help = help_text  # type: ignore[attr-defined]
        return fn

    return wrap


def arguments(builder: Callable[[argparse.ArgumentParser], object]) -> Callable[[CommandFn], CommandFn]:
    """Attach the argument builder of the sub-command below (``command`` reads it)."""

    def wrap(fn: CommandFn) -> CommandFn:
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


def add_player_options(p: argparse.ArgumentParser) -> None:
    """``--skin`` and ``--weapon``: Quake 3 player folders only (``load_model`` refuses them for anything else)."""
    p.add_argument("--skin", metavar="NAME", help="Quake 3 player: the skin (<part>_NAME.skin: default, red, blue ...)")
    p.add_argument("--weapon", metavar="PATH", help="Quake 3 player: an .md3 weapon to attach at tag_weapon")


def open_scene(args: argparse.Namespace, **options: Any) -> Scene:
    import animkit

    if getattr(args, "demo", False):
        if args.file:
            raise UsageError(f"give FILE or --demo, not both (FILE {args.file!r} would be ignored)")
        given = _player_flags(args)
        if given:
            raise UsageError(f"{given}: for Quake 3 player folders; the demo character is not one")
        return animkit.demo_character()
    if not args.file:
        raise UsageError("give a model FILE or --demo")
    return load_model(args.file, args, **options)


def load_model(path: str | os.PathLike[str], args: argparse.Namespace, **options: Any) -> Scene:
    """``animkit.load(path)`` with the command's loader options; one the file's format does not take is a UsageError."""
    import animkit
    from animkit.io.registry import formats

    rate = getattr(args, "ticks_per_second", None)
    if rate is not None:
        if not rate > 0:
            raise UsageError(f"--ticks-per-second must be positive, got {rate:g}")
        options["ticks_per_second"] = rate
    fmt = _known_format(path) if options or _player_flags(args) else None  # only what is to be checked
    options.update(player_options(path, args, fmt))
    for name in options:
        if fmt is not None and name not in fmt.options:
            takers = ", ".join(f"{f.extensions[0]} files" if f.extensions else f"{f.name} folders"
                               for f in formats().values() if name in f.options)
            raise UsageError(f"{path}: --{name.replace('_', '-')} is for {takers}; this is a {fmt.name} "
                             f"{'folder' if fmt.accepts_dir and Path(path).is_dir() else 'file'}")
    return animkit.load(path, **options)


def _known_format(path: str | os.PathLike[str]) -> Format | None:
    """The format of ``path`` (sniffed once for all the option checks), None when it is missing or unknown
    (``animkit.load`` then says so)."""
    from animkit.io.registry import detect

    try:
        return detect(path) if Path(path).exists() else None
    except AnimkitError:  # no format reads it
        return None


def _player_flags(args: argparse.Namespace) -> str:
    """'--skin', '--weapon', '--skin and --weapon' or '' for the player options given."""
    return " and ".join(f"--{n}" for n in ("skin", "weapon") if getattr(args, n, None) is not None)


def player_options(path: str | os.PathLike[str], args: argparse.Namespace, fmt: Format | None) -> dict[str, Any]:
    """``skin`` / ``weapon`` loader options from --skin / --weapon, checked: a player folder (``fmt``, the
    format of ``path``), a weapon file, a skin the folder has (the error lists those it has)."""
    import re

    given = _player_flags(args)
    if not given:
        return {}
    folder = Path(path)
    if not folder.is_dir() or fmt is None or "skin" not in fmt.options:
        what = "a folder without lower/upper/head.md3" if folder.is_dir() else (
            f"an {fmt.extensions[0]} file" if fmt is not None else "not a model file")
        raise UsageError(f"{path}: {given} {'are' if ' and ' in given else 'is'} for Quake 3 player folders "
                         f"(lower/upper/head.md3 + animation.cfg); this is {what}")
    options: dict[str, Any] = {}
    if args.weapon is not None:
        if not Path(args.weapon).is_file():
            raise UsageError(f"--weapon {args.weapon}: no such file")
        options["weapon"] = args.weapon
    if args.skin is not None:
        skins = sorted({m.group(1) for f in folder.iterdir() if (m := re.fullmatch(r"lower_(.+)\.skin", f.name, re.I))})
        if args.skin.lower() not in {s.lower() for s in skins} and args.skin != "default":
            raise UsageError(f"{path}: no skin {args.skin!r} (the folder has: {', '.join(skins) or 'none'})")
        options["skin"] = args.skin
    return options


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
    chosen = {part: getattr(args, part) for part in ("legs", "torso") if getattr(args, part, None)}
    if chosen:
        from animkit.io.registry import format_of

        fmt = format_of(scene)
        if fmt is None or fmt.combine_clips is None or not set(chosen) <= set(fmt.part_clips):
            raise UsageError("--legs/--torso need a Quake 3 player folder (lower/upper/head.md3 + animation.cfg)")
        return fmt.combine_clips(scene, **{**fmt.part_clips, **chosen})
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


def add_json(p: argparse.ArgumentParser) -> None:
    """``--json``: the command's report as one JSON object on stdout instead of tables."""
    p.add_argument("--json", action="store_true", help="one JSON object on stdout (and nothing else there)")


def written(paths: Any) -> list[dict[str, Any]]:
    """[{path, bytes}] of the files a command wrote (for its --json report)."""
    return [{"path": str(f), "bytes": Path(f).stat().st_size} for f in paths]


def print_json(obj: Any) -> None:
    """``obj`` as indented JSON on stdout (NumPy scalars and arrays, paths as plain values)."""
    from animkit.info import json_text

    print(json_text(obj))


def json_default(obj: Any) -> Any:
    from animkit.info import json_default as default

    return default(obj)
