"""Small scenes made in code, for the renderer's tests, benchmarks and docs.

``walker()``: a skinned 13-joint figure (cylinders, smooth weights at the joints)
with a 1 s ``walk`` and a 2 s ``wave`` clip.  ``baked(scene)``: the same motion
as vertex animation (morph targets, one per sampled frame, a LINEAR or STEP
weights channel).  ``textured_quad(path)``: one quad whose material names a
texture file.  Units are metres, +Y up, the figure faces +Z.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from animkit.anim.evaluate import evaluate
from animkit.scene.model import Animation, Channel, Interpolation, Material, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import quat_from_axis_angle

# name, parent, translation relative to the parent (rest pose: arms down)
JOINTS = [
    ("hips", -1, (0.0, 0.95, 0.0)), ("spine", 0, (0.0, 0.18, 0.0)), ("head", 1, (0.0, 0.40, 0.0)),
    ("l_thigh", 0, (0.1, -0.04, 0.0)), ("l_shin", 3, (0.0, -0.42, 0.0)), ("l_foot", 4, (0.0, -0.42, 0.0)),
    ("r_thigh", 0, (-0.1, -0.04, 0.0)), ("r_shin", 6, (0.0, -0.42, 0.0)), ("r_foot", 7, (0.0, -0.42, 0.0)),
    ("l_arm", 1, (0.21, 0.33, 0.0)), ("l_forearm", 9, (0.0, -0.3, 0.0)),
    ("r_arm", 1, (-0.21, 0.33, 0.0)), ("r_forearm", 11, (0.0, -0.3, 0.0)),
]
# bone, start joint world position offset, end, radius, colour index (limbs run from joint to child)
LIMBS = [
    (0, "hips", "spine", 0.13, 0), (1, "spine", "head", 0.15, 0), (2, "head", None, 0.11, 1),
    (3, "l_thigh", "l_shin", 0.065, 2), (4, "l_shin", "l_foot", 0.055, 2),
    (6, "r_thigh", "r_shin", 0.065, 2), (7, "r_shin", "r_foot", 0.055, 2),
    (9, "l_arm", "l_forearm", 0.05, 0), (10, "l_forearm", None, 0.045, 1),
    (11, "r_arm", "r_forearm", 0.05, 0), (12, "r_forearm", None, 0.045, 1),
    (5, "l_foot", None, 0.05, 3), (8, "r_foot", None, 0.05, 3),
]
COLOURS = np.array([[0.2, 0.45, 0.8, 1], [0.93, 0.75, 0.6, 1], [0.25, 0.25, 0.3, 1], [0.5, 0.3, 0.15, 1]], np.float32)


def rest_world() -> np.ndarray:
    """(13, 3) joint positions of the rest pose."""
    pos = np.zeros((len(JOINTS), 3))
    for i, (_, parent, t) in enumerate(JOINTS):
        pos[i] = (pos[parent] if parent >= 0 else 0.0) + np.asarray(t)
    return pos


def cylinder(p0: np.ndarray, p1: np.ndarray, radius: float, rings: int = 8,
             segments: int = 14) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closed cylinder from p0 to p1: positions (V, 3), normals (V, 3), indices (F, 3), t (V,) in [0, 1]."""
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    a = axis / length
    ref = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(a, ref)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    ang = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    radial = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v          # (S, 3)
    t = np.linspace(0.0, 1.0, rings + 1)
    side = p0 + t[:, None, None] * axis + radius * radial[None]          # (R+1, S, 3)
    pos = np.concatenate([side.reshape(-1, 3), [p0, p1]])
    nrm = np.concatenate([np.broadcast_to(radial, side.shape).reshape(-1, 3), [-a, a]])
    tt = np.concatenate([np.repeat(t, segments), [0.0, 1.0]])
    r, s = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    i00 = r * segments + s
    i01 = r * segments + (s + 1) % segments
    quads = np.stack([i00, i01, i00 + segments, i01, i01 + segments, i00 + segments], -1).reshape(-1, 3)
    c0, c1 = len(pos) - 2, len(pos) - 1
    ring = np.arange(segments)
    cap0 = np.stack([np.full(segments, c0), (ring + 1) % segments, ring], -1)
    top = rings * segments
    cap1 = np.stack([np.full(segments, c1), top + ring, top + (ring + 1) % segments], -1)
    return pos, nrm, np.concatenate([quads, cap0, cap1]).astype(np.uint32), tt


def _limb_weights(bone: int, t: np.ndarray, child: int | None) -> tuple[np.ndarray, np.ndarray]:
    """(V, 4) joints and weights: the bone, blended with its parent near t = 0 and its child near t = 1."""
    parent = JOINTS[bone][1]
    v = t.shape[0]
    joints = np.zeros((v, 4), np.uint16)
    weights = np.zeros((v, 4), np.float32)
    w_parent = np.clip(0.5 * (1.0 - t / 0.2), 0.0, 0.5) if parent >= 0 else np.zeros(v)
    w_child = np.clip(0.5 * (t - 0.8) / 0.2, 0.0, 0.5) if child is not None else np.zeros(v)
    joints[:, 0], joints[:, 1], joints[:, 2] = bone, max(parent, 0), child if child is not None else 0
    weights[:, 0], weights[:, 1], weights[:, 2] = 1.0 - w_parent - w_child, w_parent, w_child
    return joints, weights


def _figure_mesh() -> Mesh:
    rest = rest_world()
    names = [j[0] for j in JOINTS]
    parts = []
    for bone, start, end, radius, colour in LIMBS:
        p0 = rest[names.index(start)]
        if end is not None:
            p1 = rest[names.index(end)]
        elif start == "head":
            p1 = p0 + (0.0, 0.24, 0.0)
        elif start.endswith("foot"):
            p0, p1 = p0 + (0.0, 0.0, -0.04), p0 + (0.0, 0.0, 0.17)
        else:
            p1 = p0 + (0.0, -0.26, 0.0)
        pos, nrm, idx, t = cylinder(p0, p1, radius)
        child = names.index(end) if end is not None else None
        joints, weights = _limb_weights(bone, t, child)
        parts.append((pos, nrm, idx, joints, weights, np.broadcast_to(COLOURS[colour], (len(pos), 4))))
    offsets = np.cumsum([0] + [len(p[0]) for p in parts[:-1]])
    indices = np.concatenate([p[2] + o for p, o in zip(parts, offsets, strict=True)])
    return Mesh("figure", np.concatenate([p[0] for p in parts]), indices,
                normals=np.concatenate([p[1] for p in parts]), colors=np.concatenate([p[5] for p in parts]),
                joints=np.concatenate([p[3] for p in parts]), weights=np.concatenate([p[4] for p in parts]), material=0)


def _rot_x(deg: np.ndarray) -> np.ndarray:
    return quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), np.radians(np.asarray(deg, float)))


def _rot_z(deg: np.ndarray) -> np.ndarray:
    return quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.radians(np.asarray(deg, float)))


def _walk() -> Animation:
    times = np.linspace(0.0, 1.0, 9)
    ph = 2 * np.pi * times
    swing = 32.0 * np.sin(ph)
    tracks = {
        3: _rot_x(-swing), 6: _rot_x(swing),
        4: _rot_x(35.0 * np.clip(np.sin(ph + 1.9), 0, None)), 7: _rot_x(35.0 * np.clip(np.sin(ph + 1.9 + np.pi), 0, None)),
        9: _rot_x(0.8 * swing), 11: _rot_x(-0.8 * swing),
        10: _rot_x(np.full_like(ph, -20.0)), 12: _rot_x(np.full_like(ph, -20.0)),
    }
    samplers = [Sampler(times, q, "LINEAR") for q in tracks.values()]
    channels = [Channel(k, node, "rotation") for k, node in enumerate(tracks)]
    bob = np.stack([np.zeros_like(ph), 0.95 + 0.03 * np.cos(2 * ph), np.zeros_like(ph)], -1)
    samplers.append(Sampler(times, bob, "LINEAR"))
    channels.append(Channel(len(samplers) - 1, 0, "translation"))
    return Animation("walk", samplers, channels)


def _wave() -> Animation:
    times = np.linspace(0.0, 2.0, 9)
    raise_arm = _rot_z(np.array([0, -150, -150, -150, -150, -150, -150, -150, 0.0]))
    wave = _rot_z(np.array([0, -20, 30, -20, 30, -20, 30, -20, 0.0]))
    return Animation("wave", [Sampler(times, raise_arm, "LINEAR"), Sampler(times, wave, "LINEAR")],
                     [Channel(0, 11, "rotation"), Channel(1, 12, "rotation")])


def walker() -> Scene:
    """The skinned test figure: 13 joints, one mesh (4 influences), clips ``walk`` and ``wave``."""
    rest = rest_world()
    nodes = [Node(name, parent, translation=np.asarray(t, np.float64)) for name, parent, t in JOINTS]
    nodes.append(Node("figure", -1, mesh=0, skin=0))
    inverse_bind = np.tile(np.eye(4, dtype=np.float32), (len(JOINTS), 1, 1))
    inverse_bind[:, :3, 3] = -rest
    return Scene(nodes, [_figure_mesh()], [Skin(np.arange(len(JOINTS)), inverse_bind, "figure")],
                 [_walk(), _wave()], [Material("figure", np.ones(4))], name="walker", source_format="code")


def baked(scene: Scene, animation: str = "walk", fps: float = 15.0, interpolation: str = "LINEAR") -> Scene:
    """The clip resampled as vertex animation: one morph target per frame, a one-hot weights channel."""
    anim = scene.animation(animation)
    assert anim is not None  # the figure has its clips (a name it lacks raised KeyError)
    times = np.arange(int(round(anim.duration * fps)) + 1) / fps
    frames = [evaluate(scene, anim, t).meshes[0] for t in times]
    base = frames[0].positions
    mesh0 = scene.meshes[0]
    mesh = Mesh("figure_baked", base, mesh0.indices, normals=frames[0].normals, colors=mesh0.colors, material=0,
                morph_targets=np.stack([f.positions - base for f in frames]),
                morph_normals=np.stack([cast(np.ndarray, f.normals) - cast(np.ndarray, frames[0].normals)
                                        for f in frames]),  # the figure has normals
                target_names=[f"frame{k:03d}" for k in range(len(frames))])
    sampler = Sampler.one_hot(times, np.arange(len(frames)), len(frames), cast(Interpolation, interpolation))
    clip = Animation(f"{animation}_baked", [sampler], [Channel(0, 0, "weights")])
    return Scene([Node("figure_baked", -1, mesh=0)], [mesh], [], [clip], list(scene.materials),
                 name=f"{scene.name}_baked", source_format="code")


def textured_quad(texture_path: str | None = None, size: float = 1.0) -> Scene:
    """A square facing +Z, UVs covering the texture once (v = 0 at the image top)."""
    h = size / 2.0
    pos = np.array([[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]], np.float32)
    uvs = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    mat = Material("quad", np.ones(4), textures={"diffuse": texture_path or ""},
                   texture_paths={"diffuse": texture_path} if texture_path else {})
    mesh = Mesh("quad", pos, np.array([[0, 1, 2], [0, 2, 3]]), normals=np.tile([0, 0, 1.0], (4, 1)), uvs=uvs, material=0)
    return Scene([Node("quad", -1, mesh=0)], [mesh], [], [], [mat], name="quad", source_format="code")
