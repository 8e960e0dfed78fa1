"""Shared helpers for the benchmark scripts: timing, thread counts, compile times, JSON output.

Not a test module.  Times are wall-clock medians (and minima) over repeats; on
a shared 2-core machine the minimum is the better estimate of what the code
can do, the median shows what other load costs it.
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
SRC = Path(__file__).resolve().parent.parent / "src"


def corpus() -> Path:
    """The shared model corpus: $ANIMKIT_CORPUS, else ../shared/corpus from the repository root."""
    env = os.environ.get("ANIMKIT_CORPUS")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "shared" / "corpus"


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


def machine() -> dict[str, object]:
    """What the figures were measured on."""
    info: dict[str, object] = {"python": platform.python_version(), "numpy": np.__version__,
                               "cpus": os.cpu_count(), "load_average": os.getloadavg(), "platform": platform.platform()}
    try:
        from animkit.anim import kernels

        info["animkit_native"] = kernels.available()
        info["openmp"] = kernels.openmp()
    except ImportError:
        info["animkit_native"] = None
    return info


def write_json(name: str, payload: dict) -> Path:
    """Write benchmarks/results/<name>.json and return its path."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps({"machine": machine(), **payload}, indent=2) + "\n")
    return path


def table(rows: list[list[str]]) -> str:
    """Plain aligned text table; the first row is the header."""
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
