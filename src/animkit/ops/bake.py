"""Skeletal -> explicit (vertex) animation: sample and skin at a fixed rate, store the frames.

The study's "explicit" method keeps every animated vertex position per frame and
plays them back by frame lerp; its "implicit" (skeletal) method keeps the mesh,
the skin and the clip and computes vertices at run time.  ``bake_frames`` turns
the second into the first: it evaluates the scene at ``fps`` and returns the raw
(F, V, 3) float32 world-space positions (and normals).  ``bake`` stores them on a
new Scene as morph targets driven by a LINEAR one-hot ``weights`` channel, which
reproduces frame lerp exactly: at time t between frames i and i+1 the weights are
(1 - a) at i and a at i+1, so ``base + sum w_m target_m`` is the lerp of the two
frames in play.

What the baked Scene drops: the skeleton (no joints, skin or TRS channels), the
exact in-between motion (slerp of joints becomes lerp of vertices), and any
other clip.  It keeps uvs, colours, indices and materials.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from animkit.anim.evaluate import evaluate
from animkit.anim.frame import resolve_animation
from animkit.anim.morph import frame_lerp
from animkit.anim.pose import PosePlan
from animkit.anim.sampling import segments
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene


@dataclass
class BakedFrames:
    """Explicit vertex animation of one mesh instance.

    times : (F,) float64 seconds, strictly increasing, from the clip start
    positions : (F, V, 3) float32 world-space positions per frame
    normals : (F, V, 3) float32 unit normals per frame, or None
    node, mesh : the source instance (node index, mesh index)
    """

    times: np.ndarray
    positions: np.ndarray
    normals: np.ndarray | None
    node: int
    mesh: int

    @property
    def num_frames(self) -> int:
        return int(self.positions.shape[0])

    def nbytes(self, normals: bool = True) -> int:
        """Bytes of the stored per-frame arrays (and the frame times)."""
        total = self.positions.nbytes + self.times.nbytes
        if normals and self.normals is not None:
            total += self.normals.nbytes
        return int(total)

    def at(self, t: float, out: np.ndarray | None = None) -> np.ndarray:
        """(V, 3) float32 positions at time ``t`` by lerp of the two frames in play (clamped)."""
        i0, i1, alpha, _ = segments(self.times, np.array([t], dtype=np.float64))
        return frame_lerp(self.positions, int(i0[0]), int(i1[0]), float(alpha[0]), out=out)


def frame_times(start: float, duration: float, fps: float) -> np.ndarray:
    """(F,) sample times ``start + k / fps`` covering [start, start + duration].

    The last time is exactly ``start + duration`` (added when the duration is not
    a whole number of frames), so a looping clip's last frame matches its first.
    """
    if fps <= 0:
        raise ValueError(f"frame_times: fps must be > 0, got {fps}")
    if duration < 0:
        raise ValueError(f"frame_times: duration must be >= 0, got {duration}")
    n = int(np.floor(duration * fps + 1e-9)) + 1
    times = start + np.arange(n, dtype=np.float64) / fps
    if duration - (times[-1] - start) > 1e-9:
        times = np.append(times, start + duration)
    return times


def sample_instances(
    scene: Scene, animation: Animation | None, times: np.ndarray, normals: bool = True
) -> list[BakedFrames]:
    """Evaluate every mesh instance at each time: one BakedFrames per instance, in node order."""
    plan = PosePlan(scene, animation)
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    first = evaluate(scene, animation, float(times[0]), plan)
    out = []
    for mf in first.meshes:
        v = mf.positions.shape[0]
        nrm = np.empty((times.shape[0], v, 3), np.float32) if normals and mf.normals is not None else None
        out.append(BakedFrames(times, np.empty((times.shape[0], v, 3), np.float32), nrm, mf.node, mf.mesh))
    for f, t in enumerate(times.tolist()):  # one pose per frame; skinning is vectorised per frame
        frame = first if f == 0 else evaluate(scene, animation, t, plan)
        for baked, mf in zip(out, frame.meshes, strict=True):
            baked.positions[f] = mf.positions
            if baked.normals is not None:
                baked.normals[f] = mf.normals
    return out


def bake_frames(
    scene: Scene,
    animation: Animation | str | int | None = None,
    fps: float = 30.0,
    instance: int = 0,
    normals: bool = True,
) -> BakedFrames:
    """Raw explicit frames of one mesh instance (``instance``-th node with a mesh) at ``fps``."""
    anim = resolve_animation(scene, animation)
    start, duration = (0.0, 0.0) if anim is None else (0.0, anim.duration)
    baked = sample_instances(scene, anim, frame_times(start, duration, fps), normals)
    if not 0 <= instance < len(baked):
        raise ValueError(f"bake_frames: instance {instance} of {len(baked)} mesh instances")
    return baked[instance]


def baked_mesh(source: Mesh, frames: BakedFrames, prefix: str) -> Mesh:
    """A Mesh whose base is frame 0 and whose morph target m is frame m minus frame 0."""
    base = frames.positions[0]
    targets = frames.positions - base[None]
    nbase = frames.normals[0] if frames.normals is not None else None
    ntargets = frames.normals - nbase[None] if nbase is not None else None
    return Mesh(
        name=f"{source.name}_baked" if source.name else "baked",
        positions=base.copy(),
        indices=source.indices.copy(),
        normals=None if nbase is None else nbase.copy(),
        uvs=None if source.uvs is None else source.uvs.copy(),
        colors=None if source.colors is None else source.colors.copy(),
        morph_targets=targets,
        morph_normals=ntargets,
        target_names=[f"{prefix}_{i:03d}" for i in range(frames.num_frames)],
        material=source.material,
        extras={"baked_times": frames.times.copy()},
    )


def bake(
    scene: Scene,
    animation: Animation | str | int | None = None,
    fps: float = 30.0,
    normals: bool = True,
    frames: list[BakedFrames] | None = None,
) -> Scene:
    """A new Scene playing ``animation`` as explicit vertex animation baked at ``fps``.

    Every mesh instance becomes a root node (identity transform, world-space
    vertices) with its own morph-target mesh; one LINEAR one-hot sampler keyed
    at the frame times (key k selects frame k; stored as the (F,) frames, no
    F x F matrix) drives all of them.  Pass ``frames``
    (from ``sample_instances``) to reuse frames already computed.
    """
    anim = resolve_animation(scene, animation)
    name = anim.name if anim is not None else "rest"
    if frames is None:
        frames = sample_instances(scene, anim, frame_times(0.0, 0.0 if anim is None else anim.duration, fps), normals)
    times = frames[0].times if frames else np.zeros(1)
    out = Scene(name=f"{scene.name} ({name}, baked)".strip(), source_format="baked",
                materials=copy.deepcopy(scene.materials),
                extras={"baked_from": scene.source_format, "fps": float(fps), "animation": name})
    sampler = Sampler.one_hot(times, np.arange(times.shape[0]), times.shape[0], "LINEAR")
    channels = []
    for fr in frames:
        src_node = scene.nodes[fr.node]
        out.meshes.append(baked_mesh(scene.meshes[fr.mesh], fr, name))
        out.nodes.append(Node(name=src_node.name, mesh=len(out.meshes) - 1, extras={"baked_from_node": fr.node}))
        channels.append(Channel(0, len(out.nodes) - 1, "weights"))
    out.animations.append(Animation(name=name, samplers=[sampler], channels=channels,
                                    extras={"fps": float(fps), "baked": True}))
    return out
