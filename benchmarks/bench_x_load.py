"""Load throughput of DirectX .x files (text, binary, MSZIP) beside ``assimp info`` on the same files.

    python benchmarks/bench_x_load.py [--repeat 10] [--assimp-repeat 5]

Files: the corpus's three largest .x files (text) and their binary / 64-bit /
bzip versions made with ``animkit.io.x.transcode`` (the corpus has no large
binary .x; assimp reads these too, the benchmark checks it).  For each file:
animkit in-process times (parse = bytes -> XFile, load = file -> Scene with
conversion and validation) and MB/s of the file size; assimp as a process
(``assimp info -r`` raw import, and plain ``assimp info``), minus nothing --
its start-up cost is listed separately (the tiny cube).  Writes
benchmarks/results/x_load.json.  Needs the ``assimp`` command (Debian /
Ubuntu package assimp-utils) for the assimp column; without it that column is null.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import animkit
from _common import table, timeit, write_json
from animkit.io.x import read_x
from animkit.io.x.transcode import text_to_binary

LARGEST = ("Testwuson.X", "anim_test.x", "BCN_Epileptic.X")


def corpus() -> Path:
    env = os.environ.get("ANIMKIT_CORPUS")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "shared" / "corpus"


def assimp_seconds(path: Path, repeat: int, raw: bool) -> float | None:
    """Best wall-clock seconds of ``assimp info [-r] path`` (None without assimp or when it fails)."""
    exe = shutil.which("assimp")
    if exe is None:
        return None
    cmd = [exe, "info", str(path)] + (["-r"] if raw else [])
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        best = min(best, time.perf_counter() - start)
        if done.returncode != 0 or "Meshes" not in done.stdout:
            return None
    return best


def variants(folder: Path, out: Path) -> list[tuple[str, Path]]:
    """(encoding, path) for every benchmarked file: the text originals and their transcodings."""
    files = []
    for name in LARGEST:
        src = folder / name
        files.append(("text", src))
        data = src.read_bytes()
        for label, bits, packed in (("binary", 32, False), ("binary f64", 64, False), ("bzip", 32, True)):
            target = out / f"{src.stem}.{label.replace(' ', '_')}.x"
            target.write_bytes(text_to_binary(data, bits, packed))
            files.append((label, target))
    return files


def measure(encoding: str, path: Path, repeat: int, assimp_repeat: int) -> dict[str, object]:
    data = path.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parse = timeit(lambda: read_x(data), repeats=repeat, warmup=1)
        load = timeit(lambda: animkit.load(path), repeats=repeat, warmup=1)
        scene = animkit.load(path)
    mb = len(data) / 1e6
    raw = assimp_seconds(path, assimp_repeat, raw=True)
    full = assimp_seconds(path, assimp_repeat, raw=False)
    return {
        "file": path.name, "encoding": encoding, "bytes": len(data),
        "triangles": sum(m.num_triangles for m in scene.meshes), "keys": sum(a.num_keys for a in scene.animations),
        "parse_ms": round(parse["min_s"] * 1e3, 2), "load_ms": round(load["min_s"] * 1e3, 2),
        "load_median_ms": round(load["median_s"] * 1e3, 2),
        "load_MB_per_s": round(mb / load["min_s"], 1), "parse_MB_per_s": round(mb / parse["min_s"], 1),
        "assimp_info_raw_ms": None if raw is None else round(raw * 1e3, 1),
        "assimp_info_ms": None if full is None else round(full * 1e3, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--assimp-repeat", type=int, default=5)
    args = ap.parse_args()
    folder = corpus() / "assimp" / "X"
    with tempfile.TemporaryDirectory() as tmp:
        rows = [measure(enc, p, args.repeat, args.assimp_repeat) for enc, p in variants(folder, Path(tmp))]
    startup = assimp_seconds(folder / "test_cube_text.x", args.assimp_repeat, raw=True)
    payload = {"benchmark": "x_load", "repeat": args.repeat,
               "assimp_startup_ms": None if startup is None else round(startup * 1e3, 1), "results": rows}
    path = write_json("x_load", payload)
    head = ["file", "encoding", "KB", "animkit load ms", "MB/s", "assimp info -r ms", "assimp info ms"]
    body = [[r["file"], r["encoding"], f"{r['bytes'] / 1e3:.0f}", f"{r['load_ms']:.1f}", f"{r['load_MB_per_s']:.1f}",
             str(r["assimp_info_raw_ms"]), str(r["assimp_info_ms"])] for r in rows]
    print(table([head] + body))
    print(f"assimp start-up (info -r on the 5 KB cube): {payload['assimp_startup_ms']} ms; written to {path}")


if __name__ == "__main__":
    main()
