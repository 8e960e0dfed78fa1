"""In-between blend shapes: several ``Shape``s on one ``BlendShapeChannel`` -> one morph target each.

A channel's ``FullWeights`` gives, for each of its Shapes (in connection order), the
``DeformPercent`` at which that shape is at full strength [T-FBX; ufbx, github.com/ufbx/ufbx ``ufbx.c``].  Between two
neighbouring full weights the mesh blends linearly from one shape to the next.  Between 0 and
the nearest full weight it blends from the base mesh (a zero shape at 0 %).  This is how ufbx
interpolates a channel's keyframes (``ufbxi_update_blend_channel``: a zero key at 0, the split
around 0, the two keys around the weight), and how Maya and Unity play in-betweens.  Past the
ends, the end segment is extended, as in ufbx: a single shape at 100 % keeps weight
``DeformPercent / 100``, which is what this reader gave before.

glTF has no in-betweens, so each Shape becomes a morph target of its own.  Its weight is a
piecewise-linear function of the channel's percent (a hat with its peak at its full weight) and
sums with its neighbour to the interpolation above.  The glTF mesh therefore deforms exactly as
the FBX channel does at every percent.  For an animated DeformPercent, each target gets a weight
track: at the percent curve's key times, plus the times where a linear segment crosses a full
weight.  So a linear percent curve gives exact tracks.

Names: a channel with one shape keeps the channel's name; in-betweens are ``channel@percent``
(``Smile@50``, ``Smile@100``).  A missing ``FullWeights`` entry counts as 100.  Shapes whose full
weight repeats an earlier one of the channel (so the blend is undefined) are dropped and counted.
"""

from __future__ import annotations

import numpy as np

from animkit.io.fbx.document import Document, Obj
from animkit.io.fbx.tree import array_of


def channel_shapes(doc: Document, channel: Obj) -> tuple[list[tuple[Obj, float]], int]:
    """(shape, full weight in percent) sorted by full weight, and how many shapes were dropped as repeats."""
    shapes = [s for s, _ in doc.kids(channel.id, "Geometry")]
    full = array_of(channel.node.child("FullWeights"), np.float64, doc.where, "FullWeights")
    weights = [float(full[i]) if i < full.shape[0] else 100.0 for i in range(len(shapes))]
    if len(shapes) == 1:
        return [(shapes[0], weights[0] if weights[0] != 0 else 100.0)], 0
    order = sorted(range(len(shapes)), key=lambda i: weights[i])
    out: list[tuple[Obj, float]] = []
    seen: set[float] = set()
    for i in order:
        if weights[i] != 0 and weights[i] not in seen:
            seen.add(weights[i])
            out.append((shapes[i], weights[i]))
    return out, len(shapes) - len(out)


def responses(full: list[float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(knots, values) of each shape's weight as a function of percent: knots are the sorted full weights and 0."""
    knots = np.array(sorted([0.0, *full]))
    out = []
    for f in full:
        out.append((knots, (knots == f).astype(np.float64)))
    return out


def respond(p: np.ndarray, knots: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Piecewise-linear ``values`` over ``knots`` at ``p``, the end segments extended (linear extrapolation)."""
    p = np.asarray(p, dtype=np.float64)
    seg = np.clip(np.searchsorted(knots, p, side="right") - 1, 0, knots.shape[0] - 2)
    x0, x1 = knots[seg], knots[seg + 1]
    t = (p - x0) / (x1 - x0)
    out: np.ndarray = values[seg] + (values[seg + 1] - values[seg]) * t
    return out


def crossings(times: np.ndarray, p: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """Times strictly inside a segment where the linear percent between samples passes a knot."""
    if times.shape[0] < 2:
        return np.zeros(0)
    p0, p1 = p[:-1, None], p[1:, None]
    k = knots[None, :]
    inside = ((p0 < k) & (k < p1)) | ((p1 < k) & (k < p0))
    seg, kn = np.nonzero(inside)
    u = (knots[kn] - p[seg]) / (p[seg + 1] - p[seg])
    out: np.ndarray = times[seg] + u * (times[seg + 1] - times[seg])
    return out
