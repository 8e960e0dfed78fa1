"""``XFile`` (the file's own terms) -> ``Scene`` (animkit's glTF-shaped terms).

Coordinates: D3D is left-handed with row vectors.  Exactly as assimp's
MakeLeftHanded + FlipWindingOrder steps do, every point gets z -> -z, every
matrix M (row-major, row vectors) becomes ``S @ M.T @ S`` with
``S = diag(1, 1, -1, 1)`` (a column-vector matrix of the mirrored space), and
each triangle's winding is reversed.  A rotation key stored ``(w, x, y, z)``
is the conjugate in column-vector terms, mirrored: xyzw ``(x, y, -z, w)``
(normalised).  Position keys get z -> -z, scale keys stay.  Texture v stays
as stored (D3D and glTF both put v = 0 at the image top; assimp stores 1 - v).

Meshes: polygons are fan-triangulated; one ``Mesh`` per material used (as
assimp splits), vertices made unique per (position, normal) corner.  A frame
with one such part holds it; a frame with more gets child nodes
(``extras["kind"] == "x_mesh_part"``).  Skinning: per-bone SkinWeights become
per-vertex (V, K) joints / weights, K the largest influence count (at most
``MAX_INFLUENCES``), heaviest first; offset matrices become ``Skin.inverse_bind``.  A vertex without weights follows its
mesh's frame: the skin gets that frame as an extra joint with an identity
inverse bind (the vertices are in that frame's space, so skinning reduces to
the rigid transform).  A bone without a frame (exporter bugs) gets a root node
placed at its bind pose (``x_missing_bone``).  Weights whose sum differs from
1 by more than 1e-3 are rescaled (warned).

Time: seconds = ticks / AnimTicksPerSecond.  Without AnimTicksPerSecond the
rate is ``DEFAULT_TICKS_PER_SECOND`` = 4800 (D3DX's rate, 3ds Max's internal
tick; community-reported as D3DX's default, not documented by Microsoft),
with a LossyConversionWarning, unless the ``ticks_per_second`` load option
gives the rate.  Each AnimationSet uses the last AnimTicksPerSecond before it
(else the file's first one).  Names resolve to the first frame of that name.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import FormatError, LossyConversionWarning, SourcePath
from animkit.io.paths import resolve_inside
from animkit.io.registry import nonfinite_error
from animkit.io.report import XReport
from animkit.io.x import tokens as tk
from animkit.io.x.keys import cut
from animkit.io.x.parser import XAnimation, XAnimationSet, XFile, XFrame, XKeys, XMaterial, XMesh
from animkit.scene.model import Animation, Channel, ChannelPath, Material, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import compose, decompose, quat_normalize
from animkit.scene.validate import finite_arrays, nonfinite

try:
    from animkit.io.x import _xtext
except ImportError:  # pragma: no cover - not built: the NumPy path runs
    _xtext = None  # type: ignore[assignment]

DEFAULT_TICKS_PER_SECOND = 4800.0
FRAMES_HINT_SECONDS = 0.1
"""At 4800 ticks/s a clip shorter than this (480 ticks) was almost surely keyed in frames (warned so)."""
MAX_INFLUENCES = 64
"""More influences per vertex than this (only seen in broken files) keep the largest ones."""
MIRROR = np.diag([1.0, 1.0, -1.0, 1.0])
_Z = np.array([1.0, 1.0, -1.0])
_FLIP_Z_QUAT = np.array([1.0, 1.0, -1.0, 1.0])
_XYZW = np.array([1, 2, 3, 0])


def to_rh_matrix(m: np.ndarray) -> np.ndarray:
    """(..., 4, 4) file matrices (row vectors, left-handed) -> column-vector right-handed."""
    return MIRROR @ np.swapaxes(np.asarray(m, dtype=np.float64), -1, -2) @ MIRROR


def to_rh_quat(wxyz: np.ndarray) -> np.ndarray:
    """(K, 4) stored (w, x, y, z) rotation keys -> (K, 4) xyzw unit quaternions, right-handed."""
    q = np.asarray(wxyz, dtype=np.float64).take(_XYZW, axis=1) * _FLIP_Z_QUAT
    big = np.abs(q).max(axis=1, keepdims=True, initial=0.0)
    return quat_normalize(q / np.where(big > 0, big, 1.0))  # pre-scaled: no overflow in the norm


def _warn(path: SourcePath, what: str) -> None:
    warnings.warn(f"{path}: {what}" if path else what, LossyConversionWarning, stacklevel=4)


def frame_nodes(frames: list[XFrame], path: SourcePath) -> list[Node]:
    """Nodes of all frames: T @ R @ S of the right-handed frame matrices, decomposed in one batch."""
    matrices = np.array([np.eye(4) if f.matrix is None else f.matrix for f in frames]).reshape(-1, 4, 4)
    m = to_rh_matrix(matrices)
    t, r, s = decompose(m)
    error = np.abs(compose(t, r, s) - m).max(axis=(1, 2), initial=0.0)
    scale = np.maximum(1.0, np.abs(m).max(axis=(1, 2), initial=0.0))
    for i in np.flatnonzero(~(error <= 1e-4 * scale)).tolist():
        _warn(path, f"frame {frames[i].name!r}: the transform has shear, which T @ R @ S cannot hold; it was dropped")
    return Node.from_blocks([f.name for f in frames], [f.parent for f in frames], t, r, s,
                            [{"x_template": "Frame"} for _ in frames])


# -- materials ---------------------------------------------------------------------------------


def convert_material(xm: XMaterial, folder: Path | None) -> Material:
    """Material with its texture name as written (double backslashes collapsed) and resolved path."""
    mat = Material(xm.name, base_color=np.clip(xm.color, 0.0, 1.0), specular=xm.specular.copy(),
                   emissive=xm.emissive.copy(), shininess=xm.power)
    if xm.textures:
        name = xm.textures[0].replace("\\\\", "\\")
        mat.textures["diffuse"] = name
        found = resolve_inside(folder, name) if folder is not None else None
        if found is not None:
            mat.texture_paths["diffuse"] = str(found)
        if len(xm.textures) > 1:
            mat.extras["x_textures"] = list(xm.textures)
    return mat


class _Materials:
    """Scene materials in first-use order; references resolved by name to top-level materials."""

    def __init__(self, xf: XFile, folder: Path | None, path: SourcePath) -> None:
        self.folder, self.path = folder, path
        self.materials: list[Material] = []
        self.by_name: dict[str, int] = {}
        self.ids: dict[int, int] = {}
        for xm in xf.materials:
            self.by_name.setdefault(xm.name, self.index(xm))

    def index(self, xm: XMaterial | str) -> int:
        if isinstance(xm, str):
            if xm not in self.by_name:
                _warn(self.path, f"material {xm!r} is referenced but not defined; a default one is used")
                self.materials.append(Material(xm))
                self.by_name[xm] = len(self.materials) - 1
            return self.by_name[xm]
        if id(xm) not in self.ids:
            self.materials.append(convert_material(xm, self.folder))
            self.ids[id(xm)] = len(self.materials) - 1
        return self.ids[id(xm)]


# -- meshes ------------------------------------------------------------------------------------


def triangulate(sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangles of polygons packed back to back.

    sizes : (F,) corners per polygon.  Returns (T, 3) corner indices into the
    packed corner list, winding reversed (left- to right-handed), and (T,)
    the polygon of each triangle.  Polygons with fewer than 3 corners give none.
    """
    sizes = np.asarray(sizes, dtype=np.int64)
    if sizes.shape[0] and not (sizes != 3).any():  # triangles only (the usual mesh): the same, without the fan
        c0 = np.arange(0, 3 * sizes.shape[0], 3, dtype=np.int64)
        return np.stack([c0, c0 + 2, c0 + 1], axis=1), np.arange(sizes.shape[0])
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    ntri = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(sizes.shape[0]), ntri)
    j = np.arange(face.shape[0]) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
    c0 = first[face]
    return np.stack([c0, c0 + j + 1, c0 + j], axis=1), face


def unique_corners(vertex: np.ndarray, normal: np.ndarray | None, nv: int, nn: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(vertex * nn + normal, return_inverse=True)`` (just ``vertex`` without normals), sort-free.

    vertex (C,) in 0..nv-1, normal (C,) in 0..nn-1.  When each vertex always
    comes with the same normal (the usual case) the unique keys are the used
    vertices in order: a mark and a running count over nv instead of a sort.
    """
    same = normal is not None and np.array_equal(vertex, normal)  # each corner's normal is its vertex's (usual)
    if normal is not None and not same:
        paired = np.full(nv, -1, np.int64)
        paired[vertex] = normal
        if not np.array_equal(paired[vertex], normal):
            return np.unique(vertex * nn + normal, return_inverse=True)
    used = np.zeros(nv, bool)
    used[vertex] = True
    verts = np.flatnonzero(used)
    inverse = (np.cumsum(used) - 1)[vertex]
    return (verts if normal is None else verts * nn + (verts if same else paired[verts])), inverse


def build_parts(xm: XMesh, path: SourcePath) -> list[tuple[Mesh, int, np.ndarray]]:
    """One Mesh per material used: (mesh, material slot of the XMesh, (V,) source vertex per vertex)."""
    if np.any(xm.face_sizes < 3):
        _warn(path, f"mesh {xm.name!r}: {int(np.sum(xm.face_sizes < 3))} faces with fewer than 3 corners dropped")
    tris, face = triangulate(xm.face_sizes)
    slots = xm.face_materials[face] if xm.face_materials is not None else np.zeros(face.shape[0], np.int64)
    normals, normal_faces = xm.normals, xm.normal_face_indices  # MeshNormals gives both (templates.py)
    nn = 0 if normals is None else normals.shape[0]
    parts = []
    few = slots.shape[0] < 64 or slots.max() > 65535  # np.unique's values, without its first-call import of np.ma
    used = sorted(set(slots.tolist())) if few else np.flatnonzero(np.bincount(slots)).tolist()
    for slot in used:
        corners = tris.reshape(-1) if len(used) == 1 else tris[slots == slot].reshape(-1)
        paired = normal_faces[corners] if normal_faces is not None and nn else None
        unique, inverse = unique_corners(xm.face_indices[corners], paired, xm.positions.shape[0], nn)
        src = unique // nn if nn else unique
        mesh = Mesh(
            name=xm.name,
            positions=xm.positions.take(src, axis=0) * _Z,  # take: xm.positions[src], in a tighter loop
            indices=inverse.reshape(-1, 3),
            normals=None if normals is None or not nn else normals.take(unique % nn, axis=0) * _Z,
            uvs=xm.uvs[0].take(src, axis=0) if xm.uvs else None,
            colors=None if xm.colors is None else xm.colors.take(src, axis=0),
            extras={"x_mesh": xm.name, "x_polygons": int(np.sum(xm.face_sizes >= 3))},
        )
        if len(xm.uvs) > 1:
            mesh.extras["x_uv_sets"] = [u[src] for u in xm.uvs[1:]]
        parts.append((mesh, int(slot), src))
    return parts


def _weight_triples(xm: XMesh, bone_slot: np.ndarray,
                    repeats: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertex, joint, weight) of every positive weight of every bone; the last one per (vertex, bone) pair
    (``repeats=True``: every one, for a caller that finds repeated pairs itself)."""
    v = np.concatenate([b.vertices for b in xm.bones] + [np.zeros(0, np.int64)])
    j = np.repeat(bone_slot, [b.vertices.shape[0] for b in xm.bones]).astype(np.int64)
    w = np.concatenate([b.weights for b in xm.bones] + [np.zeros(0)])
    keep = w > 0
    v, j, w = v[keep], j[keep], w[keep]
    if repeats:
        return v, j, w
    nb = max(len(xm.bones), 1)
    _, last = np.unique((v * nb + j)[::-1], return_index=True)
    pick = np.sort(v.shape[0] - 1 - last)
    return v[pick], j[pick], w[pick]


def influences(xm: XMesh, bone_slot: np.ndarray, frame_slot: int, path: SourcePath,
               compiled: bool | None = None) -> tuple[np.ndarray, np.ndarray, bool]:
    """Per-vertex (V, K) joints and weights from per-bone SkinWeights.

    bone_slot : (B,) skin joint of each bone.  Weights <= 0 are dropped; a
    vertex listed twice by one bone keeps the last weight (as assimp).
    Vertices without weights get ``frame_slot`` with weight 1.  Influences
    are ordered heaviest first; beyond ``MAX_INFLUENCES`` the lightest are
    dropped (warned).  Returns joints, weights and whether ``frame_slot`` was used.
    ``compiled``: None places the weights with ``_xtext.influences`` when ``tokens.COMPILED``
    (one pass, no sort; it is given every triple and declines a repeated (vertex, bone) pair, so the
    sort that keeps the last of each runs only then), False by NumPy's sort (also where the C call declines).
    """
    nv = xm.positions.shape[0]
    native = tk.COMPILED if compiled is None else compiled
    v, j, w = _weight_triples(xm, bone_slot, repeats=native)
    counts = np.bincount(v, minlength=nv)
    k = max(int(counts.max(initial=0)), 1)
    placed = False
    if native and k <= MAX_INFLUENCES:
        joints, weights = np.zeros((nv, k), np.int64), np.zeros((nv, k))
        placed = _xtext.influences(v, j, w, joints, weights) == 1
    if native and not placed:  # the last weight of each repeated pair, as the NumPy path reads them
        v, j, w = _weight_triples(xm, bone_slot)
        counts = np.bincount(v, minlength=nv)
        k = max(int(counts.max(initial=0)), 1)
    lonely = counts == 0  # these get (frame_slot, 1) as their one influence, set below
    trimmed = counts > MAX_INFLUENCES
    if not placed:
        order = np.lexsort((-w, v))  # by vertex, heaviest influence first
        v, j, w = v[order], j[order], w[order]
        rank = np.arange(v.shape[0]) - (np.cumsum(counts) - counts)[v]
        if np.any(trimmed):
            _warn(path, f"mesh {xm.name!r}: vertices with up to {int(counts.max())} influences keep their "
                  f"{MAX_INFLUENCES} largest (rescaled to sum 1)")
            keep = rank < MAX_INFLUENCES
            v, j, w, rank = v[keep], j[keep], w[keep], rank[keep]
            k = MAX_INFLUENCES
        joints, weights = np.zeros((nv, k), np.int64), np.zeros((nv, k))
        joints[v, rank] = j
        weights[v, rank] = w
    joints[lonely, 0] = frame_slot
    weights[lonely, 0] = 1.0
    total = weights.sum(axis=1)
    off = np.abs(total - 1.0) > 1e-3
    if np.any(off & ~trimmed):
        _warn(path, f"mesh {xm.name!r}: {int(off.sum())} vertices have skin weights not summing to 1; rescaled")
    weights[off] /= total[off, None]
    return joints, weights, bool(lonely.any())


class _Builder:
    """Scene under construction: nodes by frame index, extra nodes appended after the frames."""

    def __init__(self, xf: XFile, folder: Path | None, path: SourcePath) -> None:
        self.xf, self.path = xf, path
        self.scene = Scene(source_format="x")
        self.scene.nodes = frame_nodes(xf.frames, path)
        self.node_by_name: dict[str, int] = {}
        for i, f in enumerate(xf.frames):
            self.node_by_name.setdefault(f.name, i)
        self.materials = _Materials(xf, folder, path)
        self.parts: dict[int, list[tuple[int, int, np.ndarray]]] = {}
        self.missing: dict[str, int] = {}

    def add_node(self, node: Node) -> int:
        self.scene.nodes.append(node)
        return len(self.scene.nodes) - 1

    def mesh_parts(self, xm: XMesh) -> list[tuple[int, int, np.ndarray]]:
        """Scene mesh indices of an XMesh's parts (built once; instances share them)."""
        if id(xm) not in self.parts:
            built = []
            for mesh, slot, src in build_parts(xm, self.path):
                if slot < len(xm.materials):
                    mesh.material = self.materials.index(xm.materials[slot])
                elif xm.face_materials is not None:
                    _warn(self.path, f"mesh {xm.name!r}: faces use material {slot}, which the list does not hold")
                self.scene.meshes.append(mesh)
                built.append((len(self.scene.meshes) - 1, slot, src))
            self.parts[id(xm)] = built
        return self.parts[id(xm)]

    def bone_node(self, name: str, offset_rh: np.ndarray) -> int:
        """The node of a bone; a bone naming no frame gets a root node at its bind pose."""
        if name in self.node_by_name:
            return self.node_by_name[name]
        if name not in self.missing:
            _warn(self.path, f"bone {name!r} has no frame; it stays at its bind pose")
            det = np.linalg.det(offset_rh)
            bind = np.linalg.inv(offset_rh) if np.isfinite(det) and abs(det) > 1e-12 else np.eye(4)
            t, r, s = decompose(bind)
            node = Node(name, translation=t, rotation=r, scale=s, extras={"kind": "x_missing_bone"})
            self.missing[name] = self.add_node(node)
        return self.missing[name]

    def skin(self, xm: XMesh, frame_node: int, parts: list[tuple[int, int, np.ndarray]]) -> int:
        """A Skin for one instance of a skinned mesh; sets joints / weights on its parts."""
        offsets = to_rh_matrix(np.array([b.offset for b in xm.bones]).reshape(-1, 4, 4))
        nodes = [self.bone_node(b.name, offsets[i]) for i, b in enumerate(xm.bones)]
        joints, weights, lonely = influences(xm, np.arange(len(nodes)), len(nodes), self.path)
        if lonely:
            nodes.append(frame_node)
            offsets = np.concatenate([offsets, np.eye(4)[None]])
        if len(nodes) > 65535:
            raise FormatError(f"mesh {xm.name!r} has {len(nodes)} bones; at most 65535 are supported", self.path)
        for mesh_index, _slot, src in parts:
            mesh = self.scene.meshes[mesh_index]
            mesh.set_influences(joints.take(src, axis=0), weights.take(src, axis=0))
        self.scene.skins.append(Skin(np.array(nodes), offsets, name=xm.name))
        return len(self.scene.skins) - 1

    def place(self, frame_node: int, meshes: list[XMesh]) -> None:
        """Attach meshes to a node: directly when there is one part, else one child node per part."""
        placed = [(xm, self.mesh_parts(xm)) for xm in meshes]
        total = sum(len(p) for _, p in placed)
        for xm, parts in placed:
            skin = self.skin(xm, frame_node, parts) if xm.bones else None
            for mesh_index, slot, _src in parts:
                target = frame_node
                if total > 1:
                    label = f"{xm.name}:{slot}" if len(parts) > 1 else xm.name
                    target = self.add_node(Node(label, parent=frame_node, extras={"kind": "x_mesh_part"}))
                self.scene.nodes[target].mesh = mesh_index
                self.scene.nodes[target].skin = skin

    def meshes(self) -> None:
        by_name = {m.name: m for m in reversed(self.xf.meshes) if m.name}
        used: set[int] = set()
        for i, frame in enumerate(self.xf.frames):
            found = list(frame.meshes)
            for ref in frame.mesh_refs:
                if ref in by_name:
                    found.append(by_name[ref])
                    used.add(id(by_name[ref]))
                elif ref not in self.node_by_name:
                    _warn(self.path, f"frame {frame.name!r} references {ref!r}, which is not a mesh")
            if found:
                self.place(i, found)
        for xm in self.xf.meshes:
            if id(xm) not in used:
                self.place(self.add_node(Node(xm.name, extras={"kind": "x_global_mesh"})), [xm])


# -- animations --------------------------------------------------------------------------------


def _sorted_keys(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Keys in time order, one per time (the last written wins); also whether anything changed."""
    if times.shape[0] < 2 or bool(np.all(times[1:] > times[:-1])):
        return times, values, False
    order = np.argsort(times, kind="stable")
    t, v = times[order], values[order]
    keep = np.append(np.diff(t) > 0, True)
    return t[keep], v[keep], True


def key_tracks(xa: XAnimation) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Tracks of one Animation: path -> (times in ticks, values), right-handed.

    Matrix keys (type 3 / 4) are decomposed into translation, rotation and
    scale; explicit rotation / scale / position keys take precedence over them.
    Explicit rotation keys stay as stored (w, x, y, z) under the path
    ``"rotation_wxyz"``: ``convert_animation`` converts them all in one step.
    """
    tracks: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    explicit: set[str] = set()
    for keys in xa.keys:
        if keys.key_type in (3, 4):
            t, r, s = decompose(to_rh_matrix(keys.values.reshape(-1, 4, 4)))
            for path, vals in (("translation", t), ("rotation", r), ("scale", s)):
                if path not in explicit and not (path == "rotation" and "rotation_wxyz" in explicit):
                    tracks[path] = (keys.times, vals)
            continue
        if keys.key_type == 0:
            path, vals = "rotation_wxyz", keys.values
            tracks.pop("rotation", None)
        elif keys.key_type == 1:
            path, vals = "scale", keys.values
        else:
            path, vals = "translation", keys.values * _Z
        if path in explicit:  # a second key list of the same type: merge
            vals = np.concatenate([tracks[path][1], vals])
            times = np.concatenate([tracks[path][0], keys.times])
        else:
            times = keys.times
        tracks[path] = (times, vals)
        explicit.add(path)
    return tracks


def set_rate(xs: XAnimationSet, ticks_per_second: float | None) -> float | None:
    """Ticks per second of an animation set: the file's, else the option, else None (the default applies)."""
    return float(xs.ticks_per_second or ticks_per_second or 0) or None


def warn_default_rate(anim: Animation, path: SourcePath) -> None:
    """The warning for a set timed at ``DEFAULT_TICKS_PER_SECOND``; a clip that lasts under
    ``FRAMES_HINT_SECONDS`` at that rate was almost surely keyed in frames, and it says so."""
    what = (f"animation set {anim.name!r}: no AnimTicksPerSecond; using {DEFAULT_TICKS_PER_SECOND:g} ticks per "
            "second (D3DX's rate)")
    if 0 < anim.duration < FRAMES_HINT_SECONDS:
        keys = anim.duration * DEFAULT_TICKS_PER_SECOND
        what += (f", at which it lasts {anim.duration * 1000:.3g} ms, so its {keys:g} ticks are almost surely frames: "
                 f"pass ticks_per_second=N (--ticks-per-second N on the command line); 30 makes it {keys / 30:.3g} s")
    else:
        what += "; pass ticks_per_second=N (--ticks-per-second N on the command line) to choose another"
    _warn(path, what)


_PATH_OF_CODE: tuple[ChannelPath, ...] = ("rotation", "scale", "translation", "translation", "rotation")
"""Channel path of each track code: 0 rotation keys as stored (w, x, y, z), 1 scale, 2 position keys as stored
(left-handed), 3 translation and 4 rotation (xyzw) already right-handed (from matrix keys or merged key lists)."""
_CODE_OF_PATH = {"rotation_wxyz": 0, "scale": 1, "translation": 3, "rotation": 4}


def _gather_tracks(xs: XAnimationSet, node_by_name: dict[str, int], anim: Animation,
                   notes: list[str]) -> tuple[list[int], list[int], list[np.ndarray], list[np.ndarray]]:
    """(node, track code, ticks, values) of every non-empty track of a set, in ``key_tracks`` order.

    The usual Animation (key lists of distinct types 0, 1, 2) is taken as
    stored, without a NumPy call: its values are converted for the whole set
    at once by ``convert_animation``.  Any other goes through ``key_tracks``.
    What is warned about is appended to ``notes``.
    """
    nodes: list[int] = []
    codes: list[int] = []
    ticks: list[np.ndarray] = []
    values: list[np.ndarray] = []
    usual: list[XKeys] = []  # the key lists taken as stored, in turn; flushed into the lists before any other
    for xa in xs.animations:
        node = node_by_name.get(xa.frame) if xa.frame is not None else None
        if node is None:
            notes.append(f"animation {xa.name!r} in set {xs.name!r} names no frame ({xa.frame!r}); skipped")
            continue
        types = [k.key_type for k in xa.keys]
        if max(types, default=0) <= 2 and len(set(types)) == len(types):
            kept = [k for k in xa.keys if k.times.shape[0]]
            usual += kept
            nodes += [node] * len(kept)
        else:
            _flush(usual, codes, ticks, values)
            for target, (t, v) in key_tracks(xa).items():
                if t.shape[0]:
                    nodes.append(node)
                    codes.append(_CODE_OF_PATH[target])
                    ticks.append(t)
                    values.append(v)
        if xa.open_closed is not None:
            anim.extras.setdefault("x_options", []).append(
                {"node": node, "open_closed": xa.open_closed, "position_quality": xa.position_quality})
    _flush(usual, codes, ticks, values)
    return nodes, codes, ticks, values


def _flush(keys: list[XKeys], codes: list[int], ticks: list[np.ndarray], values: list[np.ndarray]) -> None:
    """Append the (key type, times, values) of ``keys`` to the three lists, and empty ``keys``."""
    codes += [k.key_type for k in keys]
    ticks += [k.times for k in keys]
    values += [k.values for k in keys]
    keys.clear()


def _sort_tracks(ticks: list[np.ndarray], values: list[np.ndarray], lens: np.ndarray) -> list[int]:
    """Sort (in the lists) the keys of every track whose times do not rise (``_sorted_keys``); which ones were.

    One comparison over all tracks' times finds them; only those are touched.
    """
    every = np.concatenate(ticks)
    ends = np.cumsum(lens)
    falls = np.flatnonzero(~(every[1:] > every[:-1]))
    owner = np.searchsorted(ends, falls, side="right")
    falling = sorted(set(owner[falls + 1 < ends[owner]].tolist()))
    for i in falling:
        ticks[i], values[i], _ = _sorted_keys(ticks[i], values[i])
    return falling


def _converted(values: list[np.ndarray], codes: np.ndarray, lens: np.ndarray, picked: np.ndarray) -> np.ndarray:
    """The tracks ``picked`` (all of one width) stacked, right-handed, float32: one conversion per kind of track."""
    block = np.concatenate([values[i] for i in picked.tolist()])
    row_code = np.repeat(codes[picked], lens[picked])
    for code, convert in ((0, to_rh_quat), (2, lambda v: v * _Z)):
        rows = row_code == code
        if rows.all():
            block = convert(block)
        elif rows.any():
            block[rows] = convert(block[rows])
    return block.astype(np.float32)


def convert_animations(sets: list[XAnimationSet], node_by_name: dict[str, int], rates: list[float],
                       blocks: list[np.ndarray] | None = None) -> list[tuple[Animation, list[str]]]:
    """AnimationSets -> Animations (``rates[i]`` ticks per second for ``sets[i]``), each with what is to be
    warned about it (in order): a LINEAR sampler per animated path (slerp for rotations).

    All tracks of all sets are converted together: one concatenation of the
    times and one per value width, converted by kind of track, then cut into
    the samplers' views (``Sampler.from_blocks``); no NumPy call per track or per set.
    ``blocks``: a list that receives those arrays (every sampler's times and values are views of them).
    """
    done: list[tuple[Animation, list[str]]] = []
    nodes: list[int] = []
    code_list: list[int] = []
    ticks: list[np.ndarray] = []
    values: list[np.ndarray] = []
    first = [0]
    for xs, rate in zip(sets, rates, strict=True):
        anim = Animation(xs.name, extras={"ticks_per_second": rate})
        done.append((anim, []))
        n, c, t, v = _gather_tracks(xs, node_by_name, anim, done[-1][1])
        nodes += n
        code_list += c
        ticks += t
        values += v
        first.append(len(ticks))
    if not ticks:
        return done
    lens = np.fromiter(map(len, ticks), np.int64, len(ticks))
    reordered = _sort_tracks(ticks, values, lens)
    if reordered:
        lens = np.fromiter(map(len, ticks), np.int64, len(ticks))
        count = np.bincount(np.searchsorted(first, reordered, side="right") - 1, minlength=len(sets)).tolist()
        for xs, (_, notes), k in zip(sets, done, count, strict=True):
            if k:
                notes.append(f"animation set {xs.name!r}: {k} key lists were out of order or repeated a time; "
                             "sorted, last key per time kept")
    codes = np.array(code_list, np.int64)
    wide = (codes == 0) | (codes == 4)
    out: list[Any] = [None] * len(ticks)
    made = [] if blocks is None else blocks
    for picked in (np.flatnonzero(wide), np.flatnonzero(~wide)):
        if picked.shape[0]:
            made.append(_converted(values, codes, lens, picked))
            for i, piece in zip(picked.tolist(), cut(made[-1], lens[picked].tolist()), strict=True):
                out[i] = piece
    per_track = np.repeat(rates, np.diff(first))
    every = np.concatenate(ticks)
    made.append(every / (per_track[0] if len(sets) == 1 else np.repeat(per_track, lens)))
    seconds = cut(made[-1], lens.tolist())
    for (anim, _), a, b in zip(done, first[:-1], first[1:], strict=True):
        if a < b:
            anim.samplers = Sampler.from_blocks(seconds[a:b], out[a:b], "LINEAR")
            anim.channels = Channel.many(list(range(b - a)), nodes[a:b], [_PATH_OF_CODE[c] for c in code_list[a:b]])
    return done


def convert_animation(xs: XAnimationSet, node_by_name: dict[str, int], rate: float, path: SourcePath) -> Animation:
    """One AnimationSet -> Animation (``convert_animations`` of one set, its warnings given)."""
    [(anim, notes)] = convert_animations([xs], node_by_name, [rate])
    for note in notes:
        _warn(path, note)
    return anim


def info(xf: XFile, rates: list[float], path: SourcePath = None) -> XReport:
    """Format facts shown by ``animkit info`` (``scene.source``)."""
    return XReport(file="" if path is None else str(path), version=xf.version, encoding=xf.encoding,
                   float_bits=xf.float_bits, frames=len(xf.frames), template_declarations=xf.templates,
                   ticks_per_second=", ".join(f"{r:g}" for r in rates) if rates else "-",
                   changes=XReport.skipped(xf.skipped))


def to_scene(xf: XFile, path: str | os.PathLike[str] | None = None, ticks_per_second: float | None = None) -> Scene:
    """Convert a parsed .x file; texture names resolve inside ``path``'s folder only."""
    folder = Path(path).parent if path is not None else None
    b = _Builder(xf, folder, path)
    b.meshes()
    scene = b.scene
    scene.materials = b.materials.materials
    given = [set_rate(xs, ticks_per_second) for xs in xf.animation_sets]
    rates = [rate or DEFAULT_TICKS_PER_SECOND for rate in given]
    blocks: list[np.ndarray] = []
    converted = convert_animations(xf.animation_sets, b.node_by_name, rates, blocks)
    for rate, (anim, notes) in zip(given, converted, strict=True):
        for note in notes:  # each set's warnings in turn, as if converted one after the other
            _warn(path, note)
        scene.animations.append(anim)
        if rate is None:
            warn_default_rate(anim, path)
    scene.name = Path(path).stem if path is not None else ""
    scene.source = info(xf, rates, path)
    check_finite(scene, path, blocks)
    return scene


class NonFiniteData(FormatError):
    """``check_finite``'s error; ``read_x``'s caller adds the line or byte of the first such number."""


def check_finite(scene: Scene, path: SourcePath, key_blocks: list[np.ndarray] | None = None) -> None:
    """FormatError unless every transform, vertex, weight and key is a finite number.

    The other Scene invariants hold by construction (the tests run ``validate``
    on every corpus file and every fuzzed file that loads); non-finite numbers
    are the one thing the file's data can still bring in (NaN / inf in binary
    floats, overflowing text).  ``key_blocks``: the arrays every sampler's times
    and values are views of (``convert_animations``' ``blocks``), checked in their
    place when they are all finite (else each sampler's arrays are, as without them).
    """
    keys_checked = key_blocks is not None and finite_arrays(key_blocks)
    groups = {
        "node transforms": [a for n in scene.nodes for a in (n.translation, n.rotation, n.scale)],
        "vertices": [a for m in scene.meshes for a in (m.positions, m.normals, m.uvs, m.colors, m.weights)
                     if a is not None],
        "bone offset matrices": [s.inverse_bind for s in scene.skins],
        "animation keys": [] if keys_checked else [s.values for a in scene.animations for s in a.samplers],
    }
    for what, arrays in groups.items():
        if not finite_arrays(arrays):  # views of one block: one check of the block
            first = next(nonfinite(scene), "")  # the error path only: name the array
            raise NonFiniteData(f"the file's {what} hold numbers that are not finite ({first})", path)
    # the one array left of those the registry's check looks at (so that the format can say it checks):
    # key times, ticks over a rate, overflow only for a tiny ticks_per_second; its error is the registry's
    if not keys_checked and not finite_arrays([s.times for a in scene.animations for s in a.samplers]):
        bad = f"non-finite numbers: {next(nonfinite(scene), '')}"
        raise nonfinite_error(bad, Path(path)) if path is not None else FormatError(bad, path)
