"""Keyframe sampling at arbitrary arrays of times, and the one table of interpolation modes.

One interval search per sampler (``segments``), then a tiny kernel per mode:
STEP, LINEAR, SLERP (shortest path, normalised) and CUBICSPLINE (glTF's
Hermite form with tangents scaled by the segment length).  Times outside the
key range are clamped to the first / last key.  Arrays in, arrays out.

``MODES`` is the table every sampling path reads: per mode its NumPy kernel
over an interval search (used here and by the grouped pose path,
``animkit.anim.grouped``), or a kernel of whole samplers with their own search
(3D Studio TCB, registered by ``animkit.anim.tcb``), and its code in the
compiled pose kernel (``animkit._native``; None: only NumPy plays it).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from animkit.scene.model import ONE_HOT_INTERPOLATIONS, Sampler


def segments(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Key interval of each query time.

    times : (K,) strictly increasing; t : (T,) query times.
    Returns i0, i1 : (T,) int64 key indices with i1 = min(i0 + 1, K - 1);
    alpha : (T,) float64 in [0, 1], the position inside [times[i0], times[i1]];
    dt : (T,) float64 segment lengths (0 where clamped).
    """
    times = np.asarray(times, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    k = times.shape[0]
    if k == 0:
        raise ValueError("segments: a sampler needs at least one key")
    i0 = np.searchsorted(times, t, side="right") - 1
    np.clip(i0, 0, k - 1, out=i0)
    i1 = np.minimum(i0 + 1, k - 1)
    dt = times[i1] - times[i0]
    safe = np.where(dt > 0, dt, 1.0)
    alpha = np.clip((t - times[i0]) / safe, 0.0, 1.0)
    alpha = np.where(dt > 0, alpha, 0.0)
    return i0, i1, alpha, dt


def _rows(values: np.ndarray, i: np.ndarray) -> np.ndarray:
    """values[i] as float64: the rows in play are converted, never the whole (K, C) array."""
    result: np.ndarray = np.asarray(values)[i].astype(np.float64, copy=False)
    return result


def step(values: np.ndarray, i0: np.ndarray) -> np.ndarray:
    """Hold the key at or before each time."""
    return _rows(values, i0)


def lerp(values: np.ndarray, i0: np.ndarray, i1: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """(1 - a) v[i0] + a v[i1]."""
    a = alpha[:, None]
    result: np.ndarray = _rows(values, i0) * (1.0 - a) + _rows(values, i1) * a
    return result


def slerp(q0: np.ndarray, q1: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Shortest-path spherical interpolation of unit quaternions (..., 4).

    q and -q are the same rotation: when the dot product is negative, q1 is
    negated so the interpolation takes the short arc.  Nearly parallel pairs use
    normalised lerp.  The result is normalised.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    a = np.asarray(alpha, dtype=np.float64)[..., None]
    d = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(d < 0, -q1, q1)
    d = np.abs(d)
    near = d > 0.9995
    theta = np.arccos(np.clip(d, -1.0, 1.0))
    sin_t = np.sin(theta)
    safe = np.where(near, 1.0, sin_t)
    w0 = np.where(near, 1.0 - a, np.sin((1.0 - a) * theta) / safe)
    w1 = np.where(near, a, np.sin(a * theta) / safe)
    out = w0 * q0 + w1 * q1
    result: np.ndarray = out / np.linalg.norm(out, axis=-1, keepdims=True)
    return result


def hermite(
    values: np.ndarray,
    in_tangents: np.ndarray,
    out_tangents: np.ndarray,
    i0: np.ndarray,
    i1: np.ndarray,
    alpha: np.ndarray,
    dt: np.ndarray,
) -> np.ndarray:
    """glTF CUBICSPLINE: p(s) = h00 v0 + h10 dt b0 + h01 v1 + h11 dt a1.

    b0 is the out-tangent of key i0, a1 the in-tangent of key i1, both per
    second, multiplied by the segment length dt.
    """
    s = alpha[:, None]
    s2 = s * s
    s3 = s2 * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    b0, a1 = _rows(out_tangents, i0), _rows(in_tangents, i1)
    d = dt[:, None]
    result: np.ndarray = h00 * _rows(values, i0) + h10 * d * b0 + h01 * _rows(values, i1) + h11 * d * a1
    return result


def one_hot_frames(values: np.ndarray) -> np.ndarray | None:
    """(K,) int32 target of each key when every row of (K, M) ``values`` is a single 1 and zeros, else None.

    One vectorised test (no loop over keys), so that a frame-animation weights
    sampler read from a file becomes ``Sampler.one_hot`` instead of a (K, M) matrix.
    """
    if values.ndim != 2 or 0 in values.shape:
        return None
    ones = values == 1.0
    if not (np.all(ones | (values == 0.0)) and np.all(np.count_nonzero(ones, axis=1) == 1)):
        return None
    result: np.ndarray = np.argmax(ones, axis=1).astype(np.int32)
    return result


def one_hot_weights(frames: np.ndarray, num_targets: int, i0: np.ndarray, i1: np.ndarray,
                    alpha: np.ndarray | None) -> np.ndarray:
    """(T, M) float64 weights of a one-hot sampler: STEP (``alpha`` None) or LINEAR.

    frames : (K,) target of each key; i0, i1, alpha : (T,) from ``segments``.
    Row t is 1 at ``frames[i0[t]]`` (STEP), or ``1 - alpha`` there plus ``alpha``
    at ``frames[i1[t]]`` (LINEAR) -- the same numbers as ``step`` / ``lerp`` of the
    dense one-hot matrix, in O(T x M) without reading a (K, M) matrix.
    """
    rows = np.arange(i0.shape[0])
    out = np.zeros((i0.shape[0], num_targets))
    if alpha is None:
        out[rows, frames[i0]] = 1.0
        return out
    out[rows, frames[i0]] = 1.0 - alpha
    out[rows, frames[i1]] += alpha  # the same target at both ends: (1 - a) + a, as lerp adds
    return out


#: kernel(values, in_tangents, out_tangents, i0, i1, alpha, dt, rotation) -> (T, C) float64
IntervalKernel = Callable[..., np.ndarray]


@dataclass(frozen=True)
class Mode:
    """One interpolation mode of the table.

    kernel : the NumPy interpolation after one interval search (None for ``sampler_kernel`` modes);
    sampler_kernel : (sampler, t, rotation) -> (T, C), for modes that search and ease by themselves;
    native_code : the mode's code in the compiled pose kernel, or None; tangents : needs in/out tangents.
    """

    name: str
    kernel: IntervalKernel | None = None
    sampler_kernel: Callable[[Sampler, np.ndarray, bool], np.ndarray] | None = None
    native_code: int | None = None
    tangents: bool = False


MODES: dict[str, Mode] = {}
#: modes registered by a module on import (imported on first use: they import this module)
LAZY_MODES = {"TCB": "animkit.anim.tcb"}


def register_mode(mode: Mode) -> None:
    """Add (or replace) an interpolation mode in the table."""
    MODES[mode.name] = mode


def mode(name: str) -> Mode:
    """The table's entry for ``name`` (importing the module that registers it, if needed)."""
    if name not in MODES and name in LAZY_MODES:
        importlib.import_module(LAZY_MODES[name])
    if name not in MODES:
        raise ValueError(f"sample: unknown interpolation {name!r}")
    return MODES[name]


def _step_kernel(values: np.ndarray, _tin: np.ndarray | None, _tout: np.ndarray | None, i0: np.ndarray, _i1: np.ndarray,
                 _alpha: np.ndarray, _dt: np.ndarray, _rotation: bool) -> np.ndarray:
    return step(values, i0)


def _linear_kernel(values: np.ndarray, _tin: np.ndarray | None, _tout: np.ndarray | None, i0: np.ndarray,
                   i1: np.ndarray, alpha: np.ndarray, _dt: np.ndarray, rotation: bool) -> np.ndarray:
    return slerp(_rows(values, i0), _rows(values, i1), alpha) if rotation else lerp(values, i0, i1, alpha)


def _cubic_kernel(values: np.ndarray, tin: np.ndarray, tout: np.ndarray, i0: np.ndarray, i1: np.ndarray,
                  alpha: np.ndarray, dt: np.ndarray, rotation: bool) -> np.ndarray:
    out = hermite(values, tin, tout, i0, i1, alpha, dt)
    if rotation:
        out /= np.linalg.norm(out, axis=-1, keepdims=True)
    return out


register_mode(Mode("STEP", _step_kernel, native_code=0))
register_mode(Mode("LINEAR", _linear_kernel, native_code=1))
register_mode(Mode("CUBICSPLINE", _cubic_kernel, native_code=2, tangents=True))


def sample(sampler: Sampler, t: np.ndarray | float, rotation: bool = False) -> np.ndarray:
    """Values of ``sampler`` at times ``t`` (seconds): (T, C) float64.

    ``rotation=True`` treats values as xyzw quaternions: LINEAR becomes slerp
    and CUBICSPLINE results are normalised.  A one-hot sampler (``frames``
    set) gives (T, M) weights built from its frames (``one_hot_weights``).
    """
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    name = sampler.interpolation
    if sampler.frames is not None:
        if name not in ONE_HOT_INTERPOLATIONS:
            raise ValueError(f"sample: a one-hot sampler is STEP or LINEAR, not {name!r}")
        i0, i1, alpha, _ = segments(sampler.times, t)
        return one_hot_weights(sampler.frames, sampler.num_targets, i0, i1, None if name == "STEP" else alpha)
    entry = mode(name)
    if entry.sampler_kernel is not None:
        return entry.sampler_kernel(sampler, t, rotation)
    if entry.tangents and (sampler.in_tangents is None or sampler.out_tangents is None):
        raise ValueError(f"sample: a {name} sampler needs in_tangents and out_tangents")
    i0, i1, alpha, dt = segments(sampler.times, t)
    if entry.kernel is None:
        raise ValueError(f"sample: mode {name} has no interval kernel")
    return entry.kernel(sampler.values, sampler.in_tangents, sampler.out_tangents, i0, i1, alpha, dt, rotation)
