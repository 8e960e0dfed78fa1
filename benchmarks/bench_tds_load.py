"""Load time of the corpus .3ds files (largest first); results as JSON on stdout or to --out.

python benchmarks/bench_tds_load.py [--repeat 20] [--out results.json]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import animkit
from animkit.io.tds import parse


def corpus() -> Path:
    env = os.environ.get("ANIMKIT_CORPUS")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "shared" / "corpus"


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--out")
    args = ap.parse_args()
    files = [p for p in (corpus() / "assimp" / "3DS").rglob("*") if p.suffix.lower() == ".3ds" and p.stat().st_size]
    rows = []
    for p in sorted(files, key=lambda p: -p.stat().st_size):
        data = p.read_bytes()
        scene = animkit.load(p)
        rows.append({
            "file": str(p.relative_to(corpus())), "bytes": len(data),
            "vertices": sum(m.num_vertices for m in scene.meshes), "triangles": sum(m.num_triangles for m in scene.meshes),
            "keys": sum(a.num_keys for a in scene.animations),
            "parse_ms": round(1e3 * best_of(lambda d=data: parse(d), args.repeat), 3),
            "load_ms": round(1e3 * best_of(lambda q=p: animkit.load(q), args.repeat), 3),
        })
    text = json.dumps({"benchmark": "tds_load", "repeat": args.repeat, "results": rows}, indent=2)
    if args.out:
        Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
