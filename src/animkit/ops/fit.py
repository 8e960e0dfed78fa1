"""Key values fitted off the samples: least-squares LINEAR keys under a max-error bound.

``reduce.keep_mask`` keeps a subset of the samples, so every kept key carries
the sample's own noise: motion capture at 120 fps jitters 0.1-0.3 degrees per
frame, and a line between two noisy samples misses the next one by up to twice
the noise.  Here the knots are still sample times, but their values are solved
for: the piecewise-linear curve through the knots whose values minimise the
(weighted) squared error over every sample, so the curve runs through the
middle of the noise band instead of along its edge.

``fit_keys(times, values, tolerance)`` (vectors: Euclidean error; rotations:
the angle of the slerped fitted keys against each sample, in degrees):

1. Knots: the ends, then, pass after pass, a knot at the worst sample of every
   segment whose worst error is over the tolerance (as Ramer-Douglas-Peucker
   splits, but on the fitted curve).
2. Values: the hat-basis least-squares problem is tridiagonal in the knot
   values (each sample depends on the two knots around it); it is solved for
   every component at once by parallel cyclic reduction (``tridiagonal_solve``,
   log2(M) vectorised steps, no loop over knots).  A few Lawson reweighting
   passes (weights times the error) move the least-squares fit towards the
   least largest error, which is what the bound asks for.
3. Pruning: every other knot is taken out at once, the values re-solved, and
   the knots whose merged segment is still within the tolerance stay out; then
   the other parity; repeated while it removes knots.

Rotations are fitted as 4-vectors (sign-aligned quaternions, nearly linear
over the short segments of motion capture), the knot values normalised, and
the error measured on the slerp glTF players do, so what is checked is what
plays.  ``quantize`` rounds the knot values to 16-bit codes before the check.
"""

from __future__ import annotations

import numpy as np

from animkit.anim.sampling import slerp
from animkit.ops.quantize import quantized
from animkit.ops.reduce import quat_angle_deg

LAWSON_PASSES = 3  # reweighting passes of each fit towards the minimax
PRUNE_ROUNDS = 4  # rounds of the parity pruning


def tridiagonal_solve(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x with lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i] (rhs (M,) or (M, C)).

    Parallel cyclic reduction: each step eliminates the neighbours at distance
    s from every equation at once (s = 1, 2, 4, ...), so after ceil(log2 M)
    steps every equation holds its own unknown alone.  lower[0] and upper[-1]
    are ignored.  Stable for the symmetric positive definite normal equations
    of ``fit_values``.
    """
    a = np.asarray(lower, np.float64).copy()
    b = np.asarray(diag, np.float64).copy()
    c = np.asarray(upper, np.float64).copy()
    d = np.asarray(rhs, np.float64).copy()
    m = b.shape[0]
    vec = d.ndim == 2
    a[0] = 0.0
    c[-1] = 0.0
    s = 1
    while s < m:
        pad1 = np.zeros(s)
        padb = np.ones(s)
        am = np.concatenate([pad1, a[:-s]])  # equation i - s
        bm = np.concatenate([padb, b[:-s]])
        cm = np.concatenate([pad1, c[:-s]])
        ap = np.concatenate([a[s:], pad1])  # equation i + s
        bp = np.concatenate([b[s:], padb])
        cp = np.concatenate([c[s:], pad1])
        dpad = np.zeros((s,) + d.shape[1:])
        dm = np.concatenate([dpad, d[:-s]])
        dp = np.concatenate([d[s:], dpad])
        k1 = a / bm
        k2 = c / bp
        b = b - k1 * cm - k2 * ap
        a = -k1 * am
        c = -k2 * cp
        d = d - (k1[:, None] * dm + k2[:, None] * dp if vec else k1 * dm + k2 * dp)
        s *= 2
    out: np.ndarray = d / (b[:, None] if vec else b)
    return out


def _basis(times: np.ndarray, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K,) segment of every sample among the knots (sample indices) and its position alpha in it."""
    m = knots.shape[0]
    seg = np.clip(np.searchsorted(knots, np.arange(times.shape[0]), side="right") - 1, 0, max(m - 2, 0))
    if m < 2:
        return seg, np.zeros(times.shape[0])
    t0, t1 = times[knots[seg]], times[knots[seg + 1]]
    return seg, np.clip((times - t0) / (t1 - t0), 0.0, 1.0)


def fit_values(times: np.ndarray, values: np.ndarray, knots: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """(M, C) knot values (knots: increasing sample indices, the first and last sample among them) of the
    piecewise-linear curve nearest the samples in weighted least squares."""
    m = knots.shape[0]
    if m == 1:
        return np.asarray(values[knots], np.float64)
    seg, alpha = _basis(times, knots)
    w = np.ones(times.shape[0]) if weights is None else weights
    u, v = 1.0 - alpha, alpha
    diag: np.ndarray = np.bincount(seg, w * u * u, minlength=m) + np.bincount(seg + 1, w * v * v, minlength=m)
    off = np.bincount(seg, w * u * v, minlength=m)  # between knot seg and seg + 1
    diag = diag + 1e-12 * max(float(diag.max()), 1e-300)  # knots with (nearly) no weight stay solvable
    wu, wv = w * u, w * v
    rhs = np.stack([np.bincount(seg, wu * col, minlength=m) + np.bincount(seg + 1, wv * col, minlength=m)
                    for col in values.T], axis=1)  # one bincount per component (C <= 4)
    lower = np.concatenate([[0.0], off[:-1]])
    return tridiagonal_solve(lower, diag, off, rhs)


def _hemisphere(values: np.ndarray) -> np.ndarray:
    """Quaternions with signs flipped so that each is on the hemisphere of the one before."""
    q = np.asarray(values, np.float64)
    if q.shape[0] < 2:
        return q.copy()
    flip = np.einsum("ki,ki->k", q[1:], q[:-1]) < 0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)])
    out: np.ndarray = q * sign[:, None]
    return out


class Fitter:
    """One track's samples, and the error of any set of fitted knots against them.

    rotation : values are xyzw quaternions, the error is the slerp angle in
    degrees; else the Euclidean distance.  quantize : rotation knot values are
    rounded to 16-bit normalised codes (what a glTF file stores) before the error.
    """

    def __init__(self, times: np.ndarray, values: np.ndarray, rotation: bool = False,
                 quantize: bool = False) -> None:
        self.times = np.asarray(times, np.float64)
        self.rotation, self.quantize = rotation, quantize
        self.values = _hemisphere(values) if rotation else np.asarray(values, np.float64)

    def solve(self, knots: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """(M, C) knot values as stored (normalised, quantised rotations)."""
        fitted = fit_values(self.times, self.values, knots, weights)
        if not self.rotation:
            return fitted
        fitted /= np.linalg.norm(fitted, axis=1, keepdims=True)
        return quantized(fitted).astype(np.float64) if self.quantize else fitted

    def errors(self, knots: np.ndarray, keys: np.ndarray) -> np.ndarray:
        """(K,) error of every sample against the LINEAR curve of ``keys`` at ``knots``."""
        if knots.shape[0] == 1:
            approx = np.broadcast_to(keys[0], self.values.shape)
        else:
            seg, alpha = _basis(self.times, knots)
            if self.rotation:
                approx = slerp(keys[seg], keys[seg + 1], alpha)
            else:
                approx = keys[seg] + (keys[seg + 1] - keys[seg]) * alpha[:, None]
        err: np.ndarray = quat_angle_deg(approx, self.values) if self.rotation else np.linalg.norm(approx - self.values, axis=1)
        return err

    def best(self, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Knot values after the Lawson passes (the pass with the least largest error) and their errors."""
        weights = np.ones(self.times.shape[0])
        keys = self.solve(knots)
        err = self.errors(knots, keys)
        best_keys, best_err = keys, err
        for _ in range(LAWSON_PASSES):
            scale = err.max(initial=0.0)
            if not scale > 0:
                break
            weights = weights * (err / scale + 1e-3)
            weights /= weights.mean()
            keys = self.solve(knots, weights)
            err = self.errors(knots, keys)
            if err.max() < best_err.max():
                best_keys, best_err = keys, err
        return best_keys, best_err


def _segment_max(err: np.ndarray, seg: np.ndarray, m: int) -> np.ndarray:
    """(m - 1,) largest error of the samples in each segment."""
    out = np.zeros(max(m - 1, 1))
    np.maximum.at(out, seg, err)
    return out


def fit_keys(times: np.ndarray, values: np.ndarray, tolerance: float, rotation: bool = False,
             quantize: bool = False, prune: bool = True,
             start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(mask (K,) bool of the knot samples, (M, C) fitted values): every sample within ``tolerance``.

    ``start``: a knot mask to begin from (the ends are added).  When the knots
    reach every sample the values are the samples themselves (error 0, bar
    rotation quantisation), so the loop always ends.
    """
    fitter = Fitter(times, values, rotation, quantize)
    k = fitter.times.shape[0]
    mask = np.zeros(k, dtype=bool) if start is None else np.asarray(start, dtype=bool).copy()
    mask[[0, k - 1]] = True
    if k <= 2:
        return mask, fitter.solve(np.flatnonzero(mask))
    while True:
        knots = np.flatnonzero(mask)
        keys, err = fitter.best(knots)
        bad = err > tolerance
        if not bad.any():
            break
        seg, _ = _basis(fitter.times, knots)
        free = bad & ~mask
        near = np.flatnonzero(bad & mask)  # a knot sample off: the samples beside it become knots too
        near = np.concatenate([near - 1, near + 1])
        near = near[(near >= 0) & (near < k)]
        near = near[~mask[near]]
        if not free.any() and not near.size:  # every sample a knot, off by quantisation alone
            break
        mask[near] = True
        order = np.lexsort((-np.where(free, err, -1.0), seg))
        first = np.ones(k, dtype=bool)
        first[1:] = seg[order][1:] != seg[order][:-1]
        worst = order[first]
        mask[worst[free[worst]]] = True
    if prune:
        mask, keys = _prune(fitter, mask, keys, tolerance)
    return mask, keys


def _prune(fitter: Fitter, mask: np.ndarray, keys: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Knots taken out where the re-solved curve still keeps every sample within ``tolerance``."""
    for _ in range(PRUNE_ROUNDS):
        removed = False
        for parity in (1, 0):
            knots = np.flatnonzero(mask)
            inner = knots[1:-1]
            trial_out = inner[(np.arange(inner.size) % 2) == parity]
            if not trial_out.size:
                continue
            trial = mask.copy()
            trial[trial_out] = False
            tk = np.flatnonzero(trial)
            tkeys, terr = fitter.best(tk)
            seg, _ = _basis(fitter.times, tk)
            seg_err = _segment_max(terr, seg, tk.shape[0])
            # a removed knot stays out when the merged segment it sat in is within the bound
            where = np.searchsorted(tk, trial_out) - 1
            ok = seg_err[where] <= tolerance
            if ok.all():
                mask, keys, removed = trial, tkeys, True
                continue
            if ok.any():
                cand = mask.copy()
                cand[trial_out[ok]] = False
                ck = np.flatnonzero(cand)
                ckeys, cerr = fitter.best(ck)
                if cerr.max(initial=0.0) <= max(tolerance, _known_max(fitter, mask, keys)):
                    mask, keys, removed = cand, ckeys, True
        if not removed:
            break
    return mask, keys


def _known_max(fitter: Fitter, mask: np.ndarray, keys: np.ndarray) -> float:
    """The largest error of the current knots (the prune never makes it worse than this)."""
    return float(fitter.errors(np.flatnonzero(mask), keys).max(initial=0.0))

