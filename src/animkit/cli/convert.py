"""``animkit convert``: a model to glTF 2.0, or baked to Quake .md2 / .md3."""

from __future__ import annotations

import argparse
from pathlib import Path

from animkit.cli.common import UsageError, add_load_options, arguments, command, load_model

CONVERT_PROGRESS_BYTES = 1 << 20  # show a progress bar from 1 MiB of input on


def _convert_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="IN", help="model file (or a Quake 3 player folder)")
    p.add_argument("output", metavar="OUT", help="output file: .glb (one file), .gltf (+ .bin and textures), "
                                                 "or .md2 / .md3 (every clip baked at --fps)")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    p.add_argument("--max-influences", type=int, choices=[4], default=None,
                   help="keep the strongest 4 joint influences per vertex, renormalised (default: keep all)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show progress (default: on for inputs of 1 MiB or more)")
    add_load_options(p)

    quake_arguments(p)


def _input_bytes(path: Path) -> int:
    if path.is_dir():
        return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    return path.stat().st_size if path.exists() else 0


@command("convert", "convert a model to glTF 2.0 (.glb / .gltf) or bake it to Quake .md2 / .md3, telling what "
                    "could not be carried over")
@arguments(_convert_args)
def cmd_convert(args: argparse.Namespace) -> int:
    import time
    import warnings

    from animkit.errors import LossyConversionWarning

    src, out = Path(args.input), Path(args.output)
    if out.suffix.lower() in (".md2", ".md3"):
        return run_quake_convert(args)
    if out.suffix.lower() not in (".glb", ".gltf"):
        raise UsageError(f"{out}: OUT must end in .glb or .gltf (glTF), or .md2 / .md3 (Quake)")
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


def _run_convert(src: Path, out: Path, args: argparse.Namespace, show: bool):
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


# -- to .md2 / .md3 ------------------------------------------------------------------------------


def quake_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``animkit convert`` that only .md2 / .md3 outputs read."""
    p.add_argument("--fps", type=float, help=".md2/.md3: frames per second of the bake (default 10 / 15)")
    p.add_argument("--animation", action="append", help=".md2/.md3: a clip to bake (repeatable; default: all)")
    p.add_argument("--scale", type=float, default=1.0, help=".md2/.md3: Quake units per scene unit (default 1)")
    p.add_argument("--tag", action="append", metavar="NODE=NAME",
                   help=".md3: also write node NODE as tag NAME (nodes named tag_* always are)")


def run_quake_convert(args: argparse.Namespace) -> int:
    """``animkit convert IN out.md2|out.md3``: bake every clip and write the Quake file atomically."""
    import animkit
    from animkit.io.atomic import check_target

    src, out = Path(args.input), Path(args.output)
    check_target(out, args.force)
    if not src.exists():
        raise UsageError(f"{src}: no such file or folder")
    md3 = out.suffix.lower() == ".md3"
    fps = args.fps if args.fps is not None else (15.0 if md3 else 10.0)
    if not fps > 0 or not args.scale > 0:
        raise UsageError("--fps and --scale must be positive")
    scene = animkit.load(src)
    tags = dict(_tag_option(t) for t in args.tag or [])
    if md3:
        from animkit.io.quake.md3_write import save

        baked = save(scene, out, fps, args.animation, args.scale, tags, force=args.force)
    else:
        if tags:
            raise UsageError("--tag is for .md3 (MD2 has no tags)")
        from animkit.io.quake.md2_write import save

        baked = save(scene, out, fps, args.animation, args.scale, force=args.force)
    verts = sum(s.positions.shape[1] for s in baked.surfaces)
    tris = sum(s.triangles.shape[0] for s in baked.surfaces)
    clips = ", ".join(f"{name} ({count})" for name, _, count in baked.clips)
    print(f"wrote {out}: {out.stat().st_size:,} bytes, {baked.num_frames} frames at {fps:g} fps, {verts} vertices, "
          f"{tris} triangles in {len(baked.surfaces) if md3 else 1} surface(s)"
          + (f", tags {', '.join(baked.tags)}" if md3 and baked.tags else ""))
    print(f"clips: {clips}")
    return 0


def _tag_option(text: str) -> tuple[str, str]:
    node, sep, name = text.partition("=")
    if not sep or not node or not name:
        raise UsageError(f"--tag {text!r}: give NODE=NAME, e.g. RightHand=tag_weapon")
    return node, name
