"""Scene -> glTF 2.0 (.glb or .gltf + .bin), with pygltflib as the container.

Spec: Khronos glTF 2.0 (https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html).
Written so that the Khronos validator reports no errors and no warnings:

- nodes with TRS (rotations renormalised in float32); a skinned mesh whose node
  is not a root with an identity transform (glTF ignores that transform) is put
  on an extra root node marked ``extras.animkit.mesh_of_node`` so that the
  reader can fold it back;
- one mesh primitive per Mesh: POSITION, NORMAL, TEXCOORD_0, COLOR_0, JOINTS_n /
  WEIGHTS_n (sets of four, sorted strongest first; ``max_influences=4`` keeps the
  four strongest and renormalises instead), morph targets (POSITION / NORMAL
  displacements) with ``extras.targetNames``;
- skins with inverse bind matrices; animations with STEP / LINEAR / CUBICSPLINE
  samplers (an interpolation glTF lacks, e.g. TCB, is converted with
  ``animkit.anim.tcb`` when present, else resampled as dense LINEAR), rotations
  optionally as normalised 16-bit integers (``quantize_rotations``);
- materials: base colour factor and texture (embedded in .glb, copied next to a
  .gltf; TGA / BMP / PCX / anything not PNG or JPEG converted to PNG with Pillow).

Whatever cannot be carried over is listed in ``ExportReport.lost`` (``save``
also emits each line as a ``LossyConversionWarning``).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import LossyConversionWarning, require
from animkit.io.atomic import Outputs
from animkit.io.gltf.accessors import ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, BufferBuilder
from animkit.io.gltf.animation import write_animations
from animkit.io.gltf.materials import write_materials
from animkit.scene.model import Mesh, Scene
from animkit.scene.validate import require_finite

Progress = Callable[[str, int, int], None]


@dataclass
class ExportReport:
    """What a save wrote and what it could not carry over.

    lost : one line per dropped or approximated thing; holders : glTF node index
    -> Scene node index for the extra skinned-mesh nodes; animations : the Scene
    index of each glTF animation; bytes : file size; files : every file written, ``path`` first
    (a .gltf's .bin and textures after it).
    """

    path: Path
    lost: list[str] = field(default_factory=list)
    holders: dict[int, int] = field(default_factory=dict)
    animations: list[int] = field(default_factory=list)
    bytes: int = 0
    files: list[Path] = field(default_factory=list)


def _identity(node: Any) -> bool:
    return (np.allclose(node.translation, 0.0) and np.allclose(node.scale, 1.0)
            and np.allclose(np.abs(node.rotation[3]), 1.0))


EXTRAS_DEPTH = 64
"""Lists and dicts nested deeper than this in ``extras`` are not written (a file's extras can nest a thousand
levels; writing them would take one Python frame a level, past the interpreter's recursion limit)."""


def json_safe(value: Any, depth: int = 0) -> Any:
    """``value`` reduced to what JSON can hold (None where nothing is left: what nests past ``EXTRAS_DEPTH``)."""
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    if depth >= EXTRAS_DEPTH:
        return None
    if isinstance(value, np.ndarray) and value.size <= 64:
        return value.tolist()
    if isinstance(value, list | tuple):
        items = [json_safe(v, depth + 1) for v in value]
        return items if all(v is not None for v in items) else None
    if isinstance(value, dict):
        out = {str(k): json_safe(v, depth + 1) for k, v in value.items()}
        return {k: v for k, v in out.items() if v is not None} or None
    return None


def split_skeleton_roots(scene: Scene) -> set[int]:
    """Root nodes to put under one synthetic identity root: those of skins whose joints lie in
    more than one tree (glTF needs a common root for every skin's joints)."""
    parents = scene.parents
    root = np.arange(parents.shape[0])
    for i in range(parents.shape[0]):  # parents come first, so one pass finds every root
        if parents[i] >= 0:
            root[i] = root[parents[i]]
    out: set[int] = set()
    for skin in scene.skins:
        roots = {int(r) for r in root[skin.joints]} if skin.num_joints else set()
        if len(roots) > 1:
            out |= roots
    return out


def _needs_holder(scene: Scene, i: int, animated: set[int], joints: set[int]) -> bool:
    node = scene.nodes[i]
    return node.parent >= 0 or not _identity(node) or i in animated or i in joints


def write_nodes(gltf: Any, scene: Scene, mesh_index: dict[int, int], report: ExportReport) -> dict[int, int]:
    """Add every node (and skinned-mesh holder nodes); returns Scene node -> glTF node carrying its mesh."""
    import pygltflib

    animated = {ch.node for a in scene.animations for ch in a.channels if ch.path != "weights"}
    joints = {int(j) for s in scene.skins for j in s.joints}
    carrier: dict[int, int] = {}
    holders: list[pygltflib.Node] = []
    children: list[list[int]] = [[] for _ in scene.nodes]
    for c, other in enumerate(scene.nodes):
        if other.parent >= 0:
            children[other.parent].append(c)
    for i, node in enumerate(scene.nodes):
        gn = pygltflib.Node(name=node.name or None)
        # JSON numbers are doubles: node transforms keep float64 (rotations renormalised)
        if np.any(node.translation != 0.0):
            gn.translation = [float(v) for v in node.translation]
        norm = float(np.linalg.norm(node.rotation))
        q = node.rotation / norm if norm > 1e-12 else np.array([0.0, 0.0, 0.0, 1.0])
        if not np.array_equal(q, [0.0, 0.0, 0.0, 1.0]):
            gn.rotation = [float(v) for v in q]
        if np.any(node.scale != 1.0):
            gn.scale = [float(v) for v in node.scale]
        gn.children = children[i]
        extras = json_safe(node.extras)
        if extras:
            gn.extras = extras
        gltf.nodes.append(gn)
        if node.mesh is None or node.mesh not in mesh_index:
            continue
        skinned = node.skin is not None and scene.meshes[node.mesh].skinned
        if skinned and _needs_holder(scene, i, animated, joints):
            holders.append(pygltflib.Node(name=f"{node.name or 'node'}_skinned_mesh", mesh=mesh_index[node.mesh],
                                          skin=node.skin, extras={"animkit": {"mesh_of_node": i}}))
            carrier[i] = len(scene.nodes) + len(holders) - 1
            report.holders[carrier[i]] = i
        else:
            gn.mesh = mesh_index[node.mesh]
            gn.skin = node.skin if skinned else None
            carrier[i] = i
    gltf.nodes.extend(holders)
    return carrier


# -- meshes -------------------------------------------------------------------------------------


def unit_normals(normals: np.ndarray) -> tuple[np.ndarray, int]:
    """(V, 3) float32 unit normals; zero or non-finite rows become +Y (count returned)."""
    n = np.asarray(normals, dtype=np.float64)
    length = np.linalg.norm(n, axis=1)
    bad = ~np.isfinite(length) | (length < 1e-12)
    n = np.where(bad[:, None], [0.0, 1.0, 0.0], n / np.where(bad, 1.0, length)[:, None])
    return n.astype(np.float32), int(bad.sum())


def merge_influences(joints: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V, K') joints / weights with each joint at most once per vertex (weights of repeats summed)
    and zero weights dropped, strongest first; rows are padded with joint 0, weight 0."""
    v, k = weights.shape
    w = np.where(np.isfinite(weights) & (weights > 0), weights, 0.0).astype(np.float64)
    j = np.asarray(joints, dtype=np.int64)
    span = int(j.max(initial=0)) + 1
    key = (np.arange(v)[:, None] * span + j).ravel()
    uniq, inverse = np.unique(key, return_inverse=True)
    wsum = np.bincount(inverse.ravel(), weights=w.ravel(), minlength=uniq.shape[0])
    keep = wsum > 0
    uniq, wsum = uniq[keep], wsum[keep]
    rows, cols = uniq // span, uniq % span
    rank = np.arange(rows.shape[0]) - np.searchsorted(rows, rows, side="left")
    width = int(rank.max(initial=0)) + 1
    out_w = np.zeros((v, width))
    out_j = np.zeros((v, width), np.int64)
    out_w[rows, rank] = wsum
    out_j[rows, rank] = cols
    order = np.argsort(-out_w, axis=1, kind="stable")
    return np.take_along_axis(out_j, order, axis=1), np.take_along_axis(out_w, order, axis=1)


def influence_sets(joints: np.ndarray, weights: np.ndarray, max_influences: int | None,
                   label: str, lost: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Skin influences as (V, 4n) joints / float32 weights, strongest first, rows summing to 1.

    A joint repeated within a vertex is merged (glTF forbids repeats); zero-weight slots get
    joint 0; all-zero rows are bound fully to joint 0 (reported).  ``max_influences`` keeps
    the strongest that many and renormalises.
    """
    j, w = merge_influences(joints, weights)
    count = (w > 0).sum(axis=1)
    used = int(count.max(initial=0))
    if max_influences is not None and used > max_influences:
        lost.append(f"{label}: {int((count > max_influences).sum())} vertices had more than {max_influences} joint "
                    f"influences; kept the strongest {max_influences} and renormalised")
        used = max_influences
    used = max(used, 1)
    k = (used + 3) // 4 * 4
    w = np.pad(w[:, :used], ((0, 0), (0, k - used)))
    j = np.pad(j[:, :used], ((0, 0), (0, k - used)))
    total = w.sum(axis=1)
    off = np.abs(total - 1.0)
    if np.any((off > 1e-5) & (total > 0)) and max_influences is None:
        lost.append(f"{label}: joint weights of {int(((off > 1e-5) & (total > 0)).sum())} vertices did not sum to 1 "
                    f"(worst off by {float(off[total > 0].max()):.2g}); renormalised as glTF requires")
    empty = total <= 0
    if np.any(empty):
        lost.append(f"{label}: {int(empty.sum())} vertices had no joint weights; bound to joint 0 "
                    "(glTF needs weights that sum to 1)")
        w[empty, 0] = 1.0
        total = np.where(empty, 1.0, total)
    w32 = (w / total[:, None]).astype(np.float32)
    w32[:, 0] = (1.0 - w32[:, 1:].astype(np.float64).sum(axis=1)).astype(np.float32)
    j = np.where(w32 > 0, j, 0)
    return j, w32


def _add_vec(builder: BufferBuilder, attrs: Any, name: str, array: np.ndarray, min_max: bool = False,
             normalized: bool = False) -> None:
    setattr(attrs, name, builder.add_accessor(array, ARRAY_BUFFER, min_max=min_max, normalized=normalized))


def write_mesh(builder: BufferBuilder, scene: Scene, m: int, skinned: bool, options: dict[str, Any],
               lost: list[str]) -> Any:
    """One glTF mesh (one primitive) for ``scene.meshes[m]``."""
    import pygltflib

    mesh: Mesh = scene.meshes[m]
    label = f"mesh {m} ({mesh.name!r})"
    attrs = pygltflib.Attributes()
    _add_vec(builder, attrs, "POSITION", mesh.positions, min_max=True)
    if mesh.normals is not None:
        normals, bad = unit_normals(mesh.normals)
        if bad:
            lost.append(f"{label}: {bad} zero-length normals replaced by +Y")
        _add_vec(builder, attrs, "NORMAL", normals)
    if mesh.uvs is not None:
        _add_vec(builder, attrs, "TEXCOORD_0", mesh.uvs)
    if mesh.colors is not None:
        _add_vec(builder, attrs, "COLOR_0", np.clip(mesh.colors, 0.0, 1.0))
    if skinned and mesh.skinned:
        assert mesh.joints is not None and mesh.weights is not None  # mesh.skinned
        joints, weights = influence_sets(mesh.joints, mesh.weights, options.get("max_influences"), label, lost)
        jdt = np.uint8 if int(joints.max(initial=0)) < 256 else np.uint16
        for s in range(joints.shape[1] // 4):
            _add_vec(builder, attrs, f"JOINTS_{s}", joints[:, 4 * s:4 * s + 4].astype(jdt))
            _add_vec(builder, attrs, f"WEIGHTS_{s}", weights[:, 4 * s:4 * s + 4])
    prim = pygltflib.Primitive(attributes=attrs, material=mesh.material)
    if mesh.num_triangles:
        idt = np.uint16 if mesh.num_vertices < 65535 else np.uint32
        prim.indices = builder.add_accessor(mesh.indices.reshape(-1).astype(idt), ELEMENT_ARRAY_BUFFER)
    else:
        prim.mode = 0  # POINTS: a mesh with vertices and no faces
    out = pygltflib.Mesh(name=mesh.name or None, primitives=[prim])
    if mesh.num_morph_targets:
        prim.targets = _write_targets(builder, mesh)
        names = list(mesh.target_names)
        out.extras = {"targetNames": names} if len(names) == mesh.num_morph_targets else {}
        default = mesh.extras.get("default_weights")
        if default is not None:
            out.weights = [float(v) for v in np.asarray(default, np.float32)]
    return out


def _write_targets(builder: BufferBuilder, mesh: Mesh) -> list[Any]:
    import pygltflib

    targets: list[Any] = []
    if mesh.morph_targets is None:  # no targets
        return targets
    for t in range(mesh.num_morph_targets):
        attrs = pygltflib.Attributes()
        _add_vec(builder, attrs, "POSITION", mesh.morph_targets[t], min_max=True)
        if mesh.morph_normals is not None and mesh.normals is not None:
            _add_vec(builder, attrs, "NORMAL", mesh.morph_normals[t])
        targets.append(attrs)
    return targets


def write_skins(gltf: Any, builder: BufferBuilder, scene: Scene) -> None:
    """Skins with joints and column-major inverse bind matrices (bottom row forced to 0 0 0 1)."""
    import pygltflib

    for skin in scene.skins:
        ibm = np.array(skin.inverse_bind, dtype=np.float32)
        ibm[:, 3, :] = (0.0, 0.0, 0.0, 1.0)
        acc = builder.add_accessor(np.transpose(ibm, (0, 2, 1)).reshape(-1, 16), accessor_type="MAT4") \
            if skin.num_joints else None
        gltf.skins.append(pygltflib.Skin(name=skin.name or None, joints=[int(j) for j in skin.joints],
                                         inverseBindMatrices=acc, skeleton=skin.skeleton))


# -- the document -------------------------------------------------------------------------------


def build(scene: Scene, path: Path, binary: bool, options: dict[str, Any],
          progress: Progress | None) -> tuple[Any, bytes, ExportReport]:
    """The pygltflib document, its binary buffer and the report."""
    import pygltflib

    report = ExportReport(path)
    gltf = pygltflib.GLTF2(asset=pygltflib.Asset(version="2.0", generator="animkit"))
    builder = BufferBuilder(gltf)
    skinned_use = {n.mesh for n in scene.nodes if n.mesh is not None and n.skin is not None}
    mesh_index: dict[int, int] = {}
    for m, mesh in enumerate(scene.meshes):
        if progress:
            progress("meshes", m, len(scene.meshes))
        if mesh.num_vertices == 0:
            report.lost.append(f"mesh {m} ({mesh.name!r}) has no vertices; not written")
            continue
        mesh_index[m] = len(gltf.meshes)
        gltf.meshes.append(write_mesh(builder, scene, m, m in skinned_use, options, report.lost))
    carrier = write_nodes(gltf, scene, mesh_index, report)
    write_skins(gltf, builder, scene)
    write_materials(gltf, builder, scene, path, binary, report.lost, options.get("source"), options.get("outputs"))
    report.animations = write_animations(gltf, builder, scene, carrier, options, report.lost, progress)
    roots = [i for i, n in enumerate(scene.nodes) if n.parent < 0]
    grouped = split_skeleton_roots(scene)
    if grouped:
        gltf.nodes.append(pygltflib.Node(name="skeleton_root", children=sorted(grouped),
                                         extras={"animkit": {"synthetic_root": True}}))
        roots = [r for r in roots if r not in grouped] + [len(gltf.nodes) - 1]
    gltf.scenes = [pygltflib.Scene(name=scene.name or None, nodes=roots + sorted(report.holders))]
    gltf.scene = 0
    return gltf, builder.blob(), report


def write_gltf(scene: Scene, path: str | os.PathLike[str], max_influences: int | None = None,
               resample_rate: float = 60.0, source: str | os.PathLike[str] | None = None,
               progress: Progress | None = None, overwrite: bool = True,
               quantize_rotations: bool | None = None) -> ExportReport:
    """Write ``scene`` as .glb (one binary file) or .gltf (+ .bin and textures beside it).

    max_influences : None keeps every joint influence (extra JOINTS_n / WEIGHTS_n
    sets); 4 keeps the strongest four, renormalised.  resample_rate : keys per
    second when an interpolation glTF lacks is resampled as LINEAR.  source : the
    model file or folder the scene came from (relative texture paths are found from
    there; default: ``scene.extras["source_path"]`` when a loader set it).  The model,
    its .bin and its textures are written as one unit (``animkit.io.atomic.Outputs``:
    temporaries renamed into place at the end, removed on any error or Ctrl-C);
    ``overwrite=False`` refuses, before writing anything, when any of them exists.
    quantize_rotations : LINEAR / STEP rotation outputs as normalised 16-bit
    integers (True), float32 (False), or as each clip says (None: its
    ``extras["quantized_rotations"]``, set by ``animkit.ops.compress``).
    """
    pygltflib = require("pygltflib", "writing glTF", "gltf")  # a MissingDependencyError with the install hint

    path = Path(path)
    binary = path.suffix.lower() == ".glb"
    if source is None and isinstance(scene.extras.get("source_path"), str | os.PathLike):
        source = scene.extras["source_path"]
    require_finite(scene, f"{path}: not written")  # NaN / infinity never reach the JSON or the buffers
    with Outputs(overwrite) as outputs:
        tmp = outputs.reserve(path)  # reserved first: renamed into place last, after its sidecars
        if not binary and not overwrite:
            outputs.check(path.parent / (path.stem + ".bin"))  # refused before any texture is written
        options = {"max_influences": max_influences, "resample_rate": resample_rate,
                   "source": None if source is None else Path(source), "outputs": outputs,
                   "quantize_rotations": quantize_rotations}
        gltf, blob, report = build(scene, path, binary, options, progress)
        if progress:
            progress("writing", 0, 1)
        if blob:
            gltf.buffers = [pygltflib.Buffer(byteLength=len(blob))]
        if binary:
            if blob:
                gltf.set_binary_blob(blob)
            gltf.save_binary(str(tmp))
        else:
            if blob:
                bin_name = path.stem + ".bin"
                outputs.reserve(path.parent / bin_name).write_bytes(blob)
                gltf.buffers[0].uri = bin_name
            tmp.write_text(gltf.to_json(separators=(",", ":")), encoding="utf-8")
    report.bytes = path.stat().st_size
    report.files = [path, *(f for f in outputs.written if f != path)]
    if progress:
        progress("writing", 1, 1)
    return report


def save(scene: Scene, path: str | os.PathLike[str], **options: Any) -> None:
    """Registry entry point: ``write_gltf``, with each loss emitted as a LossyConversionWarning."""
    report = write_gltf(scene, path, **options)
    for line in report.lost:
        warnings.warn(line, LossyConversionWarning, stacklevel=3)
