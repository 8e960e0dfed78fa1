"""MD5 structures (``parse``) -> ``Scene``.

Quaternions: Doom 3 completes a stored ``(x, y, z)`` with ``w = +sqrt(1 - x² - y² - z²)``
but applies the transposed matrix, so in standard (glTF) terms the rotation is
``(x, y, z, -sqrt(max(0, 1 - x² - y² - z²)))`` (Assimp's convention, assimp PR #640).

Nodes: node 0 is ``<MD5_Root>``, the Z-up to +Y-up turn (rotation -90 degrees about
X, ``(x, y, z) -> (x, z, -y)``, exactly Assimp's root matrix) times the ``scale``
option; the joints follow in file order below it, parent-relative (the md5mesh
stores them in object space); then one node per mesh.  Meshes keep object-space
(Z-up) bind positions; the skin's inverse binds are the inverses of the object-space
joint matrices, so skinned vertices come out +Y up through the root node.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from animkit.errors import LossyConversionWarning, SourcePath
from animkit.io.md5.parse import (
    COMPONENT_BITS,
    MAX_SLOTS_BASE,
    SLOTS_PER_RECORD,
    MD5AnimFile,
    MD5Mesh,
    MD5MeshFile,
)
from animkit.io.numtext import COMPILED
from animkit.io.paths import Listings, resolve_inside
from animkit.io.report import MD5Anim
from animkit.scene.model import Animation, Channel, ChannelPath, Material, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import compose, norm, quat_conjugate, quat_from_axis_angle, quat_mul, quat_rotate

try:  # the compiled key blocks, built with the package when a C compiler is there
    from animkit.io import _numtext
except ImportError:  # pragma: no cover - depends on the build
    _numtext = None  # type: ignore[assignment]  # not built: NumPy computes them

TRACKS_COMPILED = COMPILED and _numtext is not None and hasattr(_numtext, "md5_tracks")
"""Whether ``key_blocks`` runs the compiled ``_numtext.md5_tracks`` (ANIMKIT_NO_NATIVE unset)."""
SKIN_COMPILED = TRACKS_COMPILED and hasattr(_numtext, "md5_skin")
"""Whether ``skin_group`` runs the compiled ``_numtext.md5_skin``."""
JOINTS_COMPILED = TRACKS_COMPILED and hasattr(_numtext, "md5_joints")
"""Whether ``mesh_joints`` runs the compiled ``_numtext.md5_joints``."""
ROOT_NAME = "<MD5_Root>"
Z_UP_TO_Y_UP = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), -np.pi / 2)
IMAGE_EXTENSIONS = (".tga", ".png", ".jpg", ".jpeg", ".dds", ".bmp")
KEYED: tuple[tuple[ChannelPath, int, int], ...] = (("translation", 0, 7), ("rotation", 3, 56))
"""Each joint's channels: path, first of its 3 components in a frame row, the joint flags' bits for them."""
# Assimp's guesses for a shader without an extension: <shader>_d (diffuse), _local (normal), _s, _h
TEXTURE_SUFFIXES = (("diffuse", "_d"), ("normal", "_local"), ("specular", "_s"), ("height", "_h"))


def complete_quat(xyz: np.ndarray) -> np.ndarray:
    """(..., 3) stored x, y, z -> (..., 4) xyzw unit quaternions in standard terms (w <= 0)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    w = -np.sqrt(np.maximum(0.0, 1.0 - np.sum(xyz * xyz, axis=-1, keepdims=True)))
    q = np.concatenate([xyz, w], axis=-1)
    unit: np.ndarray = q / norm(q, axis=-1, keepdims=True)  # np.linalg.norm's values, without its wrapper
    return unit


def root_node(scale: float) -> Node:
    return Node(ROOT_NAME, -1, rotation=Z_UP_TO_Y_UP, scale=np.full(3, float(scale)),
                extras={"kind": "md5_root", "axes": "z_up_to_y_up"})


def joint_nodes(names: list[str], parents: np.ndarray, pos: np.ndarray, quat: np.ndarray, first: int) -> list[Node]:
    """Nodes of joints given parent-relative (pos, quat); joint i becomes node ``first + i``, roots hang from node 0.
    Each node's transform is a row of one block (``Node.from_blocks``: no per-node conversion)."""
    count = len(names)
    return Node.from_blocks(names, np.where(parents < 0, 0, parents + first).tolist(),
                            np.ascontiguousarray(pos, np.float64).reshape(count, 3),
                            np.ascontiguousarray(quat, np.float64).reshape(count, 4), np.ones((count, 3)),
                            [{"kind": "md5_joint"} for _ in range(count)])


def relative_joints(pos: np.ndarray, quat: np.ndarray, parents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Object-space joints -> parent-relative: q_rel = conj(q_p) q, t_rel = conj(q_p) (t - t_p)."""
    p = np.maximum(parents, 0)
    root = (parents < 0)[:, None]
    qp = quat_conjugate(quat[p])
    rel_q = np.where(root, quat, quat_mul(qp, quat))
    rel_t = np.where(root, pos, quat_rotate(qp, pos - pos[p]))
    return rel_t, rel_q


def skin_arrays(mesh: MD5Mesh, pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bind positions (V, 3) float64 = sum of bias x (joint position + joint rotation applied to the offset),
    joints (V, K) and normalised weights (V, K), K the largest weight count of a vertex."""
    k = int(mesh.weight_count.max(initial=1))
    slot = np.arange(k)[None, :]
    used = slot < mesh.weight_count[:, None]
    index = np.where(used, mesh.weight_start[:, None] + slot, 0)
    joint = mesh.weight_joint[index]
    bias = np.where(used, mesh.weight_bias[index], 0.0)
    wj = mesh.weight_joint  # each weight's point once (W rows, not V x K), then gathered: the same numbers
    points = (pos[wj] + quat_rotate(quat[wj], mesh.weight_pos))[index]
    positions = np.einsum("vk,vkc->vc", bias, points)
    total = bias.sum(axis=1, keepdims=True)
    weights = bias / np.where(total > 0, total, 1.0)
    zero = total[:, 0] <= 0  # all biases 0: equal shares (every vertex has at least one weight)
    weights[zero] = used[zero] / used[zero].sum(axis=1, keepdims=True)
    return positions, np.where(used, joint, 0), weights


def skinned_meshes(meshes: list[MD5Mesh], pos: np.ndarray,
                   quat: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(positions, indices, normals, joints, weights) of each mesh, as ``skin_arrays``, ``vertex_normals`` and
    the reversed triangles give them, computed for all meshes at once (``skin_group``: one pass a file, not a mesh).

    Every vertex gets the largest weight count K of all; each mesh keeps its own first K columns (the others are
    0).  When K x all vertices would exceed the influence slots ``parse.MAX_SLOTS_BASE`` allows for the records
    (one mesh with many weights a vertex beside big meshes with few), each mesh is done alone."""
    verts = [m.weight_count.shape[0] for m in meshes]
    ks = [int(m.weight_count.max(initial=1)) for m in meshes]
    total = sum(verts)
    alone = len(meshes) < 2 or total * max(ks) > MAX_SLOTS_BASE + SLOTS_PER_RECORD * (
        total + sum(m.weight_bias.shape[0] for m in meshes))
    out = []
    for group in ([[m] for m in meshes] if alone else [meshes]):
        positions, indices, normals, joints, w = skin_group(group, pos, quat)
        v0 = t0 = 0
        for m in group:
            v1, t1, k = v0 + m.weight_count.shape[0], t0 + m.tris.shape[0], int(m.weight_count.max(initial=1))
            out.append((positions[v0:v1], indices[t0:t1], normals[v0:v1], joints[v0:v1, :k], w[v0:v1, :k]))
            v0, t0 = v1, t1
    return out


def skin_group(meshes: list[MD5Mesh], pos: np.ndarray,
               quat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(positions, indices, normals, joints, weights) of ``meshes`` end to end, K influence slots a vertex (the
    largest weight count): their records concatenated (weight ranges shifted by the weights before, triangle
    corners reversed) through ``skin_arrays`` and ``vertex_normals``, the reference, or the compiled ``md5_skin``
    in one pass (to the bit the same values); indices stay each mesh's own."""
    if SKIN_COMPILED:
        count, tris = sum(m.weight_count.shape[0] for m in meshes), sum(m.tris.shape[0] for m in meshes)
        k = max(int(m.weight_count.max(initial=1)) for m in meshes)
        out = (np.empty((count, 3)), np.empty((count, 3)), np.empty((count, k), np.int64), np.empty((count, k)),
               np.empty((tris, 3), np.int64))
        if _numtext.md5_skin([(m.weight_start, m.weight_count, m.tris, m.weight_joint, m.weight_bias, m.weight_pos)
                              for m in meshes], np.ascontiguousarray(pos, np.float64),
                             np.ascontiguousarray(quat, np.float64), *out):
            positions, normals, joints, weights, indices = out
            return positions, indices, normals, joints, weights
    verts = np.array([m.weight_count.shape[0] for m in meshes], np.int64)
    first_weight = np.cumsum([0] + [m.weight_bias.shape[0] for m in meshes])[:-1]
    first_vert = np.concatenate([[0], np.cumsum(verts)[:-1]])
    reversed_tris = [m.tris[:, [0, 2, 1]] for m in meshes]
    whole = MD5Mesh("", np.zeros((0, 2)),
                    np.concatenate([m.weight_start for m in meshes]) + np.repeat(first_weight, verts),
                    np.concatenate([m.weight_count for m in meshes]),
                    np.concatenate([t + v0 for t, v0 in zip(reversed_tris, first_vert.tolist(), strict=True)]),
                    np.concatenate([m.weight_joint for m in meshes]), np.concatenate([m.weight_bias for m in meshes]),
                    np.concatenate([m.weight_pos for m in meshes]))
    positions, joints, weights = skin_arrays(whole, pos, quat)
    return positions, np.concatenate(reversed_tris), vertex_normals(positions, whole.tris), joints, weights


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(V, 3) area-weighted unit normals (+Z where a vertex has no area around it)."""
    from animkit.ops.normals import face_normals  # lazy: loading a file does not load the runtime
    fn = np.repeat(face_normals(positions, indices), 3, axis=0)
    corner = indices.reshape(-1)
    out = np.stack([np.bincount(corner, fn[:, c], positions.shape[0]) for c in range(3)], axis=1)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.where(length > 1e-30, out / np.where(length > 1e-30, length, 1.0), [0.0, 0.0, 1.0])


def shader_material(shader: str, folder: Path | None, listings: Listings | None = None) -> Material:
    """A material named after the shader; texture files looked for inside ``folder`` only.

    The shader is tried as an image path (as given, then with each image extension); a
    shader without an extension is also tried with Assimp's suffixes (``_d`` diffuse,
    ``_local`` normal, ``_s`` specular, ``_h`` height).  Doom 3 ``.mtr`` material scripts
    are not read.  ``listings``: the folder listings of one load (read once for all its shaders).
    """
    mat = Material(shader, extras={"md5_shader": shader})
    if not shader:
        return mat
    mat.textures["diffuse"] = shader
    if folder is None:
        return mat
    found = resolve_inside(folder, shader, IMAGE_EXTENSIONS, listings=listings)
    if found is not None:
        mat.texture_paths["diffuse"] = str(found)
    if "." in shader.replace("\\", "/").rpartition("/")[2]:
        return mat  # a file name: no guessing (Assimp guesses only for names without an extension)
    for slot, suffix in TEXTURE_SUFFIXES:
        found = resolve_inside(folder, shader + suffix, IMAGE_EXTENSIONS, listings=listings)
        if found is not None:
            mat.texture_paths.setdefault(slot, str(found))
            mat.textures.setdefault(slot, found.name)
    return mat


def convert_mesh(mesh: MD5Mesh, index: int, material: int | None,
                 geometry: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> Mesh:
    """One md5 mesh: object-space bind positions, computed normals, skin joints/weights (``geometry``, from
    ``skinned_meshes``), uvs as written, triangles reversed (Doom 3 fronts are clockwise)."""
    positions, indices, normals, joints, weights = geometry
    return Mesh(mesh.shader or f"mesh{index}", positions, indices, normals=normals,
                uvs=mesh.uvs, joints=joints, weights=weights, material=material,
                extras={"md5_shader": mesh.shader, "md5_weights": int(mesh.weight_bias.shape[0])})


def mesh_joints(md5: MD5MeshFile) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The joints' completed rotations (J, 4), parent-relative translations (J, 3) and rotations (J, 4), and
    object-space bind matrices (J, 4, 4): ``complete_quat``, ``relative_joints`` and ``compose``, the reference, or
    the compiled ``md5_joints`` in one pass (to the bit the same values)."""
    if JOINTS_COMPILED:
        count = md5.joint_parents.shape[0]
        out = (np.empty((count, 4)), np.empty((count, 3)), np.empty((count, 4)), np.empty((count, 4, 4)))
        if _numtext.md5_joints(np.ascontiguousarray(md5.joint_pos, np.float64),
                               np.ascontiguousarray(md5.joint_orient, np.float64),
                               np.ascontiguousarray(md5.joint_parents, np.int64), *out):
            return out
    quat = complete_quat(md5.joint_orient)
    rel_t, rel_q = relative_joints(md5.joint_pos, quat, md5.joint_parents)
    return quat, rel_t, rel_q, compose(md5.joint_pos, quat, np.ones_like(md5.joint_pos))


def mesh_scene(md5: MD5MeshFile, folder: Path | None, scale: float = 1.0) -> Scene:
    """The bind-pose scene of an .md5mesh (no animation)."""
    quat, rel_t, rel_q, bind = mesh_joints(md5)
    nodes = [root_node(scale), *joint_nodes(md5.joint_names, md5.joint_parents, rel_t, rel_q, 1)]
    skin = Skin(np.arange(1, len(md5.joint_names) + 1), np.linalg.inv(bind), name="md5_skeleton", skeleton=0)
    materials: list[Material] = []
    by_shader: dict[str, int] = {}
    meshes = []
    listings = Listings()  # (its roots resolved by real_path: one realpath(3) where compiled)
    for i, (m, geometry) in enumerate(zip(md5.meshes, skinned_meshes(md5.meshes, md5.joint_pos, quat), strict=True)):
        if m.shader not in by_shader:
            by_shader[m.shader] = len(materials)
            materials.append(shader_material(m.shader, folder, listings))
        meshes.append(convert_mesh(m, i, by_shader[m.shader], geometry))
        nodes.append(Node(meshes[-1].name, 0, mesh=i, skin=0, extras={"kind": "md5_mesh"}))
    return Scene(nodes, meshes, [skin], [], materials, source_format="md5")


def frame_components(anim: MD5AnimFile, joints: np.ndarray | None = None) -> np.ndarray:
    """(F, J, 6) tx ty tz qx qy qz of ``joints`` (default every joint) in every frame: the base frame with the
    animated components (read in the order Tx Ty Tz Qx Qy Qz, skipping clear flag bits) put in."""
    joints = np.arange(anim.flags.shape[0]) if joints is None else joints
    base = np.concatenate([anim.base_pos, anim.base_orient], axis=1)[joints]
    bits = (anim.flags[joints, None] & COMPONENT_BITS[None, :]) != 0
    column = anim.starts[joints, None] + np.cumsum(bits, axis=1) - 1
    column = np.where(bits, column, -1)
    out = np.broadcast_to(base, (anim.frames.shape[0], *base.shape)).copy()
    j, c = np.nonzero(bits)
    out[:, j, c] = anim.frames[:, column[j, c]]
    return out


def key_blocks(anim: MD5AnimFile, animated: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The clip's key blocks, converted once (float32, as samplers store them; each sampler is a view of one
    joint's rows): (A, F, 3) translations and (A, F, 4) rotations of the ``animated`` joints in every frame, (J, 4)
    rotations of the base frame.  The compiled ``md5_tracks`` computes them in one pass, to the bit what
    ``frame_components`` and ``complete_quat`` give (the reference, and the path where it is not built)."""
    frames = anim.frames.shape[0]
    if TRACKS_COMPILED:
        moving_t = np.empty((animated.shape[0], frames, 3), np.float32)
        moving_r = np.empty((animated.shape[0], frames, 4), np.float32)
        still = np.empty((base.shape[0], 4))
        if _numtext.md5_tracks(np.ascontiguousarray(anim.flags, np.int64), np.ascontiguousarray(anim.starts, np.int64),
                               base, np.ascontiguousarray(anim.frames, np.float64), frames, moving_t, moving_r, still):
            return moving_t, moving_r, still.astype(np.float32)
    comps = frame_components(anim, animated)
    return (np.ascontiguousarray(comps[:, :, 0:3].transpose(1, 0, 2), np.float32),
            np.ascontiguousarray(complete_quat(comps[:, :, 3:6]).transpose(1, 0, 2), np.float32),
            np.ascontiguousarray(complete_quat(base[:, 3:6]), np.float32))


def animation(anim: MD5AnimFile, node_of_joint: np.ndarray, name: str) -> Animation:
    """One clip: per joint a translation and a rotation sampler (F keys where animated, else one key
    of the base frame), LINEAR (lerp / slerp, as Doom 3 blends), key k at k / frameRate seconds."""
    # only the animated joints get F keys: (F, J, 6) for all of them would grow as frames x joints, not as the file
    animated = np.flatnonzero(anim.flags != 0)
    row = np.full(anim.flags.shape[0], -1)
    row[animated] = np.arange(animated.shape[0])
    base = np.concatenate([anim.base_pos, anim.base_orient], axis=1)
    frames = anim.frames.shape[0]
    times = np.arange(frames, dtype=np.float64) / anim.frame_rate
    moving_t, moving_r, still_r = key_blocks(anim, animated, base)
    still_t = np.ascontiguousarray(base[:, 0:3], np.float32)
    one = times[:1]
    # each sampler's keys a view of one row of its block (the rows listed once: no NumPy indexing a sampler)
    (_, _, mask_t), (_, _, mask_r) = KEYED
    blocks = ((list(moving_t), list(still_t.reshape(-1, 1, 3)), mask_t),
              (list(moving_r), list(still_r.reshape(-1, 1, 4)), mask_r))
    key_times: list[np.ndarray] = []
    key_values: list[np.ndarray] = []
    for j, (flags, r) in enumerate(zip(anim.flags.tolist(), row.tolist(), strict=True)):
        for moving, still, mask in blocks:
            key_times.append(times if flags & mask else one)
            key_values.append(moving[r] if flags & mask else still[j])
    samplers = Sampler.from_blocks(key_times, key_values, "LINEAR")
    paths: list[ChannelPath] = [path for path, _, _ in KEYED]
    channels = Channel.many(list(range(len(samplers))), [n for n in node_of_joint.tolist() for _ in KEYED],
                            paths * len(node_of_joint))
    extras = {"fps": float(anim.frame_rate), "num_frames": int(frames), "md5_bounds": anim.bounds,
              "loop": "Doom 3 loops over frames 0..F-2: the last frame repeats the first"}
    return Animation(name, samplers, channels, extras)


def match_joints(scene: Scene, anim: MD5AnimFile) -> np.ndarray | str:
    """Node index of each anim joint, or the reason the anim does not fit this skeleton."""
    joints = {n.name: i for i, n in enumerate(scene.nodes) if n.extras.get("kind") == "md5_joint"}
    if len(anim.joint_names) != len(joints):
        return f"it has {len(anim.joint_names)} joints, the mesh {len(joints)}"
    out = []
    for name, parent in zip(anim.joint_names, anim.parents.tolist(), strict=True):
        if name not in joints:
            return f"its joint {name!r} is not in the mesh"
        node = joints[name]
        want = 0 if parent < 0 else joints.get(anim.joint_names[parent], -2)
        if scene.nodes[node].parent != want:
            return f"its joint {name!r} has another parent than in the mesh"
        out.append(node)
    return np.array(out, dtype=np.int64)


def anim_scene(anim: MD5AnimFile, name: str, scale: float = 1.0) -> Scene:
    """An .md5anim alone: the skeleton at its base frame and the clip (no mesh)."""
    quat = complete_quat(anim.base_orient)
    nodes = [root_node(scale), *joint_nodes(anim.joint_names, anim.parents, anim.base_pos, quat, 1)]
    clip = animation(anim, np.arange(1, len(nodes)), name)
    return Scene(nodes, animations=[clip], name=name, source_format="md5")


def add_animations(scene: Scene, anims: list[tuple[str, MD5AnimFile]], path: SourcePath) -> list[MD5Anim]:
    """Append one clip per anim that fits the skeleton; the others are skipped with a warning."""
    report = []
    for name, anim in anims:
        nodes = match_joints(scene, anim)
        entry = MD5Anim(name, int(anim.frames.shape[0]), anim.frame_rate, int(anim.frames.shape[1]))
        if isinstance(nodes, str):
            warnings.warn(f"{path}: {name}.md5anim skipped: {nodes}", LossyConversionWarning, stacklevel=3)
            entry.skipped = nodes
        else:
            scene.animations.append(animation(anim, nodes, name))
        report.append(entry)
    return report
