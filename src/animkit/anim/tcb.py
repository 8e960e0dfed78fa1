"""Kochanek-Bartels (TCB) keys as the 3D Studio keyframer uses them.

Spec: lib3ds 2.0 ``lib3ds_track.c`` (key set-up), ``lib3ds_quat.c`` (squad)
and lib3ds 1.x ``lib3ds_ease.c`` (ease curve); formulas restated in
docs/formats.md section 2.4.

* Vector and scalar tracks (position, scale, roll, FOV, colour): each key gets
  an incoming tangent ``ds`` and an outgoing tangent ``dd`` from its tension T,
  continuity C and bias B and its neighbours (time-adjusted); a segment is the
  cubic Hermite curve between two keys.  Stored in glTF units (per second), so
  ``in_tangents[i] = ds_i / (t_i - t_{i-1})`` and
  ``out_tangents[i] = dd_i / (t_{i+1} - t_i)``: without ease this IS glTF's
  CUBICSPLINE, exactly.
* Rotation tracks: the absolute quaternions are interpolated by squad with
  inner control quaternions ``a_i`` (outgoing, stored in ``out_tangents``) and
  ``b_i`` (incoming, ``in_tangents``) built from log-differences and the same
  T/C/B weights.  Slerp here is lib3ds's: no short-arc flip, so a relative key
  of more than 180 degrees turns the long way as the file says.
* Ease-to / ease-from remap the segment parameter u (lib3ds 1.x ``lib3ds_ease``:
  parabolic ease in / out, linear in the middle).  lib3ds 2.0 reads but ignores
  ease; animkit applies it, to every track type (documented choice).

``to_cubicspline`` turns a TCB sampler into a glTF CUBICSPLINE sampler: exact
for vector tracks without ease, else resampled until the error is within the
given bound, with a LossyConversionWarning saying so.
"""

from __future__ import annotations

import warnings

import numpy as np

from animkit.anim.sampling import Mode, hermite, register_mode, segments
from animkit.errors import LossyConversionWarning
from animkit.scene.model import Sampler
from animkit.scene.transforms import quat_conjugate, quat_mul

EPSILON = 1e-5  # lib3ds LIB3DS_EPSILON
TWO_PI = 2.0 * np.pi
SMOOTH_FLAG = 0x0002  # track flag: wrap neighbours around the loop


def _neighbours(frames: np.ndarray, values: np.ndarray, smooth: bool) -> tuple[np.ndarray, ...]:
    """Previous / next frames and values of every key, and which exist.

    frames : (K,) float64; values : (K, C).  With ``smooth`` (and K > 2) the
    first key's previous is key K-2 shifted back by the loop length, the last
    key's next is key 1 shifted forward (lib3ds_track_setup).
    """
    k = frames.shape[0]
    pf = np.empty(k)
    nf = np.empty(k)
    pv = np.empty_like(values)
    nv = np.empty_like(values)
    pf[1:], pv[1:] = frames[:-1], values[:-1]
    nf[:-1], nv[:-1] = frames[1:], values[1:]
    has_p = np.ones(k, bool)
    has_n = np.ones(k, bool)
    has_p[0] = has_n[-1] = False
    if smooth and k > 2:
        loop = frames[-1] - frames[0]
        pf[0], pv[0] = frames[-2] - loop, values[-2]
        nf[-1], nv[-1] = frames[1] + loop, values[1]
        has_p[0] = has_n[-1] = True
    pf[0] = pf[0] if has_p[0] else frames[0]
    nf[-1] = nf[-1] if has_n[-1] else frames[-1]
    return pf, nf, pv, nv, has_p, has_n


def _weights(frames: np.ndarray, pf: np.ndarray, nf: np.ndarray, has_p: np.ndarray, has_n: np.ndarray,
             tcb: np.ndarray) -> tuple[np.ndarray, ...]:
    """lib3ds time-adjusted TCB weights: tm*cm*bp*fp ... as (K,) arrays (tm, cm, cp, bm, bp, fp, fn)."""
    tens, cont, bias = tcb[:, 0], tcb[:, 1], tcb[:, 2]
    both = has_p & has_n
    half = np.where(both, 0.5 * (nf - pf), 1.0)
    half = np.where(half != 0, half, 1.0)
    c = np.abs(cont)
    fp = np.where(both, (frames - pf) / half, 1.0)
    fn = np.where(both, (nf - frames) / half, 1.0)
    fp = np.where(both, fp + c - c * fp, 1.0)
    fn = np.where(both, fn + c - c * fn, 1.0)
    tm = 0.5 * (1.0 - tens)
    cm = 1.0 - cont
    bm = 1.0 - bias
    return tm, cm, 2.0 - cm, bm, 2.0 - bm, fp, fn


def vector_tangents(frames: np.ndarray, values: np.ndarray, tcb: np.ndarray,
                    smooth: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """lib3ds ``pos_key_setup`` for every key at once.

    frames : (K,) key times (frames or seconds; only ratios matter);
    values : (K, C); tcb : (K, >=3) tension, continuity, bias.
    Returns ds, dd : (K, C) float64, incoming / outgoing tangents in units of
    "value per segment" (the Hermite form with u in [0, 1]).
    """
    frames = np.asarray(frames, np.float64)
    values = np.asarray(values, np.float64)
    tcb = np.asarray(tcb, np.float64)
    if frames.shape[0] < 2:
        return np.zeros_like(values), np.zeros_like(values)
    pf, nf, pv, nv, has_p, has_n = _neighbours(frames, values, smooth)
    delm = np.where(has_p[:, None], values - pv, 0.0)
    delp = np.where(has_n[:, None], nv - values, 0.0)
    delm = np.where(has_p[:, None], delm, delp)
    delp = np.where(has_n[:, None], delp, delm)
    tm, cm, cp, bm, bp, fp, fn = _weights(frames, pf, nf, has_p, has_n, tcb)
    ksm, ksp = tm * cm * bp * fp, tm * cp * bm * fp
    kdm, kdp = tm * cp * bp * fn, tm * cm * bm * fn
    ds = ksm[:, None] * delm + ksp[:, None] * delp
    dd = kdm[:, None] * delm + kdp[:, None] * delp
    return ds, dd


def per_second(times: np.ndarray, ds: np.ndarray, dd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-segment tangents -> glTF per-second in / out tangents, (K, C) each.

    ``in[i] = ds[i] / (t[i] - t[i-1])``, ``out[i] = dd[i] / (t[i+1] - t[i])``;
    the unused ends (in[0], out[K-1]) use the neighbouring segment's length.
    """
    times = np.asarray(times, np.float64)
    if times.shape[0] < 2:
        return np.zeros_like(ds), np.zeros_like(dd)
    seg = np.diff(times)
    seg_in = np.concatenate([seg[:1], seg])
    seg_out = np.concatenate([seg, seg[-1:]])
    return ds / seg_in[:, None], dd / seg_out[:, None]


def quat_ln(q: np.ndarray) -> np.ndarray:
    """Logarithm of unit quaternions (..., 4) xyzw -> (..., 4) with w = 0 (lib3ds_quat_ln)."""
    q = np.asarray(q, np.float64)
    s = np.linalg.norm(q[..., :3], axis=-1, keepdims=True)
    om = np.arctan2(s, q[..., 3:4])
    t = np.where(s < EPSILON, 0.0, om / np.where(s < EPSILON, 1.0, s))
    return np.concatenate([q[..., :3] * t, np.zeros_like(s)], axis=-1)


def quat_exp(v: np.ndarray) -> np.ndarray:
    """Exponential of pure quaternions (..., 4) (w ignored) -> unit quaternions (lib3ds_quat_exp)."""
    v = np.asarray(v, np.float64)
    om = np.linalg.norm(v[..., :3], axis=-1, keepdims=True)
    sinom = np.where(om < EPSILON, 1.0, np.sin(om) / np.where(om < EPSILON, 1.0, om))
    return np.concatenate([v[..., :3] * sinom, np.cos(om)], axis=-1)


def _ln_dif(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """ln(a^-1 b) for unit quaternions."""
    return quat_ln(quat_mul(quat_conjugate(a), b))


def quat_tangents(frames: np.ndarray, quats: np.ndarray, angles: np.ndarray, tcb: np.ndarray,
                  smooth: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """lib3ds ``rot_key_setup`` for every key: squad control quaternions.

    frames : (K,); quats : (K, 4) absolute (accumulated) xyzw; angles : (K,) the
    stored relative key angles in radians (a key of 2 pi or more is a full turn:
    its log-difference is taken as zero, as lib3ds does); tcb : (K, >=3).
    Returns b (incoming) and a (outgoing), (K, 4) each.
    """
    frames = np.asarray(frames, np.float64)
    q = np.asarray(quats, np.float64)
    angles = np.asarray(angles, np.float64)
    if frames.shape[0] < 2:
        return q.copy(), q.copy()
    pf, nf, pq, nq, has_p, has_n = _neighbours(frames, q, smooth)
    pq = np.where(np.sum(pq * q, axis=-1, keepdims=True) < 0, -pq, pq)
    nq = np.where(np.sum(nq * q, axis=-1, keepdims=True) < 0, -nq, nq)
    turn_here = angles > TWO_PI - EPSILON
    next_angle = np.concatenate([angles[1:], angles[1:2] if smooth else angles[:1]])
    turn_next = next_angle > TWO_PI - EPSILON
    qm = np.where(turn_here[:, None], 0.0, _ln_dif(pq, q))
    qp = np.where(turn_next[:, None], 0.0, _ln_dif(q, nq))
    qm = np.where(has_p[:, None], qm, qp)
    qp = np.where(has_n[:, None], qp, qm)
    tm, cm, cp, bm, bp, fp, fn = _weights(frames, pf, nf, has_p, has_n, tcb)
    ksm = 1.0 - tm * cm * bp * fp
    ksp = -tm * cp * bm * fp
    kdm = tm * cp * bp * fn
    kdp = tm * cm * bm * fn - 1.0
    qa = quat_exp(0.5 * (kdm[:, None] * qm + kdp[:, None] * qp))
    qb = quat_exp(0.5 * (ksm[:, None] * qm + ksp[:, None] * qp))
    return quat_mul(q, qb), quat_mul(q, qa)


def accumulate_rotations(angles: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Relative 3DS rotation keys -> absolute quaternions (K, 4) xyzw.

    Key i stores (angle radians, axis); its quaternion is a rotation by -angle
    about the axis (the sign rule all reference readers share, and the corpus's
    mesh matrices confirm); a zero axis is the identity.  Accumulation as
    lib3ds: ``Q[i] = q[i] * Q[i-1]`` (Hamilton product, column vectors), so key i
    is applied after the rotation reached at key i-1, in the parent's frame.
    The product runs as a short Python loop over keys (each depends on the last).
    """
    angles = np.asarray(angles, np.float64).reshape(-1)
    axes = np.asarray(axes, np.float64).reshape(-1, 3)
    length = np.linalg.norm(axes, axis=1, keepdims=True)
    zero = length < EPSILON
    half = -0.5 * angles[:, None]
    rel = np.concatenate([np.where(zero, 0.0, axes / np.where(zero, 1.0, length) * np.sin(half)),
                          np.where(zero, 1.0, np.cos(half))], axis=1)
    out = np.empty_like(rel)
    acc = np.array([0.0, 0.0, 0.0, 1.0])
    for i in range(rel.shape[0]):
        acc = quat_mul(rel[i], acc)
        acc /= np.linalg.norm(acc)
        out[i] = acc
    return out


def ease(u: np.ndarray, ease_from: np.ndarray, ease_to: np.ndarray) -> np.ndarray:
    """3D Studio ease curve (lib3ds 1.x ``lib3ds_ease``), vectorised.

    u : (T,) in [0, 1]; ease_from (of the segment's first key) and ease_to (of
    its second key) : (T,) in [0, 1], rescaled to sum to at most 1.  Zero ease
    returns u unchanged.
    """
    u = np.asarray(u, np.float64)
    ef = np.asarray(ease_from, np.float64)
    et = np.asarray(ease_to, np.float64)
    total = ef + et
    big = total > 1.0
    ef = np.where(big, ef / np.where(big, total, 1.0), ef)
    et = np.where(big, et / np.where(big, total, 1.0), et)
    a = 1.0 / (2.0 - (ef + et))
    start = a / np.where(ef > 0, ef, 1.0) * u * u
    tail = 1.0 - u
    end = 1.0 - a / np.where(et > 0, et, 1.0) * tail * tail
    mid = (2.0 * u - ef) * a
    out = np.where(u < ef, start, np.where(1.0 - et <= u, end, mid))
    return np.where(total != 0.0, out, u)


def slerp_long(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """lib3ds_quat_slerp: no short-arc flip; opposite quaternions go through a perpendicular one."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    t = np.asarray(t, np.float64)[..., None]
    cos = np.clip(np.sum(a * b, axis=-1, keepdims=True), -1.0, 1.0)
    om = np.arccos(cos)
    sinom = np.sin(om)
    ok = np.abs(sinom) > EPSILON
    safe = np.where(ok, sinom, 1.0)
    sp = np.where(ok, np.sin((1.0 - t) * om) / safe, 1.0 - t)
    sq = np.where(ok, np.sin(t * om) / safe, t)
    perp = np.stack([-a[..., 1], a[..., 0], -a[..., 3], a[..., 2]], axis=-1)
    opposite = (1.0 + cos) <= EPSILON
    sp = np.where(opposite, np.sin((1.0 - t) * np.pi / 2), sp)
    sq_b = np.where(opposite, np.sin(t * np.pi / 2), sq)
    other = np.where(opposite, perp, b)
    result: np.ndarray = sp * a + sq_b * other
    return result


def squad(q0: np.ndarray, a0: np.ndarray, b1: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """lib3ds_quat_squad: slerp(slerp(q0, q1, u), slerp(a0, b1, u), 2u(1-u)), normalised."""
    out = slerp_long(slerp_long(q0, q1, u), slerp_long(a0, b1, u), 2.0 * u * (1.0 - u))
    unit: np.ndarray = out / np.linalg.norm(out, axis=-1, keepdims=True)
    return unit


def sample_tcb(sampler: Sampler, t: np.ndarray | float, rotation: bool = False) -> np.ndarray:
    """Exact values of a TCB sampler at times ``t`` (seconds): (T, C) float64.

    Clamped outside the key range.  Vectors: eased u, then the Hermite kernel
    with the stored per-second tangents.  Rotations: eased u, then squad.
    """
    if sampler.tcb is None or sampler.in_tangents is None or sampler.out_tangents is None:
        raise ValueError("sample_tcb: a TCB sampler needs tcb parameters and tangents")
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    i0, i1, alpha, dt = segments(sampler.times, t)
    params = sampler.tcb.astype(np.float64)
    u = ease(alpha, params[i0, 4], params[i1, 3])
    if not rotation:
        return hermite(sampler.values, sampler.in_tangents, sampler.out_tangents, i0, i1, u, dt)
    v = sampler.values.astype(np.float64)
    a = sampler.out_tangents.astype(np.float64)
    b = sampler.in_tangents.astype(np.float64)
    result: np.ndarray = squad(v[i0], a[i0], b[i1], v[i1], u)
    return result


def make_vector_sampler(times: np.ndarray, values: np.ndarray, tcb: np.ndarray, smooth: bool = False) -> Sampler:
    """A sampler for a TCB vector/scalar track: CUBICSPLINE when no key has ease (exact), else TCB.

    Two keys with T = C = B = 0 give a straight line: LINEAR.
    """
    times = np.asarray(times, np.float64)
    values = np.asarray(values, np.float64).reshape(times.shape[0], -1)
    tcb = np.asarray(tcb, np.float64).reshape(times.shape[0], 5)
    if times.shape[0] == 2 and not np.any(tcb[:, :3]) and not np.any(tcb[:, 3:]):
        return Sampler(times, values, "LINEAR")
    ds, dd = vector_tangents(times, values, tcb, smooth)
    tin, tout = per_second(times, ds, dd)
    if not np.any(tcb[:, 3:]):
        return Sampler(times, values, "CUBICSPLINE", tin, tout)
    return Sampler(times, values, "TCB", tin, tout, tcb=tcb)


def make_rotation_sampler(times: np.ndarray, quats: np.ndarray, angles: np.ndarray, tcb: np.ndarray,
                          smooth: bool = False) -> Sampler:
    """A TCB (squad) sampler for absolute rotation keys; LINEAR where squad is exactly a short-arc slerp."""
    times = np.asarray(times, np.float64)
    tcb = np.asarray(tcb, np.float64).reshape(times.shape[0], 5)
    b, a = quat_tangents(times, quats, angles, tcb, smooth)
    q = np.asarray(quats, np.float64)
    short = np.all(np.sum(q[1:] * q[:-1], axis=1) >= 0)
    if times.shape[0] == 2 and not np.any(tcb) and short:
        return Sampler(times, q, "LINEAR")
    return Sampler(times, q, "TCB", b, a, tcb=tcb)


def _error(exact: np.ndarray, approx: np.ndarray, rotation: bool) -> float:
    if rotation:
        d = np.abs(np.sum(exact * approx, axis=1)) / np.linalg.norm(approx, axis=1)
        return float(np.max(2.0 * np.arccos(np.clip(d, -1.0, 1.0)), initial=0.0))
    return float(np.max(np.abs(exact - approx), initial=0.0))


def _resampled(sampler: Sampler, steps: int, rotation: bool) -> Sampler:
    """CUBICSPLINE through ``steps`` samples per key segment, tangents from the exact curve's derivative."""
    k = sampler.num_keys
    frac = np.linspace(0.0, 1.0, steps + 1)[:-1]
    times = np.concatenate([sampler.times[:-1, None] + np.diff(sampler.times)[:, None] * frac, sampler.times[-1:, None]],
                           axis=None) if k > 1 else sampler.times.copy()
    values = sample_tcb(sampler, times, rotation)
    # one-sided second-order differences: ease makes the slope jump at the original keys,
    # so the in-tangent takes the curve on the left of a key and the out-tangent the right
    h = 1e-4 * float(np.min(np.diff(times))) if times.shape[0] > 1 else 1e-4
    left = (3 * values - 4 * sample_tcb(sampler, times - h, rotation) + sample_tcb(sampler, times - 2 * h, rotation)) / (2 * h)
    right = (-3 * values + 4 * sample_tcb(sampler, times + h, rotation) - sample_tcb(sampler, times + 2 * h, rotation)) / (2 * h)
    left[0], right[-1] = right[0], left[-1]  # outside the key range the curve is clamped: use the inner side
    return Sampler(times, values, "CUBICSPLINE", left, right)


def to_cubicspline(sampler: Sampler, tolerance: float = 1e-4, rotation: bool = False,
                   max_steps: int = 256) -> Sampler:
    """A glTF-ready sampler (STEP / LINEAR / CUBICSPLINE) for ``sampler``.

    Non-TCB samplers come back unchanged.  A TCB vector track without ease is
    converted exactly (its tangents already are glTF's).  Otherwise (ease, or a
    squad rotation, which no per-component cubic reproduces) the track is
    resampled with 1, 2, 4 ... ``max_steps`` CUBICSPLINE keys per key segment
    until the largest error, measured at 8 points per new segment, is within
    ``tolerance`` (value units; radians of rotation for rotations); a
    LossyConversionWarning states the error reached.
    """
    if sampler.interpolation != "TCB":
        return sampler
    if not rotation and (sampler.tcb is None or not np.any(sampler.tcb[:, 3:])):
        return Sampler(sampler.times, sampler.values, "CUBICSPLINE", sampler.in_tangents, sampler.out_tangents)
    from animkit.anim.sampling import sample

    steps = 1
    while True:
        out = _resampled(sampler, steps, rotation)
        probe = np.concatenate([out.times[:-1, None] + np.diff(out.times)[:, None] * np.linspace(0, 1, 9)[1:-1]],
                               axis=None) if out.num_keys > 1 else out.times
        err = _error(sample_tcb(sampler, probe, rotation), sample(out, probe, rotation=rotation), rotation)
        if err <= tolerance or steps >= max_steps:
            break
        steps *= 2
    unit = "rad" if rotation else "units"
    warnings.warn(f"TCB track resampled as CUBICSPLINE with {steps} keys per segment ({out.num_keys} keys); "
                  f"max error {err:.3g} {unit} (bound {tolerance:g})", LossyConversionWarning, stacklevel=2)
    return out


register_mode(Mode("TCB", sampler_kernel=sample_tcb))  # NumPy only: the compiled pose kernel has no TCB
