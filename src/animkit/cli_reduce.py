"""The bodies of ``animkit reduce`` and of ``animkit convert`` to .md2 / .md3 (argparse stays in cli.py).

``animkit reduce IN OUT``: every skeletal clip through ``ops.compress`` (one
hierarchical error bound), every vertex-animated clip through
``ops.frames.compress_frames`` (stored frames that lerp reproduces dropped), the
result written as glTF; prints keys and bytes before and after, the ratio, the
max and 99th percentile error and the optimal-key comparison.  ``--max-error``
is millimetres (scene units taken as metres, glTF's unit) or ``N%`` of the
skeleton's (or model's) size; default 0.03 %.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from animkit.errors import AnimkitError

DEFAULT_ERROR = "0.03%"


class ReduceUsageError(AnimkitError):
    """A bad ``animkit reduce`` argument."""


def parse_length(text: str, size: float, what: str) -> float:
    """``N%`` of ``size``, or N millimetres in metres (scene units); positive."""
    raw = text.strip()
    try:
        value = float(raw[:-1]) / 100.0 * size if raw.endswith("%") else float(raw) / 1000.0
    except ValueError:
        raise ReduceUsageError(f"{what} {text!r}: give millimetres (e.g. 0.5) or a percentage of the "
                               "skeleton's size (e.g. 0.03%)") from None
    if not value > 0:
        raise ReduceUsageError(f"{what} {text!r} must be positive")
    return value


def reduce_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="IN", help="model file (or a Quake 3 player folder)")
    p.add_argument("output", metavar="OUT", help="output .glb or .gltf")
    p.add_argument("--max-error", metavar="MM", default=DEFAULT_ERROR,
                   help="largest virtual-vertex error: millimetres (scene units as metres) or N%% of the "
                        f"skeleton's size (default {DEFAULT_ERROR})")
    p.add_argument("--shell", metavar="MM", help="shell distance of the virtual vertices: millimetres or N%% "
                                                 "(default 1.76%%: ACL's 3 cm on a 1.7 m character)")
    p.add_argument("--no-quantize", action="store_true", help="keep rotations float32 (default: 16-bit)")
    p.add_argument("--no-optimal", action="store_true", help="skip the exact optimal-key comparison (faster)")
    p.add_argument("--json", action="store_true", help="one JSON object")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")


def run_reduce(args: argparse.Namespace) -> int:
    import animkit
    from animkit.io.atomic import atomic_folder, check_target
    from animkit.io.gltf.writer import write_gltf
    from animkit.ops.frames import compress_scene

    src, out = Path(args.input), Path(args.output)
    if out.suffix.lower() not in (".glb", ".gltf"):
        raise ReduceUsageError(f"{out}: OUT must end in .glb or .gltf")
    check_target(out, args.force)
    scene = animkit.load(src)
    from animkit.ops.pose_error import skeleton_size

    size = skeleton_size(scene, scene.animation())
    bound = parse_length(args.max_error, size, "--max-error")
    shell = None if args.shell is None else parse_length(args.shell, size, "--shell")
    reduced, result = compress_scene(scene, bound, shell_distance=shell, quantize=not args.no_quantize,
                                     optimal=not args.no_optimal)
    with atomic_folder(out, args.force) as folder:
        export = write_gltf(reduced, folder / out.name, source=src)
    summary = {"input": str(src), "output": str(out), "bytes_written": export.bytes, "size": size,
               "max_error": bound, **result.as_dict()}
    if args.json:
        print(json.dumps(summary, indent=2, default=_plain))
    else:
        print_summary(summary)
    return 0


def _plain(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def print_summary(s: dict[str, Any]) -> None:
    from animkit.cli import print_table

    size = s["size"]
    print(f"wrote {s['output']}: {s['bytes_written']:,} bytes; error bound {s['max_error']:.4g} "
          f"({100 * s['max_error'] / size:.4f} % of the size {size:.4g})")
    clips = s["clips"]
    if clips:
        print_table("skeletal clips", ["name", "keys", "raw float32 B", "glTF B", "ratio", "max / p99 error %",
                                       "RDP / optimal keys"],
                    [[c["name"], f"{c['keys_before']:,} -> {c['keys_after']:,}", f"{c['raw_bytes']:,}",
                      f"{c['bytes_before']:,} -> {c['bytes_after']:,}", f"{c['ratio']:.2f}:1",
                      f"{100 * c['max_error'] / c['size']:.4f} / {100 * c['p99_error'] / c['size']:.4f}",
                      f"{c['keys_rdp']:,} / -" if c["keys_optimal"] is None else
                      f"{c['keys_rdp']:,} / {c['keys_optimal']:,} ({100 * c['gap_to_optimal']:+.1f} %)"]
                     for c in clips])
        for c in clips:
            if c["mesh_error"]:
                print(f"  {c['name']}: mesh vertices move up to {c['mesh_error'][0]:.4g} (p99 {c['mesh_error'][1]:.4g})")
    frames = s["frames"]
    if frames:
        print_table("vertex animation (stored frames)", ["mesh", "frames", "bytes", "ratio", "max error"],
                    [[f["mesh"], f"{f['frames_before']} -> {f['frames_after']}",
                      f"{f['bytes_before']:,} -> {f['bytes_after']:,}", f"{f['ratio']:.2f}:1",
                      f"{f['max_error']:.4g}"] for f in frames])
    if not clips and not frames:
        print("nothing to reduce: the model has no animation")


def compare_rows(report: dict[str, Any]) -> list[list[str]]:
    """The CPU rows of ``animkit compare`` for the compressed forms, and a line on what they dropped."""
    us, red = report["time_per_frame_us"], report["reduced"]
    print(f"compressed forms within {red['bound']:.3g} (0.03 % of the character's size): clip "
          f"{red['clip_keys'][0]:,} -> {red['clip_keys'][1]:,} keys ({red['clip_ratio_raw']:.2f}:1 over raw float32, "
          f"max error {red['clip_max_error']:.3g}); frames {red['frames'][0]} -> {red['frames'][1]} "
          f"(max error {red['frames_max_error']:.3g})")
    return [["skeletal reduced", "Player.evaluate with the compressed clip", f"{us['skeletal_reduced']:.1f}"],
            ["explicit reduced", "Player.evaluate of the frames lerp still needs", f"{us['explicit_reduced']:.1f}"]]


# -- convert to .md2 / .md3 -------------------------------------------------------------------------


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
        raise ReduceUsageError(f"{src}: no such file or folder")
    md3 = out.suffix.lower() == ".md3"
    fps = args.fps if args.fps is not None else (15.0 if md3 else 10.0)
    if not fps > 0 or not args.scale > 0:
        raise ReduceUsageError("--fps and --scale must be positive")
    scene = animkit.load(src)
    tags = dict(_tag_option(t) for t in args.tag or [])
    if md3:
        from animkit.io.md3_write import save

        baked = save(scene, out, fps, args.animation, args.scale, tags, force=args.force)
    else:
        if tags:
            raise ReduceUsageError("--tag is for .md3 (MD2 has no tags)")
        from animkit.io.md2_write import save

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
        raise ReduceUsageError(f"--tag {text!r}: give NODE=NAME, e.g. RightHand=tag_weapon")
    return node, name
