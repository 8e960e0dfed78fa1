"""``animkit batch convert / info / sample / report``: every model under a folder, on Dask.

The work is ``animkit.batch`` (discovery, the manifest, the Dask run); this module checks the
arguments, shows the progress on stderr and prints the summary (a table, or ``--json``).
Exit status: 0 when the run finished, also when some models failed (they are rows of the
summary and the manifest: read ``failed`` in ``--json``); 2 for a usage error or a missing
Dask; 130 when interrupted (the summary of what finished is printed first).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from animkit.cli.common import UsageError, add_load_options, arguments, command, finite_float, print_json
from animkit.cli.tables import plural, print_table


def _cluster_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this existing Dask scheduler (tcp://host:8786)")
    p.add_argument("--in-process", action="store_true", help="one worker thread in this process (small runs, debugging)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="the summary as one JSON object")
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="on an error, show its traceback too")
    add_load_options(p)


def _batch_args(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    c = sub.add_parser("convert", help="convert every model to glTF or bake it to Quake .md2 / .md3")
    c.add_argument("input", metavar="SRC", help="folder (or archive) of models")
    c.add_argument("out", metavar="OUT", help="output folder: SRC's layout mirrored, each model's name + .EXT")
    c.add_argument("--to", required=True, choices=["glb", "gltf", "md2", "md3"], help="output format")
    c.add_argument("--force", action="store_true", help="overwrite outputs that exist")
    c.add_argument("--max-influences", type=int, choices=[4], default=None, help="glTF: keep the strongest 4 joint influences")
    c.add_argument("--fps", type=finite_float, help=".md2/.md3: frames per second of the bake (default 10 / 15)")
    c.add_argument("--animation", action="append", help=".md2/.md3: a clip to bake (repeatable; default: all)")
    c.add_argument("--scale", type=finite_float, default=1.0, help=".md2/.md3: Quake units per scene unit (default 1)")
    _cluster_args(c)
    i = sub.add_parser("info", help="describe every model (a table; with OUT also each model's `animkit info --json`)")
    i.add_argument("input", metavar="SRC", help="folder (or archive) of models")
    i.add_argument("out", metavar="OUT", nargs="?", help="output folder for MODEL.json files and the manifest")
    i.add_argument("--force", action="store_true", help="overwrite outputs that exist")
    _cluster_args(i)
    s = sub.add_parser("sample", help="evaluate every model at the given times, one .npz per model and time")
    s.add_argument("input", metavar="SRC", help="folder (or archive) of models")
    s.add_argument("out", metavar="OUT", help="output folder: MODEL@Ts.npz for each time T")
    s.add_argument("--times", type=finite_float, nargs="+", required=True, metavar="T", help="clip times in seconds")
    s.add_argument("--animation", help="animation name or index (default: the first)")
    s.add_argument("--force", action="store_true", help="overwrite outputs that exist")
    _cluster_args(s)
    r = sub.add_parser("report", help="write OUT/animkit-batch.html: the summary, the failures, a thumbnail per model")
    r.add_argument("input", metavar="OUT", help="a batch run's output folder (holding animkit-batch.jsonl)")
    r.add_argument("--no-thumbnails", action="store_true", help="leave the thumbnails out")
    r.add_argument("--size", type=int, default=160, help="thumbnail size in pixels (default 160)")
    r.add_argument("--force", action="store_true", help="overwrite the page if it exists")
    r.add_argument("--json", action="store_true", help="what was written, as one JSON object")
    r.add_argument("--quiet", action="store_true", help="no progress on stderr")
    r.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="on an error, show its traceback too")


@command("batch", "convert, describe or sample every model under a folder on Dask (resumable; see 'animkit batch ACTION --help')")
@arguments(_batch_args)
def cmd_batch(args: argparse.Namespace) -> int:
    if args.action == "report":
        return _report(args)
    src = Path(args.input)
    if not src.exists():
        raise UsageError(f"{src}: no such file or folder")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.scheduler and (args.workers is not None or args.in_process):
        raise UsageError("--scheduler runs on that cluster's workers: give no --workers / --in-process with it")
    options: dict[str, Any] = {}
    if args.ticks_per_second is not None:
        if not args.ticks_per_second > 0:
            raise UsageError(f"--ticks-per-second must be positive, got {args.ticks_per_second:g}")
        options["load"] = {"ticks_per_second": args.ticks_per_second}
    if args.action == "convert":
        if args.fps is not None and not args.fps > 0 or not args.scale > 0:
            raise UsageError("--fps and --scale must be positive")
        options.update(to=args.to, max_influences=args.max_influences, fps=args.fps, animations=args.animation,
                       scale=args.scale)
    elif args.action == "sample":
        options.update(times=list(dict.fromkeys(args.times)), animation=_animation_option(args.animation))
    else:
        options["write"] = args.out is not None
    from animkit.batch.engine import run_batch

    show = not (args.quiet or args.json)
    summary = _run(run_batch, src, args, options, show)
    if args.json:
        print_json(summary)
    else:
        _print_summary(summary)
    return 130 if summary["interrupted"] else 0


def _animation_option(name: str | None) -> str | int | None:
    return int(name) if name is not None and name.isdigit() else name


def _run(run_batch: Any, src: Path, args: argparse.Namespace, options: dict[str, Any], show: bool) -> dict[str, Any]:
    from contextlib import ExitStack

    from animkit.cli.progress import throughput

    stack = ExitStack()
    advance = [lambda _n: None]

    def started(info: dict[str, Any]) -> None:
        if not show:
            return
        if info["dashboard"]:
            print(f"animkit batch: dask dashboard at {info['dashboard']}", file=sys.stderr)
        done = f", {info['skipped']} done before (skipped)" if info["skipped"] else ""
        print(f"animkit batch: {plural(info['to_do'], 'model')} to {args.action} ({info['bytes']:,} bytes) on "
              f"{plural(info['workers'], 'worker')}{done}", file=sys.stderr)
        advance[0] = stack.enter_context(throughput(f"batch {args.action}", info["to_do"], info["bytes"]))

    def result(row: dict[str, Any]) -> None:
        advance[0](row.get("size", 0))

    with stack:
        try:
            summary: dict[str, Any] = run_batch(src, args.action, options, out=args.out, force=args.force,
                                                workers=args.workers, scheduler=args.scheduler,
                                                in_process=args.in_process, on_start=started, on_result=result)
            return summary
        except KeyboardInterrupt as exc:
            partial: dict[str, Any] | None = getattr(exc, "summary", None)
            if partial is None:
                raise
            print("animkit batch: interrupted; what finished is in the manifest, run again to go on", file=sys.stderr)
            return partial


def _print_summary(s: dict[str, Any]) -> None:
    verb = {"convert": "converted", "sample": "sampled", "info": "described"}[s["operation"]]
    rows = [[verb, s["done"]], ["skipped (done before, unchanged)", s["skipped"]], ["failed", s["failed"]]]
    rows += [[f"  {reason}", n] for reason, n in s["failed_by_reason"].items()]
    if s["not_run"]:
        rows.append(["not run (interrupted)", s["not_run"]])
    print_table(f"batch {s['operation']}", ["", "models"], rows)
    if s["operation"] == "info" and s["results"]:
        headers = ["model", "format", "nodes", "meshes", "vertices", "triangles", "joints", "animations", "duration_s"]
        print_table("models", headers, [[r["source"], *[r["info"][h] for h in headers[1:]]] for r in s["results"]])
    if s["failures"]:
        print_table("failures", ["model", "reason", "error"], [[f["source"], f["reason"], f["error"]] for f in s["failures"]])
    for note in s["notes"]:
        print(f"note: {note}")
    print(f"{plural(s['models'], 'model')} under {s['source']}; {s['done'] + s['failed']} worked in {s['seconds']:.2f} s "
          f"({s['files_per_s']:.1f} files/s) on {plural(s['workers'], 'worker')}"
          + (f"; manifest {Path(s['out']) / 'animkit-batch.jsonl'}" if s["out"] else ""))


def _report(args: argparse.Namespace) -> int:
    from animkit.batch.report import write_report

    report = write_report(Path(args.input), thumbnails=not args.no_thumbnails, size=args.size, force=args.force,
                          progress=not (args.quiet or args.json))
    if args.json:
        print_json(report)
        return 0
    print(f"wrote {report['page']}: {plural(report['models'], 'model')}, {plural(report['failed'], 'failure')}, "
          f"{plural(report['thumbnails'], 'thumbnail')}")
    if report["thumbnail_note"]:
        print(f"note: {report['thumbnail_note']}")
    return 0
