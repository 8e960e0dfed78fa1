"""Vertex animation speed: frame lerp and two-target morph against the memory-bandwidth floor.

frame_lerp reads the two float32 frames in play and writes one; morph with two
active targets reads the base and two targets and writes one.  The floor is
np.copyto moving the same number of bytes (half read, half written).  GB/s
counts the bytes each operation must move.  Compiled kernels at 1 and all
threads beside the NumPy fallback, and the first-call compilation time (cold,
and from Numba's on-disk cache).

    python benchmarks/bench_morph.py [--vertices V ...] [--frames F] [--repeats R]

Prints a table and writes benchmarks/results/morph.json.
"""

from __future__ import annotations

import argparse
import contextlib

import numpy as np

from _common import compile_line, compile_times, numba_modes, table, timeit, write_json
from animkit.anim.morph import frame_lerp, morph

SETUP = """
import numpy as np
from animkit.anim.morph import frame_lerp, morph
frames = np.ones((4, 100_000, 3), np.float32)
out = np.empty((100_000, 3), np.float32)
def call():
    frame_lerp(frames, 1, 2, 0.25, out=out)
    morph(frames[0], frames, np.array([0.0, 0.5, 0.5, 0.0]), out=out)
"""


def floor(nbytes: int, repeats: int) -> dict[str, float]:
    """np.copyto of nbytes / 2 bytes: nbytes moved."""
    src = np.ones(nbytes // 8, np.float32)
    dst = np.empty_like(src)
    return timeit(lambda: np.copyto(dst, src), repeats)


def measure(v: int, num_frames: int, repeats: int) -> list[dict]:
    rng = np.random.default_rng(0)
    frames = rng.normal(size=(num_frames, v, 3)).astype(np.float32)
    out = np.empty((v, 3), np.float32)
    w = np.zeros(num_frames)
    w[[1, 2]] = 0.3, 0.7
    frame_bytes = frames[0].nbytes
    ops = {
        "frame_lerp": (3 * frame_bytes, lambda be: frame_lerp(frames, 1, 2, 0.3, out=out, backend=be)),
        "morph (2 targets)": (4 * frame_bytes, lambda be: morph(frames[0], frames, w, out=out, backend=be)),
    }
    rows = []
    for name, (nbytes, fn) in ops.items():
        base = floor(nbytes, repeats)
        paths = [(label, mode, "numba") for label, mode in numba_modes()] + [("numpy", contextlib.nullcontext, "numpy")]
        for label, mode, backend in paths:
            with mode():
                t = timeit(lambda fn=fn, backend=backend: fn(backend), repeats)
            rows.append({"op": name, "vertices": v, "path": label, "bytes": nbytes, **t,
                         "gb_per_s_best": nbytes / t["min_s"] / 1e9, "floor_min_s": base["min_s"],
                         "floor_gb_per_s": nbytes / base["min_s"] / 1e9, "x_floor_best": t["min_s"] / base["min_s"]})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=40)
    args = parser.parse_args()
    rows = [r for v in args.vertices for r in measure(v, args.frames, args.repeats)]
    compile_s = compile_times(SETUP)
    header = ["op", "vertices", "path", "us (median)", "us (best)", "GB/s (best)", "floor GB/s", "x floor"]
    body = [[r["op"], f"{r['vertices']:,}", r["path"], f"{r['median_s'] * 1e6:.1f}", f"{r['min_s'] * 1e6:.1f}",
             f"{r['gb_per_s_best']:.1f}", f"{r['floor_gb_per_s']:.1f}", f"{r['x_floor_best']:.2f}"] for r in rows]
    print("vertex animation (float32 frames); floor = np.copyto of the same bytes")
    print(table([header] + body))
    print(compile_line(compile_s))
    path = write_json("morph", {"frames": args.frames, "rows": rows, "first_call": compile_s})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
