"""Automatic skin weights from each vertex's distance to each bone segment.

The study (Balzaris 2006, section 2.4.1) suggests, for a model that comes without
weights, computing them "from the vertex's distance to the bone".  Here a bone is
the segment from its joint (head) to its tail: the mean of its child joints, or
an explicit ``extras["bone_tail"]`` point in the joint's local space, or, for a
leaf, half its parent bone's length further along the parent's direction.

Weights, for vertex v and bone b at distance d[v, b] (bind space, scene units)::

    d[v, b] /= radius[b]                           (the bone's thickness, estimated or given)
    raw[v, b] = (d[v, b] + eps) ** -power          (smooth inverse-distance falloff)
    keep the K largest; subtract the (K+1)-th      (continuous when bones swap rank)
    renormalise so each row sums to 1

Dividing by the thickness (by default estimated as the median distance of the
vertices nearest each bone) keeps a thin arm hanging beside a wide torso from
capturing the torso's flank, which plain distances do.  Everything is vectorised
over vertices x bones (the only Python loops run once per bone); the (V, B)
distance matrix comes from matrix products, so no (V, B, 3) temporary is built.
"""

from __future__ import annotations

import numpy as np

from animkit.scene.model import Mesh, Scene


def segment_distances(points: np.ndarray, heads: np.ndarray, tails: np.ndarray) -> np.ndarray:
    """Euclidean distance of every point to every segment.

    points : (V, 3); heads, tails : (B, 3) segment ends (a zero-length segment is
    a point).  Returns (V, B) float64, same units as the inputs.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    h = np.asarray(heads, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(tails, dtype=np.float64).reshape(-1, 3) - h
    if h.shape != d.shape:
        raise ValueError(f"segment_distances: heads {h.shape} and tails {d.shape} differ")
    len2 = np.einsum("bi,bi->b", d, d)
    # |p - h|^2 and (p - h) . d as (V, B) matrix products
    ph2 = np.einsum("vi,vi->v", p, p)[:, None] - 2.0 * (p @ h.T) + np.einsum("bi,bi->b", h, h)[None, :]
    proj = p @ d.T - np.einsum("bi,bi->b", h, d)[None, :]
    t = np.clip(proj / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
    t[:, len2 <= 0] = 0.0
    dist2 = ph2 - 2.0 * t * proj + t * t * len2[None, :]
    result: np.ndarray = np.sqrt(np.maximum(dist2, 0.0))
    return result


def top_k_weights(raw: np.ndarray, max_influences: int) -> tuple[np.ndarray, np.ndarray]:
    """Keep the K largest of (V, B) non-negative raw weights per row, renormalised.

    The (K+1)-th largest is subtracted first, so a bone's weight reaches zero
    exactly when it drops out of the top K (no popping).  Returns joints (V, K)
    uint16 bone indices, heaviest first, and weights (V, K) float32 rows summing
    to 1, with K = min(max_influences, B).
    """
    raw = np.asarray(raw, dtype=np.float64)
    v, b = raw.shape
    if max_influences < 1:
        raise ValueError(f"top_k_weights: max_influences must be >= 1, got {max_influences}")
    if b == 0:
        raise ValueError("top_k_weights: no bones")
    k = min(int(max_influences), b)
    order = np.argsort(-raw, axis=1, kind="stable")
    sorted_raw = np.take_along_axis(raw, order, axis=1)
    w = sorted_raw[:, :k].copy()
    if k < b:
        w -= sorted_raw[:, k : k + 1]
    total = w.sum(axis=1, keepdims=True)
    tied = total[:, 0] <= 0  # all top-K equal to the next one: share equally
    w[tied] = 1.0
    total[tied] = k
    w /= total
    return order[:, :k].astype(np.uint16), w.astype(np.float32)


def bone_radii(dist: np.ndarray) -> np.ndarray:
    """(B,) thickness of each bone: the median distance of the vertices nearest to it.

    dist : (V, B) vertex-to-bone distances.  A bone nearest to no vertex gets the
    median over all vertices of their nearest-bone distance.  Never zero.
    """
    nearest = np.argmin(dist, axis=1)
    own = dist[np.arange(dist.shape[0]), nearest]
    fallback = float(np.median(own)) if own.size else 1.0
    order = np.argsort(nearest, kind="stable")
    bounds = np.searchsorted(nearest[order], np.arange(dist.shape[1] + 1))
    radii = np.array([np.median(own[order[a:b]]) if b > a else fallback
                      for a, b in zip(bounds[:-1], bounds[1:], strict=True)])  # one entry per bone
    positive = radii[radii > 0]
    floor = float(positive.min()) if positive.size else 1.0
    return np.where(radii > 0, radii, floor)


def auto_weights(
    positions: np.ndarray,
    heads: np.ndarray,
    tails: np.ndarray,
    max_influences: int = 4,
    power: float = 4.0,
    radii: np.ndarray | str | None = "auto",
    eps: float = 1e-4,
) -> tuple[np.ndarray, np.ndarray]:
    """Skin weights of (V, 3) bind-space vertices for B bone segments.

    heads, tails : (B, 3) bone segments in the same space as ``positions``.
    power : falloff exponent of the inverse distance (higher = stiffer limbs).
    radii : distances are divided by each bone's thickness, so a thin arm hanging
    beside a wide torso does not capture the torso's flank: ``"auto"`` estimates
    it (``bone_radii``), an array (B,) gives it, None uses plain distances.
    With radii None, distances are divided by one global scale (the median
    nearest-bone distance), which leaves the plain-distance ratios unchanged.
    eps : softening of the (relative) distance, so a vertex on a bone stays finite.
    Returns joints (V, K) uint16 (bone indices, heaviest first) and weights
    (V, K) float32 summing to 1 per vertex.
    """
    if power <= 0:
        raise ValueError(f"auto_weights: power must be > 0, got {power}")
    dist = segment_distances(positions, heads, tails)
    if isinstance(radii, str):
        if radii != "auto":
            raise ValueError(f"auto_weights: radii must be 'auto', None or an array, got {radii!r}")
        radii = bone_radii(dist)
    if radii is not None:
        r = np.asarray(radii, dtype=np.float64).reshape(-1)
        if r.shape != (dist.shape[1],) or np.any(r <= 0):
            raise ValueError(f"auto_weights: radii must be {dist.shape[1]} positive values, got {r.shape}")
        dist = dist / r[None, :]
    else:
        scale = float(np.median(dist.min(axis=1))) if dist.size else 1.0
        dist = dist / (scale if scale > 0 else 1.0)
    # relative to the nearest bone, so the powers neither under- nor overflow
    near = dist.min(axis=1, keepdims=True)
    raw = ((near + eps) / (dist + eps)) ** power
    return top_k_weights(raw, max_influences)


def bind_matrices(scene: Scene, skin: int = 0) -> np.ndarray:
    """(J, 4, 4) float64 joint matrices in bind (mesh) space: inverse of each inverse bind."""
    return np.linalg.inv(scene.skins[skin].inverse_bind.astype(np.float64))


def bone_segments(scene: Scene, skin: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Bone segments of a skin in bind space: heads (J, 3), tails (J, 3).

    A joint's tail is, in order of preference: ``node.extras["bone_tail"]`` (a
    point in the joint's local space), the mean of its child joints' heads, or
    (a leaf) its head plus half of its parent bone, continued; a lone joint is
    a point.
    """
    sk = scene.skins[skin]
    bind = bind_matrices(scene, skin)
    heads = bind[:, :3, 3].copy()
    tails = heads.copy()
    slot = {int(node): j for j, node in enumerate(sk.joints)}
    parent_slot = np.array([slot.get(scene.nodes[int(n)].parent, -1) for n in sk.joints], dtype=np.int64)
    children: dict[int, list[int]] = {}
    for j, pj in enumerate(parent_slot.tolist()):
        if pj >= 0:
            children.setdefault(pj, []).append(j)
    for j, node in enumerate(sk.joints.tolist()):  # once per skeleton, not per vertex
        tail = scene.nodes[node].extras.get("bone_tail")
        if tail is not None:
            tails[j] = bind[j, :3, :3] @ np.asarray(tail, dtype=np.float64) + bind[j, :3, 3]
        elif j in children:
            tails[j] = heads[children[j]].mean(axis=0)
        elif parent_slot[j] >= 0:
            tails[j] = heads[j] + 0.5 * (heads[j] - heads[parent_slot[j]])
    return heads, tails


def apply_auto_weights(
    scene: Scene,
    mesh: int = 0,
    skin: int = 0,
    max_influences: int = 4,
    power: float = 4.0,
    radii: np.ndarray | str | None = "auto",
) -> Mesh:
    """Compute automatic weights for ``scene.meshes[mesh]`` against ``scene.skins[skin]``.

    Sets ``joints`` (indices into the skin's joint list) and ``weights`` on the
    mesh in place and returns it.  The mesh positions must be in the skin's bind
    space (the space its inverse bind matrices map from).
    """
    heads, tails = bone_segments(scene, skin)
    m = scene.meshes[mesh]
    m.set_influences(*auto_weights(m.positions, heads, tails, max_influences, power, radii))
    return m
