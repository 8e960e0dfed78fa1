"""Bring a Scene into canonical form: parents before children.

Loaders may create nodes in any order; ``sort_nodes`` reorders them (stable:
siblings keep their relative order, depth-first) and rewrites every index that
refers to a node (parents, channels, skin joints and skeleton roots).
"""

from __future__ import annotations

import numpy as np

from animkit.errors import ValidationError
from animkit.scene.model import Scene


def topological_order(parents: np.ndarray) -> np.ndarray:
    """Depth-first order of node indices with every parent before its children.

    Raises ValidationError naming a node when the parents form a cycle or point
    outside the node list.
    """
    parents = np.asarray(parents, dtype=np.int64)
    n = parents.shape[0]
    bad = np.flatnonzero((parents < -1) | (parents >= n))
    if bad.size:
        raise ValidationError([f"node {int(bad[0])} has parent {int(parents[bad[0]])} out of range"])
    children: list[list[int]] = [[] for _ in range(n)]
    roots: list[int] = []
    for i, p in enumerate(parents.tolist()):
        (roots if p < 0 else children[p]).append(i)
    order: list[int] = []
    stack = list(reversed(roots))
    while stack:
        i = stack.pop()
        order.append(i)
        stack.extend(reversed(children[i]))
    if len(order) != n:
        seen = np.zeros(n, bool)
        seen[order] = True
        first = int(np.flatnonzero(~seen)[0])
        raise ValidationError([f"node {first} is part of a parent cycle"])
    return np.array(order, dtype=np.int64)


def sort_nodes(scene: Scene) -> Scene:
    """Reorder ``scene.nodes`` in place so that ``parent[i] < i``; returns the scene."""
    parents = scene.parents
    order = topological_order(parents)
    if np.array_equal(order, np.arange(len(order))):
        return scene
    new_index = np.empty_like(order)
    new_index[order] = np.arange(order.shape[0])
    nodes = [scene.nodes[i] for i in order.tolist()]
    for node in nodes:
        if node.parent >= 0:
            node.parent = int(new_index[node.parent])
    scene.nodes = nodes
    for anim in scene.animations:
        for ch in anim.channels:
            ch.node = int(new_index[ch.node])
    for skin in scene.skins:
        skin.joints = new_index[skin.joints]
        if skin.skeleton is not None:
            skin.skeleton = int(new_index[skin.skeleton])
    return scene
