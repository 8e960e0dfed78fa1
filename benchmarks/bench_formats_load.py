"""Load time of the Doom 3 MD5 and COLLADA readers beside Assimp's import of the same files.

    python benchmarks/bench_formats_load.py [--repeat 10] [--assimp-repeat 5]

Files: the biggest corpus file of each format (Bob.md5mesh with Bob.md5anim; COLLADA.dae) and
the animated / skinned COLLADA files.  animkit: in-process ``animkit.load`` (bytes -> Scene,
with every conversion), minimum and median of ``--repeat`` runs.  Assimp: ``assimp info -r``
(raw import, Debian's assimp-utils), both the import time Assimp itself prints ("import took
approx.", in process) and the wall time of the whole process; null without the command or when
Assimp fails on the file (library_animation_clips.dae).  Writes benchmarks/results/formats_load.json.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import animkit
from _common import corpus, table, timeit, write_json

FILES = ("MD5/nonbsd/Bob.md5mesh", "Collada/COLLADA.dae", "Collada/duck.dae", "Collada/box_nested_animation.dae",
         "Collada/library_animation_clips.dae", "Collada/duck_nomanifest.zae")
IMPORT_TOOK = re.compile(r"import took approx\. ([0-9.]+) seconds")


def assimp_times(path: Path, repeat: int) -> tuple[float | None, float | None]:
    """Best (in-process import seconds Assimp reports, process wall seconds) of ``assimp info path -r``."""
    exe = shutil.which("assimp")
    if exe is None:
        return None, None
    best_import, best_wall = float("inf"), float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run([exe, "info", str(path), "-r"], capture_output=True, text=True, check=False)
        wall = time.perf_counter() - start
        found = IMPORT_TOOK.search(done.stdout)
        if done.returncode != 0 or found is None:
            return None, None
        best_import, best_wall = min(best_import, float(found.group(1))), min(best_wall, wall)
    return best_import, best_wall


def measure(rel: str, repeat: int, assimp_repeat: int) -> dict[str, object]:
    path = corpus() / "assimp" / rel
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        load = timeit(lambda: animkit.load(path), repeats=repeat, warmup=1)
        scene = animkit.load(path)
    size = path.stat().st_size + sum(p.stat().st_size for p in path.parent.glob("*.md5anim") if rel.endswith("md5mesh"))
    imported, wall = assimp_times(path, assimp_repeat)
    return {"file": rel, "bytes": size, "triangles": sum(m.num_triangles for m in scene.meshes),
            "keys": sum(a.num_keys for a in scene.animations),
            "load_ms": round(load["min_s"] * 1e3, 1), "load_median_ms": round(load["median_s"] * 1e3, 1),
            "assimp_import_ms": None if imported is None else round(imported * 1e3, 1),
            "assimp_process_ms": None if wall is None else round(wall * 1e3, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--assimp-repeat", type=int, default=5)
    args = ap.parse_args()
    rows = [measure(rel, args.repeat, args.assimp_repeat) for rel in FILES]
    path = write_json("formats_load", {"benchmark": "formats_load", "repeat": args.repeat, "results": rows})
    head = ["file", "KB", "animkit load ms (min / median)", "assimp import ms", "assimp process ms"]
    body = [[r["file"], f"{r['bytes'] / 1e3:.0f}", f"{r['load_ms']} / {r['load_median_ms']}",
             str(r["assimp_import_ms"]), str(r["assimp_process_ms"])] for r in rows]
    print(table([head] + body))
    print(f"written to {path}")


if __name__ == "__main__":
    main()
