"""Vertex animation: morph targets driven by weights.

Frame animation (the nearest stored pose) and keyframe animation (lerp of the
two frames in play) are both morph evaluation: the weights channel is STEP or
LINEAR over one-hot weights, so at most two weights are non-zero.  ``morph``
touches only the targets whose weight is non-zero — never all frames.
"""

from __future__ import annotations

import numpy as np


def active_targets(weights: np.ndarray, eps: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Indices and values of the weights whose magnitude exceeds ``eps``."""
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    idx = np.flatnonzero(np.abs(w) > eps)
    return idx, w[idx]


def morph(
    base: np.ndarray,
    targets: np.ndarray,
    weights: np.ndarray,
    renormalize: bool = False,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """base + sum_i weights[i] * targets[i], over the non-zero weights only.

    base : (V, 3) float32; targets : (M, V, 3) displacements; weights : (M,).
    ``renormalize`` makes every row unit length (for normals).
    """
    base = np.asarray(base, dtype=np.float32)
    if targets.shape[1:] != base.shape:
        raise ValueError(f"morph: targets {targets.shape} do not match base {base.shape}")
    if np.asarray(weights).shape != (targets.shape[0],):
        raise ValueError(f"morph: {np.asarray(weights).shape} weights for {targets.shape[0]} targets")
    idx, w = active_targets(weights)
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


def frame_lerp(
    frames: np.ndarray,
    i0: int,
    i1: int,
    alpha: float,
    renormalize: bool = False,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """(1 - alpha) * frames[i0] + alpha * frames[i1] for absolute (F, V, 3) frames.

    Only the two frames in play are read.  ``alpha = 0`` gives frame animation.
    """
    a = np.float32(alpha)
    f0 = frames[i0]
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
