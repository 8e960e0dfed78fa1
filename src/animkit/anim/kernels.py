"""Compiled (Numba) kernels for the runtime's hot paths.

This module is imported lazily, on the first call that can use it
(``linear_blend``, ``morph``, ``frame_lerp``, ``PosePlan.world_batch`` /
``PosePlan.palettes``), never by ``import animkit``.  Each kernel is compiled
on its first call (``cache=True``: the machine code is kept on disk next to
this file, or under ``$NUMBA_CACHE_DIR``, so later processes load it instead
of compiling).

Selection (``select``): ``backend="auto"`` uses these kernels when Numba is
importable and the environment variable ``ANIMKIT_NO_NUMBA`` is unset (or
``0``), otherwise the NumPy code, which gives the same numbers (the tests
compare both with the slow loops of ``tests/reference.py``).  ``"numpy"``
forces the fallback, ``"numba"`` insists on the kernels.

Threads: every kernel takes ``chunks``; 1 runs it on the calling thread
(no parallel launch), more split the work into that many pieces over
Numba's threads (``NUMBA_NUM_THREADS`` / ``numba.set_num_threads`` bound
them).  ``chunks_for`` picks 1 for small work: a parallel launch costs a few
microseconds and, on a loaded machine, waits for a busy core.

Kernels follow the runtime's conventions: column vectors, xyzw quaternions,
``T @ R @ S``, parents before children; positions float32, matrices float64.
They never allocate their outputs (the callers own the buffers) and never
raise: invalid indices are counted and returned so that the caller raises.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType

import numpy as np

from animkit.errors import MissingDependencyError


def disabled() -> bool:
    """True when ``ANIMKIT_NO_NUMBA`` asks for the NumPy fallback."""
    return os.environ.get("ANIMKIT_NO_NUMBA", "").strip() not in ("", "0")


try:  # numba is an optional extra: animkit[fast]
    if disabled():
        raise ImportError("ANIMKIT_NO_NUMBA is set")
    import numba as _nb
    from numba import prange
except ImportError:  # the plain-Python bodies below stay valid, but are never dispatched to
    _nb = None
    prange = range

BACKENDS = ("auto", "numpy", "numba")
_OPTS = {"cache": True, "error_model": "numpy"}

#: work sizes from which a kernel is split over Numba's threads (below them it runs serially)
PARALLEL_MIN_VERTICES = 20_000
PARALLEL_MIN_CHARACTERS = 16
PARALLEL_MIN_FLOATS = 1_000_000  # vertex animation is bandwidth-bound: one core is already near the floor
#: pieces a parallel call is split into (a few per thread, so a slow thread delays less)
PARALLEL_CHUNKS = 4 * (_nb.config.NUMBA_NUM_THREADS if _nb is not None else 1)


def _jit(parallel: bool = False):  # noqa: ANN202 - a decorator
    """numba.njit with the module's options, or the identity without Numba."""
    if _nb is None:
        return lambda f: f
    return _nb.njit(parallel=parallel, **_OPTS)


def select(backend: str = "auto") -> ModuleType | None:
    """This module when its kernels should run, None for the NumPy path.

    backend : "auto" (kernels when available), "numpy" or "numba" (raises
    MissingDependencyError when Numba is missing or disabled).
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "numpy":
        return None
    ok = _nb is not None and not disabled()
    if not ok and backend == "numba":
        raise MissingDependencyError("compiled kernels (backend='numba', ANIMKIT_NO_NUMBA unset)", "fast", "numba")
    return sys.modules[__name__] if ok else None


def available() -> bool:
    """Whether ``backend="auto"`` picks the compiled kernels."""
    return select("auto") is not None


def chunks_for(work: int, parallel_from: int) -> int:
    """The ``chunks`` argument of a kernel: PARALLEL_CHUNKS from ``parallel_from`` work items on, else 1 (serial).

    Always 1 when Numba has a single thread (``NUMBA_NUM_THREADS=1``): the way
    to keep every kernel on the calling thread, e.g. on a machine shared with
    other busy processes, where a parallel loop waits for a core.
    """
    return PARALLEL_CHUNKS if work >= parallel_from and PARALLEL_CHUNKS > 4 else 1


@_jit()
def _bounds(n, chunks, c):  # noqa: ANN001, ANN202
    """[lo, hi) of piece c of range(n) split into ``chunks`` pieces."""
    return n * c // chunks, n * (c + 1) // chunks


# --------------------------------------------------------------------------- skinning


@_jit()
def _lbs_rows(positions, joints, weights, pal, out):  # noqa: ANN001, ANN202
    """Skin every row; returns the count of joint indices outside the palette (skipped)."""
    nk = joints.shape[1]
    nj = pal.shape[0]
    bad = 0
    for v in range(positions.shape[0]):
        x, y, z = positions[v, 0], positions[v, 1], positions[v, 2]
        ox = np.float32(0.0)
        oy = np.float32(0.0)
        oz = np.float32(0.0)
        for k in range(nk):
            j = joints[v, k]
            if j < 0 or j >= nj:
                bad += 1
                continue
            w = weights[v, k]
            ox += w * (pal[j, 0, 0] * x + pal[j, 0, 1] * y + pal[j, 0, 2] * z + pal[j, 0, 3])
            oy += w * (pal[j, 1, 0] * x + pal[j, 1, 1] * y + pal[j, 1, 2] * z + pal[j, 1, 3])
            oz += w * (pal[j, 2, 0] * x + pal[j, 2, 1] * y + pal[j, 2, 2] * z + pal[j, 2, 3])
        out[v, 0] = ox
        out[v, 1] = oy
        out[v, 2] = oz
    return bad


@_jit(parallel=True)
def lbs(positions, joints, weights, pal, out, chunks):  # noqa: ANN001, ANN201
    """Linear blend skinning of positions; returns the count of bad joint indices.

    positions : (V, 3) float32; joints : (V, K) ints; weights : (V, K) float32;
    pal : (J, 3, 4) float32 palette rows; out : (V, 3) float32.  Each
    influence's matrix transforms the point and the results are summed with
    the weights (the same sum as blending the matrices first).
    """
    if chunks <= 1:
        return _lbs_rows(positions, joints, weights, pal, out)
    n = positions.shape[0]
    bad = 0
    for c in prange(chunks):  # pieces are passed as slices: Numba vectorises those, not index ranges
        lo, hi = _bounds(n, chunks, c)
        bad += _lbs_rows(positions[lo:hi], joints[lo:hi], weights[lo:hi], pal, out[lo:hi])
    return bad


@_jit()
def _lbs_normal_rows(positions, normals, joints, weights, pal, npal, out, out_n):  # noqa: ANN001, ANN202
    """``_lbs_rows`` plus normals through the (J, 3, 3) normal matrices, renormalised."""
    nk = joints.shape[1]
    nj = pal.shape[0]
    bad = 0
    for v in range(positions.shape[0]):
        x, y, z = positions[v, 0], positions[v, 1], positions[v, 2]
        a, b, c = normals[v, 0], normals[v, 1], normals[v, 2]
        ox = np.float32(0.0)
        oy = np.float32(0.0)
        oz = np.float32(0.0)
        na = np.float32(0.0)
        nb = np.float32(0.0)
        nc = np.float32(0.0)
        for k in range(nk):
            j = joints[v, k]
            if j < 0 or j >= nj:
                bad += 1
                continue
            w = weights[v, k]
            ox += w * (pal[j, 0, 0] * x + pal[j, 0, 1] * y + pal[j, 0, 2] * z + pal[j, 0, 3])
            oy += w * (pal[j, 1, 0] * x + pal[j, 1, 1] * y + pal[j, 1, 2] * z + pal[j, 1, 3])
            oz += w * (pal[j, 2, 0] * x + pal[j, 2, 1] * y + pal[j, 2, 2] * z + pal[j, 2, 3])
            na += w * (npal[j, 0, 0] * a + npal[j, 0, 1] * b + npal[j, 0, 2] * c)
            nb += w * (npal[j, 1, 0] * a + npal[j, 1, 1] * b + npal[j, 1, 2] * c)
            nc += w * (npal[j, 2, 0] * a + npal[j, 2, 1] * b + npal[j, 2, 2] * c)
        out[v, 0] = ox
        out[v, 1] = oy
        out[v, 2] = oz
        length = np.sqrt(na * na + nb * nb + nc * nc)
        if length > 0:
            na, nb, nc = na / length, nb / length, nc / length
        out_n[v, 0] = na
        out_n[v, 1] = nb
        out_n[v, 2] = nc
    return bad


@_jit(parallel=True)
def lbs_normals(positions, normals, joints, weights, pal, npal, out, out_n, chunks):  # noqa: ANN001, ANN201
    """``lbs`` of positions and, in the same pass, of normals through (J, 3, 3) float32 ``npal``.

    Normals are blended the same way, then renormalised (zero-length results
    stay zero).  Returns the count of bad joint indices.
    """
    if chunks <= 1:
        return _lbs_normal_rows(positions, normals, joints, weights, pal, npal, out, out_n)
    n = positions.shape[0]
    bad = 0
    for c in prange(chunks):
        lo, hi = _bounds(n, chunks, c)
        bad += _lbs_normal_rows(positions[lo:hi], normals[lo:hi], joints[lo:hi], weights[lo:hi], pal, npal,
                                out[lo:hi], out_n[lo:hi])
    return bad


# --------------------------------------------------------------------------- morph


@_jit()
def _lerp_range(f0, f1, alpha, out):  # noqa: ANN001, ANN202
    for i in range(out.shape[0]):
        out[i] = (f1[i] - f0[i]) * alpha + f0[i]


@_jit(parallel=True)
def lerp_flat(f0, f1, alpha, out, chunks):  # noqa: ANN001, ANN201
    """out = (f1 - f0) * alpha + f0 over flat float32 arrays, in one pass (alpha float32)."""
    if chunks <= 1:
        _lerp_range(f0, f1, alpha, out)
        return
    n = out.shape[0]
    for c in prange(chunks):
        lo, hi = _bounds(n, chunks, c)
        _lerp_range(f0[lo:hi], f1[lo:hi], alpha, out[lo:hi])


@_jit()
def _morph2_range(base, t0, t1, w0, w1, out):  # noqa: ANN001, ANN202
    for i in range(out.shape[0]):
        out[i] = (base[i] + w0 * t0[i]) + w1 * t1[i]


@_jit(parallel=True)
def morph2_flat(base, t0, t1, w0, w1, out, chunks):  # noqa: ANN001, ANN201
    """out = (base + w0 * t0) + w1 * t1 over flat float32 arrays, in one pass (w0, w1 float32).

    Two targets is the common case (keyframe lerp); more are added pair by
    pair with ``base = out``, a single one with w1 = 0.
    """
    if chunks <= 1:
        _morph2_range(base, t0, t1, w0, w1, out)
        return
    n = out.shape[0]
    for c in prange(chunks):
        lo, hi = _bounds(n, chunks, c)
        _morph2_range(base[lo:hi], t0[lo:hi], t1[lo:hi], w0, w1, out[lo:hi])


@_jit()
def renormalize_rows(rows):  # noqa: ANN001, ANN201
    """Make every (V, 3) float32 row unit length in place (zero rows stay zero)."""
    for v in range(rows.shape[0]):
        x, y, z = rows[v, 0], rows[v, 1], rows[v, 2]
        length = np.sqrt(x * x + y * y + z * z)
        if length > 0:
            rows[v, 0] = x / length
            rows[v, 1] = y / length
            rows[v, 2] = z / length


# --------------------------------------------------------------------------- clip sampling

STEP, LINEAR, CUBIC = 0, 1, 2
MODE_CODES = {"STEP": STEP, "LINEAR": LINEAR, "CUBICSPLINE": CUBIC}
PATH_COLUMN = {"translation": 0, "rotation": 1, "scale": 2}
PATH_WIDTH = {"translation": 3, "rotation": 4, "scale": 3}


@_jit()
def _segment(ktimes, lo, hi, t):  # noqa: ANN001, ANN202
    """Key interval of time t among ktimes[lo:hi]: (i0, i1, alpha, dt) as in sampling.segments."""
    a, b = lo, hi
    while a < b:  # first key > t (searchsorted side="right")
        m = (a + b) >> 1
        if ktimes[m] <= t:
            a = m + 1
        else:
            b = m
    i0 = max(a - 1, lo)
    i1 = min(i0 + 1, hi - 1)
    dt = ktimes[i1] - ktimes[i0]
    alpha = 0.0
    if dt > 0:
        alpha = min(max((t - ktimes[i0]) / dt, 0.0), 1.0)
    return i0, i1, alpha, dt


@_jit()
def _slerp(kvals, kseg, i0, i1, alpha):  # noqa: ANN001, ANN202
    """Shortest-path slerp of quaternion keys i0 -> i1, normalised (the numbers of sampling.slerp).

    kseg[i0] holds the segment's constants from ``slerp_segments`` (theta,
    1 / sin(theta) or 0 for nearly parallel keys, |dot|, sign of the dot), so
    that a sample costs one sin and one cos.
    """
    theta, inv_sin, d, sign = kseg[i0, 0], kseg[i0, 1], kseg[i0, 2], kseg[i0, 3]
    if inv_sin == 0.0:  # nearly parallel: normalised lerp
        a0, a1 = 1.0 - alpha, alpha
    else:  # sin((1 - a) theta) / sin(theta) = cos(a theta) - cos(theta) sin(a theta) / sin(theta)
        sa, ca = np.sin(alpha * theta), np.cos(alpha * theta)
        a0, a1 = ca - d * sa * inv_sin, sa * inv_sin
    a1 *= sign
    x = a0 * kvals[i0, 0] + a1 * kvals[i1, 0]
    y = a0 * kvals[i0, 1] + a1 * kvals[i1, 1]
    z = a0 * kvals[i0, 2] + a1 * kvals[i1, 2]
    w = a0 * kvals[i0, 3] + a1 * kvals[i1, 3]
    n = np.sqrt(x * x + y * y + z * z + w * w)
    return x / n, y / n, z / n, w / n


@_jit()
def _sample_track(tr, t, starts, modes, is_rot, ktimes, kvals, kin, kout, kseg):  # noqa: ANN001, ANN202
    """Value of packed track ``tr`` at time ``t``: 4 floats (the 4th is 0 for vectors)."""
    i0, i1, a, dt = _segment(ktimes, starts[tr], starts[tr + 1], t)
    mode = modes[tr]
    if mode == STEP:
        return kvals[i0, 0], kvals[i0, 1], kvals[i0, 2], kvals[i0, 3]
    if mode == LINEAR and is_rot[tr]:
        return _slerp(kvals, kseg, i0, i1, a)
    if mode == LINEAR:
        b = 1.0 - a
        return (kvals[i0, 0] * b + kvals[i1, 0] * a, kvals[i0, 1] * b + kvals[i1, 1] * a,
                kvals[i0, 2] * b + kvals[i1, 2] * a, kvals[i0, 3] * b + kvals[i1, 3] * a)
    s2 = a * a
    s3 = s2 * a
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + a) * dt, -2 * s3 + 3 * s2, (s3 - s2) * dt
    x = h00 * kvals[i0, 0] + h10 * kout[i0, 0] + h01 * kvals[i1, 0] + h11 * kin[i1, 0]
    y = h00 * kvals[i0, 1] + h10 * kout[i0, 1] + h01 * kvals[i1, 1] + h11 * kin[i1, 1]
    z = h00 * kvals[i0, 2] + h10 * kout[i0, 2] + h01 * kvals[i1, 2] + h11 * kin[i1, 2]
    w = h00 * kvals[i0, 3] + h10 * kout[i0, 3] + h01 * kvals[i1, 3] + h11 * kin[i1, 3]
    if is_rot[tr]:
        n = np.sqrt(x * x + y * y + z * z + w * w)
        return x / n, y / n, z / n, w / n
    return x, y, z, w


@_jit()
def _pose_one(t, parents, track_of, starts, modes, is_rot, ktimes, kvals, kin, kout, kseg,  # noqa: ANN001, ANN202
              rest_t, rest_r, rest_s, world):
    """World (N, 3, 4) rows (T @ R @ S along the hierarchy) of one character at clip time t."""
    for i in range(parents.shape[0]):
        tx, ty, tz = rest_t[i, 0], rest_t[i, 1], rest_t[i, 2]
        x, y, z, w = rest_r[i, 0], rest_r[i, 1], rest_r[i, 2], rest_r[i, 3]
        sx, sy, sz = rest_s[i, 0], rest_s[i, 1], rest_s[i, 2]
        tr = track_of[i, 0]
        if tr >= 0:
            tx, ty, tz, _ = _sample_track(tr, t, starts, modes, is_rot, ktimes, kvals, kin, kout, kseg)
        tr = track_of[i, 1]
        if tr >= 0:
            x, y, z, w = _sample_track(tr, t, starts, modes, is_rot, ktimes, kvals, kin, kout, kseg)
        tr = track_of[i, 2]
        if tr >= 0:
            sx, sy, sz, _ = _sample_track(tr, t, starts, modes, is_rot, ktimes, kvals, kin, kout, kseg)
        xx, yy, zz, xy, xz, yz = x * x, y * y, z * z, x * y, x * z, y * z
        wx, wy, wz = w * x, w * y, w * z
        m00, m01, m02 = (1 - 2 * (yy + zz)) * sx, 2 * (xy - wz) * sy, 2 * (xz + wy) * sz
        m10, m11, m12 = 2 * (xy + wz) * sx, (1 - 2 * (xx + zz)) * sy, 2 * (yz - wx) * sz
        m20, m21, m22 = 2 * (xz - wy) * sx, 2 * (yz + wx) * sy, (1 - 2 * (xx + yy)) * sz
        p = parents[i]
        if p < 0:
            world[i, 0, 0], world[i, 0, 1], world[i, 0, 2], world[i, 0, 3] = m00, m01, m02, tx
            world[i, 1, 0], world[i, 1, 1], world[i, 1, 2], world[i, 1, 3] = m10, m11, m12, ty
            world[i, 2, 0], world[i, 2, 1], world[i, 2, 2], world[i, 2, 3] = m20, m21, m22, tz
            continue
        for r in range(3):
            a0, a1, a2, a3 = world[p, r, 0], world[p, r, 1], world[p, r, 2], world[p, r, 3]
            world[i, r, 0] = a0 * m00 + a1 * m10 + a2 * m20
            world[i, r, 1] = a0 * m01 + a1 * m11 + a2 * m21
            world[i, r, 2] = a0 * m02 + a1 * m12 + a2 * m22
            world[i, r, 3] = a0 * tx + a1 * ty + a2 * tz + a3


@_jit()
def _characters(times, clip, joints, inverse_bind, world_out, pal_out):  # noqa: ANN001, ANN202
    """``pose_batch`` on a run of characters: pose each, then copy out world rows and / or palettes."""
    parents, track_of, starts, modes, is_rot, ktimes, kvals, kin, kout, kseg, rest_t, rest_r, rest_s = clip
    nn = parents.shape[0]
    world = np.empty((nn, 3, 4))
    for ch in range(times.shape[0]):
        _pose_one(times[ch], parents, track_of, starts, modes, is_rot, ktimes, kvals, kin, kout, kseg,
                  rest_t, rest_r, rest_s, world)
        if world_out.shape[0] > 0:
            for i in range(nn):
                for r in range(3):
                    for c in range(4):
                        world_out[ch, i, r, c] = world[i, r, c]
                world_out[ch, i, 3, 0] = 0.0
                world_out[ch, i, 3, 1] = 0.0
                world_out[ch, i, 3, 2] = 0.0
                world_out[ch, i, 3, 3] = 1.0
        if pal_out.shape[0] > 0:
            for j in range(joints.shape[0]):
                g = joints[j]
                for r in range(3):
                    w0, w1, w2, w3 = world[g, r, 0], world[g, r, 1], world[g, r, 2], world[g, r, 3]
                    for c in range(4):
                        pal_out[ch, j, r, c] = (w0 * inverse_bind[j, 0, c] + w1 * inverse_bind[j, 1, c]
                                                + w2 * inverse_bind[j, 2, c] + w3 * inverse_bind[j, 3, c])
                for c in range(4):
                    pal_out[ch, j, 3, c] = inverse_bind[j, 3, c]


@_jit(parallel=True)
def pose_batch(times, clip, joints, inverse_bind, world_out, pal_out, chunks):  # noqa: ANN001, ANN201
    """Sample, pose and (optionally) build skin palettes for C characters, each at its own time.

    times : (C,) clip seconds.  clip : the tuple of ``pack_clip`` — parents (N,),
    track_of (N, 3) track per node and path (-1 = rest pose), starts (tracks + 1,)
    key offsets, modes / is_rot per track, ktimes (keys,), kvals / kin / kout /
    kseg (keys, 4) float64, rest_t / rest_r / rest_s (N, 3|4|3).  world_out :
    (C, N, 4, 4) or (0, N, 4, 4) to skip; pal_out : (C, J, 4, 4) or
    (0, J, 4, 4) to skip, palette[j] = world[joints[j]] @ inverse_bind[j].
    Returns the count of joint indices outside [0, N) (then nothing is written).
    """
    nn = clip[0].shape[0]
    bad = 0
    for j in range(joints.shape[0]):
        if joints[j] < 0 or joints[j] >= nn:
            bad += 1
    if bad:
        return bad
    if chunks <= 1:
        _characters(times, clip, joints, inverse_bind, world_out, pal_out)
        return 0
    n = times.shape[0]
    for c in prange(chunks):  # an output of 0 rows (skipped) stays 0 rows when sliced
        lo, hi = _bounds(n, chunks, c)
        _characters(times[lo:hi], clip, joints, inverse_bind, world_out[lo:hi], pal_out[lo:hi])
    return 0


def pack_clip(channels: list, rest: tuple[np.ndarray, np.ndarray, np.ndarray], parents: np.ndarray) -> tuple | None:
    """Flatten a clip's TRS channels into the arrays ``pose_batch`` reads.

    channels : (Sampler, node, path) triples (a later channel on the same
    node and path wins, as in ``PosePlan.sample``; ``weights`` channels are
    skipped).  Returns the ``clip`` tuple of ``pose_batch``, or None when
    the clip holds something only the NumPy path handles (or reports): an
    empty sampler, an unknown mode (TCB), missing tangents, a value width that
    does not match its path, a bad node index.
    """
    n = parents.shape[0]
    track_of = np.full((n, 3), -1, dtype=np.int64)
    used: list = []
    for smp, node, path in channels:
        if path == "weights":
            continue
        if path not in PATH_COLUMN or not 0 <= node < n or smp.num_keys == 0:
            return None
        cubic = smp.interpolation == "CUBICSPLINE"
        if smp.interpolation not in MODE_CODES or (cubic and (smp.in_tangents is None or smp.out_tangents is None)):
            return None
        if smp.values.shape[1] != PATH_WIDTH[path]:
            return None
        track_of[node, PATH_COLUMN[path]] = len(used)
        used.append((smp, path))
    counts = np.array([0] + [s.num_keys for s, _ in used], dtype=np.int64)
    starts = np.cumsum(counts)
    total = int(starts[-1])
    ktimes = np.zeros(total)
    kvals, kin, kout, kseg = (np.zeros((total, 4)) for _ in range(4))
    for k, (smp, _path) in enumerate(used):
        lo, hi, width = starts[k], starts[k + 1], smp.values.shape[1]
        ktimes[lo:hi] = smp.times
        kvals[lo:hi, :width] = smp.values
        if smp.interpolation == "CUBICSPLINE":
            kin[lo:hi, :width] = smp.in_tangents
            kout[lo:hi, :width] = smp.out_tangents
        elif smp.interpolation == "LINEAR" and _path == "rotation":
            kseg[lo:hi] = slerp_segments(kvals[lo:hi])
    modes = np.array([MODE_CODES[s.interpolation] for s, _ in used], dtype=np.int64)
    is_rot = np.array([p == "rotation" for _, p in used], dtype=np.bool_)
    rest_t, rest_r, rest_s = (np.ascontiguousarray(a, dtype=np.float64) for a in rest)
    return (np.ascontiguousarray(parents, dtype=np.int64), track_of, starts, modes, is_rot,
            ktimes, kvals, kin, kout, kseg, rest_t, rest_r, rest_s)


def slerp_segments(q: np.ndarray) -> np.ndarray:
    """(K, 4) constants of the slerp from key i to key i + 1 of (K, 4) quaternions.

    Columns: theta = acos(|dot|), 1 / sin(theta) (0 where |dot| > 0.9995:
    normalised lerp, as sampling.slerp), |dot|, and the sign of the dot (-1:
    the second key is negated, the short way).  The last row (no segment) is
    (0, 0, 0, 1): at the last key alpha is 0.
    """
    seg = np.zeros((q.shape[0], 4))
    seg[:, 3] = 1.0
    if q.shape[0] > 1:
        d = np.sum(q[:-1] * q[1:], axis=1)
        seg[:-1, 3] = np.where(d < 0, -1.0, 1.0)
        d = np.abs(d)
        near = d > 0.9995
        seg[:-1, 0] = np.arccos(np.clip(d, 0.0, 1.0))
        seg[:-1, 1] = np.where(near, 0.0, 1.0 / np.sqrt(1.0 - np.where(near, 0.0, d) ** 2))
        seg[:-1, 2] = d
    return seg
