"""The run: plan (what to do, skip or refuse), hand the models to Dask, record the rows as they come back.

``run_batch`` discovers the models under SRC, compares them with the manifest in OUT
(``animkit.batch.manifest``), refuses outputs that exist (without ``force``) before any work,
and maps ``animkit.batch.tasks.run_job`` over the rest on a Dask cluster: a ``LocalCluster``
of worker processes (one per core, one thread each) bound to 127.0.0.1 by default, an
existing scheduler with ``scheduler=ADDRESS``, or one worker thread in this process with
``in_process=True``.  Results are written to the manifest as they arrive, so an interrupted
run (Ctrl-C, a killed worker or client) loses at most the models in flight; a worker that
dies is replaced by Dask and its models handed to another, and a model that kills workers
again and again becomes a failed row ("worker died").
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import time
import uuid
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

from animkit.batch.discover import Item, discover, source_hash
from animkit.batch.manifest import Manifest
from animkit.batch.tasks import outputs_for

STALE_PART = re.compile(r"^\..+\.[a-z0-9_]{8}\.part(\.[^./]+)?$")  # animkit.io.atomic's temporaries


def require_dask() -> None:
    """Raise MissingDependencyError with the install hint unless dask.distributed imports."""
    from animkit.errors import MissingDependencyError

    try:
        import dask.distributed  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError("animkit batch", "batch", "dask.distributed") from exc


def options_key(op: str, options: dict[str, Any]) -> str:
    """What makes two runs' work the same: the operation and its options (a short sha256)."""
    text = json.dumps({"op": op, "options": options}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def remove_stale_parts(out: Path) -> int:
    """Remove the temporaries a killed worker left under ``out`` (atomic writes never finished); returns how many."""
    removed = 0
    for here, _dirs, names in os.walk(out):
        for name in names:
            if STALE_PART.match(name):
                Path(here, name).unlink(missing_ok=True)
                removed += 1
    return removed


def plan(items: list[Item], op: str, options: dict[str, Any], out: Path | None, force: bool,
         state: dict[str, dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """(jobs to run, rows of models skipped as done and unchanged, rows of models refused: an output exists)."""
    key = options_key(op, options)
    jobs: list[dict[str, Any]] = []
    skipped: list[dict[str, Any]] = []
    refused: list[dict[str, Any]] = []
    for item in items:
        outputs = outputs_for(item, op, options)
        base = {"source": item.rel, "kind": item.kind, "format": item.format, "size": item.size,
                "mtime_ns": item.mtime_ns, "op": op, "key": key, "outputs": outputs,
                "path": item.path, "member": item.member, "files": list(item.files)}
        prev = state.get(item.rel, {})
        same_work = prev.get("key") == key and prev.get("size") == item.size
        present = out is not None and all((out / o).exists() for o in outputs)
        if prev.get("status") == "done" and same_work and present and out is not None:
            if prev.get("mtime_ns") == item.mtime_ns or prev.get("sha256") == source_hash(item):
                skipped.append({**prev, "status": "skipped"})
                continue
        ours = prev.get("status") == "started" and prev.get("key") == key  # in flight when a run stopped
        overwrite = force or ours
        existing = [o for o in outputs if out is not None and (out / o).exists()] if not overwrite else []
        if existing:
            assert out is not None  # outputs exist only under an out folder
            changed = " (its source changed since it was written)" if prev.get("status") == "done" else ""
            refused.append({**base, "status": "failed", "reason": "OutputExistsError",
                            "error": f"{out / existing[0]} exists{changed}; pass --force to overwrite it"})
            continue
        jobs.append({"item": asdict(item), "op": op, "options": options, "out": None if out is None else str(out),
                     "outputs": outputs, "force": overwrite, "base": base})
    jobs.sort(key=lambda j: -j["item"]["size"])  # the largest first: fewer workers idle at the end
    return jobs, skipped, refused


def start_client(workers: int | None = None, scheduler: str | None = None,
                 in_process: bool = False) -> tuple[Any, Any]:
    """(client, cluster or None): a Dask client on an existing scheduler, in this process, or on a new LocalCluster."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="30s"), None
    dashboard = "127.0.0.1:0"  # distributed serves its status routes even without bokeh: on loopback, any free port
    # Dask's own logging stays quiet (a worker's heartbeat after the scheduler closed logs a traceback at ERROR):
    # every model's failure is a row of the run, not a log line
    if in_process:
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=dashboard,
                               silence_logs=logging.CRITICAL)
    else:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=dashboard, silence_logs=logging.CRITICAL)
    return Client(cluster), cluster


def dashboard_link(client: Any, local: bool) -> str | None:
    """The dashboard's address when the scheduler serves one, else None (a local cluster's needs bokeh here)."""
    from importlib.util import find_spec

    try:
        port = client.scheduler_info().get("services", {}).get("dashboard")
    except Exception:
        return None
    if port is None or (local and find_spec("bokeh") is None):
        return None
    return f"http://127.0.0.1:{port}/status" if local else client.dashboard_link


def run_batch(src: str | os.PathLike[str], op: str, options: dict[str, Any], *, out: str | os.PathLike[str] | None = None,
              force: bool = False, workers: int | None = None, scheduler: str | None = None, in_process: bool = False,
              client: Any = None, on_start: Callable[[dict[str, Any]], None] | None = None,
              on_result: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Run ``op`` ("convert", "sample", "info") over every model under ``src``; returns the summary (see ``summarise``).

    ``on_start(plan)`` gets the numbers before work starts (models, bytes to do, skipped, the
    dashboard); ``on_result(row)`` each row as it arrives.  Ctrl-C stops the run: what finished
    is in the manifest, the summary says ``interrupted`` and KeyboardInterrupt is raised again
    after it is written (``summary`` attribute on the exception).
    """
    started = time.perf_counter()
    out_path = None if out is None else Path(out)
    items, notes = discover(src, exclude=out_path)
    manifest = Manifest(out_path) if out_path is not None else None
    if out_path is not None:
        out_path.mkdir(parents=True, exist_ok=True)
        stale = remove_stale_parts(out_path)
        if stale:
            notes.append(f"removed {stale} unfinished temporary file(s) an earlier run left in {out_path}")
    state = manifest.latest() if manifest is not None else {}
    jobs, skipped, refused = plan(items, op, options, out_path, force, state)
    if jobs and client is None:
        require_dask()  # discovery and planning need no Dask: a run with nothing to do runs without it
    rows: list[dict[str, Any]] = [*skipped]
    for row in refused:
        _record(manifest, row, rows, on_result)
    interrupted = False
    info = {"models": len(items), "to_do": len(jobs), "bytes": sum(j["item"]["size"] for j in jobs),
            "skipped": len(skipped), "refused": len(refused), "dashboard": None, "workers": 0}
    try:
        if jobs:
            own = client is None
            cluster = None
            if own:
                client, cluster = start_client(workers, scheduler, in_process)
            info["dashboard"] = dashboard_link(client, local=cluster is not None)
            info["workers"] = len(client.scheduler_info().get("workers", {}))
            if on_start is not None:
                on_start(info)
            try:
                _run_jobs(client, jobs, manifest, rows, on_result)
            except KeyboardInterrupt:
                interrupted = True
            finally:
                if own:
                    client.close()
                    if cluster is not None:
                        cluster.close()
        elif on_start is not None:
            on_start(info)
    finally:
        if manifest is not None:
            manifest.close()
    summary = summarise(rows, op, src, out_path, time.perf_counter() - started, notes, info, interrupted)
    if interrupted:
        exc = KeyboardInterrupt()
        exc.summary = summary  # type: ignore[attr-defined]
        raise exc
    return summary


def _record(manifest: Manifest | None, row: dict[str, Any], rows: list[dict[str, Any]],
            on_result: Callable[[dict[str, Any]], None] | None) -> None:
    if manifest is not None:
        manifest.append(row)
    rows.append(row)
    if on_result is not None:
        on_result(row)


def _run_jobs(client: Any, jobs: list[dict[str, Any]], manifest: Manifest | None, rows: list[dict[str, Any]],
              on_result: Callable[[dict[str, Any]], None] | None) -> None:
    from dask.distributed import as_completed

    from animkit.batch.tasks import run_job

    run = uuid.uuid4().hex[:12]  # keys unique per run: a key cancelled by an interrupted run is never reused
    payloads = [{k: v for k, v in j.items() if k != "base"} for j in jobs]
    keys = [f"animkit-{j['op']}-{run}-{i}" for i, j in enumerate(jobs)]
    if manifest is not None:
        for j in jobs:
            manifest.append({**j["base"], "status": "started", "run": run, "at": time.time()})
    futures = client.map(run_job, payloads, key=keys, pure=False)
    base_of = {f.key: j["base"] for f, j in zip(futures, jobs, strict=True)}
    pending = as_completed(futures)
    try:
        for future in pending:
            base = base_of[future.key]
            try:
                row = {**base, **future.result()}
            except Exception as exc:
                reason = "worker died" if type(exc).__name__ == "KilledWorker" else f"dask {type(exc).__name__}"
                row = {**base, "status": "failed", "reason": reason, "error": " ".join(str(exc).split())[:500]}
            row["run"] = run
            _record(manifest, row, rows, on_result)
            future.release()
    except BaseException:
        client.cancel(futures)
        raise


def summarise(rows: list[dict[str, Any]], op: str, src: Any, out: Path | None, seconds: float, notes: list[str],
              info: dict[str, Any], interrupted: bool) -> dict[str, Any]:
    """The run in numbers: done / skipped / failed (by reason), the failures, rates, notes."""
    done = [r for r in rows if r["status"] == "done"]
    failed = [r for r in rows if r["status"] == "failed"]
    busy = sum(r.get("seconds", 0.0) for r in done + failed)
    worked = sum(r.get("size", 0) for r in done + failed)
    return {
        "operation": op, "source": str(src), "out": None if out is None else str(out),
        "models": info["models"], "done": len(done), "skipped": sum(r["status"] == "skipped" for r in rows),
        "failed": len(failed), "not_run": max(info["to_do"] + info["refused"] - len(done) - len(failed), 0),
        "failed_by_reason": dict(Counter(r.get("reason", "?") for r in failed).most_common()),
        "failures": [{"source": r["source"], "reason": r.get("reason"), "error": r.get("error")} for r in failed],
        "interrupted": interrupted, "seconds": seconds, "task_seconds": busy, "bytes": worked,
        "files_per_s": (len(done) + len(failed)) / seconds if seconds > 0 else 0.0,
        "workers": info["workers"], "dashboard": info["dashboard"], "notes": notes,
        "results": [{k: r.get(k) for k in ("source", "format", "status", "outputs", "seconds", "info", "warnings")}
                    for r in done],
    }
