"""Linear blend skinning speed: 100,000 vertices x 4 influences, 64 joints.

Compiled kernel (animkit.anim.kernels, at 1 and all threads) beside the NumPy
fallback, with the memory-bandwidth floor (np.copyto of the bytes one
skinning pass reads and writes: 48 bytes per vertex for positions) and the
first-call compilation time (cold, and from Numba's on-disk cache).

    python benchmarks/bench_skinning.py [--vertices N] [--influences K] [--repeats R]

Prints a table and writes benchmarks/results/skinning.json.
"""

from __future__ import annotations

import argparse

import numpy as np

from _common import compile_line, compile_times, numba_modes, table, timeit, write_json
from animkit.anim import kernels
from animkit.anim.skinning import linear_blend
from animkit.scene.transforms import compose

SETUP = """
import numpy as np
from animkit.anim.skinning import linear_blend
rng = np.random.default_rng(0)
v, k = 100_000, 4
pos = rng.normal(size=(v, 3)).astype(np.float32)
nrm = pos / np.linalg.norm(pos, axis=1, keepdims=True)
jt = rng.integers(0, 64, size=(v, k)).astype(np.uint16)
w = np.full((v, k), 1.0 / k, np.float32)
pal = np.tile(np.eye(4), (64, 1, 1))
"""


def inputs(v: int, k: int, j: int = 64) -> tuple[np.ndarray, ...]:
    """positions, normals, joints (uint16), weights (rows sum to 1), palette (J, 4, 4)."""
    rng = np.random.default_rng(0)
    positions = rng.normal(size=(v, 3)).astype(np.float32)
    normals = positions / np.linalg.norm(positions, axis=1, keepdims=True)
    joints = rng.integers(0, j, size=(v, k)).astype(np.uint16)
    weights = rng.random((v, k)).astype(np.float32) + 0.05
    weights /= weights.sum(axis=1, keepdims=True)
    q = rng.normal(size=(j, 4))
    palette = compose(rng.normal(size=(j, 3)), q / np.linalg.norm(q, axis=1, keepdims=True), np.ones((j, 3)))
    return positions, normals, joints, weights, palette


def bandwidth_floor(bytes_per_vertex: int, v: int, repeats: int) -> dict[str, float]:
    """np.copyto moving the same bytes (half read, half written) as one pass over v vertices."""
    src = np.ones(bytes_per_vertex * v // 8, np.float32)
    dst = np.empty_like(src)
    return timeit(lambda: np.copyto(dst, src), repeats)


def row(label: str, t: dict[str, float], v: int) -> dict[str, float | str]:
    return {"path": label, "ns_per_vertex_median": t["median_s"] / v * 1e9, "ns_per_vertex_min": t["min_s"] / v * 1e9,
            "vertices_per_s_median": v / t["median_s"], "vertices_per_s_best": v / t["min_s"]}


def measure(v: int, k: int, repeats: int) -> list[dict]:
    positions, normals, joints, weights, palette = inputs(v, k)
    pal = np.ascontiguousarray(palette[:, :3, :], dtype=np.float32)
    out = np.empty_like(positions)
    cases = {
        "": lambda be: linear_blend(positions, joints, weights, palette, backend=be),
        " + normals": lambda be: linear_blend(positions, joints, weights, palette, normals, backend=be),
    }
    rows = []
    for label, mode in numba_modes():
        with mode():
            for suffix, fn in cases.items():
                rows.append(row(f"{label}{suffix}", timeit(lambda fn=fn: fn("numba"), repeats), v))
    chunks = kernels.chunks_for(v, kernels.PARALLEL_MIN_VERTICES) if kernels.available() else 1
    if kernels.available():
        t = timeit(lambda: kernels.lbs(positions, joints, weights, pal, out, chunks), repeats)
        rows.append(row(f"numba kernel only, chunks={chunks} (auto), buffers reused", t, v))
    for suffix, fn in cases.items():
        rows.append(row(f"numpy{suffix}", timeit(lambda fn=fn: fn("numpy"), max(5, repeats // 4)), v))
    floor_bytes = 12 + 12 + k * (2 + 4)  # positions in, positions out, joints uint16, weights float32
    rows.append(row(f"bandwidth floor (copy {floor_bytes} B/vertex)", bandwidth_floor(floor_bytes, v, repeats), v))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=100_000)
    parser.add_argument("--influences", type=int, default=4)
    parser.add_argument("--repeats", type=int, default=40)
    args = parser.parse_args()
    rows = measure(args.vertices, args.influences, args.repeats)
    compile_s = {
        "positions": compile_times(SETUP + "def call():\n    linear_blend(pos, jt, w, pal)"),
        "positions_and_normals": compile_times(SETUP + "def call():\n    linear_blend(pos, jt, w, pal, nrm)"),
    }
    header = ["path", "ns/vertex (median)", "ns/vertex (best)", "Mvertices/s (best)"]
    print(f"linear blend skinning, {args.vertices:,} vertices x {args.influences} influences, 64 joints")
    print(table([header] + [[r["path"], f"{r['ns_per_vertex_median']:.2f}", f"{r['ns_per_vertex_min']:.2f}",
                             f"{r['vertices_per_s_best'] / 1e6:.1f}"] for r in rows]))
    for name, c in compile_s.items():
        print(compile_line(c, f"first call ({name})"))
    path = write_json("skinning", {"vertices": args.vertices, "influences": args.influences, "joints": 64, "rows": rows,
                                   "first_call": compile_s})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
