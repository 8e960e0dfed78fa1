"""What a glTF file gets slightly wrong, made right (with a LossyConversionWarning) or rejected after reading.

The glTF spec requires unit rotation quaternions, skin weights that sum to 1, joint indices
inside the node's skin and ``weights`` channels on nodes whose mesh has that many morph targets.
Exporters round rotations and weights, and some leave a vertex without any weight: those are
normalised (a zero quaternion is a FormatError; a vertex with no weight gets
weight 1 on its first influence, as three.js's ``normalizeSkinWeights`` does).  A negative
weight, a weighted influence past the skin's joints or a weights channel of the wrong width
is a broken file (FormatError); an unweighted influence past the skin is pointed at joint 0,
and a weights channel on a node without morph targets is dropped.  Found by the fuzz
campaign: each of these used to load into a Scene that ``validate()`` rejects.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.scene.model import Mesh, Scene
from animkit.scene.validate import QUAT_TOL, WEIGHT_TOL, plain_weights, row_sums


def unit_scale(q: np.ndarray, what: str, path: SourcePath, warn: Callable[[str], None]) -> np.ndarray | None:
    """1 / length of each (..., 4) rotation quaternion when any is off unit length, else None;
    a zero quaternion is no rotation at all: FormatError."""
    norms = np.linalg.norm(np.asarray(q, np.float64), axis=-1, keepdims=True)
    if np.any(norms == 0):
        raise FormatError(f"{what} has a zero-length rotation quaternion", path)
    off = np.abs(norms - 1.0) > QUAT_TOL
    if not off.any():
        return None
    warn(f"{what}: {int(off.sum())} rotation(s) not of unit length; normalised")
    scale: np.ndarray = 1.0 / norms
    return scale


def normalise_weights(mesh: Mesh, label: str, path: SourcePath, warn: Callable[[str], None]) -> None:
    """Skin weights (V, K) of ``mesh`` scaled to sum to 1 per vertex; a negative weight is a FormatError."""
    w = mesh.weights
    if w is None or not w.size or plain_weights(w):  # plain: no negative weight, every sum 1 within WEIGHT_TOL
        return
    if (w < 0).any():
        raise FormatError(f"{label} has negative skin weights (vertex {int(np.argmax((w < 0).any(axis=1)))})", path)
    sums = row_sums(w)
    none = sums == 0
    off = ~none & (np.abs(sums - 1.0) > WEIGHT_TOL)
    if not (none.any() or off.any()):
        return
    w = w.astype(np.float64)
    w[off] /= sums[off, None]
    w[none, 0] = 1.0
    mesh.weights = w.astype(np.float32)
    warn(f"{label}: skin weights of {int(off.sum())} vertices normalised to sum to 1"
         + (f", {int(none.sum())} unweighted vertices given to their first joint" if none.any() else ""))


def check_skin_joints(scene: Scene, path: SourcePath, warn: Callable[[str], None]) -> None:
    """Joint indices of every skinned mesh inside its node's skin (unweighted ones past it become 0)."""
    inside: set[tuple[int, int]] = set()  # (mesh, joint count) known to fit: a mesh on many nodes is looked at once
    for i, node in enumerate(scene.nodes):
        if node.mesh is None or node.skin is None or scene.meshes[node.mesh].joints is None:
            continue
        mesh, count = scene.meshes[node.mesh], scene.skins[node.skin].num_joints
        assert mesh.joints is not None and mesh.weights is not None  # a mesh with joints has weights
        if (node.mesh, count) in inside:
            continue
        past = np.asarray(mesh.joints >= count)
        if count:  # after the fix below too; with no joints every index stays past (and is warned of again)
            inside.add((node.mesh, count))
        if not past.any():
            continue
        if np.any(mesh.weights[past] > 0):
            raise FormatError(f"mesh {node.mesh} ({mesh.name!r}) of node {i} weights joint {int(mesh.joints[past].max())} "
                              f"of skin {node.skin}, which has {count}", path)
        mesh.joints = np.where(past, 0, mesh.joints).astype(np.uint16)
        warn(f"mesh {node.mesh} ({mesh.name!r}): {int(past.sum())} unweighted joint indices past skin {node.skin} set to 0")


def check_weights_channels(scene: Scene, path: SourcePath, warn: Callable[[str], None]) -> None:
    """``weights`` channels only on nodes whose mesh has as many morph targets as the sampler has weights."""
    for a, anim in enumerate(scene.animations):
        if all(ch.path != "weights" for ch in anim.channels):
            continue  # nothing below applies: every channel is kept
        keep = []
        for c, ch in enumerate(anim.channels):
            mesh = scene.nodes[ch.node].mesh if ch.path == "weights" else None
            targets = scene.meshes[mesh].num_morph_targets if mesh is not None else 0
            if ch.path == "weights" and not targets:
                warn(f"animation {a} channel {c} animates the weights of node {ch.node}, which has no morph targets; dropped")
                continue
            width = anim.samplers[ch.sampler].width
            if ch.path == "weights" and width != targets:
                raise FormatError(f"animation {a} channel {c} has {width} weights per key for the {targets} morph targets "
                                  f"of node {ch.node}", path)
            keep.append(ch)
        anim.channels = keep
