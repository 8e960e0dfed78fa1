"""Vertex animation: morph targets driven by weights.

Frame animation (the nearest stored pose) and keyframe animation (lerp of the
two frames in play) are both morph evaluation: the weights channel is STEP or
LINEAR over one-hot weights, so at most two weights are non-zero.  ``morph``
touches only the targets whose weight is non-zero — never all frames.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from animkit.anim import kernels


def active_targets(weights: np.ndarray, eps: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Indices and values of the weights whose magnitude exceeds ``eps``."""
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    idx = np.flatnonzero(np.abs(w) > eps)
    return idx, w[idx]


#: below this many floats ``backend="auto"`` stays with NumPy: a few microseconds either way
MIN_KERNEL_SIZE = 30_000


def _compiled(backend: str, size: int, out: np.ndarray | None, shape: tuple[int, ...]) -> ModuleType | None:
    """The kernels module for this call, or None for NumPy (small inputs, odd ``out``)."""
    if backend == "numpy":
        return None
    compiled = kernels.select(backend)
    if compiled is None or (backend == "auto" and size < MIN_KERNEL_SIZE) or len(shape) != 2 or shape[1] != 3:
        return None
    if out is not None and (out.dtype != np.float32 or out.shape != shape or not out.flags.c_contiguous):
        return None
    return compiled


def morph(
    base: np.ndarray,
    targets: np.ndarray,
    weights: np.ndarray,
    renormalize: bool = False,
    out: np.ndarray | None = None,
    *,
    backend: str = "auto",
) -> np.ndarray:
    """base + sum_i weights[i] * targets[i], over the non-zero weights only.

    base : (V, 3) float32; targets : (M, V, 3) displacements; weights : (M,).
    ``renormalize`` makes every row unit length (for normals).  ``backend``:
    "auto" uses the one-pass compiled kernel when it is built (and the mesh is
    large enough to gain), "numpy" / "native" force one.
    """
    base = np.asarray(base, dtype=np.float32)
    if targets.shape[1:] != base.shape:
        raise ValueError(f"morph: targets {targets.shape} do not match base {base.shape}")
    if np.asarray(weights).shape != (targets.shape[0],):
        raise ValueError(f"morph: {np.asarray(weights).shape} weights for {targets.shape[0]} targets")
    idx, w = active_targets(weights)
    compiled = _compiled(backend, base.size, out, base.shape)
    if compiled is not None and targets.dtype == np.float32 and targets.flags.c_contiguous:
        return _morph_compiled(compiled, base, targets, idx, w, renormalize, out)
    if out is None:
        result = base.copy()
    else:
        np.copyto(out, base)
        result = out
    for i, wi in zip(idx.tolist(), w.tolist(), strict=True):  # at most a few targets
        result += np.float32(wi) * targets[i]
    if renormalize:
        length = np.linalg.norm(result, axis=1, keepdims=True)
        result /= np.where(length > 0, length, 1.0)
    return result


def _morph_compiled(
    kernels: ModuleType, base: np.ndarray, targets: np.ndarray, idx: np.ndarray, w: np.ndarray, renormalize: bool,
    out: np.ndarray | None,
) -> np.ndarray:
    """morph through the one-pass compiled kernel: targets added two at a time, as (base + w0 t0) + w1 t1."""
    result = out if out is not None else np.empty(base.shape, dtype=np.float32)
    threads = kernels.threads_for(base.size, kernels.PARALLEL_MIN_FLOATS)
    first = kernels.morph_job(np.ascontiguousarray(base), targets, result, renormalize and idx.size <= 2)
    pairs = [(int(idx[k]), float(w[k]), int(idx[k + 1]) if k + 1 < idx.size else -1, float(w[k + 1]) if k + 1 < idx.size else 0.0)
             for k in range(0, idx.size, 2)] or [(-1, 0.0, -1, 0.0)]
    first.run(*pairs[0], threads)
    if len(pairs) > 1:  # more than two targets in play: the rest added in place
        more = kernels.morph_job(result, targets, result, False)
        for pair in pairs[1:]:
            more.run(*pair, threads)
        if renormalize:
            length = np.linalg.norm(result, axis=1, keepdims=True)
            result /= np.where(length > 0, length, 1.0)
    return result


def frame_lerp(
    frames: np.ndarray,
    i0: int,
    i1: int,
    alpha: float,
    renormalize: bool = False,
    out: np.ndarray | None = None,
    *,
    backend: str = "auto",
) -> np.ndarray:
    """(1 - alpha) * frames[i0] + alpha * frames[i1] for absolute (F, V, 3) frames.

    Only the two frames in play are read.  ``alpha = 0`` gives frame animation.
    ``backend`` as in ``morph``: the compiled kernel reads both frames and
    writes ``out`` in one pass (NumPy needs three).
    """
    if out is not None and backend == "auto" and not renormalize and alpha != 0.0 and kernels.available():
        try:  # the player's case, checked and run in one C call (a wrong dtype or layout: the general path)
            kernels.frame_lerp(frames, i0, i1, alpha, out, kernels.threads_for(out.size, kernels.PARALLEL_MIN_FLOATS))
            return out
        except ValueError:
            pass
    a = np.float32(alpha)
    f0 = frames[i0]
    compiled = _compiled(backend, f0.size, out, f0.shape)
    if compiled is not None and frames.dtype == np.float32 and frames.flags.c_contiguous and alpha != 0.0:
        if out is None:
            out = np.empty(f0.shape, dtype=np.float32)
        compiled.lerp(f0, frames[i1], a, out, compiled.threads_for(out.size, compiled.PARALLEL_MIN_FLOATS))
        if renormalize:
            length = np.linalg.norm(out, axis=1, keepdims=True)
            out /= np.where(length > 0, length, 1.0)
        return out
    if out is None:
        out = np.empty_like(f0, dtype=np.float32)
    if alpha == 0.0:
        out[...] = f0
    else:
        np.subtract(frames[i1], f0, out=out)
        out *= a
        out += f0
    if renormalize:
        length = np.linalg.norm(out, axis=1, keepdims=True)
        out /= np.where(length > 0, length, 1.0)
    return out
