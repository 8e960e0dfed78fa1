"""Hierarchical error of an approximated clip: virtual vertices through the whole chain.

An error in a hip rotation moves everything below the hip, so the error of a
reduced or quantised clip is measured where it shows, not per track: around
every node sit virtual vertices (its origin and the points at the *shell
distance* on its local X, Y and Z axes, ACL's rigid shell), carried into object
space by the node's world matrix, i.e. through every parent.  The error of a node
at a time is the largest distance between where its virtual vertices are with
the reference clip and with the approximation; the clip's error is the largest
over every node and every original sample time, with the 99th percentile of the
(time, node) errors beside it (ACL's figures).  ``mesh_error`` does the same on
the vertices of every mesh instance (linear blend skinned, or rigid on its node).

Defaults (ACL ``track_desc_transformf``: 3 cm shell, published errors near
0.05 cm on 1.7 m actors), scaled to the skeleton: shell distance = 3/170 of the
skeleton's size, error bound = 0.03 % of it.  ``skeleton_size`` is the largest
side of the bounding box of the node origins in the rest pose (the height of a
standing figure; the arm span of a T pose is about the same), in scene units.

World matrices come from ``PosePlan.world_batch`` (the compiled pose kernel
where built, else NumPy's ``world(sample(times))``, the same numbers): all
sample times at once, no loop over keys.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animkit.anim.pose import PosePlan
from animkit.anim.skinning import skin_palette
from animkit.scene.model import Animation, Mesh, Scene, Skin

SHELL_FRACTION = 3.0 / 170.0  # ACL's 3 cm shell on a 1.7 m character
ERROR_FRACTION = 3e-4  # 0.03 % of the skeleton's size: 0.05 cm on a 1.7 m actor
SPLINE_RATE = 60.0  # samples per second where a spline track is checked between its keys
MESH_CHUNK = 1 << 21  # vertex x time products per block of the mesh error


def skeleton_size(scene: Scene, animation: Animation | None = None) -> float:
    """Largest side of the bounding box of the node origins and mesh vertices (scene units).

    The rest pose is used (rigid meshes placed by their nodes, skinned ones in
    bind space); when that is a point (a file that stores no rest offsets), the
    first frame of ``animation``.  1.0 when both are points.
    """
    for anim in (None,) if animation is None else (None, animation):
        plan = PosePlan(scene, anim)
        world = plan.world(plan.sample(0.0 if anim is None else anim.start))
        points = [world[:, :3, 3]]
        for i, node in enumerate(scene.nodes):
            mesh = scene.meshes[node.mesh] if node.mesh is not None else None
            if mesh is not None and mesh.num_vertices:
                p = mesh.positions.astype(np.float64)
                points.append(p if node.skin is not None and mesh.skinned else p @ world[i, :3, :3].T + world[i, :3, 3])
        allp = np.concatenate(points)
        size = float(np.ptp(allp, axis=0).max(initial=0.0)) if allp.size else 0.0
        if size > 0:
            return size
    return 1.0


def evaluation_times(animation: Animation, rate: float = SPLINE_RATE) -> np.ndarray:
    """(T,) float64 seconds at which a clip is compared with its approximation.

    Every key time of every sampler (the original samples); where a sampler is a
    spline (CUBICSPLINE, TCB), also a grid of ``rate`` per second over its keys,
    since a spline bends between keys.
    """
    keys = [s.times for s in animation.samplers if s.num_keys]
    if not keys:
        return np.zeros(1)
    for s in animation.samplers:
        if s.interpolation not in ("LINEAR", "STEP") and s.num_keys > 1:
            n = int(np.ceil((s.times[-1] - s.times[0]) * rate)) + 1
            keys.append(np.linspace(s.times[0], s.times[-1], max(n, 2)))
    return np.unique(np.concatenate(keys))


def shell_points(world: np.ndarray, shell: np.ndarray) -> np.ndarray:
    """(..., N, 4, 3) virtual vertices: each node's origin and the points at ``shell`` on its X, Y, Z axes.

    world : (..., N, 4, 4) object-space matrices; shell : (N,) distances in the
    nodes' local units (so a scaled node's shell scales with it, as ACL's does).
    """
    origin = world[..., :3, 3]
    axes = np.swapaxes(world[..., :3, :3], -1, -2) * np.asarray(shell, np.float64)[:, None, None]
    return np.concatenate([origin[..., None, :], origin[..., None, :] + axes], axis=-2)


def shell_error(world: np.ndarray, reference: np.ndarray, shell: np.ndarray) -> np.ndarray:
    """(..., N) largest distance between the virtual vertices of two sets of (..., N, 4, 4) matrices.

    The same as comparing ``shell_points`` of both, without building them: the
    difference of the matrices' top rows times the homogeneous local points
    (0, 0, 0, 1) and (shell e_a, 1).
    """
    shell = np.asarray(shell, np.float64)
    local = np.zeros((shell.shape[0], 4, 4))
    local[:, 3, :] = 1.0
    local[:, [0, 1, 2], [1, 2, 3]] = shell[:, None]
    moved = (world[..., :3, :] - reference[..., :3, :]) @ local  # (..., N, 3, 4): one column per point
    result: np.ndarray = np.sqrt(np.square(moved).sum(axis=-2).max(axis=-1))
    return result


@dataclass
class PoseError:
    """Errors of an approximation at every (sample time, node).

    times : (T,) seconds; per_node : (T, N) float64, the largest displacement of
    each node's virtual vertices (scene units); mesh : (max, p99) on the mesh
    vertices, or None when the scene has no mesh instance (or it was not asked).
    """

    times: np.ndarray
    per_node: np.ndarray
    mesh: tuple[float, float] | None = None

    @property
    def max(self) -> float:
        return float(self.per_node.max(initial=0.0))

    @property
    def p99(self) -> float:
        return float(np.percentile(self.per_node, 99)) if self.per_node.size else 0.0

    def worst(self) -> tuple[float, int]:
        """(time in seconds, node index) of the largest error."""
        t, n = np.unravel_index(int(np.argmax(self.per_node)), self.per_node.shape)
        return float(self.times[t]), int(n)


class ErrorMeter:
    """The reference clip evaluated once; ``measure(approximation)`` for any number of candidates.

    scene : the skeleton; reference : the original clip; times : (T,) sample
    times (default ``evaluation_times(reference)``); shell_distance : a scalar or
    (N,) per node (default ``SHELL_FRACTION * skeleton_size``).
    """

    def __init__(self, scene: Scene, reference: Animation, times: np.ndarray | None = None,
                 shell_distance: float | np.ndarray | None = None) -> None:
        self.scene = scene
        self.reference = reference
        self.times = evaluation_times(reference) if times is None else np.asarray(times, np.float64).reshape(-1)
        self.size = skeleton_size(scene, reference)
        n = len(scene.nodes)
        shell = self.size * SHELL_FRACTION if shell_distance is None else shell_distance
        self.shell = np.broadcast_to(np.asarray(shell, np.float64), (n,)).copy()
        if np.any(self.shell < 0) or not np.all(np.isfinite(self.shell)):
            raise ValueError("ErrorMeter: shell distances must be finite and >= 0")
        self.world_ref = self.world(reference)
        self.points_ref = shell_points(self.world_ref, self.shell)

    def world(self, animation: Animation) -> np.ndarray:
        """(T, N, 4, 4) object-space matrices of ``animation`` at the sample times."""
        return PosePlan(self.scene, animation).world_batch(self.times)

    def measure(self, animation: Animation, mesh: bool = False) -> PoseError:
        """Errors of ``animation`` against the reference (and on mesh vertices when ``mesh``)."""
        world = self.world(animation)
        return PoseError(self.times, shell_error(world, self.world_ref, self.shell),
                         self.mesh_error(world) if mesh else None)

    def lever_lengths(self, blocked: np.ndarray | None = None) -> np.ndarray:
        """(N,) the farthest any virtual vertex of a node's subtree gets from the node's origin (over all times).

        A rotation error of angle a at node n moves the vertices below it by at
        most 2 sin(a / 2) times this length (ozz's hierarchy length, measured).
        blocked : (N,) bool, nodes whose rotation is re-derived from their parent's
        approximation (``ops.compress.Compensation``): an ancestor's error moves
        their origin only, and nothing below them.
        """
        parents = self.scene.parents
        origin = self.world_ref[..., :3, 3]
        reach = np.linalg.norm(self.points_ref - origin[:, :, None, :], axis=-1).max(axis=(0, 2))
        lever = reach.copy()
        stop = np.zeros(len(parents), dtype=bool) if blocked is None else np.asarray(blocked, dtype=bool)
        for node in range(len(parents)):  # O(N x depth) distance arrays of length T
            points = self.points_ref[:, node, :1] if stop[node] else self.points_ref[:, node]
            a = parents[node]
            while a >= 0:
                dist = np.linalg.norm(points - origin[:, a, None, :], axis=-1).max()
                lever[a] = max(lever[a], dist)
                if stop[a]:
                    break
                a = parents[a]
        result: np.ndarray = lever
        return result

    def mesh_error(self, world: np.ndarray) -> tuple[float, float] | None:
        """(max, p99) displacement of every mesh instance's vertices (bind-pose positions, no morphs)."""
        errors = []
        for node_index, node in enumerate(self.scene.nodes):
            if node.mesh is None or self.scene.meshes[node.mesh].num_vertices == 0:
                continue
            mesh = self.scene.meshes[node.mesh]
            errors.append(self._instance_error(world, node_index, mesh))
        if not errors:
            return None
        err = np.concatenate([e.ravel() for e in errors])
        return float(err.max()), float(np.percentile(err, 99))

    def _instance_error(self, world: np.ndarray, node_index: int, mesh: Mesh) -> np.ndarray:
        """(T, V) vertex displacements of one mesh instance, in blocks of times."""
        node = self.scene.nodes[node_index]
        skin = self.scene.skins[node.skin] if node.skin is not None and mesh.skinned else None
        step = max(1, MESH_CHUNK // max(mesh.num_vertices, 1))
        out = np.empty((self.times.shape[0], mesh.num_vertices))
        for t0 in range(0, self.times.shape[0], step):
            block = slice(t0, t0 + step)
            a = posed_vertices(self.world_ref[block], node_index, mesh, skin)
            b = posed_vertices(world[block], node_index, mesh, skin)
            out[block] = np.linalg.norm(a - b, axis=-1)
        return out


def posed_vertices(world: np.ndarray, node_index: int, mesh: Mesh, skin: Skin | None) -> np.ndarray:
    """(T, V, 3) object-space vertices of one mesh instance for (T, N, 4, 4) world matrices.

    Skinned: sum_k w_k palette[joint_k] @ p (glTF: the node's own transform is not
    applied); rigid: world[node] @ p.  Bind-pose positions, morph targets not applied.
    """
    p = mesh.positions.astype(np.float64)
    if skin is None:
        m = world[:, node_index]
        result: np.ndarray = np.einsum("tij,vj->tvi", m[:, :3, :3], p) + m[:, None, :3, 3]
        return result
    palette = skin_palette(world, skin.joints, skin.inverse_bind)  # (T, J, 4, 4)
    assert mesh.joints is not None and mesh.weights is not None  # a skin is given for a skinned mesh only
    out = np.zeros((world.shape[0], p.shape[0], 3))
    for k in range(mesh.joints.shape[1]):  # influences: a handful; vertices and times are vectorised
        m = palette[:, mesh.joints[:, k]]  # (T, V, 4, 4)
        moved = np.einsum("tvij,vj->tvi", m[..., :3, :3], p) + m[..., :3, 3]
        out += mesh.weights[None, :, k, None] * moved
    return out
