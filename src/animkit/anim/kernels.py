"""The compiled kernels (``animkit._native``, C built at install time) and how they are chosen.

``animkit._native`` is a small C extension compiled when the package is installed
(``setup.py``); nothing is compiled at run time.  Its kernels are *jobs*: a job binds
its input and output arrays once and then runs any number of times (a player's
per-frame cost is the math plus one method call).  The NumPy code in
``animkit.anim`` gives the same numbers (tests compare both on random inputs, and both
with the slow loops of ``tests/reference.py``) and runs where the extension is not
built (no C compiler at install) or is disabled.

Selection (``select``): ``backend="auto"`` uses the extension when it is importable and
the environment variable ``ANIMKIT_NO_NATIVE`` is unset (or ``0``; read at import, or
again by ``refresh()``), otherwise NumPy,
with one ``SlowPathWarning`` per process when the extension is missing; ``"numpy"``
forces the fallback, ``"native"`` insists on the extension.

Threads: kernels take a thread count; ``threads_for`` picks 1 for small work (starting
threads costs microseconds and, on a loaded machine, waits for a busy core), else
``max_threads()``: ``ANIMKIT_THREADS`` when set, else the cores this process may use.
"""

from __future__ import annotations

import functools
import os
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.anim.sampling import MODES
from animkit.errors import MissingDependencyError, SlowPathWarning
from animkit.scene.model import PATH_WIDTH, ChannelPath, Sampler

try:
    from animkit import _native as _built
except ImportError:  # not built (no compiler at install time): the NumPy path runs
    _built = None
_native: Any = _built  # the compiled module (a C extension: no type information), or None

Job = Any
"""A compiled job bound to its arrays (``job.run(...)``); see each factory's docstring."""

BACKENDS = ("auto", "numpy", "native")

#: work sizes from which a kernel is split over threads (below them it runs on the calling thread)
PARALLEL_MIN_VERTICES = 20_000
PARALLEL_MIN_CHARACTERS = 16
PARALLEL_MIN_FLOATS = 1_000_000  # vertex animation is bandwidth-bound: one core is already near the floor

LBS, DQS = 0, 1  # skin_job methods
SKIN_METHODS = {"lbs": LBS, "dqs": DQS}
_warned = False


_disabled = native_disabled()


def disabled() -> bool:
    """True when ``ANIMKIT_NO_NATIVE`` asked for the NumPy fallback (read at import and by ``refresh``)."""
    return _disabled


def refresh() -> None:
    """Read ``ANIMKIT_NO_NATIVE`` again (it is read once, at import: hot paths do not look it up)."""
    global _disabled
    _disabled = native_disabled()


def select(backend: str = "auto") -> ModuleType | None:
    """This module when the compiled kernels should run, None for the NumPy path.

    backend : "auto" (compiled when available), "numpy" or "native" (raises
    MissingDependencyError when the extension is missing or disabled).
    """
    global _warned
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "numpy":
        return None
    if _native is not None and not _disabled:
        return sys.modules[__name__]
    if backend == "native":
        raise MissingDependencyError("compiled kernels (animkit._native; ANIMKIT_NO_NATIVE unset)", "all", "animkit._native")
    if _native is None and not _warned:
        _warned = True
        warnings.warn("animkit's compiled kernels are not built (no C compiler at install?): the NumPy code runs, "
                      "several times slower; reinstall with a C compiler and Python headers to build them",
                      SlowPathWarning, stacklevel=3)
    return None


def available() -> bool:
    """Whether ``backend="auto"`` picks the compiled kernels."""
    return _native is not None and not _disabled


def max_threads() -> int:
    """Threads a parallel kernel uses: ``ANIMKIT_THREADS`` when set, else the cores this process may use."""
    env = os.environ.get("ANIMKIT_THREADS", "").strip()
    if env.isdigit() and int(env) > 0:
        return int(env)
    return _cores()


@functools.cache
def _cores() -> int:
    """The cores this process may use (asked once: a system call)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def openmp() -> bool:
    """Whether the extension was built with OpenMP (threads); without it every kernel runs serially."""
    return _native is not None and _native.openmp_threads() > 0


def threads_for(work: int, parallel_from: int) -> int:
    """Thread count for ``work`` items: ``max_threads()`` from ``parallel_from`` items on, else 1."""
    return max_threads() if work >= parallel_from else 1


def f32(a: np.ndarray) -> np.ndarray:
    """A C-contiguous float32 view or copy."""
    return np.ascontiguousarray(a, dtype=np.float32)


# --------------------------------------------------------------------------- jobs


def skin_job(positions: np.ndarray, normals: np.ndarray | None, joints: np.ndarray, weights: np.ndarray,
             palette34: np.ndarray, out: np.ndarray, out_normals: np.ndarray | None, method: str = "lbs",
             characters: int = 1) -> Job:
    """A skinning job: ``job.run(threads)`` skins ``positions`` (and normals) with the (C, J, 3, 4) float32
    ``palette34`` as it is at run time into (C, V, 3) ``out`` / ``out_normals``, C = ``characters``
    (a crowd: each character with its own palette).

    joints : (V, K) uint16; weights : (V, K) float32.  Raises ValueError for a joint
    index outside the palette.  ``run`` returns how normals went: 1 through the
    palette (every joint a rotation times one common uniform scale: exact and cheap),
    2 through inverse-transpose matrices, 3 dual quaternions, 0 without normals.
    """
    return _native.skin_job(positions, normals, joints, weights, palette34, out, out_normals, SKIN_METHODS[method], characters)


def pose_job(packed: tuple[Any, ...], times: np.ndarray, world: np.ndarray | None, joints: np.ndarray | None,
             inverse_bind: np.ndarray | None, palette34: np.ndarray | None, palette44: np.ndarray | None,
             threads: int = 1, *, world34: np.ndarray | None = None) -> Job:
    """A posing job over the clip of ``pack_clip``: ``job.run(threads)`` poses C characters at ``times`` (C,)
    into world (C, N, 4, 4) float64 and / or world34 (C, N, 3, 4) float32 (the rows a crowd needs) and / or
    palettes (C, J, 3, 4) float32 / (C, J, 4, 4) float64; ``job.run1(t)`` poses character 0 at ``t``.
    joints (J,) int64, inverse_bind (J, 4, 4) float64.  The job keeps, per character and track, the key
    interval it found last and tries it (and the next one) before searching: playback that moves
    forward by less than a key interval per call costs no search; results do not depend on it.
    """
    return _native.pose_job(*packed, times, world, joints, inverse_bind, palette34, palette44, world34, threads)


def morph_job(base: np.ndarray, targets: np.ndarray, out: np.ndarray, renormalize: bool = False) -> Job:
    """``job.run(f0, w0, f1, w1, threads)``: out = base + w0 * targets[f0] + w1 * targets[f1] (f < 0: unused)."""
    return _native.morph_job(base, targets, out, renormalize)


def frames_job(times: np.ndarray, frames: np.ndarray, linear: bool, weights: np.ndarray, base: np.ndarray,
               targets: np.ndarray, out: np.ndarray, normals: np.ndarray | None = None,
               normal_targets: np.ndarray | None = None, out_normals: np.ndarray | None = None) -> Job:
    """Vertex animation in one call per frame: ``job.run(t, threads=1)`` finds clip time ``t`` among the
    (K,) float64 key ``times`` (the interval found last is tried first), writes the (M,) float64
    ``weights`` (1 - a and a for the two frames in play, 0 elsewhere; ``linear`` False: STEP, a = 0) and
    out = base + (1 - a) * targets[frames[i0]] + a * targets[frames[i1]] ((M, V, 3) float32 targets),
    normals likewise and made unit length in the same pass.  Raises ValueError for a key selecting a
    target outside ``targets`` or times that decrease.
    """
    times = np.ascontiguousarray(times, dtype=np.float64)
    return _native.frames_job(times, times.astype(np.float32), np.ascontiguousarray(frames, dtype=np.int64), linear,
                              weights, base, targets, out, normals, normal_targets, out_normals)


def rigid_job(positions: np.ndarray, normals: np.ndarray | None, world: np.ndarray, node: int, out: np.ndarray,
              out_normals: np.ndarray | None) -> Job:
    """``job.run()``: the (4, 4) matrix ``world[node]`` (of an (N, 4, 4) float64 array, as it is at run time) applied."""
    return _native.rigid_job(positions, normals, world, node, out, out_normals)


def frame_lerp(frames: np.ndarray, i0: int, i1: int, alpha: float, out: np.ndarray, threads: int = 1) -> None:
    """out = (frames[i1] - frames[i0]) * alpha + frames[i0] for (F, ...) float32 frames, checked in C
    (ValueError for another dtype or layout, IndexError for a frame out of range)."""
    _native.frame_lerp(frames, i0, i1, alpha, out, threads)


def lerp(f0: np.ndarray, f1: np.ndarray, alpha: float, out: np.ndarray, threads: int = 1) -> None:
    """out = (f1 - f0) * alpha + f0 over float32 arrays of one size (one pass)."""
    _native.lerp(f0, f1, float(alpha), out, threads)


# --------------------------------------------------------------------------- clip packing

PATH_COLUMN = {"translation": 0, "rotation": 1, "scale": 2}


def native_modes() -> dict[str, int]:
    """Interpolation name -> code in the compiled pose kernel, from the one table (sampling.MODES)."""
    return {name: m.native_code for name, m in MODES.items() if m.native_code is not None}


def pack_clip(channels: Sequence[tuple[Sampler, int, ChannelPath]], rest: tuple[np.ndarray, np.ndarray, np.ndarray],
              parents: np.ndarray) -> tuple[Any, ...] | None:
    """Flatten a clip's TRS channels into the arrays a pose job reads.

    channels : (Sampler, node, path) triples (a later channel on the same node and
    path wins, as in ``PosePlan.sample``; ``weights`` channels are skipped).  Returns
    (parents (N,) int64, track_of (N, 3) int64 track per node and path (-1: rest
    pose), starts (tracks + 1,) key offsets, modes (tracks,) int64, is_rot (tracks,)
    uint8, ktimes (keys,) float64 and its float32 copy (the search runs on it: half the
    cache footprint for crowds), kv flat float32 values (as stored in the Sampler; a
    slerped rotation's segment constants beside each key), voff (tracks,) int64 where each
    track's values start in kv (``track_width`` floats per key, nothing padded: a crowd's
    keys take the least cache), kin / kout (keys, 4) float32 tangents, rest_t /
    rest_r / rest_s (N, 3|4|3) float64), or None when the clip holds something only
    the NumPy path handles (or reports): an empty sampler, TCB keys, missing tangents,
    a value width that does not match its path, a bad node index.
    """
    n = parents.shape[0]
    codes = native_modes()
    track_of = np.full((n, 3), -1, dtype=np.int64)
    used: list[tuple[Sampler, ChannelPath]] = []
    for smp, node, path in channels:
        if path == "weights":
            continue
        if path not in PATH_COLUMN or not 0 <= node < n or smp.num_keys == 0:
            return None
        tangents = smp.interpolation in codes and MODES[smp.interpolation].tangents
        if smp.interpolation not in codes or smp.frames is not None or (
                tangents and (smp.in_tangents is None or smp.out_tangents is None)):
            return None
        if smp.values.shape[1] != PATH_WIDTH[path]:
            return None
        track_of[node, PATH_COLUMN[path]] = len(used)
        used.append((smp, path))
    counts = np.array([0] + [s.num_keys for s, _ in used], dtype=np.int64)
    starts = np.cumsum(counts)
    total = int(starts[-1])
    modes = np.array([codes[s.interpolation] for s, _ in used], dtype=np.int64)
    is_rot = np.array([p == "rotation" for _, p in used], dtype=np.uint8)
    widths = np.array([track_width(s.interpolation, p) for s, p in used], dtype=np.int64)
    voff = np.concatenate([[0], np.cumsum(widths * counts[1:])]).astype(np.int64)
    ktimes = np.zeros(total)
    kv = np.zeros(int(voff[-1]), np.float32)
    kin, kout = np.zeros((total, 4), np.float32), np.zeros((total, 4), np.float32)
    for k, (smp, _path) in enumerate(used):
        lo, hi, width = starts[k], starts[k + 1], smp.values.shape[1]
        ktimes[lo:hi] = smp.times
        rows = kv[voff[k]:voff[k + 1]].reshape(-1, widths[k])
        rows[:, :width] = smp.values
        if MODES[smp.interpolation].tangents:
            kin[lo:hi, :width] = smp.in_tangents
            kout[lo:hi, :width] = smp.out_tangents
        elif widths[k] == 8:
            rows[:, 4:] = slerp_segments(smp.values.astype(np.float64))
    rest_t, rest_r, rest_s = (np.ascontiguousarray(a, dtype=np.float64) for a in rest)
    return (np.ascontiguousarray(parents, dtype=np.int64), track_of, starts, modes, is_rot,
            ktimes, ktimes.astype(np.float32), kv, voff[:-1].copy(), kin, kout, rest_t, rest_r, rest_s)


def track_width(interpolation: str, path: str) -> int:
    """Floats per key of a track in the packed values (``track_width`` of _native.c): 3 for a translation
    or scale, 4 for a rotation, 8 for a slerped rotation (value, then its segment's slerp constants)."""
    if path != "rotation":
        return 3
    return 8 if interpolation == "LINEAR" else 4


def slerp_segments(q: np.ndarray) -> np.ndarray:
    """(K, 4) constants of the slerp from key i to key i + 1 of (K, 4) quaternions.

    Columns: theta = acos(|dot|), 1 / sin(theta) (0 where |dot| > 0.9995:
    normalised lerp, as sampling.slerp), |dot|, and the sign of the dot (-1:
    the second key is negated, the short way).  The last row (no segment) is
    (0, 0, 0, 1): at the last key alpha is 0.
    """
    seg = np.zeros((q.shape[0], 4))
    seg[:, 3] = 1.0
    if q.shape[0] > 1:
        d = np.sum(q[:-1] * q[1:], axis=1)
        seg[:-1, 3] = np.where(d < 0, -1.0, 1.0)
        d = np.abs(d)
        near = d > 0.9995
        seg[:-1, 0] = np.arccos(np.clip(d, 0.0, 1.0))
        seg[:-1, 1] = np.where(near, 0.0, 1.0 / np.sqrt(1.0 - np.where(near, 0.0, d) ** 2))
        seg[:-1, 2] = d
    return seg
