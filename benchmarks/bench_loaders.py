"""Load time of every corpus model over 50 KB beside Assimp's, interleaved in one run.

    python benchmarks/bench_loaders.py [--rounds 7] [--min-kb 50] [--only SUBSTRING ...]
                                       [--baseline LABEL=SRC_DIR ...] [--no-generated]

e.g. the FBX, COLLADA and MD5 readers beside the commit before a change:
    git archive OLD src | tar -x -C /tmp/old    (copy the built .so files in as well)
    python benchmarks/bench_loaders.py --only FBX Collada MD5 --no-generated --baseline old=/tmp/old/src

Files: every corpus file over ``--min-kb`` KB with an extension a registered format reads, the
small files of ``ALWAYS`` (load paths the big files do not take, e.g. FBX cubic keys resampled),
and (unless ``--no-generated``) glTF / GLB files written by animkit from corpus models (the
corpus holds no glTF), so that the glTF reader is timed too.

animkit: ``animkit.load(path)`` timed in process, in a worker process per source tree (this
checkout's ``src``, and each ``--baseline`` tree, e.g. another commit exported with ``git
archive``), so that versions are timed side by side.  Assimp: ``assimp info FILE -r`` (raw
import, no post-processing) as a process; its start-up is the same command on the 5 KB cube,
timed in the same rounds, and "adjusted" is the file's time minus that.  The import time
Assimp prints itself ("import took approx.", in process, file reading included) is listed
too.  Every round times every file with every loader in turn, and the best of the rounds is
kept, for wall-clock time and for CPU time (the worker's process time; the Assimp process's
user + system time): the machine is shared, CPU time is the less disturbed by other load,
and ratios measured side by side are what hold.  Prints both tables and writes
benchmarks/results/loaders.json.
"""

from __future__ import annotations

import argparse
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import SRC, corpus, table, write_json

TINY = Path("assimp/X/test_cube_text.x")
GENERATED = (("assimp/X/BCN_Epileptic.X", ".glb"), ("openarena/models/players/gargoyle/upper.md3", ".glb"),
             ("assimp/MD2/faerie.md2", ".gltf"), ("assimp/BVH/01_01.bvh", ".glb"))
"""(corpus file, extension): glTF files written by animkit for the glTF rows."""
ALWAYS = ("assimp/FBX/nonbsd/2013_BINARY/multiple_animations_test.fbx",)
"""Corpus files timed whatever their size: three stacks of cubic Euler keys, resampled (34 KB)."""
IMPORT_TOOK = re.compile(r"import took approx\. ([0-9.]+) seconds")
CLOCKS = ("wall", "cpu")

_WORKER = r"""
import sys, time, warnings
sys.path.insert(0, sys.argv[1])
import animkit
warnings.simplefilter("ignore")
for line in sys.stdin:
    path = line.rstrip("\n")
    try:
        start, cpu = time.perf_counter(), time.process_time()
        animkit.load(path)
        print(time.perf_counter() - start, time.process_time() - cpu, flush=True)
    except Exception as exc:
        print("error " + type(exc).__name__ + ": " + str(exc).replace("\n", " "), flush=True)
"""


class Worker:
    """A process with one animkit source tree imported; ``load(path)`` returns its in-process seconds."""

    def __init__(self, src: Path) -> None:
        self.proc = subprocess.Popen([sys.executable, "-c", _WORKER, str(src)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)

    def load(self, path: Path) -> dict[str, float]:
        """{"wall": s, "cpu": s} of ``animkit.load(path)`` in the worker; {} when it failed."""
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(f"{path}\n")
        self.proc.stdin.flush()
        answer = self.proc.stdout.readline().split()
        if not answer or answer[0] == "error":
            return {}
        return {"wall": float(answer[0]), "cpu": float(answer[1])}

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def assimp_seconds(path: Path) -> dict[str, float]:
    """{"wall", "cpu" (user + system), "import" (what it prints)} seconds of ``assimp info path -r``.

    {} without assimp, or when it fails to import the file.
    """
    exe = shutil.which("assimp")
    if exe is None:
        return {}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([exe, "info", str(path), "-r"], capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0 or "Meshes" not in done.stdout:
        return {}
    out = {"wall": wall, "cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)}
    took = IMPORT_TOOK.search(done.stdout)
    if took is not None:
        out["import"] = float(took.group(1))
    return out


def extensions() -> set[str]:
    """Every file extension a registered format of this checkout reads."""
    sys.path.insert(0, str(SRC))
    import animkit

    return {e for f in animkit.formats().values() if f.load is not None for e in f.extensions}


def corpus_files(root: Path, min_bytes: int) -> list[Path]:
    """Corpus model files over ``min_bytes`` that animkit loads (oracle reports excluded)."""
    known = extensions()
    always = {root / rel for rel in ALWAYS}
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in known
                  and (p.stat().st_size > min_bytes or p in always) and "oracle" not in p.relative_to(root).parts)


def generated_files(root: Path, out: Path) -> list[tuple[str, Path]]:
    """glTF / GLB copies of a few corpus models, written by animkit (label, path)."""
    sys.path.insert(0, str(SRC))
    import animkit

    made = []
    for rel, ext in GENERATED:
        source = root / rel
        if not source.exists():
            continue
        target = out / (source.stem + ext)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            animkit.save(animkit.load(source), target)
        made.append((f"{rel} -> {ext}", target))
    return made


def measure(files: list[tuple[str, Path]], workers: dict[str, Worker], tiny: Path, rounds: int) -> dict:
    """Best seconds over ``rounds``: {(file label, loader, clock): s}, every (file, loader) interleaved."""
    best: dict[tuple[str, str, str], float] = {}

    def keep(label: str, loader: str, times: dict[str, float]) -> None:
        for clock, seconds in times.items():
            key = (label, loader, clock)
            best[key] = min(best.get(key, float("inf")), seconds)

    for _, path in files:  # warm-up: imports, caches, the file in the page cache
        for w in workers.values():
            w.load(path)
    for _ in range(rounds):
        for label, path in files:
            for name, w in workers.items():
                # every load follows an Assimp process (its start-up, timed): no tree's load runs in the caches the
                # tree before it just warmed with the same file (the first tree in the order read 5-10% slower)
                keep("startup", "assimp", assimp_seconds(tiny))
                keep(label, name, w.load(path))
            keep(label, "assimp", assimp_seconds(path))
    return best


def rows(best: dict, files: list[tuple[str, Path]], trees: list[str], sizes: dict[str, int], clock: str) -> list[dict]:
    """One result row per file for ``clock`` (wall or cpu), times in ms and ratios to Assimp."""
    startup = best.get(("startup", "assimp", clock))
    out = []
    for label, _ in files:
        raw = best.get((label, "assimp", clock))
        adjusted = None if raw is None or startup is None else raw - startup
        row = {"file": label, "bytes": sizes[label], "assimp_raw_ms": _ms(raw), "assimp_adjusted_ms": _ms(adjusted),
               "assimp_import_took_ms": _ms(best.get((label, "assimp", "import")))}
        for name in trees:
            t = best.get((label, name, clock))
            row[f"{name}_ms"] = _ms(t)
            row[f"{name}_vs_assimp_adjusted"] = None if t is None or not adjusted else round(t / adjusted, 2)
            row[f"{name}_vs_assimp_raw"] = None if t is None or not raw else round(t / raw, 2)
        out.append(row)
    return out


def show(result: list[dict], trees: list[str], clock: str, startup: float | None) -> str:
    head = ["file", "KB", *[f"{n} ms" for n in trees], "assimp ms: raw / adj. / import took",
            *[f"{n} / assimp adj. (raw)" for n in trees]]
    body = [[r["file"], f"{r['bytes'] / 1e3:.0f}", *[str(r[f"{n}_ms"]) for n in trees],
             f"{r['assimp_raw_ms']} / {r['assimp_adjusted_ms']} / {r['assimp_import_took_ms']}",
             *[f"{r[f'{n}_vs_assimp_adjusted']} ({r[f'{n}_vs_assimp_raw']})" for n in trees]] for r in result]
    return f"{clock} time; assimp start-up (info -r on the 5 KB cube): {_ms(startup)} ms\n" + table([head] + body)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--min-kb", type=float, default=50.0)
    ap.add_argument("--only", nargs="*", default=[], help="time only files whose path contains one of these")
    ap.add_argument("--baseline", nargs="*", default=[], metavar="LABEL=SRC", help="other animkit src trees to time")
    ap.add_argument("--no-generated", action="store_true", help="skip the glTF files written from corpus models")
    args = ap.parse_args()
    root = corpus()
    with tempfile.TemporaryDirectory() as tmp:
        files = [(str(p.relative_to(root)), p) for p in corpus_files(root, int(args.min_kb * 1000))]
        if not args.no_generated:
            files += generated_files(root, Path(tmp))
        if args.only:
            files = [f for f in files if any(s in f[0] for s in args.only)]
        trees = {"animkit": SRC, **{b.split("=", 1)[0]: Path(b.split("=", 1)[1]) for b in args.baseline}}
        workers = {name: Worker(src) for name, src in trees.items()}
        try:
            best = measure(files, workers, root / TINY, args.rounds)
        finally:
            for w in workers.values():
                w.close()
        sizes = {label: path.stat().st_size for label, path in files}
    results = {clock: rows(best, files, list(trees), sizes, clock) for clock in CLOCKS}
    startup = {clock: best.get(("startup", "assimp", clock)) for clock in CLOCKS}
    path = write_json("loaders", {"benchmark": "loaders", "rounds": args.rounds,
                                  "assimp_startup_ms": {c: _ms(s) for c, s in startup.items()},
                                  "trees": {k: str(v) for k, v in trees.items()}, "results": results})
    for clock in CLOCKS:
        print(show(results[clock], list(trees), clock, startup[clock]) + "\n")
    print(f"best of {args.rounds} rounds; written to {path}")


def _ms(seconds: float | None) -> float | None:
    return None if seconds is None else round(seconds * 1e3, 2)


if __name__ == "__main__":
    main()
