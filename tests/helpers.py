"""Shared test helpers: the corpus location and comparison utilities."""

from __future__ import annotations

import dataclasses
import json
import os
import time
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent


def default_sigint() -> None:
    """``preexec_fn`` of a subprocess that must be stopped by SIGINT: its default action back.  A shell starts a
    background job (``cmd &``) with SIGINT ignored, which its children inherit and Python then keeps (no
    KeyboardInterrupt), so the Ctrl-C tests would fail when the suite itself runs in the background."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def corpus_path() -> Path:
    """Where the shared corpus should be: $ANIMKIT_CORPUS, else ../shared/corpus beside the repo."""
    env = os.environ.get("ANIMKIT_CORPUS")
    return Path(env) if env else REPO.parent / "shared" / "corpus"


def corpus_dir() -> Path:
    """The shared corpus (see ``corpus_path``); skips when absent."""
    path = corpus_path()
    if not path.is_dir():
        pytest.skip(f"shared corpus not found at {path} (set ANIMKIT_CORPUS to its folder)")
    return path


def assimp_scene(folder: str, name: str):
    """``animkit.load`` of ``assimp/<folder>/<name>`` in the corpus, its warnings silenced."""
    import animkit

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return animkit.load(corpus_dir() / "assimp" / folder / name)


def assimp_oracle(folder: str, name: str) -> dict:
    """Assimp's view of ``assimp/<folder>/<name>`` (``oracle/assimp/<folder>/<name>.json``; see the oracle's README)."""
    return json.loads((corpus_dir() / "oracle" / "assimp" / folder / f"{name}.json").read_text())


def fuzz_examples(default: int = 200) -> int:
    """How many fuzz cases to run: ANIMKIT_FUZZ_EXAMPLES, else a CI-sized default."""
    return int(os.environ.get("ANIMKIT_FUZZ_EXAMPLES", default))


def assert_scenes_or_format_errors(loads: Iterable[Callable[[], object]], seconds: float = 60.0) -> dict[str, int]:
    """Run each load (of a mutated file): a Scene that validates, or a FormatError; any other exception fails the
    test.  Both outcomes must occur, all within ``seconds``; returns the counts {"ok": ..., "error": ...}."""
    import animkit

    outcomes = {"ok": 0, "error": 0}
    start = time.perf_counter()
    for load in loads:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                scene = load()
            animkit.validate(scene)
            outcomes["ok"] += 1
        except animkit.FormatError:
            outcomes["error"] += 1
    assert outcomes["ok"] > 0 and outcomes["error"] > 0, outcomes
    assert time.perf_counter() - start < seconds
    return outcomes


def assert_quat_close(a: np.ndarray, b: np.ndarray, atol: float = 1e-6) -> None:
    """Quaternions equal up to sign (q and -q are the same rotation)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    d = np.abs(np.sum(a * b, axis=-1))
    assert np.all(np.abs(d - 1.0) <= atol), f"quaternions differ: {a} vs {b}"


def point_set_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric nearest-neighbour (Hausdorff) distance between two point sets."""
    from scipy.spatial import cKDTree

    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    da, _ = cKDTree(b).query(a)
    db, _ = cKDTree(a).query(b)
    return float(max(da.max(initial=0.0), db.max(initial=0.0)))


def bbox_diagonal(points: np.ndarray) -> float:
    p = np.asarray(points, dtype=np.float64)
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def load_direct(path, format_name: str, **options):
    """Call a format's own loader, bypassing the registry's safety net that wraps stray exceptions.

    Fuzz and bad-input tests use this so that an IndexError from a loader fails the test.
    """
    import animkit

    return animkit.formats()[format_name].load(path, **options)


def same_records(a: object, b: object) -> bool:
    """Deep equality of dataclass records (e.g. an XFile), arrays compared bit for bit (dtype, shape, bytes)."""
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(same_records(getattr(a, f.name), getattr(b, f.name))
                                          for f in dataclasses.fields(a))
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(same_records(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same_records(a[k], b[k]) for k in a)
    return a == b
