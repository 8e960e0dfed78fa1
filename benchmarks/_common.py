"""Shared helpers for the benchmark scripts: timing, thread counts, compile times, JSON output.

Not a test module.  Times are wall-clock medians (and minima) over repeats; on
a shared 2-core machine the minimum is the better estimate of what the code
can do, the median shows what other load costs it.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
SRC = Path(__file__).resolve().parent.parent / "src"


def timeit(fn: Callable[[], object], repeats: int = 30, warmup: int = 2) -> dict[str, float]:
    """Median and minimum seconds of ``fn()`` over ``repeats`` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"median_s": float(np.median(times)), "min_s": float(np.min(times))}


def numba_modes() -> list[tuple[str, Callable[[], contextlib.AbstractContextManager]]]:
    """(label, context) pairs for the compiled kernels: serial, and split over all Numba threads.

    Each context forces one choice by moving the work-size thresholds of
    animkit.anim.kernels (``backend="auto"`` picks by size; see chunks_for).
    [] without Numba.
    """
    from animkit.anim import kernels

    if not kernels.available():
        return []
    import numba

    return [("numba serial", lambda: _thresholds(10**18)),
            (f"numba parallel ({numba.get_num_threads()} threads)", lambda: _thresholds(0))]


@contextlib.contextmanager
def _thresholds(value: int) -> Iterator[None]:
    from animkit.anim import kernels

    names = ("PARALLEL_MIN_VERTICES", "PARALLEL_MIN_CHARACTERS", "PARALLEL_MIN_FLOATS")
    saved = {n: getattr(kernels, n) for n in names}
    try:
        for n in names:
            setattr(kernels, n, value)
        yield
    finally:
        for n, v in saved.items():
            setattr(kernels, n, v)


def compile_times(body: str) -> dict[str, dict[str, float]] | None:
    """Seconds to import Numba and to make the first call of ``body``, in fresh processes.

    ``body`` is Python that sets up inputs and defines ``call()``; ``call()`` is
    timed on its first run (compilation or cache load included) and again
    after.  Runs twice with one new, empty NUMBA_CACHE_DIR: "cold" compiles
    and writes the cache, "cached" loads it.  None without Numba.
    """
    from animkit.anim import kernels

    if not kernels.available():
        return None
    script = "\n".join([
        "import json, time",
        "t0 = time.perf_counter()",
        "import numba",
        "import animkit.anim.kernels",
        "imported = time.perf_counter() - t0",
        body,
        "t0 = time.perf_counter(); call(); first = time.perf_counter() - t0",
        "t0 = time.perf_counter(); call(); again = time.perf_counter() - t0",
        "print(json.dumps({'import_numba_s': imported, 'first_call_s': first, 'steady_call_s': again}))",
    ])
    out: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(SRC)}
        for name in ("cold", "cached"):
            done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
            out[name] = json.loads(done.stdout.strip().splitlines()[-1])
    return out


def machine() -> dict[str, object]:
    """What the figures were measured on."""
    info: dict[str, object] = {"python": platform.python_version(), "numpy": np.__version__,
                               "cpus": os.cpu_count(), "load_average": os.getloadavg(), "platform": platform.platform()}
    try:
        import numba

        info["numba"] = numba.__version__
    except ImportError:
        info["numba"] = None
    return info


def write_json(name: str, payload: dict) -> Path:
    """Write benchmarks/results/<name>.json and return its path."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps({"machine": machine(), **payload}, indent=2) + "\n")
    return path


def compile_line(c: dict[str, dict[str, float]] | None, what: str = "first call") -> str:
    """One line: cold and cached first-call seconds (and the Numba import) from ``compile_times``."""
    if not c:
        return f"{what}: numba not available (NumPy fallback, nothing to compile)"
    return (f"{what}: cold {c['cold']['first_call_s']:.2f} s, from cache {c['cached']['first_call_s']:.2f} s"
            f" (+ import numba {c['cold']['import_numba_s']:.2f} s, once per process)")


def table(rows: list[list[str]]) -> str:
    """Plain aligned text table; the first row is the header."""
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
