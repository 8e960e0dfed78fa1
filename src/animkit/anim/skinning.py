"""Linear blend skinning of positions and normals, any number of influences.

palette[j] = world[skin.joints[j]] @ inverse_bind[j]; a vertex becomes
sum_k w_k * palette[joint_k] @ p.  Normals use the inverse transpose of each
palette matrix (exact under non-uniform scale), blended the same way and
renormalised.  The result is in world space: a skinned mesh's own node
transform is not applied on top (glTF's rule).
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from animkit.anim import kernels
from animkit.scene.transforms import matrix3_to_quat, quat_mul, quat_to_matrix3


def skin_palette(world: np.ndarray, joints: np.ndarray, inverse_bind: np.ndarray) -> np.ndarray:
    """(..., J, 4, 4) skinning matrices from (..., N, 4, 4) world matrices."""
    return np.asarray(world)[..., np.asarray(joints), :, :] @ np.asarray(inverse_bind, dtype=np.float64)


def normal_palette(palette: np.ndarray) -> np.ndarray:
    """(..., J, 3, 3) inverse-transpose of each palette matrix's linear part.

    Computed from cofactors (columns b x c, c x a, a x b of the columns a, b, c,
    divided by the determinant), so a singular matrix (a bone scaled to zero)
    gives its cofactor matrix instead of raising LinAlgError.
    """
    m = np.asarray(palette, dtype=np.float64)[..., :3, :3]
    cof = np.empty(m.shape)
    for i in range(3):  # cof[i, j] = m[i+1, j+1] m[i+2, j+2] - m[i+1, j+2] m[i+2, j+1] (indices mod 3)
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            cof[..., i, j] = m[..., i1, j1] * m[..., i2, j2] - m[..., i1, j2] * m[..., i2, j1]
    det = np.sum(m[..., 0, :] * cof[..., 0, :], axis=-1)
    return cof / np.where(np.abs(det) > 1e-300, det, 1.0)[..., None, None]


def _check(
    positions: np.ndarray, joints: np.ndarray, weights: np.ndarray, palette: np.ndarray, check_range: bool = True
) -> None:
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"linear_blend: positions must be (V, 3), got {positions.shape}")
    if joints.shape != weights.shape or joints.shape[0] != positions.shape[0]:
        raise ValueError(
            f"linear_blend: joints {joints.shape} and weights {weights.shape} must be (V, K) for V={positions.shape[0]}"
        )
    if palette.ndim != 3 or palette.shape[1:] != (4, 4):
        raise ValueError(f"linear_blend: palette must be (J, 4, 4), got {palette.shape}")
    if joints.dtype.kind not in "iu":
        raise ValueError(f"linear_blend: joints must be integers, got {joints.dtype}")
    if check_range and joints.size and int(joints.max()) >= palette.shape[0]:
        raise ValueError(f"linear_blend: joint index {int(joints.max())} >= palette size {palette.shape[0]}")
    if check_range and joints.size and joints.dtype.kind == "i" and int(joints.min()) < 0:
        raise ValueError(f"linear_blend: negative joint index {int(joints.min())}")


def linear_blend(
    positions: np.ndarray,
    joints: np.ndarray,
    weights: np.ndarray,
    palette: np.ndarray,
    normals: np.ndarray | None = None,
    *,
    backend: str = "auto",
) -> tuple[np.ndarray, np.ndarray | None]:
    """Skin (V, 3) positions (and normals) with (V, K) joints / weights.

    palette : (J, 4, 4).  Returns float32 positions and unit normals.
    ``backend``: "auto" runs the compiled kernel (animkit.anim.kernels) when it
    is built, else this NumPy code, which blends the (3, 4) matrices of the K
    influences per vertex, then applies them; "numpy" / "native" force one.
    """
    positions = np.asarray(positions)
    joints = np.asarray(joints)
    weights = np.asarray(weights)
    palette = np.asarray(palette)
    compiled = kernels.select(backend)
    _check(positions, joints, weights, palette, check_range=compiled is None)
    if compiled is not None and palette.shape[0] > 65536:
        compiled = None  # uint16 joint indices only
    if normals is not None and np.shape(normals) != positions.shape:
        raise ValueError(f"linear_blend: normals {np.shape(normals)} must match positions {positions.shape}")
    if compiled is not None:
        return _linear_blend_compiled(compiled, positions, joints, weights, palette, normals)
    pal = palette[:, :3, :].astype(np.float32)
    w = weights.astype(np.float32)
    blended = np.einsum("vk,vkij->vij", w, pal[joints])
    out = np.einsum("vij,vj->vi", blended[:, :, :3], positions.astype(np.float32)) + blended[:, :, 3]
    out_n = None
    if normals is not None:
        npal = normal_palette(palette).astype(np.float32)
        nb = np.einsum("vk,vkij->vij", w, npal[joints])
        out_n = np.einsum("vij,vj->vi", nb, np.asarray(normals, dtype=np.float32))
        length = np.linalg.norm(out_n, axis=1, keepdims=True)
        out_n /= np.where(length > 0, length, 1.0)
    return out.astype(np.float32, copy=False), out_n


def _linear_blend_compiled(
    kernels: ModuleType, positions: np.ndarray, joints: np.ndarray, weights: np.ndarray, palette: np.ndarray,
    normals: np.ndarray | None, method: str = "lbs",
) -> tuple[np.ndarray, np.ndarray | None]:
    """Skinning through the compiled kernel, ``method`` "lbs" or "dqs" (the NumPy numbers within float32 rounding)."""
    if joints.dtype.kind == "i" and joints.size and int(joints.min()) < 0:
        raise ValueError(f"linear_blend: negative joint index {int(joints.min())}")
    if joints.size and int(joints.max()) >= palette.shape[0]:
        raise ValueError(f"linear_blend: joint index {int(joints.max())} >= palette size {palette.shape[0]}")
    f32 = kernels.f32
    out = np.empty(positions.shape, dtype=np.float32)
    out_n = None if normals is None else np.empty(positions.shape, dtype=np.float32)
    job = kernels.skin_job(f32(positions), None if normals is None else f32(normals),
                           np.ascontiguousarray(joints, dtype=np.uint16), f32(weights), f32(palette[:, :3, :]), out, out_n,
                           method)
    job.run(kernels.threads_for(positions.shape[0], kernels.PARALLEL_MIN_VERTICES))
    return out, out_n


def rigid(world: np.ndarray, positions: np.ndarray, normals: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Transform a rigid mesh by its node's (4, 4) world matrix: float32 (V, 3) positions, unit normals."""
    m = np.asarray(world, dtype=np.float64)
    lin = m[:3, :3].astype(np.float32)
    p = np.asarray(positions, dtype=np.float32) @ lin.T
    p += m[:3, 3].astype(np.float32)
    n = None
    if normals is not None:
        nm = normal_palette(m)  # inverse transpose; defined for a zero scale too
        n = np.asarray(normals, dtype=np.float32) @ nm.T.astype(np.float32)
        if not np.allclose(nm @ nm.T, np.eye(3), atol=1e-6):  # a pure rotation keeps unit normals unit
            length = np.linalg.norm(n, axis=1, keepdims=True)
            n /= np.where(length > 0, length, 1.0)
    return p, n


def palette_dual_quaternions(palette: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(J, 4) real and (J, 4) dual xyzw quaternions of each palette matrix's rigid part.

    The rotation comes from the 3x3 divided by the cube root of its determinant (a
    uniform scale removed); dual = 0.5 * (t, 0) * real.
    """
    m = np.asarray(palette, dtype=np.float64)
    lin = m[:, :3, :3]
    scale = np.cbrt(np.linalg.det(lin))
    real = matrix3_to_quat(lin / np.where(scale != 0, scale, 1.0)[:, None, None])
    real /= np.linalg.norm(real, axis=1, keepdims=True)
    t = np.concatenate([m[:, :3, 3], np.zeros((m.shape[0], 1))], axis=1)
    return real, 0.5 * quat_mul(t, real)


def dual_quaternion(
    positions: np.ndarray,
    joints: np.ndarray,
    weights: np.ndarray,
    palette: np.ndarray,
    normals: np.ndarray | None = None,
    *,
    backend: str = "auto",
) -> tuple[np.ndarray, np.ndarray | None]:
    """Dual-quaternion skinning (Kavan et al. 2007) of (V, 3) positions (and normals).

    Each influence's rigid transform becomes a unit dual quaternion; they are blended
    with the weights (signs flipped to the hemisphere of the first influence),
    normalised and applied, so a twisted joint keeps its volume where linear blend
    collapses it ("candy wrapper").  A uniform scale per joint is blended linearly and
    applied before the rotation; non-uniform scale is not representable (use linear
    blend).  palette : (J, 4, 4).  Equal to linear blend on single-influence vertices.
    """
    positions = np.asarray(positions)
    joints = np.asarray(joints)
    weights = np.asarray(weights)
    palette = np.asarray(palette)
    compiled = kernels.select(backend)
    _check(positions, joints, weights, palette, check_range=compiled is None)
    if compiled is not None and palette.shape[0] <= 65536:
        return _linear_blend_compiled(compiled, positions, joints, weights, palette, normals, "dqs")
    real, dual = palette_dual_quaternions(palette)
    w = weights.astype(np.float64)[..., None]
    r = real[joints]  # (V, K, 4)
    sign = np.where(np.sum(r * r[:, :1], axis=-1, keepdims=True) < 0, -1.0, 1.0)
    br = np.sum(w * sign * r, axis=1)
    bd = np.sum(w * sign * dual[joints], axis=1)
    length = np.linalg.norm(br, axis=1, keepdims=True)
    length = np.where(length > 0, length, 1.0)
    br, bd = br / length, bd / length
    conj = br * np.array([-1.0, -1.0, -1.0, 1.0])
    t = 2.0 * quat_mul(bd, conj)[:, :3]
    scale = np.sum(weights * np.cbrt(np.linalg.det(palette[:, :3, :3].astype(np.float64)))[joints], axis=1)
    rot = quat_to_matrix3(br)
    out = np.einsum("vij,vj->vi", rot, positions.astype(np.float64) * scale[:, None]) + t
    out_n = None
    if normals is not None:
        out_n = np.einsum("vij,vj->vi", rot, np.asarray(normals, dtype=np.float64))
        nl = np.linalg.norm(out_n, axis=1, keepdims=True)
        out_n = (out_n / np.where(nl > 0, nl, 1.0)).astype(np.float32)
    return out.astype(np.float32), out_n
