"""The built-in demo character, made by code: a low-poly humanoid with a walk and a wave.

No third-party asset: the body is built from primitive pieces (capsules, boxes,
spheres), merged into ONE mesh with normals, uvs (each piece in its own atlas
tile) and per-piece vertex colours, then skinned to a 19-joint skeleton with
``animkit.ops.weights`` (distance to bone segments).  Conventions: metres, +Y up,
facing +Z (the character's left is +X), feet on y = 0, about 1.8 m tall.  The
rest pose is a slight A-pose (arms 20 degrees from the body) so that hands are
far from the thighs when the weights are computed.

Animations are keyframes (rotation keys, LINEAR = slerp; a pelvis translation
track): ``walk`` is a 1 s looping walk cycle in place with swinging arms,
``wave`` is a 2 s right-hand wave that starts and ends at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from animkit.ops.weights import apply_auto_weights
from animkit.scene.model import Animation, Channel, ChannelPath, Material, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import quat_from_axis_angle, quat_mul

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

HEIGHT = 1.80
ARM_ANGLE = np.radians(20.0)
ARM_DIR = np.array([np.sin(ARM_ANGLE), -np.cos(ARM_ANGLE), 0.0])  # left arm, rest pose

SKIN = (0.93, 0.75, 0.62, 1.0)
SHIRT = (0.20, 0.42, 0.75, 1.0)
PANTS = (0.22, 0.24, 0.30, 1.0)
SHOES = (0.35, 0.22, 0.12, 1.0)
DARK = (0.08, 0.08, 0.10, 1.0)


# -- primitives -------------------------------------------------------------------------------------


@dataclass
class Piece:
    """One primitive: positions / normals (P, 3), uvs (P, 2) in [0, 1], indices (T, 3), an RGBA colour."""

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    indices: np.ndarray
    color: tuple[float, float, float, float]


def grid_indices(rows: int, cols: int) -> np.ndarray:
    """Two counter-clockwise triangles per quad of a rows x cols vertex grid (row-major)."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    a = (r * cols + c).ravel()
    b, d, e = a + 1, a + cols, a + cols + 1
    return np.stack([np.stack([a, b, d], 1), np.stack([b, e, d], 1)], 1).reshape(-1, 3).astype(np.uint32)


def _align_y(direction: np.ndarray) -> np.ndarray:
    """(3, 3) rotation taking +Y onto the unit vector ``direction`` (Rodrigues)."""
    y = np.array([0.0, 1.0, 0.0])
    v, c = np.cross(y, direction), float(y @ direction)
    if c < -1.0 + 1e-9:
        return np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    rotation: np.ndarray = np.eye(3) + k + k @ k / (1.0 + c)
    return rotation


def _placed(p: np.ndarray, n: np.ndarray, uv: np.ndarray, idx: np.ndarray, linear: np.ndarray,
            origin: np.ndarray, color: tuple[float, float, float, float]) -> Piece:
    """Apply ``linear`` (3, 3) and ``origin`` to local points; normals by the inverse transpose."""
    nn = n @ np.linalg.inv(linear)  # (M^-T n)^T = n^T M^-1
    nn /= np.linalg.norm(nn, axis=1, keepdims=True)
    return Piece(p @ linear.T + origin, nn, uv, idx, color)


def capsule(a: ArrayLike, b: ArrayLike, radius: float, color: tuple[float, float, float, float], segments: int = 16,
            rings: int = 6, cap_rings: int = 4, scale: ArrayLike = (1.0, 1.0, 1.0)) -> Piece:
    """A capsule around segment a -> b (a sphere when a == b), built as a lathe around local +Y.

    ``scale`` stretches the local frame (x, along-axis y, z) about ``a`` (elliptic sections).
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    length = float(np.linalg.norm(b - a))
    phi_lo = -np.pi / 2 + (np.pi / 2) * np.arange(cap_rings) / cap_rings
    phi_hi = (np.pi / 2) * np.arange(1, cap_rings + 1) / cap_rings
    cyl = np.linspace(0.0, length, rings + 1) if length > 0 else np.zeros(1)
    y = np.concatenate([radius * np.sin(phi_lo), cyl, length + radius * np.sin(phi_hi)])
    rho = np.concatenate([radius * np.cos(phi_lo), np.full(cyl.shape, radius), radius * np.cos(phi_hi)])
    ny = np.concatenate([np.sin(phi_lo), np.zeros(cyl.shape), np.sin(phi_hi)])
    nr = np.concatenate([np.cos(phi_lo), np.ones(cyl.shape), np.cos(phi_hi)])
    theta = 2.0 * np.pi * np.arange(segments + 1) / segments
    st, ct = np.sin(theta)[None, :], np.cos(theta)[None, :]
    p = np.stack([rho[:, None] * st, np.broadcast_to(y[:, None], (y.size, theta.size)), rho[:, None] * ct], -1)
    n = np.stack([nr[:, None] * st, np.broadcast_to(ny[:, None], (y.size, theta.size)), nr[:, None] * ct], -1)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(y), np.diff(rho)))])
    uv = np.stack(np.meshgrid(theta / (2 * np.pi), 1.0 - arc / arc[-1], indexing="xy"), -1)
    direction = (b - a) / length if length > 0 else np.array([0.0, 1.0, 0.0])
    linear = _align_y(direction) @ np.diag(scale)
    p, idx = p.reshape(-1, 3), grid_indices(y.size, theta.size)
    keep = np.linalg.norm(np.cross(p[idx[:, 1]] - p[idx[:, 0]], p[idx[:, 2]] - p[idx[:, 0]]), axis=1) > 1e-12
    return _placed(p, n.reshape(-1, 3), uv.reshape(-1, 2), idx[keep], linear, a, color)  # no pole slivers


def sphere(center: ArrayLike, radius: float, color: tuple[float, float, float, float], segments: int = 16, rings: int = 6,
           scale: ArrayLike = (1.0, 1.0, 1.0)) -> Piece:
    """A UV sphere (an ellipsoid with ``scale``)."""
    return capsule(center, center, radius, color, segments, 0, rings, scale)


FACES = ((0, 1, 2), (0, 1, 2), (1, 2, 0), (1, 2, 0), (2, 0, 1), (2, 0, 1))  # (normal, u, v) axes, +/- faces


def box(center: ArrayLike, size: ArrayLike, color: tuple[float, float, float, float], subdivisions: int = 2) -> Piece:
    """An axis-aligned box with flat-shaded faces, each a (subdivisions + 1)^2 vertex grid."""
    g = np.linspace(-1.0, 1.0, subdivisions + 1)
    gu, gv = np.meshgrid(g, g, indexing="xy")  # u along grid columns, v along rows
    parts = []
    for k, (na, ua, va) in enumerate(FACES):
        sign = 1.0 if k % 2 == 0 else -1.0
        if sign < 0:
            ua, va = va, ua  # keep u x v = normal
        local = np.zeros((gu.size, 3))
        local[:, na], local[:, ua], local[:, va] = sign, gu.ravel(), gv.ravel()
        normal = np.zeros((gu.size, 3))
        normal[:, na] = sign
        uv = np.stack([(gu.ravel() + 1) / 2, 1 - (gv.ravel() + 1) / 2], 1)
        parts.append((local, normal, uv))
    idx = grid_indices(subdivisions + 1, subdivisions + 1)
    count = (subdivisions + 1) ** 2
    indices = np.concatenate([idx + k * count for k in range(6)])
    p, n, uv = (np.concatenate([part[i] for part in parts]) for i in range(3))
    return _placed(p, n, uv, indices, np.diag(np.asarray(size, float) / 2), np.asarray(center, float), color)


def merge(pieces: list[Piece], name: str, atlas_cols: int = 8) -> Mesh:
    """One Mesh from many pieces; piece i's uvs go to atlas tile i (row-major, ``atlas_cols`` wide)."""
    offsets = np.cumsum([0] + [pc.positions.shape[0] for pc in pieces])
    rows = -(-len(pieces) // atlas_cols)
    uvs = []
    for i, pc in enumerate(pieces):
        tile = np.array([i % atlas_cols, i // atlas_cols], float)
        uvs.append((tile + 0.02 + 0.96 * pc.uvs) / np.array([atlas_cols, rows]))
    colors = np.concatenate([np.tile(pc.color, (pc.positions.shape[0], 1)) for pc in pieces])
    return Mesh(
        name=name,
        positions=np.concatenate([pc.positions for pc in pieces]),
        normals=np.concatenate([pc.normals for pc in pieces]),
        uvs=np.concatenate(uvs),
        colors=colors,
        indices=np.concatenate([pc.indices + np.uint32(o) for pc, o in zip(pieces, offsets[:-1], strict=True)]),
        material=0,
    )


# -- skeleton ---------------------------------------------------------------------------------------

# name, parent name, world rest position (bind space); rest rotations are identity
def _joint_table() -> list[tuple[str, str | None, np.ndarray]]:
    table: list[tuple[str, str | None, np.ndarray]] = [
        ("pelvis", None, np.array([0.0, 0.95, 0.0])),
        ("spine", "pelvis", np.array([0.0, 1.05, 0.0])),
        ("chest", "spine", np.array([0.0, 1.25, 0.0])),
        ("neck", "chest", np.array([0.0, 1.47, 0.0])),
        ("head", "neck", np.array([0.0, 1.57, 0.0])),
    ]
    for side, sx in (("l", 1.0), ("r", -1.0)):
        mirror = np.array([sx, 1.0, 1.0])
        shoulder = np.array([0.19, 1.42, 0.0])
        elbow = shoulder + 0.28 * ARM_DIR
        wrist = elbow + 0.25 * ARM_DIR
        table += [
            (f"shoulder_{side}", "chest", np.array([0.04, 1.42, 0.0]) * mirror),
            (f"upper_arm_{side}", f"shoulder_{side}", shoulder * mirror),
            (f"forearm_{side}", f"upper_arm_{side}", elbow * mirror),
            (f"hand_{side}", f"forearm_{side}", wrist * mirror),
        ]
    for side, sx in (("l", 1.0), ("r", -1.0)):
        table += [
            (f"thigh_{side}", "pelvis", np.array([0.10 * sx, 0.92, 0.0])),
            (f"shin_{side}", f"thigh_{side}", np.array([0.10 * sx, 0.50, 0.0])),
            (f"foot_{side}", f"shin_{side}", np.array([0.10 * sx, 0.09, 0.0])),
        ]
    return table


# bone tails (joint-local points) where "mean of the children" is not the bone's direction
BONE_TAILS = {
    "pelvis": (0.0, -0.05, 0.0),  # the hip block; the spine owns the belly
    "chest": (0.0, 0.22, 0.0),
    "head": (0.0, 0.23, 0.0),
    "hand_l": tuple(0.17 * ARM_DIR),
    "hand_r": tuple(0.17 * ARM_DIR * np.array([-1.0, 1.0, 1.0])),
    "foot_l": (0.0, -0.05, 0.15),
    "foot_r": (0.0, -0.05, 0.15),
}


def build_skeleton() -> tuple[list[Node], np.ndarray]:
    """Joint nodes (parents first) and their (J, 4, 4) rest world matrices."""
    table = _joint_table()
    index = {name: i for i, (name, _, _) in enumerate(table)}
    nodes, world = [], np.tile(np.eye(4), (len(table), 1, 1))
    for i, (name, parent, pos) in enumerate(table):
        p = -1 if parent is None else index[parent]
        local = pos - (table[p][2] if p >= 0 else 0.0)
        extras = {"bone_tail": BONE_TAILS[name]} if name in BONE_TAILS else {}
        nodes.append(Node(name=name, parent=p, translation=local, extras=extras))
        world[i, :3, 3] = pos
    return nodes, world


# -- body -------------------------------------------------------------------------------------------


def body_pieces(joints: dict[str, np.ndarray]) -> list[Piece]:
    """The primitive pieces of the body in bind space (joint name -> world rest position)."""
    j = joints
    pieces = [
        capsule((-0.08, 0.93, 0.0), (0.08, 0.93, 0.0), 0.12, PANTS, scale=(1.0, 1.0, 0.75)),
        capsule((0.0, 1.04, 0.0), (0.0, 1.30, 0.0), 0.15, SHIRT, rings=8, scale=(1.0, 1.0, 0.62)),
        capsule((0.0, 1.44, 0.0), (0.0, 1.58, 0.0), 0.05, SKIN, rings=2),
        sphere((0.0, 1.685, 0.0), 0.115, SKIN, rings=6, scale=(0.85, 1.0, 0.95)),
        sphere((0.0, 1.665, 0.105), 0.022, SKIN, segments=8, rings=3, scale=(1.0, 1.2, 1.3)),
        sphere((0.036, 1.70, 0.093), 0.016, DARK, segments=8, rings=3),
        sphere((-0.036, 1.70, 0.093), 0.016, DARK, segments=8, rings=3),
    ]
    for side, sx in (("l", 1.0), ("r", -1.0)):
        arm = ARM_DIR * np.array([sx, 1.0, 1.0])
        wrist = j[f"hand_{side}"]
        pieces += [
            sphere(j[f"upper_arm_{side}"] + (-0.01 * sx, 0.0, 0.0), 0.062, SHIRT, rings=5),
            capsule(j[f"upper_arm_{side}"], j[f"forearm_{side}"], 0.05, SHIRT),
            capsule(j[f"forearm_{side}"], wrist, 0.042, SKIN),
            capsule(wrist + 0.03 * arm, wrist + 0.12 * arm, 0.045, SKIN, rings=3, scale=(0.55, 1.0, 1.0)),
            capsule(j[f"thigh_{side}"], j[f"shin_{side}"], 0.075, PANTS),
            capsule(j[f"shin_{side}"], j[f"foot_{side}"] + (0.0, 0.02, 0.0), 0.055, PANTS),
            box((0.10 * sx, 0.045, 0.05), (0.10, 0.09, 0.26), SHOES),
        ]
    return pieces


# -- animations -------------------------------------------------------------------------------------


def euler_keys(x_deg: ArrayLike, y_deg: ArrayLike = 0.0, z_deg: ArrayLike = 0.0) -> np.ndarray:
    """(K, 4) xyzw keys of R = Rz @ Ry @ Rx (X first) from per-key angles in degrees."""
    x, y, z = np.broadcast_arrays(*(np.radians(np.asarray(a, float)) for a in (x_deg, y_deg, z_deg)))
    qx = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), x)
    qy = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), y)
    qz = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), z)
    return quat_mul(qz, quat_mul(qy, qx))


def make_clip(name: str, times: np.ndarray, rotations: dict[str, np.ndarray],
              translations: dict[str, np.ndarray], index: dict[str, int]) -> Animation:
    """An Animation with one LINEAR sampler per track (rotations slerp)."""
    anim = Animation(name=name, extras={"authored": "keyframes"})
    paths: tuple[tuple[ChannelPath, dict[str, np.ndarray]], ...] = (("rotation", rotations), ("translation", translations))
    for path, tracks in paths:
        for joint, values in tracks.items():
            anim.samplers.append(Sampler(times, values, "LINEAR"))
            anim.channels.append(Channel(len(anim.samplers) - 1, index[joint], path))
    return anim


def walk_clip(index: dict[str, int], rest: dict[str, np.ndarray], keys: int = 17) -> Animation:
    """A 1 s looping walk in place: legs swing 22 degrees, knees bend in the swing, arms counter-swing."""
    t = np.linspace(0.0, 1.0, keys)
    s, c = np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)
    knee_l, knee_r = 5 + 50 * np.maximum(0, c) ** 2, 5 + 50 * np.maximum(0, -c) ** 2
    rot = {
        "pelvis": euler_keys(0.0, -6 * s, 2 * s),
        "spine": euler_keys(3.0, 6 * s),
        "chest": euler_keys(0.0, 4 * s),
        "head": euler_keys(0.0, -4 * s),
        "thigh_l": euler_keys(-22 * s), "thigh_r": euler_keys(22 * s),
        "shin_l": euler_keys(knee_l), "shin_r": euler_keys(knee_r),
        "foot_l": euler_keys(-0.5 * (-22 * s + knee_l)), "foot_r": euler_keys(-0.5 * (22 * s + knee_r)),
        "upper_arm_l": euler_keys(20 * s, 0.0, -6.0), "upper_arm_r": euler_keys(-20 * s, 0.0, 6.0),
        "forearm_l": euler_keys(-(15 + 15 * np.maximum(0, -s))),
        "forearm_r": euler_keys(-(15 + 15 * np.maximum(0, s))),
    }
    bob = rest["pelvis"] + np.outer(-0.045 * (1 - np.cos(4 * np.pi * t)) / 2, [0.0, 1.0, 0.0])
    return make_clip("walk", t, rot, {"pelvis": bob}, index)


def _smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    u = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return u * u * (3 - 2 * u)


def wave_clip(index: dict[str, int], keys: int = 17) -> Animation:
    """A 2 s wave: the right arm rises to the side, the forearm swings +/-25 degrees twice, then lowers."""
    t = np.linspace(0.0, 2.0, keys)
    up = _smoothstep(0.0, 0.5, t) * (1 - _smoothstep(1.5, 2.0, t))
    hold = _smoothstep(0.375, 0.625, t) * (1 - _smoothstep(1.375, 1.625, t))
    osc = 25 * np.sin(2 * np.pi * (t - 0.5) / 0.5) * hold
    rot = {
        "upper_arm_r": euler_keys(-10 * up, 0.0, -80 * up),
        "forearm_r": euler_keys(0.0, 0.0, -80 * up + osc),
        "hand_r": euler_keys(0.0, 0.0, 0.4 * osc),
        "upper_arm_l": euler_keys(0.0, 0.0, -8 * up),
        "neck": euler_keys(0.0, -10 * up),
        "head": euler_keys(0.0, -15 * up, -5 * up),
        "chest": euler_keys(0.0, 0.0, 3 * up),
    }
    return make_clip("wave", t, rot, {}, index)


# -- the character ----------------------------------------------------------------------------------


def build_character(max_influences: int = 4) -> Scene:
    """The demo humanoid: one skinned mesh, 19 joints, clips ``walk`` and ``wave``.

    Nodes 0..18 are the joints (parents first), node 19 holds the mesh and skin.
    Mesh positions are in bind space (= world space at rest); the skin's inverse
    bind matrices are the inverses of the joints' rest world matrices.
    """
    nodes, world = build_skeleton()
    names = [n.name for n in nodes]
    index = {name: i for i, name in enumerate(names)}
    rest = {name: world[i, :3, 3].copy() for i, name in enumerate(names)}
    mesh = merge(body_pieces(rest), "body")
    skin = Skin(joints=np.arange(len(nodes)), inverse_bind=np.linalg.inv(world), name="skeleton", skeleton=0)
    nodes.append(Node(name="body", mesh=0, skin=0))
    scene = Scene(nodes=nodes, meshes=[mesh], skins=[skin],
                  materials=[Material(name="body", base_color=np.ones(4))],
                  name="animkit demo character", source_format="demo",
                  extras={"height_m": HEIGHT, "up": "+Y", "forward": "+Z"})
    apply_auto_weights(scene, mesh=0, skin=0, max_influences=max_influences)
    scene.animations = [walk_clip(index, {"pelvis": rest["pelvis"]}), wave_clip(index)]
    return scene

