"""Scene invariants, one small check each.

``validate(scene)`` runs every check and returns the findings (strings); with
``raise_errors=True`` (the default) it raises ``ValidationError`` listing them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from operator import attrgetter
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import ValidationError
from animkit.scene.model import INTERPOLATIONS, ONE_HOT_INTERPOLATIONS, PATH_WIDTH, PATHS, Animation, Sampler, Scene

try:
    from animkit import _native as _built
except ImportError:  # not built: the NumPy path runs
    _built = None
_native: Any = _built  # the compiled module (a C extension: no type information), or None
COMPILED = _native is not None and not native_disabled()
"""Whether ``all_finite`` runs ``_native.all_finite`` (built, and ANIMKIT_NO_NATIVE unset at import)."""
_OWNERS = COMPILED and hasattr(_native, "owners_finite")
"""Whether ``finite_arrays`` asks ``_native.owners_finite`` first."""
_WEIGHTS = COMPILED and hasattr(_native, "weights_ok")
"""Whether ``plain_weights`` asks ``_native.weights_ok``."""

QUAT_TOL = 1e-3
WEIGHT_TOL = 1e-3


def _plainly_unit(q: np.ndarray) -> np.ndarray:
    """Per row of the (n, 4) quaternions ``q``: True when its length is within QUAT_TOL / 2 of 1 (squared lengths,
    in q's dtype), so that the exact check (float64 norms, within QUAT_TOL) passes it too; False for NaN."""
    c = q.T  # four column views: four products and three sums over the rows (einsum's 4-wide rows cost more)
    squared: np.ndarray = c[0] * c[0]
    for k in (1, 2, 3):
        squared += c[k] * c[k]
    return (squared >= (1.0 - QUAT_TOL / 2) ** 2) & (squared <= (1.0 + QUAT_TOL / 2) ** 2)


def _unsure_rotations(scene: Scene) -> set[int]:
    """Nodes whose rotation is not plainly of unit length (``_plainly_unit``, all nodes at once): only these
    need ``_check_hierarchy``'s exact test."""
    if not scene.nodes:
        return set()
    try:
        q = np.stack([node.rotation for node in scene.nodes]).astype(np.float64, copy=False)
    except ValueError:  # a rotation of another shape: test every node
        return set(range(len(scene.nodes)))
    if q.ndim != 2 or q.shape[1] != 4:
        return set(range(len(scene.nodes)))
    return set(np.flatnonzero(~_plainly_unit(q)).tolist())


def _check_hierarchy(scene: Scene) -> Iterator[str]:
    unsure = _unsure_rotations(scene)
    for i, node in enumerate(scene.nodes):
        if node.parent >= i:
            yield f"node {i} ({node.name!r}) comes before its parent {node.parent}"
        if node.parent < -1:
            yield f"node {i} ({node.name!r}) has invalid parent {node.parent}"
        if node.mesh is not None and not 0 <= node.mesh < len(scene.meshes):
            yield f"node {i} ({node.name!r}) names mesh {node.mesh} of {len(scene.meshes)}"
        if node.skin is not None and not 0 <= node.skin < len(scene.skins):
            yield f"node {i} ({node.name!r}) names skin {node.skin} of {len(scene.skins)}"
        if i in unsure and abs(np.linalg.norm(node.rotation) - 1.0) > QUAT_TOL:
            yield f"node {i} ({node.name!r}) rotation is not a unit quaternion"


def row_sums(w: np.ndarray) -> np.ndarray:
    """``w.sum(axis=1, dtype=np.float64)`` of a (V, K) array, the same numbers: for K < 8 (NumPy then adds each
    row in order, from +0.0) as K column additions in float64, a third of the cost of the casting reduction."""
    if w.ndim != 2 or not 0 < w.shape[1] < 8:
        sums: np.ndarray = w.sum(axis=1, dtype=np.float64)
        return sums
    columns = w.T
    sums = np.zeros(w.shape[0])
    for k in range(w.shape[1]):
        sums += columns[k]
    return sums


def plain_weights(w: np.ndarray, compiled: bool | None = None) -> bool:
    """True when the (V, K) skin weights ``w`` plainly need nothing: no weight below 0 and every row sum
    (``row_sums``) neither 0 nor further than WEIGHT_TOL from 1; then ``_check_meshes`` finds nothing in them and
    ``fixups.normalise_weights`` changes nothing.  False: ask those checks (any other array, or without C).
    ``compiled``: None runs ``_native.weights_ok`` (one pass, float32 (V, K < 8) only) when built, False answers
    False."""
    return bool((_WEIGHTS if compiled is None else compiled) and _native.weights_ok(w, WEIGHT_TOL) == 1)


def _check_meshes(scene: Scene) -> Iterator[str]:
    for i, mesh in enumerate(scene.meshes):
        v = mesh.num_vertices
        if mesh.indices.size and int(mesh.indices.max()) >= v:
            yield f"mesh {i} ({mesh.name!r}) has a triangle index {int(mesh.indices.max())} >= {v} vertices"
        for attr in ("normals", "uvs", "colors", "joints", "weights"):
            a = getattr(mesh, attr)
            if a is not None and a.shape[0] != v:
                yield f"mesh {i} ({mesh.name!r}) {attr} has {a.shape[0]} rows for {v} vertices"
        if (mesh.joints is None) != (mesh.weights is None):
            yield f"mesh {i} ({mesh.name!r}) has joints without weights or weights without joints"
        elif mesh.joints is not None and mesh.weights is not None and mesh.weights.shape[0] == v:
            if mesh.joints.shape != mesh.weights.shape:
                yield f"mesh {i} ({mesh.name!r}) joints {mesh.joints.shape} and weights {mesh.weights.shape} differ"
            if not plain_weights(mesh.weights):  # else neither check below finds anything
                sums = row_sums(mesh.weights)
                bad = np.flatnonzero(np.abs(sums - 1.0) > WEIGHT_TOL)
                if bad.size:
                    yield (f"mesh {i} ({mesh.name!r}) has {bad.size} vertices whose weights do not sum to 1 "
                           f"(vertex {int(bad[0])}: {sums[bad[0]]:.6g})")
                if (mesh.weights < 0).any():
                    yield f"mesh {i} ({mesh.name!r}) has negative skin weights"
        if mesh.material is not None and not 0 <= mesh.material < len(scene.materials):
            yield f"mesh {i} ({mesh.name!r}) names material {mesh.material} of {len(scene.materials)}"
        if mesh.morph_targets is not None and mesh.morph_targets.shape[1:] != (v, 3):
            yield f"mesh {i} ({mesh.name!r}) morph targets have shape {mesh.morph_targets.shape}"


def _check_skins(scene: Scene) -> Iterator[str]:
    n = len(scene.nodes)
    for i, skin in enumerate(scene.skins):
        if skin.joints.size and (skin.joints.min() < 0 or skin.joints.max() >= n):
            yield f"skin {i} names a joint node outside 0..{n - 1}"
        if skin.inverse_bind.shape[0] != skin.joints.shape[0]:
            yield f"skin {i} has {skin.inverse_bind.shape[0]} inverse bind matrices for {skin.joints.shape[0]} joints"
    users: dict[Any, list[Any]] = {}  # mesh -> the skins of its nodes, in node order (one pass, not one a mesh)
    for nd in scene.nodes:
        if nd.mesh is not None and nd.skin is not None:
            users.setdefault(nd.mesh, []).append(nd.skin)
    for m, mesh in enumerate(scene.meshes):
        if mesh.joints is None or not mesh.joints.size:
            continue
        top = int(mesh.joints.max())  # once a mesh, however many nodes use it
        for s in users.get(m, ()):
            if top >= scene.skins[s].num_joints:
                yield f"mesh {m} ({mesh.name!r}) uses joint {top} of skin {s} with {scene.skins[s].num_joints}"


def _check_one_hot(smp: Sampler, label: str) -> Iterator[str]:
    """A one-hot sampler: one frame per key, each naming one of its ``num_targets`` targets."""
    if smp.frames is None:
        return
    if smp.frames.shape[0] != smp.num_keys:
        yield f"{label} has {smp.frames.shape[0]} one-hot frames for {smp.num_keys} keys"
    if smp.frames.size and (smp.frames.min() < 0 or smp.frames.max() >= smp.num_targets):
        yield f"{label} one-hot frames {int(smp.frames.min())}..{int(smp.frames.max())} are outside 0..{smp.num_targets - 1}"
    if smp.interpolation not in ONE_HOT_INTERPOLATIONS:
        yield f"{label} is one-hot with interpolation {smp.interpolation!r} (STEP or LINEAR only)"


def surely_unit(rotations: list[np.ndarray], compiled: bool | None = None) -> bool:
    """True when every row of the (K, 4) float32 arrays is plainly a unit quaternion (``_plainly_unit``), so
    that the exact check passes them too; False when any may fail it (or is not finite, or any array is not
    (K, 4) float32): then ask the exact check.  Squared lengths in float32, one pass over all keys.
    ``compiled``: None runs ``_native.unit_rows`` (the same float32 sums, every array in one call) when
    ``COMPILED``, False the NumPy path (also where the C call declines an array)."""
    if COMPILED if compiled is None else compiled:
        verdict = _native.unit_rows(rotations, _UNIT_LO, _UNIT_HI)
        if verdict >= 0:
            return bool(verdict)
    if any(r.ndim != 2 or r.shape[1] != 4 or r.dtype != np.float32 for r in rotations):
        return False
    if sum(r.shape[0] for r in rotations) >= 1024 * len(rotations):  # long tracks: no copy into one array
        return all(bool(_plainly_unit(r).all()) for r in rotations)
    rows = np.concatenate(rotations) if len(rotations) > 1 else rotations[0]
    return bool(_plainly_unit(rows).all())


_UNIT_LO, _UNIT_HI = float(np.float32((1.0 - QUAT_TOL / 2) ** 2)), float(np.float32((1.0 + QUAT_TOL / 2) ** 2))
"""``_plainly_unit``'s bounds as a float32 array is compared with them (NumPy casts the Python float to float32)."""
UNIT_BOUNDS = (_UNIT_LO, _UNIT_HI)
"""``surely_unit``'s squared-length bounds (for a compiled loader that checks its rotations itself)."""


def strictly_increasing(times: list[np.ndarray], compiled: bool | None = None) -> bool:
    """True when every one of the 1-D key time arrays strictly increases (``np.diff(t) > 0``, the rule of
    ``_check_animations``), all of them in one pass rather than one NumPy call per sampler.
    ``compiled``: as in ``surely_unit`` (``_native.increasing``, for C-contiguous float64 arrays)."""
    if COMPILED if compiled is None else compiled:
        verdict = _native.increasing(times)
        if verdict >= 0:
            return bool(verdict)
    times = [x for x in times if x.shape[0] > 1]
    if not times:
        return True
    t = np.concatenate(times)
    bad = t[1:] - t[:-1] <= 0  # np.diff's numbers
    bad[np.cumsum([x.shape[0] for x in times])[:-1] - 1] = False  # one array's last key to the next's first
    return not bad.any()


def _keys_and_rotations_ok(scene: Scene, proven: frozenset[int] = frozenset()) -> bool:
    """True when every sampler's times strictly increase and every rotation channel's keys are unit
    quaternions: the two numeric checks of ``_check_animations``, over all samplers at once (of the animations
    not in ``proven``, whose numbers passed them)."""
    times: list[np.ndarray] = []
    rotations: list[np.ndarray] = []
    for anim in scene.animations:
        if id(anim) in proven:
            continue
        times.extend(map(_TIMES, anim.samplers))  # smp.times of each
        for ch in anim.channels:
            if ch.path == "rotation" and 0 <= ch.sampler < len(anim.samplers):
                smp = anim.samplers[ch.sampler]
                if smp.num_keys and smp.frames is None:
                    rotations.append(smp.values)
    return strictly_increasing(times) and (not rotations or surely_unit(rotations))


_PLAIN_INTERPOLATIONS = ("STEP", "LINEAR")
_TIMES = attrgetter("times")


def _plainly_fine(anim: Animation, num_nodes: int) -> bool:
    """True when ``_check_animations`` finds nothing in ``anim`` (given its key times and rotations passed
    ``_keys_and_rotations_ok``): every sampler has keys and 2-D values, is not one-hot, and is STEP, LINEAR or
    CUBICSPLINE with both tangents; every channel drives a TRS path of a node in range through a sampler in
    range whose values have the path's width.  Over plain attribute reads, not a generator step per check
    (a file has hundreds of samplers); False sends the animation through the checks one by one."""
    samplers = anim.samplers
    if not all(s.frames is None and s.times.shape[0] and s.values.ndim == 2
               and (s.interpolation in _PLAIN_INTERPOLATIONS or (s.interpolation == "CUBICSPLINE"
                                                                 and s.in_tangents is not None
                                                                 and s.out_tangents is not None))
               for s in samplers):
        return False
    m = len(samplers)
    return all(type(c.sampler) is int and 0 <= c.sampler < m and type(c.node) is int and 0 <= c.node < num_nodes
               and PATH_WIDTH.get(c.path) == samplers[c.sampler].values.shape[1] for c in anim.channels)


def _nodes_in_range(anim: Animation, num_nodes: int) -> bool:
    """The node part of ``_plainly_fine``: every channel drives a node (an int) in range."""
    return all(type(c.node) is int and 0 <= c.node < num_nodes for c in anim.channels)


def _check_animations(scene: Scene, proven: frozenset[int] = frozenset()) -> Iterator[str]:
    """``proven``: the ids of animations whose samplers the caller vouches for (``validate``): only their channels'
    nodes are looked at (``_nodes_in_range``)."""
    numbers_ok = _keys_and_rotations_ok(scene, proven)  # then the loop below skips its per-sampler NumPy calls
    for a, anim in enumerate(scene.animations):
        if id(anim) in proven and _nodes_in_range(anim, len(scene.nodes)):
            continue  # nothing below would be found
        if numbers_ok and _plainly_fine(anim, len(scene.nodes)):
            continue  # nothing below would be found
        label = f"animation {a} ({anim.name!r})"
        for s, smp in enumerate(anim.samplers):
            if smp.interpolation not in INTERPOLATIONS:
                yield f"{label} sampler {s} has unknown interpolation {smp.interpolation!r}"
            if smp.num_keys == 0:
                yield f"{label} sampler {s} has no keys"
            elif not numbers_ok and np.any(np.diff(smp.times) <= 0):
                yield f"{label} sampler {s} times are not strictly increasing"
            if smp.frames is not None:
                yield from _check_one_hot(smp, f"{label} sampler {s}")
            if smp.interpolation == "CUBICSPLINE" and (smp.in_tangents is None or smp.out_tangents is None):
                yield f"{label} sampler {s} is CUBICSPLINE without tangents"
            if smp.interpolation == "TCB" and (smp.in_tangents is None or smp.out_tangents is None or smp.tcb is None):
                yield f"{label} sampler {s} is TCB without tangents or tcb parameters"
        for c, ch in enumerate(anim.channels):
            if not 0 <= ch.sampler < len(anim.samplers):
                yield f"{label} channel {c} names sampler {ch.sampler} of {len(anim.samplers)}"
                continue
            if not 0 <= ch.node < len(scene.nodes):
                yield f"{label} channel {c} names node {ch.node} of {len(scene.nodes)}"
                continue
            if ch.path not in PATHS:
                yield f"{label} channel {c} has unknown path {ch.path!r}"
                continue
            smp = anim.samplers[ch.sampler]
            width = PATH_WIDTH.get(ch.path)
            if smp.frames is not None and ch.path != "weights":
                yield f"{label} channel {c} drives {ch.path} with a one-hot (morph weights) sampler"
            elif width is not None and smp.width != width:
                yield f"{label} channel {c} ({ch.path}) values have {smp.width} components"
            if not numbers_ok and ch.path == "rotation" and smp.num_keys and smp.frames is None:
                norms = np.linalg.norm(smp.values.astype(np.float64), axis=1)
                if np.any(np.abs(norms - 1.0) > QUAT_TOL):
                    yield f"{label} channel {c} has rotation keys that are not unit quaternions"
            if ch.path == "weights":
                mesh = scene.nodes[ch.node].mesh
                if mesh is None:
                    yield f"{label} channel {c} animates weights of node {ch.node}, which has no mesh"
                elif smp.width != (targets := scene.meshes[mesh].num_morph_targets):
                    yield f"{label} channel {c} has {smp.width} weights for {targets} targets"


MESH_ARRAYS = ("positions", "normals", "uvs", "colors", "weights", "morph_targets", "morph_normals")
SAMPLER_ARRAYS = ("times", "values", "in_tangents", "out_tangents", "tcb")


def _first_bad(a: np.ndarray) -> str | None:
    """'N non-finite values (first at row R)' for an array with NaN or infinity, else None (one pass)."""
    ok = np.isfinite(a)
    if ok.all():
        return None
    bad = ~ok
    row = int(np.flatnonzero(bad.reshape(a.shape[0], -1).any(axis=1))[0]) if a.ndim > 1 else int(np.flatnonzero(bad)[0])
    return f"{int(bad.sum())} non-finite values (first at row {row})"


SMALL = 4096
"""Arrays with fewer elements than this are checked together, one isfinite over their concatenation."""


def _arrays(scene: Scene, proven: frozenset[int] = frozenset()) -> list[np.ndarray]:
    """Every array ``nonfinite`` looks at (a list built with plain attribute reads: a scene has thousands), but
    those of the samplers of the animations in ``proven`` (finite, as ``validate``'s caller vouches)."""
    out: list[np.ndarray] = []
    add = out.append
    for node in scene.nodes:
        add(node.translation)
        add(node.rotation)
        add(node.scale)
    for mesh in scene.meshes:
        for attr in MESH_ARRAYS[:-2] if mesh.morph_pending else MESH_ARRAYS:  # pending: finite by construction
            if (a := getattr(mesh, attr)) is not None:
                add(a)
    for skin in scene.skins:
        add(skin.inverse_bind)
    for anim in scene.animations:
        if id(anim) in proven:
            continue
        for smp in anim.samplers:
            for a in (smp.times, smp.values, smp.in_tangents, smp.out_tangents, smp.tcb):  # SAMPLER_ARRAYS
                if a is not None:
                    add(a)
    return out


def finite_arrays(arrays: Iterable[np.ndarray], compiled: bool | None = None) -> bool:
    """True when none of ``arrays`` holds NaN or infinity.

    Views are checked through the array that owns their memory, once for all
    its views (a loader that cuts thousands of samplers out of one block has
    one check to make, not thousands); that owner is a superset, so when it
    is not all finite the arrays themselves are checked, exactly.
    ``compiled``: None runs ``_native.all_finite`` (every array in one call) when ``COMPILED``,
    False the NumPy path (also where the C call declines an array).
    """
    arrays = list(arrays)
    if (_OWNERS if compiled is None else compiled) and _native.owners_finite(arrays, np.ndarray) == 1:
        return True  # the owners, found and checked in one C call (any other verdict: the path below decides)
    owners: dict[int, np.ndarray] = {}
    for a in arrays:
        b = a.base
        if b is None:
            owners[id(a)] = a
        elif type(b) is np.ndarray and (b.dtype is a.dtype or b.dtype == a.dtype):  # base: the memory's owner
            owners[id(b)] = b
        else:  # an intermediate view, or memory NumPy does not own
            owners[id(a)] = a
    check = _finite_compiled if (COMPILED if compiled is None else compiled) else _finite
    return check(list(owners.values())) or check(arrays)


def _finite_compiled(arrays: list[np.ndarray]) -> bool:
    verdict = _native.all_finite(arrays)
    return bool(verdict) if verdict >= 0 else _finite(arrays)


def _finite(arrays: Iterable[np.ndarray]) -> bool:
    """The NumPy path: large arrays one by one, small ones together."""
    small = []
    for a in arrays:
        if a.size >= SMALL:
            if not np.isfinite(a).all():
                return False
        elif a.size:
            small.append(a.reshape(-1))
    return not small or bool(np.isfinite(np.concatenate(small, dtype=np.float64)).all())


def all_finite(scene: Scene, compiled: bool | None = None, proven: frozenset[int] = frozenset()) -> bool:
    """True when no array of the scene holds NaN or infinity (``finite_arrays``; ``compiled`` as there; the
    samplers of ``proven`` animations are not looked at, see ``validate``).

    One check per scene rather than per array: a file has thousands of small
    node and key arrays, where the per-call cost of isfinite is the whole cost.
    """
    return finite_arrays(_arrays(scene, proven), compiled)


def nonfinite(scene: Scene, proven: frozenset[int] = frozenset()) -> Iterator[str]:
    """Every array of the scene holding NaN or infinity, named: node transforms, mesh vertex data and
    morph targets, inverse bind matrices, key times, values and tangents.  Loaders raise FormatError
    with these, writers refuse to write them."""
    if all_finite(scene, proven=proven):  # the usual case, in one pass; the loops below name what is not
        return
    for i, node in enumerate(scene.nodes):
        for attr in ("translation", "rotation", "scale"):
            if (why := _first_bad(np.asarray(getattr(node, attr), dtype=np.float64))) is not None:
                yield f"node {i} ({node.name!r}) {attr}: {why}"
    for i, mesh in enumerate(scene.meshes):
        for attr in MESH_ARRAYS:
            a = getattr(mesh, attr)
            if a is not None and (why := _first_bad(a)) is not None:
                yield f"mesh {i} ({mesh.name!r}) {attr}: {why}"
    for i, skin in enumerate(scene.skins):
        if (why := _first_bad(skin.inverse_bind)) is not None:
            yield f"skin {i} ({skin.name!r}) inverse_bind: {why}"
    for a, anim in enumerate(scene.animations):
        for s, smp in enumerate(anim.samplers):
            for attr in SAMPLER_ARRAYS:
                arr = getattr(smp, attr)
                if arr is not None and arr.size and (why := _first_bad(arr)) is not None:
                    yield f"animation {a} ({anim.name!r}) sampler {s} {attr}: {why}"


def require_finite(scene: Scene, what: str) -> None:
    """Raise ValidationError naming every non-finite array (``what``: who asks, e.g. 'glTF writer')."""
    found = list(nonfinite(scene))
    if found:
        raise ValidationError([f"{what}: {f}" for f in found])


CHECKS: tuple[Callable[[Scene], Iterator[str]], ...] = (
    nonfinite,
    _check_hierarchy,
    _check_meshes,
    _check_skins,
    _check_animations,
)


PROVABLE: tuple[Callable[..., Iterator[str]], ...] = (nonfinite, _check_animations)
"""The checks that take ``validate``'s ``proven`` animations."""


def validate(scene: Scene, raise_errors: bool = True, proven: Iterable[Animation] = ()) -> list[str]:
    """Run every invariant check; raise ValidationError unless ``raise_errors`` is False.

    ``proven``: animations of the scene whose samplers the caller built and checked itself, so that what the
    checks find in them is nothing but what their channels' nodes may give: every sampler STEP or LINEAR, not
    one-hot, with keys, its times strictly increasing, its values 2-D and every number finite, every channel
    naming a sampler in range with a TRS path of its width and rotations plainly of unit length
    (``surely_unit``).  Their samplers are not looked at again (a loader's proof, e.g. the glTF reader's compiled
    animations); the findings are the same."""
    known = frozenset(map(id, proven))
    findings = [f for check in CHECKS for f in (check(scene, known) if known and check in PROVABLE  # type: ignore[call-arg]
                                                  else check(scene))]
    if findings and raise_errors:
        raise ValidationError(findings)
    return findings
