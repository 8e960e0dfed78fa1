"""Quake 3 tags: ``q3_lerp_tag`` (Quake 3's R_LerpTag), the tag -> TRS conversion (nearest rotations of
the lerped, unnormalised axes), the substeps that keep a fast-turning tag on Quake 3's path, and
how far our keys depart from it.
"""

from __future__ import annotations

from itertools import accumulate
from typing import cast

import numpy as np

from animkit._env import native_disabled
from animkit.io.quake.common import Clip
from animkit.scene.model import Interpolation, Sampler
from animkit.scene.transforms import matrix3_to_quat

try:
    from animkit import _native
except ImportError:  # not built (no compiler at install time): the NumPy path runs
    _native = None

COMPILED = _native is not None and not native_disabled()
"""Whether ``tag_rotations`` runs the compiled ``_native.tag_quats`` (built, and ANIMKIT_NO_NATIVE unset)."""

# -- tags ----------------------------------------------------------------------------------------


def q3_lerp_tag(origin0: np.ndarray, axes0: np.ndarray, origin1: np.ndarray, axes1: np.ndarray,
                frac: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Quake 3's R_LerpTag: lerp origin and the three axis rows, then normalise each row.

    origin : (..., 3); axes : (..., 3, 3) rows axis[0..2]; frac in [0, 1] (the
    renderer's ``1 - backlerp``).  Returns origin (..., 3), axes (..., 3, 3).
    """
    f = np.asarray(frac, dtype=np.float64)
    origin = (1.0 - f[..., None]) * origin0 + f[..., None] * origin1
    axes = (1.0 - f[..., None, None]) * axes0 + f[..., None, None] * axes1
    norms = np.linalg.norm(axes, axis=-1, keepdims=True)
    np.divide(axes, norms, out=axes, where=norms > 0)  # as VectorNormalize: a zero row stays zero (not NaN)
    return origin, axes


def _svd_rotations(m: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> the nearest rotations, ``u @ diag(1, 1, d) @ vt`` of the SVD (d flips a reflection)."""
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt))
    u[..., :, 2] *= np.where(d == 0, 1.0, d)[..., None]
    rotations: np.ndarray = u @ vt
    return rotations


NEWTON_MIN = 32
"""Smallest batch ``nearest_rotations`` orthonormalises by Newton steps rather than one batched SVD."""

NEWTON_DONE = 1.49e-8
"""A matrix is done after a Newton step of at most this in every entry: it then stands within 1e-15 of the polar
factor.  Each step maps the singular values s to (s + 1/s) / 2, so an error e = s - 1 becomes e^2 / (2 (1 + e)),
and a step of size d = |e (2 + e)| / (2 (1 + e)) leaves at most d^2 / 2 (the ratio peaks at e = 0); a step
whose entries are at most m has a spectral norm of at most 3 m, so what is left is at most 4.5 m^2 <= 1e-15.
Stopping there rather than after a step of 1e-15 saves the last step, which only confirmed convergence (tag
axes, orthonormal to float32 rounding, take 2 steps instead of 3; lerped ones 3 to 4 instead of 4 to 5)."""


def _wrapped(m: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> (5, 5, N): component-major (each entry one contiguous run over N), rows and columns 0, 1
    repeated after 2, so that ``w[a, b] = m[:, a % 3, b % 3]``."""
    w = np.empty((5, 5, m.shape[0]))
    w[:3, :3] = m.transpose(1, 2, 0)
    _wrap(w)
    return w


def _wrap(w: np.ndarray) -> None:
    """Refresh the repeated rows and columns of ``_wrapped`` after ``w[:3, :3]`` changed."""
    w[3:, :3] = w[:2, :3]
    w[:, 3:] = w[:, :2]


def _cofactors(w: np.ndarray) -> np.ndarray:
    """(5, 5, N) from ``_wrapped`` -> (3, 3, N) cofactor matrices: row i is r[i+1] x r[i+2] (all N at once).

    Entry (i, j) is ``r[i+1, j+1] * r[i+2, j+2] - r[i+1, j+2] * r[i+2, j+1]`` (indices mod 3): four shifted
    views of the wrapped matrix, each a contiguous run per entry, so no gathers and no 3-wide loops.
    """
    cof: np.ndarray = w[1:4, 1:4] * w[2:5, 2:5] - w[1:4, 2:5] * w[2:5, 1:4]
    return cof


def _det(r: np.ndarray, cof: np.ndarray) -> np.ndarray:
    """(N,) determinants: row 0 of ``r`` dotted with row 0 of its cofactors (component-major, left to right)."""
    det: np.ndarray = r[0, 0] * cof[0, 0] + r[0, 1] * cof[0, 1] + r[0, 2] * cof[0, 2]
    return det


def nearest_rotations(m: np.ndarray, iterations: int = 30) -> np.ndarray:
    """(N, 3, 3) float64 matrices -> (N, 3, 3) the nearest rotation of each (least squares).

    Newton's iteration for the polar factor, ``R <- (R + R^-T) / 2`` (R^-T is
    the cofactor matrix over the determinant), vectorised over N; it converges
    quadratically to the SVD's ``u @ vt`` (within a few ulps; a matrix stops after a
    step of at most ``NEWTON_DONE``, then stays where it is, as in the compiled
    ``_native.tag_quats``), several times faster than a batched SVD.  Matrices that do not
    converge, are singular or mirror (negative determinant: then the nearest
    rotation is not the polar factor) take the SVD, and so do batches under
    ``NEWTON_MIN`` (there the SVD's one call costs less than the steps).
    The matrices are held component-major (``_wrapped``) while they iterate.
    """
    if m.shape[0] < NEWTON_MIN:
        return _svd_rotations(m.copy())
    w = _wrapped(m)
    r = w[:3, :3]  # a view: each step updates it in place, then refreshes the wrapped copies
    done = np.zeros(m.shape[0], bool)
    with np.errstate(all="ignore"):  # singular rows turn to NaN here and go to the SVD below
        det0 = _det(r, _cofactors(w))
        for _ in range(iterations):
            cof = _cofactors(w)
            step = 0.5 * (cof * (1.0 / _det(r, cof)) - r)
            step[:, :, done] = 0.0  # a matrix that is done stays where it stopped
            r += step
            _wrap(w)
            done |= np.abs(step).max(axis=(0, 1), initial=0.0) <= NEWTON_DONE  # NaN: never done
            if done.all():
                break
    out = np.ascontiguousarray(r.transpose(2, 0, 1))
    redo = ~(done & (det0 > 0) & np.isfinite(out).all(axis=(1, 2)))
    if redo.any():
        out[redo] = _svd_rotations(m[redo])
    return out


def tag_rotations(axes: np.ndarray, compiled: bool | None = None) -> np.ndarray:
    """(..., 3, 3) tag axis rows -> (..., 4) xyzw quaternions, hemisphere-continuous.

    The rotation's columns are axis[0], axis[1], axis[2] (ioq3's R_LerpTag; docs/formats/md3.md); axes
    that are not exactly orthonormal are replaced by the nearest rotation (SVD).  ``compiled``: None
    uses ``_native.tag_quats`` (the same Newton steps and quaternion, one matrix at a time in C; the
    matrices it cannot take go to the NumPy path) when ``COMPILED``; False forces NumPy.
    """
    a = np.asarray(axes, dtype=np.float64)
    if compiled is None:
        compiled = COMPILED
    if compiled:
        flat = np.ascontiguousarray(a).reshape(-1, 3, 3)
        q: np.ndarray = np.empty((flat.shape[0], 4))
        redo = np.empty(flat.shape[0], np.uint8)
        if _native.tag_quats(flat, q, redo):
            bad = redo.view(bool)
            q[bad] = matrix3_to_quat(_svd_rotations(np.swapaxes(flat[bad], -1, -2).copy()))
        q = q.reshape(a.shape[:-2] + (4,))
    else:
        m = np.swapaxes(a, -1, -2)
        q = matrix3_to_quat(nearest_rotations(m.reshape(-1, 3, 3)).reshape(m.shape))
    if q.ndim == 2 and len(q) > 1:  # keep neighbouring keys on one hemisphere
        flips = np.cumprod(np.where(np.sum(q[1:] * q[:-1], axis=-1) < 0, -1.0, 1.0))
        q[1:] *= flips[:, None]
    return q


#: default largest rotation (degrees) between two tag keys; bigger frame steps get Quake 3 keys in between.
TAG_MAX_STEP_DEG = 10.0


def segment_substeps(axes: np.ndarray, frames: np.ndarray, substeps: int, max_step_deg: float | None) -> np.ndarray:
    """(K-1,) keys per segment: at least ``substeps``, more where the tag turns more than ``max_step_deg``."""
    n = np.full(len(frames) - 1, max(int(substeps), 1), dtype=np.int64)
    if max_step_deg:
        q = tag_rotations(axes[frames])
        step = np.degrees(2.0 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0.0, 1.0)))
        n = np.maximum(n, np.ceil(step / max_step_deg).astype(np.int64))
    return n


def tag_samplers(origins: np.ndarray, axes: np.ndarray, clip: Clip, interpolation: str,
                 substeps: int = 1, max_step_deg: float | None = TAG_MAX_STEP_DEG) -> tuple[Sampler, Sampler]:
    """Translation and rotation samplers of one tag playing ``clip``.

    origins : (F, 3), axes : (F, 3, 3) of every model frame.  Keys sit at the
    clip's frames, so evaluation is exact there.  Between frames the Scene slerps
    the orthonormalised rotation while Quake 3 lerps and normalises the axis rows
    (``q3_lerp_tag``); the two agree closely for small turns but not for large
    ones (a 150 degree step differs by up to ~57 degrees halfway).  So a LINEAR
    segment gets ``max(substeps, ceil(turn / max_step_deg))`` keys computed with
    ``q3_lerp_tag`` at k/n of the segment: exact there, and within a fraction of
    a degree of Quake 3 in between (see benchmarks/bench_quake.py).  Origins
    are lerped by both, so they match Quake 3 at every time.
    """
    times, frames = clip.keys()
    if interpolation != "LINEAR" or len(times) < 2:
        mode = cast(Interpolation, interpolation)  # Sampler checks it
        return Sampler(times, origins[frames], mode), Sampler(times, tag_rotations(axes[frames]), mode)
    n = segment_substeps(axes, frames, substeps, max_step_deg)
    seg = np.repeat(np.arange(len(n)), n)
    frac = (np.arange(seg.shape[0]) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    a, b = frames[:-1][seg], frames[1:][seg]
    o, x = q3_lerp_tag(origins[a], axes[a], origins[b], axes[b], frac)
    t = np.append(times[:-1][seg] + frac * np.diff(times)[seg], times[-1])
    o = np.vstack([o, origins[frames[-1]][None]])
    x = np.concatenate([x, axes[frames[-1]][None]])
    return Sampler(t, o, "LINEAR"), Sampler(t, tag_rotations(x), "LINEAR")


def part_tag_samplers(origins: np.ndarray, axes: np.ndarray, clip: Clip, interpolation: str, substeps: int = 1,
                      max_step_deg: float | None = TAG_MAX_STEP_DEG, compiled: bool | None = None,
                      keys: tuple[np.ndarray, np.ndarray] | None = None) -> list[tuple[Sampler, Sampler]]:
    """``tag_samplers`` of every tag of a part: origins (F, T, 3), axes (F, T, 3, 3) float64 -> T pairs.

    ``compiled``: None runs ``_native.tag_steps`` / ``tag_fill`` (the keys of all tags in two calls, the
    same operations in the same order as ``tag_samplers``) when ``COMPILED`` and the clip is LINEAR with
    two keys or more; False (or a rotation the C path leaves to the SVD) runs ``tag_samplers`` per tag.
    ``keys``: ``clip.keys()`` when the caller has them already (only read here).
    """
    if compiled is None:
        compiled = COMPILED
    times, frames = clip.keys() if keys is None else keys
    if compiled and interpolation == "LINEAR" and len(times) >= 2 and origins.shape[1]:
        done = _compiled_tag_samplers(origins, axes, times, frames, substeps, max_step_deg)
        if done is not None:
            return done
    return [tag_samplers(origins[:, t], axes[:, t], clip, interpolation, substeps, max_step_deg)
            for t in range(origins.shape[1])]


def _compiled_tag_samplers(origins: np.ndarray, axes: np.ndarray, times: np.ndarray, frames: np.ndarray,
                           substeps: int, max_step_deg: float | None) -> list[tuple[Sampler, Sampler]] | None:
    """The C path of ``part_tag_samplers``; None where a rotation needs the SVD (then NumPy runs)."""
    num_tags = origins.shape[1]
    counts = np.empty((num_tags, len(frames) - 1), np.int64)
    origins, axes = np.ascontiguousarray(origins, np.float64), np.ascontiguousarray(axes, np.float64)
    total = _native.tag_steps(axes, frames, counts, max(int(substeps), 1), float(max_step_deg or 0.0))
    if total < 0:
        return None
    out_t, out_o, out_q = np.empty(total), np.empty((total, 3), np.float32), np.empty((total, 4), np.float32)
    if _native.tag_fill(origins, axes, frames, times, counts, out_t, out_o, out_q) < 0:
        return None
    ends = list(accumulate(n + 1 for n in counts.sum(axis=1).tolist()))
    stored = Sampler.stored  # the rows of C-contiguous float64 / float32 blocks: what __init__ would keep
    return [(stored(out_t[a:b], out_o[a:b], "LINEAR"), stored(out_t[a:b], out_q[a:b], "LINEAR"))
            for a, b in zip([0, *ends[:-1]], ends, strict=True)]


def tag_lerp_deviation(origins: np.ndarray, axes: np.ndarray, clip: Clip, translation: Sampler, rotation: Sampler,
                       fractions: np.ndarray | None = None) -> tuple[float, float]:
    """How far a tag's samplers are from Quake 3's R_LerpTag while ``clip`` plays.

    Samples every frame step of the clip at ``fractions`` (default 0, 1/8 ... 7/8)
    and returns (largest origin distance in Quake units, largest angle in degrees
    between the sampled rotation and the normalised-lerp axes, orthonormalised).
    """
    from animkit.anim.sampling import sample
    from animkit.scene.transforms import quat_to_matrix3

    times, frames = clip.keys()
    if len(times) < 2:
        return 0.0, 0.0
    f = np.arange(8) / 8.0 if fractions is None else np.asarray(fractions, dtype=np.float64)
    seg = np.repeat(np.arange(len(times) - 1), len(f))
    frac = np.tile(f, len(times) - 1)
    t = times[seg] + frac * np.diff(times)[seg]
    o, x = q3_lerp_tag(origins[frames[seg]], axes[frames[seg]], origins[frames[seg + 1]], axes[frames[seg + 1]], frac)
    ref = quat_to_matrix3(tag_rotations(x))
    got = quat_to_matrix3(sample(rotation, t, rotation=True))
    cos = (np.einsum("nij,nij->n", got, ref) - 1.0) / 2.0
    dist = np.linalg.norm(sample(translation, t) - o, axis=1)
    return float(dist.max()), float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max())
