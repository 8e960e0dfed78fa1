"""animkit batch convert: files per second, 1 vs 2 (vs N) Dask workers against a loop of single-file processes.

    python benchmarks/bench_batch.py [--files 500] [--loop-files 40] [--workers 1,2] [--to glb]

The corpus: the readable models of ../shared/corpus (assimp's X, 3DS, MD2, MD3, BVH and the
OpenArena players and weapon), copied round-robin into a temporary folder until it holds
--files files.  Each mode converts the whole folder into a fresh OUT:

- loop: ``python -m animkit convert FILE OUT`` once per file, a new process each (what a
  shell loop does today); timed over the first --loop-files files and reported per file;
- batch N: ``animkit batch convert`` on a LocalCluster of N worker processes, cluster
  start-up included (and reported apart).

The per-file task times of the 1-worker run (from its manifest) give the overhead per file
(wall time less task time, over files) and a cost model for a cluster: M machines of C cores
on the CMU database (2,500 clips like 01_01.bvh, the corpus's CMU clip): the sum of task times
over M x C workers, bounded below by Dask's own cost per task (measured here: 1,000 empty tasks
through the same cluster) paid serially on the one scheduler, plus one clip's time.  Results go to benchmarks/results/batch.json.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import SRC, corpus, write_json

MODELS = [  # (path under the corpus, is a folder)
    ("assimp/X/test_cube_text.x", False), ("assimp/X/test_cube_binary.x", False), ("assimp/X/Testwuson.X", False),
    ("assimp/X/BCN_Epileptic.X", False), ("assimp/3DS/test1.3ds", False), ("assimp/3DS/fels.3ds", False),
    ("assimp/3DS/CameraRollAnimWithChildObject.3ds", False), ("assimp/MD2/faerie.md2", False),
    ("assimp/MD2/nonbsd/flag.md2", False), ("assimp/MD2/nonbsd/dolphin.md2", False),
    ("assimp/MD3/nonbsd/watercan.md3", False), ("openarena/models/weapons2/shotgun/shotgun.md3", False),
    ("assimp/BVH/01_01.bvh", False), ("openarena/models/players/major", True),
]


def build(folder: Path, files: int) -> list[Path]:
    root = corpus()
    made = []
    for k in range(files):
        rel, is_dir = MODELS[k % len(MODELS)]
        source = root / rel
        target = folder / f"set{k // len(MODELS):03d}" / (source.name if not is_dir else f"{source.name}")
        if is_dir:
            shutil.copytree(source, target, ignore=shutil.ignore_patterns("*_1.md3", "*_2.md3", "icon*"))
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(source, target)
        made.append(target)
    return made


def loop(models: list[Path], out: Path, to: str) -> float:
    import os

    env = {**os.environ, "PYTHONPATH": str(SRC)}
    out.mkdir(parents=True)
    started = time.perf_counter()
    for k, m in enumerate(models):
        subprocess.run([sys.executable, "-m", "animkit", "convert", str(m), str(out / f"{k}.{to}")], env=env,
                       check=False, capture_output=True)
    return time.perf_counter() - started


def batch(src: Path, out: Path, to: str, workers: int) -> dict:
    import logging

    from dask.distributed import Client, LocalCluster

    from animkit.batch import run_batch

    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        client.wait_for_workers(workers)
        client.run(lambda: __import__("animkit.batch.tasks"))  # each worker imports animkit once: start-up, not work
        startup = time.perf_counter() - t0
        t1 = time.perf_counter()
        summary = run_batch(src, "convert", {"to": to}, out=out, client=client)
        wall = time.perf_counter() - t1
        t2 = time.perf_counter()
        client.gather(client.map(_noop, range(1000), pure=False))  # Dask's own cost per task, nothing to do
        per_task = (time.perf_counter() - t2) / 1000
    rows = [json.loads(line) for line in (out / "animkit-batch.jsonl").read_text().splitlines()]
    task = sum(r.get("seconds", 0.0) for r in rows if r["status"] in ("done", "failed"))
    return {"workers": workers, "startup_s": startup, "wall_s": wall, "task_s": task, "dask_per_task_ms": 1000 * per_task,
            "done": summary["done"],
            "failed": summary["failed"], "files_per_s": (summary["done"] + summary["failed"]) / wall,
            "per_file": {r["source"].split("/", 1)[1]: r["seconds"] for r in rows if r["status"] == "done"}}


def _noop(x: int) -> int:
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", type=int, default=500)
    ap.add_argument("--loop-files", type=int, default=40)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--to", default="glb")
    args = ap.parse_args()
    sys.path.insert(0, str(SRC))
    tmp = Path(tempfile.mkdtemp(prefix="animkit-bench-batch."))
    try:
        models = build(tmp / "src", args.files)
        n = len(models)
        results: dict = {"files": n, "distinct_models": len(MODELS), "bytes": sum(
            p.stat().st_size if p.is_file() else sum(f.stat().st_size for f in p.iterdir()) for p in models)}
        runs = []
        for w in [int(x) for x in args.workers.split(",")]:
            runs.append(batch(tmp / "src", tmp / f"out{w}", args.to, w))
            r = runs[-1]
            print(f"batch, {w} worker(s): {r['wall_s']:.1f} s for {n} files = {r['files_per_s']:.1f} files/s "
                  f"(cluster start {r['startup_s']:.1f} s; work {r['task_s']:.1f} s)", flush=True)
        sample = models[: args.loop_files]
        loop_s = loop(sample, tmp / "loop", args.to)
        loop_rate = len(sample) / loop_s
        print(f"loop of single-file processes: {loop_s:.1f} s for {len(sample)} files = {loop_rate:.2f} files/s", flush=True)
        one = runs[0]
        for r in runs:
            r["speedup_vs_1_worker"] = one["wall_s"] / r["wall_s"]
            r["speedup_vs_loop"] = r["files_per_s"] / loop_rate
            r["overhead_per_file_ms"] = 1000 * (r["wall_s"] * r["workers"] - r["task_s"]) / n
        per_file_loop = loop_s / len(sample)
        mean_task = one["task_s"] / n
        results.update(loop={"files": len(sample), "wall_s": loop_s, "files_per_s": loop_rate,
                             "per_file_s": per_file_loop, "start_up_per_file_s": per_file_loop - mean_task},
                       batch=[{k: v for k, v in r.items() if k != "per_file"} for r in runs])
        bvh = [s for name, s in one["per_file"].items() if name.endswith("01_01.bvh")]
        clip_s = min(bvh) if bvh else mean_task
        model = []
        for machines, cores in [(1, 2), (10, 16), (100, 16)]:
            workers = machines * cores
            work = 2500 * clip_s / workers
            scheduling = 2500 * min(r["dask_per_task_ms"] for r in runs) / 1000  # paid on the one scheduler, serially
            model.append({"machines": machines, "cores": cores, "clip_s": clip_s, "work_s": work,
                          "scheduler_s": scheduling, "makespan_s": max(work, scheduling) + clip_s})
        results["cmu_cost_model"] = model
        for m in model:
            print(f"model: CMU 2,500 clips on {m['machines']} x {m['cores']} cores: ~{m['makespan_s']:.1f} s "
                  f"(work {m['work_s']:.1f} s, scheduler {m['scheduler_s']:.1f} s, a clip {m['clip_s']:.2f} s)")
        print(f"wrote {write_json('batch', results)}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
