"""Local -> world matrices along the hierarchy (parents before children).

Nodes are grouped by depth; each depth level is one batched matmul over all
its nodes (and over any leading batch axes: times, characters).
"""

from __future__ import annotations

import numpy as np


def depth_levels(parents: np.ndarray) -> list[np.ndarray]:
    """Node indices grouped by depth (roots first); requires parent[i] < i."""
    parents = np.asarray(parents, dtype=np.int64)
    n = parents.shape[0]
    if n and np.any(parents >= np.arange(n)):
        bad = int(np.flatnonzero(parents >= np.arange(n))[0])
        raise ValueError(f"depth_levels: node {bad} comes before its parent {int(parents[bad])}")
    depth = np.zeros(n, dtype=np.int64)
    for i in range(n):  # O(N) once per skeleton, not per frame
        if parents[i] >= 0:
            depth[i] = depth[parents[i]] + 1
    return [np.flatnonzero(depth == d) for d in range(int(depth.max()) + 1 if n else 0)]


def world_matrices(
    local: np.ndarray,
    parents: np.ndarray,
    levels: list[np.ndarray] | None = None,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """World matrices: world[i] = world[parent[i]] @ local[i].

    local : (..., N, 4, 4); parents : (N,) with parent[i] < i (-1 for roots).
    Returns (..., N, 4, 4) float64 (written into ``out`` when given).
    """
    local = np.asarray(local, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    if local.shape[-3] != parents.shape[0] or local.shape[-2:] != (4, 4):
        raise ValueError(f"world_matrices: local {local.shape} does not match {parents.shape[0]} parents")
    if levels is None:
        levels = depth_levels(parents)
    world = out if out is not None else np.empty_like(local)
    for idx in levels:
        p = parents[idx]
        roots = p < 0
        if np.all(roots):
            world[..., idx, :, :] = local[..., idx, :, :]
        elif not np.any(roots):
            world[..., idx, :, :] = world[..., p, :, :] @ local[..., idx, :, :]
        else:
            r, c = idx[roots], idx[~roots]
            world[..., r, :, :] = local[..., r, :, :]
            world[..., c, :, :] = world[..., parents[c], :, :] @ local[..., c, :, :]
    return world
