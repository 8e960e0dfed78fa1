"""``animkit reduce``.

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
from pathlib import Path
from typing import Any

from animkit.cli.common import UsageError, arguments, command, print_json
from animkit.cli.tables import print_table

DEFAULT_ERROR = "0.03%"


def parse_length(text: str, size: float, what: str) -> float:
    """``N%`` of ``size``, or N millimetres in metres (scene units); positive."""
    raw = text.strip()
    try:
        value = float(raw[:-1]) / 100.0 * size if raw.endswith("%") else float(raw) / 1000.0
    except ValueError:
        raise UsageError(f"{what} {text!r}: give millimetres (e.g. 0.5) or a percentage of the "
                               "skeleton's size (e.g. 0.03%)") from None
    if not value > 0:
        raise UsageError(f"{what} {text!r} must be positive")
    return value


def reduce_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", metavar="IN", help="model file (or a Quake 3 player folder)")
    p.add_argument("output", metavar="OUT", help="output .glb or .gltf")
    p.add_argument("--max-error", metavar="MM", default=DEFAULT_ERROR,
                   help="largest virtual-vertex error: millimetres (scene units as metres) or N%% of the "
                        f"skeleton's size (default {DEFAULT_ERROR.replace('%', '%%')})")
    p.add_argument("--shell", metavar="MM", help="shell distance of the virtual vertices: millimetres or N%% "
                                                 "(default 1.76%%: ACL's 3 cm on a 1.7 m character)")
    p.add_argument("--no-quantize", action="store_true", help="keep rotations float32 (default: 16-bit)")
    p.add_argument("--no-optimal", action="store_true", help="skip the exact optimal-key comparison (faster)")
    p.add_argument("--compensate", action="store_true",
                   help="also try children re-targeted to their parent's approximation (slower; kept where smaller)")
    p.add_argument("--fit", action="store_true",
                   help="also try least-squares fitted key values (keys off the samples; slower; kept where smaller)")
    p.add_argument("--fps", type=float, metavar="N",
                   help="resample skeletal clips to N fps first (ACL's CMU figures are at 24); the bound then holds "
                        "against the resampled clip, and the error against the clip as loaded is printed too")
    p.add_argument("--json", action="store_true", help="one JSON object")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")


def run_reduce(args: argparse.Namespace) -> int:
    import animkit
    from animkit.io.atomic import atomic_folder, check_target
    from animkit.io.gltf.writer import write_gltf
    from animkit.ops.frames import compress_scene

    src, out = Path(args.input), Path(args.output)
    if out.suffix.lower() not in (".glb", ".gltf"):
        raise UsageError(f"{out}: OUT must end in .glb or .gltf")
    check_target(out, args.force)
    if args.fps is not None and not (args.fps > 0 and args.fps < 1e6):
        raise UsageError(f"--fps {args.fps:g} must be a positive rate")
    scene = animkit.load(src)
    from animkit.ops.pose_error import skeleton_size

    size = skeleton_size(scene, scene.animation())
    bound = parse_length(args.max_error, size, "--max-error")
    shell = None if args.shell is None else parse_length(args.shell, size, "--shell")
    reduced, result = compress_scene(scene, bound, shell_distance=shell, quantize=not args.no_quantize,
                                     optimal=not args.no_optimal, compensate=args.compensate, fit=args.fit,
                                     fps=args.fps)
    with atomic_folder(out, args.force) as folder:
        export = write_gltf(reduced, folder / out.name, source=src)
    summary = {"input": str(src), "output": str(out), "bytes_written": export.bytes, "size": size,
               "max_error": bound, **result.as_dict()}
    if args.json:
        print_json(summary)
    else:
        print_summary(summary)
    return 0


def print_summary(s: dict[str, Any]) -> None:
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
            kinds = ", ".join(f"{k} {v:,}" for k, v in c["bytes_by_kind"].items())
            print(f"  {c['name']}: bytes written by kind: {kinds}; {c['ratio_qvv']:.2f}:1 over ACL's raw size "
                  f"({c['qvv_bytes']:,} B: 10 float32 per animated joint per sample); {c['tracks_rest']} tracks at "
                  f"their rest value dropped, {c['tracks_constant']} held by one key"
                  + ("; children compensated" if c["compensated"] else ""))
            if c["fps"] is not None:
                src_err = c["source_error"]
                print(f"  {c['name']}: resampled to {c['fps']:g} fps first: {c['ratio_source']:.2f}:1 over the raw "
                      f"float32 keys as loaded ({c['raw_bytes_source']:,} B); against the clip as loaded the error "
                      f"is {100 * src_err[0] / c['size']:.4f} % max, {100 * src_err[1] / c['size']:.4f} % p99 (resampling "
                      "included)")
            if c["tracks_fitted"]:
                print(f"  {c['name']}: {c['tracks_fitted']} tracks written with least-squares fitted keys")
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


@command("reduce", "compress every clip under one error bound (virtual vertices through the hierarchy) to glTF")
@arguments(reduce_arguments)
def cmd_reduce(args: argparse.Namespace) -> int:
    return run_reduce(args)
