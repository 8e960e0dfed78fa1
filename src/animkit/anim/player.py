"""``Player``: one clip on one character, every buffer owned, nothing allocated per frame.

``Player(scene, animation)`` resolves the clip once (``PosePlan``), allocates the
Frame it will return (world matrices, one MeshFrame per mesh instance, morph
weights) and binds the compiled jobs of ``animkit.anim.kernels`` to those arrays:

- one pose job samples the clip, walks the hierarchy and writes the world matrices
  and the float32 (J, 3, 4) skinning palettes of every skin (meshes that share a
  skin are skinned from one palette);
- one job per mesh instance: morph (the two frames in play of vertex animation: one
  frames job finds the key interval, writes the weights, lerps positions and normals and
  renormalises the normals in one C call; or the non-zero targets of blend shapes),
  then skin (linear blend or dual quaternions) or apply the node's world matrix.  Normals go through the palette itself when
  every joint is a rotation times one common uniform scale (exact, cheap), else
  through the inverse-transpose matrices.

``player.evaluate(t)`` runs them and returns the same Frame object every time
(its arrays are overwritten by the next call: copy what you keep).  Vertex
animation costs O(1) in the number of stored frames: a one-hot weights channel
(``Sampler.frames``) gives the two frames in play with one interval search.
``player.pose_batch(times)`` poses a crowd (each character at its own time) on
several threads, and ``player.skin_batch`` skins it.

Where the compiled extension is not built, or the clip holds keys only the NumPy
path plays (3D Studio TCB), the same Player runs the NumPy code into the same
buffers: same numbers, more time.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from animkit.anim import kernels as _kernels
from animkit.anim.frame import Frame, MeshFrame, resolve_animation
from animkit.anim.morph import morph
from animkit.anim.pose import PosePlan
from animkit.anim.sampling import one_hot_frames, sample
from animkit.anim.skinning import dual_quaternion, linear_blend, rigid, skin_palette
from animkit.scene.model import Animation, Mesh, Sampler, Scene, Skin

SKINNING = ("lbs", "dqs")


#: world layouts of ``Player.pose_batch``: (C, N, 4, 4) float64, (C, N, 3, 4) float32 rows, or none
CROWD_WORLD = ("4x4", "3x4", None)


@dataclass
class Crowd:
    """Poses of C characters: world (C, N, 4, 4) float64 (``world="4x4"``), (C, N, 3, 4) float32 rows
    (``"3x4"``: the affine rows, as a GPU reads them) or None (``world=None``: palettes only);
    palettes[s] (C, J_s, 3, 4) float32 for skin s."""

    times: np.ndarray
    world: np.ndarray | None
    palettes: list[np.ndarray]


class _Weights:
    """One morphing node's weights at a time: (M,) array updated in place, and the targets in play."""

    def __init__(self, node: int, default: np.ndarray, sampler: Sampler | None) -> None:
        self.node = node
        self.values = np.array(default, dtype=np.float64)
        self.default = self.values.copy()
        self.sampler = sampler
        frames = getattr(sampler, "frames", None) if sampler is not None else None
        if frames is None and sampler is not None and sampler.interpolation in ("STEP", "LINEAR"):
            frames = one_hot_frames(sampler.values)
        self.frames = None if frames is None else np.asarray(frames, dtype=np.int64)
        self.times: list[float] = [] if sampler is None else sampler.times.tolist()  # bisect on a list: no array per frame
        self.frame_list: list[int] | None = None if self.frames is None else self.frames.tolist()
        self.linear = sampler is not None and sampler.interpolation != "STEP"
        self.set_idx: Sequence[int] = []
        self.pairs: Sequence[tuple[int, float, int, float]] = []
        if sampler is None:
            self._from_values()

    def update(self, t: float) -> None:
        """Weights and pairs of targets in play at clip time t (O(1) for one-hot frames)."""
        if self.sampler is None:
            return
        times, frames, values = self.times, self.frame_list, self.values
        if frames is None:  # blend shapes: the (M,) weights sampled (M is small)
            values[:] = sample(self.sampler, t)[0]
            self._from_values()
            return
        k = len(times)
        i0 = min(max(bisect_right(times, t) - 1, 0), k - 1)
        i1 = min(i0 + 1, k - 1)
        dt = times[i1] - times[i0]
        a = 0.0
        if dt > 0 and self.linear:
            a = min(max((t - times[i0]) / dt, 0.0), 1.0)
        f0, f1 = frames[i0], frames[i1]
        for i in self.set_idx:
            values[i] = 0.0
        if a == 0.0 or f0 == f1:
            values[f0] = 1.0
            self.set_idx = (f0,)
            self.pairs = ((f0, 1.0, -1, 0.0),)
        else:
            values[f0] = 1.0 - a
            values[f1] = a
            self.set_idx = (f0, f1)
            self.pairs = ((f0, 1.0 - a, f1, a),)

    def _from_values(self) -> None:
        idx = np.flatnonzero(self.values).tolist()
        w = [float(self.values[i]) for i in idx]
        self.set_idx = idx
        self.pairs = [(idx[k], w[k], idx[k + 1] if k + 1 < len(idx) else -1, w[k + 1] if k + 1 < len(idx) else 0.0)
                      for k in range(0, len(idx), 2)] or [(-1, 0.0, -1, 0.0)]


class Player:
    """Plays ``animation`` on ``scene``; see the module docstring.

    skinning : "lbs" (linear blend) or "dqs" (dual quaternions: no collapse on twisted
    joints; scale is taken as uniform).  backend : "auto", "numpy" or "native" as in
    ``animkit.anim.kernels.select``.
    """

    def __init__(self, scene: Scene, animation: Animation | str | int | None = None, *, skinning: str = "lbs",
                 backend: str = "auto") -> None:
        if skinning not in SKINNING:
            raise ValueError(f"skinning must be one of {SKINNING}, got {skinning!r}")
        self.scene = scene
        self.animation = resolve_animation(scene, animation)
        self.skinning = skinning
        self.plan = PosePlan(scene, self.animation)
        n = self.plan.num_nodes
        self._times = np.zeros(1)
        self._world4 = np.zeros((1, n, 4, 4))
        self._world4[..., :, :] = np.eye(4)
        compiled = _kernels.select(backend)
        self._packed = None if compiled is None else self.plan.packed()
        self._native = compiled is not None
        self._skins, self._skin_rows = self._skin_layout()
        rows = self._skin_rows[-1] if self._skin_rows else 0
        self._pal34 = np.zeros((rows, 3, 4), dtype=np.float32)
        self.frame = Frame(0.0, self._world4[0], [], {}, self.plan)
        self._weights = self._weights_in_play()
        self.frame.weights = {w.node: w.values for w in self._weights.values()}
        self._py_weights = list(self._weights.values())  # updated in Python each frame (the rest by frames jobs)
        self._frame_runs: list[tuple[Callable[..., object], int]] = []  # (frames job's run, threads): run(t, threads)
        self._pose: _kernels.Job | None = None
        self._crowd: tuple[Crowd, np.ndarray, _kernels.Job | None, str | None] | None = None
        if self._packed is not None and compiled is not None:
            joints = np.concatenate([s.joints for s in self._skins] or [np.zeros(0, np.int64)]).astype(np.int64)
            ibind = np.concatenate([s.inverse_bind.astype(np.float64) for s in self._skins] or [np.zeros((0, 4, 4))])
            self._pose = compiled.pose_job(self._packed, self._times, self._world4, joints, ibind,
                                           self._pal34[None], None, 1)
        self._identity_nodes = self._nodes_at_identity()
        self._steps = [self._mesh_step(i) for i, node in enumerate(scene.nodes) if node.mesh is not None]
        self.frame.meshes = [step[0] for step in self._steps]
        self._fingerprint = self._fingerprint_now()

    def _fingerprint_now(self) -> tuple[Any, ...]:
        """Identities of what the player bound: the meshes' and skins' arrays, the node and clip layout."""
        sc = self.scene
        meshes = tuple((id(m.positions), id(m.normals), id(m.joints), id(m.weights), id(m.morph_targets),
                        id(m.morph_normals)) for m in sc.meshes)
        skins = tuple((id(s.joints), id(s.inverse_bind)) for s in sc.skins)
        anim = self.animation
        clip = () if anim is None else (len(anim.samplers), len(anim.channels))
        return len(sc.nodes), meshes, skins, clip

    def stale(self) -> bool:
        """Whether the scene's meshes, skins, node count or clip layout changed since this player bound them.

        Cheap enough to check every call; it does not see keys or rest transforms edited in
        place (they are packed once): make a new Player (or clear ``scene.runtime_cache``) then.
        """
        return self._fingerprint_now() != self._fingerprint

    # ------------------------------------------------------------------ set-up

    def _skin_layout(self) -> tuple[list[Skin], list[int]]:
        """Skins used by mesh instances (each once) and their row offsets in the shared palette array."""
        used: list[int] = []
        for node in self.scene.nodes:
            if node.mesh is not None and node.skin is not None and self.scene.meshes[node.mesh].skinned:
                if node.skin not in used:
                    used.append(node.skin)
        skins = [self.scene.skins[s] for s in used]
        rows = np.cumsum([0] + [s.num_joints for s in skins]).tolist()
        self._skin_slot = {s: k for k, s in enumerate(used)}
        return skins, rows

    def _nodes_at_identity(self) -> set[int]:
        """Nodes whose world matrix is the identity at every time: neither they nor an ancestor is animated
        and their rest transforms compose to the identity (baked vertex animation lives there)."""
        moved = {node for _smp, node, path in self.plan.channels if path != "weights"}
        rest_t, rest_r, rest_s = self.plan.rest_t, self.plan.rest_r, self.plan.rest_s
        unit = (np.all(np.abs(rest_t) < 1e-12, axis=1) & np.all(np.abs(rest_s - 1.0) < 1e-12, axis=1)
                & (np.abs(np.abs(rest_r[:, 3]) - 1.0) < 1e-12))
        out: set[int] = set()
        for i, p in enumerate(self.plan.parents.tolist()):  # parents first: one pass, O(N) once
            if i not in moved and bool(unit[i]) and (p < 0 or p in out):
                out.add(i)
        return out

    def _weights_in_play(self) -> dict[int, _Weights]:
        """node -> _Weights for every morphing node (its channel, else its default weights)."""
        channels: dict[int, Sampler] = {}
        for smp, node, path in self.plan.channels:
            if path == "weights" and node in self.plan.default_weights:
                channels[node] = smp
        return {node: _Weights(node, default, channels.get(node)) for node, default in self.plan.default_weights.items()}

    def _mesh_step(self, i: int) -> tuple[Any, ...]:
        """(MeshFrame with owned arrays, morph jobs, final job) for mesh instance ``i``."""
        node = self.scene.nodes[i]
        index = node.mesh
        if index is None:
            raise ValueError(f"Player: node {i} has no mesh")
        mesh = self.scene.meshes[index]
        v = mesh.num_vertices
        out_p = np.zeros((v, 3), dtype=np.float32)
        out_n = None if mesh.normals is None else np.zeros((v, 3), dtype=np.float32)
        mf = MeshFrame(i, index, out_p, out_n)
        src_p, src_n = mesh.positions, mesh.normals
        morphs = []
        weights = self._weights.get(i)
        joints, vertex_weights = mesh.joints, mesh.weights
        skinned = node.skin is not None and joints is not None and vertex_weights is not None and v > 0
        fixed = not skinned and i in self._identity_nodes  # world = identity at every time: no transform to run
        targets, normal_targets = mesh.morph_targets, mesh.morph_normals
        if weights is not None and targets is not None and self._native:
            src_p = out_p if fixed else np.zeros((v, 3), dtype=np.float32)  # baked frames: morph straight into the Frame
            morph_n = src_n is not None and mesh.normals is not None and normal_targets is not None
            if morph_n:
                src_n = out_n if fixed else np.zeros((v, 3), dtype=np.float32)
            job = self._frames_job(weights, mesh, src_p, src_n if morph_n else None)
            if job is not None:  # one-hot frames: weights, positions and normals in one C call per frame
                self._frame_runs.append((job.run, _kernels.threads_for(6 * v, _kernels.PARALLEL_MIN_FLOATS)))
                self._py_weights.remove(weights)
            else:
                morphs.append((weights, *self._morph_jobs(mesh.positions, targets, src_p, False)))
                if morph_n and mesh.normals is not None and normal_targets is not None and src_n is not None:
                    morphs.append((weights, *self._morph_jobs(mesh.normals, normal_targets, src_n, True)))
        if not self._native:
            return mf, morphs, None
        if fixed:
            if src_p is not out_p:  # nothing moves it: its rest vertices, once
                out_p[...] = src_p
            if out_n is not None and src_n is not out_n:
                out_n[...] = src_n
            return mf, morphs, (None, None)
        if skinned and node.skin is not None and joints is not None and vertex_weights is not None:
            lo, hi = self._skin_rows[self._skin_slot[node.skin]], self._skin_rows[self._skin_slot[node.skin] + 1]
            if joints.size and int(joints.max()) >= hi - lo:
                raise ValueError(f"mesh {mesh.name!r}: joint index {int(joints.max())} outside its skin of {hi - lo}")
            job = _kernels.skin_job(src_p, src_n, joints, vertex_weights, self._pal34[lo:hi], out_p, out_n,
                                    self.skinning)
            return mf, morphs, (job, _kernels.threads_for(v, _kernels.PARALLEL_MIN_VERTICES))
        return mf, morphs, (_kernels.rigid_job(src_p, src_n, self._world4[0], i, out_p, out_n), None)

    @staticmethod
    def _frames_job(weights: _Weights, mesh: Mesh, out: np.ndarray, out_normals: np.ndarray | None) -> _kernels.Job | None:
        """The compiled frames job of a one-hot weights channel (vertex animation), or None where the
        general morph jobs run (blend shapes, or frames the job refuses: those report at evaluate)."""
        targets = mesh.morph_targets
        if (weights.frames is None or weights.sampler is None or targets is None
                or weights.values.shape[0] != targets.shape[0]):
            return None
        try:
            return _kernels.frames_job(weights.sampler.times, weights.frames, weights.linear, weights.values,
                                       mesh.positions, targets, out,
                                       None if out_normals is None else mesh.normals,
                                       None if out_normals is None else mesh.morph_normals, out_normals)
        except ValueError:
            return None

    @staticmethod
    def _morph_jobs(base: np.ndarray, targets: np.ndarray, out: np.ndarray, renormalize: bool) -> tuple[Any, ...]:
        """(first pair, first pair renormalised, later pair in place, later pair renormalised): the
        rows are made unit length once, after the last pair in play (normals)."""
        return (_kernels.morph_job(base, targets, out, False), _kernels.morph_job(base, targets, out, renormalize),
                _kernels.morph_job(out, targets, out, False), _kernels.morph_job(out, targets, out, renormalize))

    # ------------------------------------------------------------------ playback

    def evaluate(self, t: float) -> Frame:
        """The Frame at clip time ``t`` seconds (the same object every call, overwritten in place)."""
        t = float(t)
        if t != t:
            raise ValueError("Player.evaluate: time is NaN")
        for w in self._py_weights:
            w.update(t)
        if self._pose is not None:
            self._pose.run1(t)
        else:
            self._pose_numpy(t)
        if self._native:
            for run, threads in self._frame_runs:
                run(t, threads)
            for _mf, morphs, (job, threads) in self._steps:
                for weights, first, first_last, more, more_last in morphs:
                    pairs = weights.pairs
                    (first if len(pairs) > 1 else first_last).run(*pairs[0], 1)
                    for k in range(1, len(pairs)):
                        (more if k + 1 < len(pairs) else more_last).run(*pairs[k], 1)
                if threads is not None:
                    job.run(threads)
                elif job is not None:
                    job.run()
        else:
            self._deform_numpy()
        self.frame.time = t
        self.frame._pose = None
        return self.frame

    def pose(self, t: float) -> np.ndarray:
        """Only the pose at clip time ``t``: world matrices (N, 4, 4) (owned, overwritten next call) and the
        skinning palettes, without deforming meshes or sampling morph weights."""
        t = float(t)
        if self._pose is not None:
            self._pose.run1(t)
        else:
            self._pose_numpy(t)
        result: np.ndarray = self._world4[0]
        return result

    def _pose_numpy(self, t: float) -> None:
        """World matrices and palettes through the NumPy path (TCB clips, or no compiled build)."""
        world = self.plan.world(self.plan.sample(t))
        self._world4[0] = world
        for k, skin in enumerate(self._skins):
            lo, hi = self._skin_rows[k], self._skin_rows[k + 1]
            self._pal34[lo:hi] = skin_palette(world, skin.joints, skin.inverse_bind)[:, :3, :]

    def _deform_numpy(self) -> None:
        """Every mesh instance through the NumPy functions, copied into the owned buffers."""
        world = self._world4[0]
        for mf, _morphs, _job in self._steps:
            node = self.scene.nodes[mf.node]
            mesh = self.scene.meshes[mf.mesh]
            p, n = mesh.positions, mesh.normals
            w = self._weights.get(mf.node)
            if w is not None and mesh.morph_targets is not None:
                p = morph(p, mesh.morph_targets, w.values, backend="numpy")
                if n is not None and mesh.morph_normals is not None:
                    n = morph(n, mesh.morph_normals, w.values, renormalize=True, backend="numpy")
            if node.skin is not None and mesh.skinned and mesh.num_vertices:
                k = self._skin_slot[node.skin]
                pal = np.zeros((self._skin_rows[k + 1] - self._skin_rows[k], 4, 4))
                pal[:, :3, :] = self._pal34[self._skin_rows[k]:self._skin_rows[k + 1]]
                pal[:, 3, 3] = 1.0
                blend = dual_quaternion if self.skinning == "dqs" else linear_blend
                p, n = blend(p, mesh.joints, mesh.weights, pal, n, backend="numpy")
            else:
                p, n = rigid(world[mf.node], p, n)
            mf.positions[...] = p
            if mf.normals is not None and n is not None:
                mf.normals[...] = n

    # ------------------------------------------------------------------ crowds

    def pose_batch(self, times: np.ndarray, threads: int | None = None, world: str | None = "4x4") -> Crowd:
        """World matrices and palettes of C characters, each at its own clip time (C,), on threads.

        world : "4x4" (C, N, 4, 4) float64 world matrices, "3x4" (C, N, 3, 4) float32 rows (the
        same matrices without their constant last row: less than a third of the bytes to write)
        or None (only the skinning palettes).  The buffers are owned and reused while C and the
        layout stay the same (copy what you keep).  The compiled job remembers each character's
        key intervals, so a crowd advanced by a frame per call finds its keys without a search.
        """
        if world not in CROWD_WORLD:
            raise ValueError(f"pose_batch: world must be one of {CROWD_WORLD}, got {world!r}")
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(times)):
            raise ValueError("Player.pose_batch: times must be finite")
        c = times.shape[0]
        crowd = self._crowd
        if crowd is None or crowd[0].times.shape[0] != c or crowd[3] != world:
            crowd = self._crowd = self._crowd_buffers(c, world)
        buf, pal, job, _layout = crowd
        buf.times[:] = times
        if job is not None:
            job.run(threads if threads is not None else _kernels.threads_for(c, _kernels.PARALLEL_MIN_CHARACTERS))
            return buf
        world4 = self.plan.world(self.plan.sample(times))
        if buf.world is not None:  # "4x4" or "3x4"
            buf.world[...] = world4[..., : buf.world.shape[-2], :]
        for k, skin in enumerate(self._skins):
            buf.palettes[k][...] = skin_palette(world4, skin.joints, skin.inverse_bind)[..., :3, :]
        return buf

    def _crowd_buffers(self, c: int, world: str | None) -> tuple[Crowd, np.ndarray, _kernels.Job | None, str | None]:
        """(Crowd, palette array, compiled job or None, world layout) for C characters."""
        n = self.plan.num_nodes
        rows = self._skin_rows[-1] if self._skin_rows else 0
        w44 = np.zeros((c, n, 4, 4)) if world == "4x4" else None
        w34 = np.zeros((c, n, 3, 4), dtype=np.float32) if world == "3x4" else None
        buf = Crowd(np.zeros(c), w44 if w34 is None else w34, [])
        pal = np.zeros((c, rows, 3, 4), dtype=np.float32)
        buf.palettes = [pal[:, self._skin_rows[k]:self._skin_rows[k + 1]] for k in range(len(self._skins))]
        job = None
        if self._packed is not None:
            joints = np.concatenate([s.joints for s in self._skins] or [np.zeros(0, np.int64)]).astype(np.int64)
            ibind = np.concatenate([s.inverse_bind.astype(np.float64) for s in self._skins] or [np.zeros((0, 4, 4))])
            job = _kernels.pose_job(self._packed, buf.times, w44, joints, ibind, pal, None, _kernels.max_threads(),
                                    world34=w34)
        return buf, pal, job, world

    def skin_batch(self, crowd: Crowd, mesh_instance: int = 0, out: np.ndarray | None = None,
                   normals: bool = True, threads: int | None = None) -> tuple[np.ndarray, np.ndarray | None]:
        """Skin one skinned mesh instance (index into ``frame.meshes``) for every character of ``crowd``.

        Returns (C, V, 3) positions (into ``out`` when given) and normals (or None).
        Morph targets are not applied here (a crowd shares the rest shape).
        """
        mf = self.frame.meshes[mesh_instance]
        node = self.scene.nodes[mf.node]
        mesh = self.scene.meshes[mf.mesh]
        joints, vertex_weights = mesh.joints, mesh.weights
        if node.skin is None or joints is None or vertex_weights is None:
            raise ValueError(f"skin_batch: mesh instance {mesh_instance} ({mesh.name!r}) is not skinned")
        pal = crowd.palettes[self._skin_slot[node.skin]]
        c, v = pal.shape[0], mesh.num_vertices
        out = np.empty((c, v, 3), dtype=np.float32) if out is None else out
        nrm = np.empty((c, v, 3), dtype=np.float32) if normals and mesh.normals is not None else None
        if self._native:
            job = _kernels.skin_job(mesh.positions, None if nrm is None else mesh.normals, joints, vertex_weights,
                                    np.ascontiguousarray(pal), out, nrm, self.skinning, c)
            job.run(threads if threads is not None else _kernels.threads_for(c * v, _kernels.PARALLEL_MIN_VERTICES))
            return out, nrm
        blend = dual_quaternion if self.skinning == "dqs" else linear_blend
        for k in range(c):  # the NumPy fallback: one character at a time
            p44 = np.zeros((pal.shape[1], 4, 4))
            p44[:, :3, :] = pal[k]
            p44[:, 3, 3] = 1.0
            p, n = blend(mesh.positions, joints, vertex_weights, p44, None if nrm is None else mesh.normals,
                         backend="numpy")
            out[k] = p
            if nrm is not None:
                nrm[k] = n
        return out, nrm
