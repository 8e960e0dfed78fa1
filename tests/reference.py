"""Slow, obviously-correct loop versions of every vectorised runtime kernel.

Plain Python floats and loops, one element at a time, written from the
definitions (glTF 2.0 for sampling, T @ R @ S and column vectors for
transforms), not from the vectorised code.  Used only by the tests, which
compare the NumPy path, the compiled (Numba) path and these on random inputs.
Every function returns NumPy arrays so that comparisons are one call.
"""

from __future__ import annotations

import math

import numpy as np

# --------------------------------------------------------------------------- sampling


def segment(times: list[float], t: float) -> tuple[int, int, float, float]:
    """(i0, i1, alpha, dt) of one query time: the last key at or before t, clamped."""
    k = len(times)
    i0 = 0
    for i in range(k):  # linear scan instead of a binary search
        if times[i] <= t:
            i0 = i
    i1 = min(i0 + 1, k - 1)
    dt = times[i1] - times[i0]
    if dt <= 0:
        return i0, i1, 0.0, dt
    alpha = (t - times[i0]) / dt
    return i0, i1, min(max(alpha, 0.0), 1.0), dt


def segments(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``segment`` for every time in t: i0, i1, alpha, dt as arrays."""
    rows = [segment([float(x) for x in times], float(ti)) for ti in np.asarray(t, dtype=np.float64).reshape(-1)]
    i0, i1, a, dt = zip(*rows, strict=True) if rows else ((), (), (), ())
    return np.array(i0, np.int64), np.array(i1, np.int64), np.array(a), np.array(dt)


def quat_slerp(q0: list[float], q1: list[float], alpha: float) -> list[float]:
    """Textbook slerp of the unit quaternions along q0, q1 (the short arc: q1 -> -q1 when the dot is
    negative), normalised."""
    q0 = [c / math.sqrt(sum(x * x for x in q0)) for c in q0]
    q1 = [c / math.sqrt(sum(x * x for x in q1)) for c in q1]
    d = sum(a * b for a, b in zip(q0, q1, strict=True))
    if d < 0:
        q1 = [-c for c in q1]
        d = -d
    theta = math.acos(min(d, 1.0))
    if math.sin(theta) < 1e-9:  # identical rotations
        out = list(q0)
    else:
        w0 = math.sin((1 - alpha) * theta) / math.sin(theta)
        w1 = math.sin(alpha * theta) / math.sin(theta)
        out = [w0 * a + w1 * b for a, b in zip(q0, q1, strict=True)]
    n = math.sqrt(sum(c * c for c in out))
    return [c / n for c in out]


def hermite_value(v0: float, b0: float, v1: float, a1: float, s: float, dt: float) -> float:
    """glTF CUBICSPLINE between two keys: tangents per second, scaled by dt."""
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * v0 + h10 * dt * b0 + h01 * v1 + h11 * dt * a1


def sample(sampler, t: np.ndarray | float, rotation: bool = False) -> np.ndarray:
    """(T, C) values of a Sampler at times t, one time and one component at a time."""
    times = [float(x) for x in sampler.times]
    vals = [[float(x) for x in row] for row in sampler.dense_values()]
    out = []
    for ti in np.atleast_1d(np.asarray(t, dtype=np.float64)):
        i0, i1, a, dt = segment(times, float(ti))
        if sampler.interpolation == "STEP":
            out.append(vals[i0])
        elif sampler.interpolation == "LINEAR" and rotation:
            out.append(quat_slerp(vals[i0], vals[i1], a))
        elif sampler.interpolation == "LINEAR":
            out.append([(1 - a) * x0 + a * x1 for x0, x1 in zip(vals[i0], vals[i1], strict=True)])
        else:
            row = [hermite_value(vals[i0][c], float(sampler.out_tangents[i0][c]), vals[i1][c],
                                 float(sampler.in_tangents[i1][c]), a, dt) for c in range(len(vals[i0]))]
            if rotation:
                n = math.sqrt(sum(c * c for c in row))
                row = [c / n for c in row]
            out.append(row)
    return np.array(out, dtype=np.float64)


# --------------------------------------------------------------------------- transforms


def quat_matrix(q: list[float]) -> list[list[float]]:
    """3 x 3 rotation matrix of a unit xyzw quaternion (column vectors)."""
    x, y, z, w = q
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def matmul(a: list[list[float]], b: list[list[float]]) -> list[list[float]]:
    """Product of two small matrices as nested lists."""
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))] for i in range(len(a))]


def trs_matrix(t: list[float], q: list[float], s: list[float]) -> list[list[float]]:
    """4 x 4 T @ R @ S, built as three matrices and multiplied."""
    tm = [[1.0, 0, 0, t[0]], [0, 1.0, 0, t[1]], [0, 0, 1.0, t[2]], [0, 0, 0, 1.0]]
    r3 = quat_matrix(q)
    rm = [r3[0] + [0.0], r3[1] + [0.0], r3[2] + [0.0], [0.0, 0, 0, 1]]
    sm = [[s[0], 0, 0, 0], [0, s[1], 0, 0], [0, 0, s[2], 0], [0, 0, 0, 1.0]]
    return matmul(matmul(tm, rm), sm)


def inverse3(m: list[list[float]]) -> list[list[float]]:
    """Inverse of a 3 x 3 matrix by cofactors."""
    (a, b, c), (d, e, f), (g, h, i) = m
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    adj = [[e * i - f * h, c * h - b * i, b * f - c * e],
           [f * g - d * i, a * i - c * g, c * d - a * f],
           [d * h - e * g, b * g - a * h, a * e - b * d]]
    return [[adj[r][k] / det for k in range(3)] for r in range(3)]


# --------------------------------------------------------------------------- pose and hierarchy


def pose(scene, animation, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[int, np.ndarray]]:
    """Local translation (N,3), rotation (N,4), scale (N,3) and morph weights at one time.

    The rest pose of every node, overridden by the channels in order (a later
    channel on the same node and path wins).
    """
    tr = [list(map(float, n.translation)) for n in scene.nodes]
    rot = [list(map(float, n.rotation)) for n in scene.nodes]
    sc = [list(map(float, n.scale)) for n in scene.nodes]
    weights: dict[int, np.ndarray] = {}
    for i, n in enumerate(scene.nodes):
        if n.mesh is not None and scene.meshes[n.mesh].num_morph_targets:
            mesh = scene.meshes[n.mesh]
            default = mesh.extras.get("default_weights")
            weights[i] = np.zeros(mesh.num_morph_targets) if default is None else np.asarray(default, np.float64)
    for ch in [] if animation is None else animation.channels:
        smp = animation.samplers[ch.sampler]
        value = sample(smp, t, rotation=ch.path == "rotation")[0]
        if ch.path == "translation":
            tr[ch.node] = list(value)
        elif ch.path == "rotation":
            rot[ch.node] = list(value)
        elif ch.path == "scale":
            sc[ch.node] = list(value)
        elif ch.path == "weights" and ch.node in weights:
            weights[ch.node] = np.array(value)
    return np.array(tr), np.array(rot), np.array(sc), weights


def world_matrices(local: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """(N, 4, 4) world[i] = world[parent[i]] @ local[i], by recursion up to the root."""
    local_l = [[[float(x) for x in row] for row in m] for m in np.asarray(local)]
    cache: dict[int, list[list[float]]] = {}

    def world(i: int) -> list[list[float]]:
        if i not in cache:
            p = int(parents[i])
            cache[i] = local_l[i] if p < 0 else matmul(world(p), local_l[i])
        return cache[i]

    return np.array([world(i) for i in range(len(local_l))])


def pose_world(scene, animation, t: float) -> np.ndarray:
    """(N, 4, 4) world matrices of every node at clip time t."""
    tr, rot, sc, _ = pose(scene, animation, t)
    local = np.array([trs_matrix(list(tr[i]), list(rot[i]), list(sc[i])) for i in range(len(scene.nodes))])
    return world_matrices(local, scene.parents)


def shell_error(scene, reference, approximation, t: float, shell: float) -> list[float]:
    """Per node at one time: the largest distance between its virtual vertices (origin and the points
    at ``shell`` on its local X, Y, Z axes, carried into object space) under two clips."""
    a, b = pose_world(scene, reference, t), pose_world(scene, approximation, t)
    out = []
    for n in range(len(scene.nodes)):
        worst = 0.0
        for point in ([0.0, 0.0, 0.0, 1.0], [shell, 0.0, 0.0, 1.0], [0.0, shell, 0.0, 1.0], [0.0, 0.0, shell, 1.0]):
            pa = [sum(a[n][r][c] * point[c] for c in range(4)) for r in range(3)]
            pb = [sum(b[n][r][c] * point[c] for c in range(4)) for r in range(3)]
            worst = max(worst, math.sqrt(sum((x - y) ** 2 for x, y in zip(pa, pb, strict=True))))
        out.append(worst)
    return out


def palette(world: np.ndarray, joints: np.ndarray, inverse_bind: np.ndarray) -> np.ndarray:
    """(J, 4, 4) world[joints[j]] @ inverse_bind[j]."""
    w = [[[float(x) for x in row] for row in m] for m in np.asarray(world)]
    ib = [[[float(x) for x in row] for row in m] for m in np.asarray(inverse_bind, dtype=np.float64)]
    return np.array([matmul(w[int(j)], ib[k]) for k, j in enumerate(joints)])


# --------------------------------------------------------------------------- skinning


def linear_blend(positions: np.ndarray, joints: np.ndarray, weights: np.ndarray, palette_: np.ndarray,
                 normals: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Per vertex: p' = sum_k w_k * palette[j_k] @ [p, 1]; n' = normalise(sum_k w_k * inv(M_k)^T n)."""
    pal = [[[float(x) for x in row] for row in m] for m in np.asarray(palette_, dtype=np.float64)]
    normal_mats = [[list(r) for r in zip(*inverse3([row[:3] for row in m[:3]]), strict=True)] for m in pal]
    out_p, out_n = [], []
    for v in range(len(positions)):
        p = [float(x) for x in positions[v]] + [1.0]
        acc = [0.0, 0.0, 0.0]
        nacc = [0.0, 0.0, 0.0]
        for j, w in zip(joints[v], weights[v], strict=True):
            m = pal[int(j)]
            for r in range(3):
                acc[r] += float(w) * sum(m[r][c] * p[c] for c in range(4))
            if normals is not None:
                nm = normal_mats[int(j)]
                for r in range(3):
                    nacc[r] += float(w) * sum(nm[r][c] * float(normals[v][c]) for c in range(3))
        out_p.append(acc)
        if normals is not None:
            length = math.sqrt(sum(c * c for c in nacc))
            out_n.append([c / length if length > 0 else c for c in nacc])
    return np.array(out_p), (np.array(out_n) if normals is not None else None)


def _matrix_quat(m: list[list[float]]) -> list[float]:
    """Unit xyzw quaternion of a 3 x 3 rotation (Shepperd: from the largest of w, x, y, z)."""
    tr = m[0][0] + m[1][1] + m[2][2]
    cands = [tr, m[0][0], m[1][1], m[2][2]]
    big = cands.index(max(cands))
    if big == 0:
        w = math.sqrt(1.0 + tr) / 2
        q = [(m[2][1] - m[1][2]) / (4 * w), (m[0][2] - m[2][0]) / (4 * w), (m[1][0] - m[0][1]) / (4 * w), w]
    else:
        i = big - 1
        j, k = (i + 1) % 3, (i + 2) % 3
        a = math.sqrt(1.0 + m[i][i] - m[j][j] - m[k][k]) / 2
        q = [0.0, 0.0, 0.0, (m[k][j] - m[j][k]) / (4 * a)]
        q[i], q[j], q[k] = a, (m[j][i] + m[i][j]) / (4 * a), (m[k][i] + m[i][k]) / (4 * a)
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def _qmul(a: list[float], b: list[float]) -> list[float]:
    """Hamilton product of xyzw quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


def dual_quaternion(positions: np.ndarray, joints: np.ndarray, weights: np.ndarray, palette_: np.ndarray,
                    normals: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Kavan et al. 2007 per vertex, with a uniform scale per joint (the cube root of the determinant,
    blended linearly and applied first): each joint's rotation r and dual 0.5 * (t, 0) r, blended with the
    weights (negated where r . r_first < 0), divided by |r|, applied as p' = r (s p) r* + 2 d r*;
    normals rotated by r and made unit length."""
    pal = [[[float(x) for x in row] for row in m] for m in np.asarray(palette_, dtype=np.float64)]
    dqs, scales = [], []
    for m in pal:
        a = [row[:3] for row in m[:3]]
        det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) \
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
        s = math.copysign(abs(det) ** (1 / 3), det)
        r = _matrix_quat([[c / s for c in row] for row in a])
        dqs.append((r, [0.5 * c for c in _qmul([m[0][3], m[1][3], m[2][3], 0.0], r)]))
        scales.append(s)
    out_p, out_n = [], []
    for v in range(len(positions)):
        first = dqs[int(joints[v][0])][0]
        br, bd, sc = [0.0] * 4, [0.0] * 4, 0.0
        for j, w in zip(joints[v], weights[v], strict=True):
            r, d = dqs[int(j)]
            sc += float(w) * scales[int(j)]
            sw = -float(w) if sum(x * y for x, y in zip(r, first, strict=True)) < 0 else float(w)
            br = [x + sw * y for x, y in zip(br, r, strict=True)]
            bd = [x + sw * y for x, y in zip(bd, d, strict=True)]
        n = math.sqrt(sum(c * c for c in br))
        br, bd = [c / n for c in br], [c / n for c in bd]
        conj = [-br[0], -br[1], -br[2], br[3]]
        t = [2 * c for c in _qmul(bd, conj)[:3]]
        p = [sc * float(c) for c in positions[v]] + [0.0]
        out_p.append([a + b for a, b in zip(_qmul(_qmul(br, p), conj)[:3], t, strict=True)])
        if normals is not None:
            rn = _qmul(_qmul(br, [float(c) for c in normals[v]] + [0.0]), conj)[:3]
            length = math.sqrt(sum(c * c for c in rn))
            out_n.append([c / length if length > 0 else c for c in rn])
    return np.array(out_p), (np.array(out_n) if normals is not None else None)


# --------------------------------------------------------------------------- vertex animation


def _unit_rows(rows: list[list[float]]) -> list[list[float]]:
    out = []
    for row in rows:
        length = math.sqrt(sum(c * c for c in row))
        out.append([c / length for c in row] if length > 0 else row)
    return out


def morph(base: np.ndarray, targets: np.ndarray, weights: np.ndarray, renormalize: bool = False) -> np.ndarray:
    """base + sum over all targets of weight * displacement, element by element."""
    rows = []
    for v in range(len(base)):
        row = []
        for c in range(len(base[v])):
            x = float(base[v][c])
            for m in range(len(weights)):
                x += float(weights[m]) * float(targets[m][v][c])
            row.append(x)
        rows.append(row)
    return np.array(_unit_rows(rows) if renormalize else rows)


def frame_lerp(frames: np.ndarray, i0: int, i1: int, alpha: float, renormalize: bool = False) -> np.ndarray:
    """(1 - alpha) * frames[i0] + alpha * frames[i1], element by element."""
    rows = [[(1 - alpha) * float(a) + alpha * float(b) for a, b in zip(r0, r1, strict=True)]
            for r0, r1 in zip(frames[i0], frames[i1], strict=True)]
    return np.array(_unit_rows(rows) if renormalize else rows)


# --------------------------------------------------------------------------- playback


def clip_time(t: np.ndarray | float, duration: float, mode: str = "loop", speed: float = 1.0,
              start: float = 0.0) -> np.ndarray:
    """Clip time of each clock time: once clamps, loop wraps, pingpong bounces (Python floor-mod)."""
    out = []
    for ti in np.atleast_1d(np.asarray(t, dtype=np.float64)).reshape(-1):
        x = float(ti) * speed
        if duration == 0:
            out.append(start)
        elif mode == "once":
            if speed < 0:
                x = duration + x
            out.append(start + min(max(x, 0.0), duration))
        elif mode == "loop":
            out.append(start + x % duration)
        else:
            phase = x % (2 * duration)
            out.append(start + (phase if phase <= duration else 2 * duration - phase))
    return np.array(out).reshape(np.shape(t))


def corner_normals(positions: np.ndarray, indices: np.ndarray, groups: np.ndarray | None = None) -> np.ndarray:
    """(F, 3, 3) corner normals by 3D Studio's rule, one corner and one neighbouring corner at a time.

    A corner's normal sums the (area-weighted) normals of the faces of every corner
    at its vertex whose smoothing mask shares a bit with its own face's mask, its
    own face always; a face with mask 0 is flat.  ``groups`` None: all faces are smooth.
    """
    pts = np.asarray(positions, np.float64)
    tris = np.asarray(indices, np.int64)
    fn = [np.cross(pts[b] - pts[a], pts[c] - pts[a]) for a, b, c in tris]
    at: dict[int, list[int]] = {}
    for f, tri in enumerate(tris):
        for v in tri:
            at.setdefault(int(v), []).append(f)
    out = np.zeros((len(tris), 3, 3))
    for f, tri in enumerate(tris):
        mine = None if groups is None else int(groups[f])
        for k, v in enumerate(tri):
            total = np.zeros(3)
            if mine == 0:
                total = fn[f].copy()
            else:
                for other in at[int(v)]:
                    if mine is None or (int(groups[other]) & mine) != 0:
                        total += fn[other]
            length = float(np.sqrt(total @ total))
            out[f, k] = total / length if length > 0 else total
    return out
