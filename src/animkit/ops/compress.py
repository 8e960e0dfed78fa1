"""Skeletal clip compression under one hierarchical error bound, in plain glTF terms.

``compress_clip(scene, animation, max_error)`` returns a clip whose virtual
vertices (``animkit.ops.pose_error``: origin and shell points of every node,
through the whole chain, at every original sample time) stay within
``max_error`` of the original's, with as few bytes as glTF can store:

1. Budget.  A track's error moves everything below its node, and errors along a
   chain add up at worst; so track t on node n gets ``s * share_n * max_error``
   of displacement, share_n = 1 / (most tracks on any root-to-leaf chain through
   n), turned into the track's own units with the node's lever length (the
   farthest virtual vertex below it; rotation: chord 2 sin(a / 2) * lever,
   translation: the parent's scale, scale: the lever).
2. Keys per track.  Ramer-Douglas-Peucker's split tree is built once per track
   (``reduce.rdp_thresholds``), so every tolerance costs one comparison per key.
   CUBICSPLINE / TCB tracks are resampled at 60 keys per second and reduced as
   LINEAR, used where that is smaller than the spline (else kept as they are).
   A track within its tolerance of its first key keeps that key alone.
3. Storage.  A track keeps either its chosen keys with their own times, or all
   its keys sharing the clip's time accessor with the other dense tracks
   (noisy motion capture: key times would cost more than the keys saved);
   rotations are 16-bit normalised integers when ``quantize`` (``ops.quantize``;
   the decoded values are what is measured and written).
4. Search.  The largest s that keeps the *measured* error within the bound
   (0.2 % kept in reserve for players that slerp where animkit lerps nearly
   equal quaternions; the chain sum is a worst case, so s usually ends above 1), by doubling and
   bisection; then, per track, largest first, a looser tolerance is kept where
   the measured bound still holds.  Each check evaluates the whole clip at once.
5. Rest values.  A track written as one key whose nodes' rest value is within
   its tolerance of every key loses its channel (the node shows its rest
   value), kept only if the measured bound still holds.
6. Compensation (``compensate=True``, opt-in).  Tracks are reduced parents first
   and each child's rotation target is re-derived from its parent as
   approximated (``Compensation``), so a parent's error moves its child's origin
   and no further; levers stop there.  Both ways are searched and the smaller
   kept.  It pays where children take back their parent's jitter (a jitter
   pair: 482 -> 36 keys); on CMU 01_01 it is 3 % smaller at several times the
   time (the targets change with every budget, so RDP runs afresh each time).
7. Optimum.  Under the final per-track tolerances the fewest keys per track are
   found exactly (``reduce.optimal_keep``, a dynamic programme); where that is
   fewer than RDP's and the measured bound still holds, they are written.  The
   report gives both counts, so the gap of the greedy method is a number.

Weights (morph) channels are left as they are here (see ``compress_frames``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from animkit.anim.hierarchy import depth_levels
from animkit.anim.sampling import sample
from animkit.ops.fit import fit_keys
from animkit.ops.humanoid import ancestors
from animkit.ops.pose_error import ERROR_FRACTION, SPLINE_RATE, ErrorMeter, evaluation_times
from animkit.ops.quantize import quantized
from animkit.ops.reduce import (
    constant_within,
    joint_keep_mask,
    keep_mask,
    optimal_keep,
    quat_angle_deg,
    rdp_thresholds,
)
from animkit.scene.model import Animation, Sampler, Scene
from animkit.scene.transforms import matrix3_to_quat

TRS = ("translation", "rotation", "scale")
SEARCH_STEPS = 6  # bisection steps of the budget scale
SCALE_RANGE = (2.0 ** -8, 2.0 ** 10)
REFINE_FACTORS = (4.0, 2.0)
SHARE_ROUNDS = 3  # rounds of ``shared_keys``: joint keys, then the tracks they cost more leave
#: the search keeps the measured error within this fraction of the bound: animkit lerps and normalises
#: quaternions less than 3.6 degrees apart where an exact slerp (three.js) differs by up to ~0.2 % of the error
PLAYER_MARGIN = 0.998


@dataclass
class Track:
    """One TRS sampler being compressed: its keys as LINEAR/STEP, and what a displacement costs it.

    keys : the sampler reduced (the source, or a spline resampled as LINEAR);
    stored : those values as written (16-bit decoded rotations when quantised);
    per_unit : track units (degrees for rotations) allowed per scene unit of
    displacement, as a function ``tolerance(displacement)``; share : budget share.
    """

    sampler: int
    path: str
    source: Sampler
    keys: Sampler
    stored: np.ndarray
    lever: float
    parent_scale: float
    share: float
    thresholds: np.ndarray | None = None
    factor: float = 1.0
    shared_times: bool = False
    joint: bool = False  # on keys chosen with other tracks (``shared_keys``): its own keys, times shared
    fitted: bool = False  # keys are least-squares fitted values (``ops.fit``), not samples: stored holds them

    @property
    def rotation(self) -> bool:
        return self.path == "rotation"

    def tolerance(self, displacement: float) -> float:
        """The track's own tolerance for a displacement budget (scene units)."""
        if self.rotation:
            return float(np.degrees(2.0 * np.arcsin(min(displacement / (2.0 * max(self.lever, 1e-300)), 1.0))))
        if self.path == "translation":
            return displacement / max(self.parent_scale, 1e-300)
        return displacement / max(self.lever, 1e-300)

    def value_bytes(self, quantize: bool) -> int:
        """Bytes of one key's output: 8 for a 16-bit quaternion, else 4 per float (x3 for a spline)."""
        width = self.keys.values.shape[1]
        per = 2 if quantize and self.rotation else 4
        result: int = width * per
        return result


def _kept(track: Track, tol: float) -> np.ndarray:
    """(K,) bool keys of ``track.keys`` needed within ``tol`` (RDP; STEP holds; one key when constant)."""
    keys = track.keys
    if constant_within(track.stored, tol, track.rotation):
        mask = np.zeros(keys.num_keys, dtype=bool)
        mask[0] = True
        return mask
    if track.thresholds is not None:
        return track.thresholds > tol
    return keep_mask(keys.times, track.stored, tol, track.rotation, step=keys.interpolation == "STEP")


def _choice(track: Track, mask: np.ndarray, quantize: bool) -> tuple[Sampler, int]:
    """The sampler written for ``mask`` and its bytes: own keys, all keys on shared times, or the spline."""
    vb = track.value_bytes(quantize)
    n = int(mask.sum())
    if track.joint:
        return Sampler(track.keys.times[mask], track.stored[mask], track.keys.interpolation), n * vb
    own = n * (4 + vb)
    options = [(own, "own")]
    if track.shared_times:
        options.append((track.keys.num_keys * vb, "dense"))
    if track.source.interpolation not in ("LINEAR", "STEP"):
        options.append((track.source.num_keys * (4 + 3 * 4 * track.keys.values.shape[1]), "spline"))
    cost, kind = min(options)
    if kind == "spline":
        return track.source, cost
    if kind == "dense":
        return Sampler(track.keys.times, track.stored, track.keys.interpolation), cost
    return Sampler(track.keys.times[mask], track.stored[mask], track.keys.interpolation), cost


@dataclass
class ClipReport:
    """What ``compress_clip`` did to one clip, in numbers (lengths in scene units).

    raw_bytes : float32 values of every key (no times); qvv_bytes : ACL's raw
    measure, a float32 rotation, translation and scale (10 floats) for every
    animated node at every sample time, constant parts included; bytes_before /
    bytes_after : the clip's glTF accessor bytes (float32 times, shared where
    equal, and outputs) as stored before and as written after; max_error /
    p99_error : virtual-vertex error (``pose_error``), ``mesh_error`` (max, p99)
    on mesh vertices; keys_rdp / keys_optimal : keys needed per track under the
    final per-track tolerances by RDP and by the exact optimum (over the tracks
    where the optimum was computed, ``tracks_optimal`` of them); bytes_by_kind :
    bytes_after split into times and each path's outputs; tracks_rest : channels
    dropped at their rest value; compensated : the written clip is the
    compensated one.
    """

    name: str
    keys_before: int
    keys_after: int
    raw_bytes: int
    qvv_bytes: int
    bytes_before: int
    bytes_after: int
    bound: float
    max_error: float
    p99_error: float
    size: float
    shell_distance: float
    quantized: bool
    keys_rdp: int = 0
    keys_optimal: int | None = None
    keys_written_rdp: int = 0
    tracks: int = 0
    tracks_optimal: int = 0
    tracks_dense: int = 0
    tracks_constant: int = 0
    tracks_spline_kept: int = 0
    tracks_rest: int = 0
    tracks_joint: int = 0
    tracks_fitted: int = 0
    fps: float | None = None
    raw_bytes_source: int = 0
    source_error: tuple[float, float] | None = None
    optimal_used: bool = False
    budget_scale: float = 1.0
    evaluations: int = 0
    seconds: float = 0.0
    mesh_error: tuple[float, float] | None = None
    worst: tuple[float, int] | None = None
    by_path: dict[str, tuple[int, int]] = field(default_factory=dict)
    compensated: bool = False
    bytes_by_kind: dict[str, int] = field(default_factory=dict)

    @property
    def ratio(self) -> float:
        """raw float32 keys / bytes written."""
        return self.raw_bytes / max(self.bytes_after, 1)

    @property
    def ratio_source(self) -> float:
        """raw float32 keys of the clip as loaded (before ``fps`` resampling) / bytes written."""
        return (self.raw_bytes_source or self.raw_bytes) / max(self.bytes_after, 1)

    @property
    def ratio_qvv(self) -> float:
        """ACL's measure (see ``qvv_bytes``) / bytes written."""
        return self.qvv_bytes / max(self.bytes_after, 1)

    @property
    def gap_to_optimal(self) -> float | None:
        """RDP's keys over the optimum's, minus 1, on the tracks where the optimum was computed."""
        if not self.keys_optimal:
            return None
        return self.keys_rdp / self.keys_optimal - 1.0

    def as_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in self.__dict__.items()}
        out.update(ratio=self.ratio, ratio_qvv=self.ratio_qvv, ratio_source=self.ratio_source, gap_to_optimal=self.gap_to_optimal,
                   max_error_fraction=self.max_error / self.size, p99_error_fraction=self.p99_error / self.size)
        return out


# -- bytes ----------------------------------------------------------------------------------------


def output_bytes(smp: Sampler, path: str, quantize: bool) -> int:
    """Bytes of one sampler's glTF output accessor (one-hot weights are written dense)."""
    per = 2 if quantize and path == "rotation" and smp.interpolation in ("LINEAR", "STEP") else 4
    per_key = 3 if smp.interpolation in ("CUBICSPLINE", "TCB") else 1
    return smp.num_keys * smp.width * per * per_key


def animation_bytes(animation: Animation, quantize: bool = False) -> int:
    """glTF accessor bytes of a clip: float32 key times (one accessor per distinct set) and outputs."""
    paths = {c.sampler: c.path for c in animation.channels}
    inputs = {s.times.astype(np.float32).tobytes() for i, s in enumerate(animation.samplers) if i in paths}
    outputs = sum(output_bytes(s, paths[i], quantize) for i, s in enumerate(animation.samplers) if i in paths)
    return int(sum(len(b) for b in inputs) + outputs)


def bytes_by_kind(animation: Animation, quantize: bool = False) -> dict[str, int]:
    """``animation_bytes`` split into ``times`` (each distinct set once) and the outputs of each path."""
    paths = {c.sampler: c.path for c in animation.channels}
    out: dict[str, int] = {"times": 0}
    seen: set[bytes] = set()
    for i, smp in enumerate(animation.samplers):
        if i not in paths:
            continue
        key = smp.times.astype(np.float32).tobytes()
        if key not in seen:
            seen.add(key)
            out["times"] += len(key)
        out[paths[i]] = out.get(paths[i], 0) + output_bytes(smp, paths[i], quantize)
    return out


def qvv_bytes(animation: Animation, samples: int) -> int:
    """ACL's raw size: 10 float32 (rotation, translation, scale) per animated node per sample time."""
    return 40 * len({c.node for c in animation.channels if c.path in TRS}) * samples


def raw_bytes(animation: Animation) -> int:
    """float32 values of every key of every channel's sampler, no times (the uncompressed clip)."""
    used = {c.sampler for c in animation.channels}
    return int(sum(s.num_keys * s.width * 4 for i, s in enumerate(animation.samplers) if i in used))


# -- building the tracks ----------------------------------------------------------------------------


def budget_shares(scene: Scene, nodes_of_track: list[list[int]]) -> np.ndarray:
    """(tracks,) 1 / (most tracks on any root-to-leaf chain through the track's nodes)."""
    parents = scene.parents
    n = len(parents)
    count = np.zeros(n, dtype=np.int64)
    for nodes in nodes_of_track:
        for node in set(nodes):
            count[node] += 1
    above = count.copy()
    for i in range(n):  # parents first
        if parents[i] >= 0:
            above[i] += above[parents[i]]
    through = above.copy()
    for i in range(n - 1, -1, -1):  # children last: push the deepest chain up
        if parents[i] >= 0:
            through[parents[i]] = max(through[parents[i]], through[i])
    return np.array([1.0 / max(int(through[nodes].max()), 1) for nodes in nodes_of_track])


def _as_linear(smp: Sampler, rotation: bool, rate: float) -> Sampler:
    """LINEAR / STEP samplers as they are; a spline resampled as LINEAR at ``rate`` keys per second."""
    if smp.interpolation in ("LINEAR", "STEP"):
        return smp
    if smp.num_keys < 2:
        return Sampler(smp.times, smp.values, "LINEAR")
    n = int(np.ceil((smp.times[-1] - smp.times[0]) * rate)) + 1
    times = np.union1d(smp.times, np.linspace(smp.times[0], smp.times[-1], max(n, 2)))
    return Sampler(times, sample(smp, times, rotation=rotation), "LINEAR")


def make_tracks(scene: Scene, animation: Animation, meter: ErrorMeter, quantize: bool,
                compensate: bool = False) -> list[Track]:
    """The TRS tracks of ``animation`` (one per sampler; a sampler on several nodes takes the strictest).

    compensate : rotation levers stop at the children that ``Compensation`` re-targets."""
    nodes: dict[int, list[int]] = {}
    paths: dict[int, str] = {}
    for ch in animation.channels:
        if ch.path in TRS and animation.samplers[ch.sampler].num_keys:
            nodes.setdefault(ch.sampler, []).append(ch.node)
            paths[ch.sampler] = ch.path
    order = sorted(nodes)
    shares = budget_shares(scene, [nodes[i] for i in order])
    lever = meter.lever_lengths(compensating_nodes(scene, animation, meter) if compensate else None)
    world_scale = np.linalg.norm(meter.world_ref[..., :3, :3], axis=-2).max(axis=(0, 2))
    parents = scene.parents
    time_sets: dict[bytes, int] = {}
    for i in order:
        key = animation.samplers[i].times.tobytes()
        time_sets[key] = time_sets.get(key, 0) + 1
    tracks = []
    for i, share in zip(order, shares, strict=True):
        smp, path = animation.samplers[i], paths[i]
        keys = _as_linear(smp, path == "rotation", SPLINE_RATE)
        stored = quantized(keys.values) if quantize and path == "rotation" else keys.values
        ps = [world_scale[parents[n]] if parents[n] >= 0 else 1.0 for n in nodes[i]]
        shared = keys is smp and time_sets[smp.times.tobytes()] > 1
        track = Track(i, path, smp, keys, stored, float(min(lever[nodes[i]])), float(max(ps)), float(share),
                      shared_times=shared)
        if keys.interpolation == "LINEAR" and keys.num_keys > 2:
            track.thresholds = rdp_thresholds(keys.times, stored, rotation=path == "rotation")
        tracks.append(track)
    return tracks


# -- compensation -----------------------------------------------------------------------------------

#: world scales this close to uniform let a child's rotation be re-derived from its parent's (R = Rp^T Rc)
UNIFORM_SCALE = 1e-6


def compensable(scene: Scene, animation: Animation, meter: ErrorMeter) -> dict[int, tuple[int, int, np.ndarray]]:
    """sampler -> (node, parent, indices of its key times in ``meter.times``) of the rotation tracks
    ``Compensation`` re-targets: LINEAR, on one node with a parent, not constant in the source, keyed
    at sample times; none when some world matrix has a non-uniform scale."""
    norms = np.linalg.norm(meter.world_ref[..., :3, :3], axis=-2)
    if not np.allclose(norms, norms[..., :1], rtol=UNIFORM_SCALE, atol=0.0):
        return {}
    uses: dict[int, list[int]] = {}
    for ch in animation.channels:
        uses.setdefault(ch.sampler, []).append(ch.node if ch.path == "rotation" else -1)
    parents = scene.parents
    out = {}
    for i, nodes in uses.items():
        smp = animation.samplers[i]
        if len(nodes) != 1 or nodes[0] < 0 or parents[nodes[0]] < 0 or smp.interpolation != "LINEAR":
            continue
        if smp.num_keys < 3 or not np.ptp(smp.values, axis=0).max() > 0:
            continue
        idx = np.clip(np.searchsorted(meter.times, smp.times), 0, meter.times.shape[0] - 1)
        if np.array_equal(meter.times[idx], smp.times):
            out[i] = (nodes[0], int(parents[nodes[0]]), idx)
    return out


def compensating_nodes(scene: Scene, animation: Animation, meter: ErrorMeter) -> np.ndarray:
    """(N,) bool: the nodes whose rotation ``Compensation`` re-targets."""
    mask = np.zeros(len(scene.nodes), dtype=bool)
    for node, _, _ in compensable(scene, animation, meter).values():
        mask[node] = True
    return mask


def unit_rotations(world: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations of uniformly scaled (..., 4, 4) matrices."""
    m = world[..., :3, :3]
    result: np.ndarray = m / np.linalg.norm(m[..., :, :1], axis=-2, keepdims=True)
    return result


class Compensation:
    """Children re-targeted to their parent's approximation (Unreal's "retarget" of linear key removal).

    Motion capture stores each joint relative to its parent, and the solver's
    jitter of a parent comes back, opposite, in its children (their world
    rotations are steadier than their local ones).  Reducing tracks parents
    first, each child's target becomes ``R^_parent(t)^T R_child(t)`` (the parent's
    rotation as approximated, quantised values included, against the child's
    original world rotation), so a parent's error turns its child's origin only
    and the rest of the subtree follows the original; levers stop at those
    children (``ErrorMeter.lever_lengths(blocked)``).
    """

    def __init__(self, meter: ErrorMeter, tracks: list[Track], quantize: bool) -> None:
        self.meter, self.quantize = meter, quantize
        scene, animation = meter.scene, meter.reference
        self.tracks = compensable(scene, animation, meter)
        levels = depth_levels(scene.parents)
        depth = np.zeros(len(scene.nodes), dtype=np.int64)
        for d, nodes in enumerate(levels):
            depth[nodes] = d
        by_depth: dict[int, list[int]] = {}
        for k, track in enumerate(tracks):
            if track.sampler in self.tracks:
                by_depth.setdefault(int(depth[self.tracks[track.sampler][0]]), []).append(k)
        self.levels = [by_depth[d] for d in sorted(by_depth)]

    def target(self, world: np.ndarray, track: Track) -> Track:
        """``track`` with its values re-derived from the approximated parent rotations in ``world``."""
        node, parent, idx = self.tracks[track.sampler]
        rel = np.swapaxes(unit_rotations(world[idx, parent]), -1, -2) @ unit_rotations(self.meter.world_ref[idx, node])
        q = matrix3_to_quat(rel)
        q *= np.where(np.einsum("ki,ki->k", q, track.keys.values) < 0, -1.0, 1.0)[:, None]
        stored = quantized(q) if self.quantize else q.astype(np.float32)
        return replace(track, stored=stored, thresholds=None)

    def candidate(self, search: Search, scale: float) -> Candidate:
        tracks = list(search.tracks)
        masks = [np.ones(t.keys.num_keys, dtype=bool) for t in tracks]
        for k, track in enumerate(tracks):
            if track.sampler not in self.tracks:
                masks[k] = _kept(track, search.tolerance(track, scale))
        for level in self.levels:
            world = self.meter.world(search.build((tracks, masks))[0])
            for k in level:
                tracks[k] = self.target(world, tracks[k])
                masks[k] = _kept(tracks[k], search.tolerance(tracks[k], scale))
        return tracks, masks


# -- the search ------------------------------------------------------------------------------------


Candidate = tuple[list["Track"], list[np.ndarray]]  # the tracks as written (values) and their key masks


class Search:
    """Candidate clips for a budget scale, each measured through the hierarchy (measured once per key set).

    compensate : children's rotation targets re-derived from their parent's
    *approximated* world rotation (``compensated``), so a parent's error is
    absorbed below it instead of swinging the whole subtree.
    """

    def __init__(self, animation: Animation, tracks: list[Track], meter: ErrorMeter, bound: float,
                 quantize: bool, compensate: bool = False) -> None:
        self.animation, self.tracks, self.meter = animation, tracks, meter
        self.bound, self.quantize = bound, quantize
        self.evaluations = 0
        self._seen: dict[bytes, bool] = {}
        self.compensation = Compensation(meter, tracks, quantize) if compensate else None
        if self.compensation is not None and not self.compensation.tracks:
            self.compensation = None

    def tolerance(self, track: Track, scale: float) -> float:
        return track.tolerance(scale * track.factor * track.share * self.bound)

    def candidate(self, scale: float) -> Candidate:
        """The tracks (re-targeted where compensated) and their key masks for a budget scale."""
        if self.compensation is not None:
            return self.compensation.candidate(self, scale)
        return self.tracks, [_kept(t, self.tolerance(t, scale)) for t in self.tracks]

    def build(self, cand: Candidate) -> tuple[Animation, int]:
        """The clip for a candidate, and its glTF bytes."""
        samplers = list(self.animation.samplers)
        for track, mask in zip(*cand, strict=True):
            samplers[track.sampler] = _choice(track, mask, self.quantize)[0]
        extras = dict(self.animation.extras, quantized_rotations=self.quantize)
        anim = Animation(self.animation.name, samplers, list(self.animation.channels), extras)
        return anim, animation_bytes(anim, self.quantize)

    def passes(self, cand: Candidate) -> bool:
        """Whether the clip for ``cand`` keeps every virtual vertex within the bound."""
        key = b"".join(np.packbits(m).tobytes() + bytes([int(m.size % 8), t.joint]) for t, m in zip(*cand, strict=True))
        if self.compensation is not None:
            key += b"".join(t.stored.tobytes() for t in cand[0] if t.sampler in self.compensation.tracks)
        key += b"".join(t.keys.times.tobytes() + t.stored.tobytes() for t in cand[0] if t.fitted)
        if key not in self._seen:
            self.evaluations += 1
            self._seen[key] = self.meter.measure(self.build(cand)[0]).max <= PLAYER_MARGIN * self.bound
        return self._seen[key]

    def best_scale(self) -> float | None:
        """The largest budget scale whose clip passes (doubling, then bisection); None if none does."""
        def ok(s: float) -> bool:
            return self.passes(self.candidate(s))

        lo, hi = None, None
        s = 1.0
        if ok(s):
            lo = s
            while s < SCALE_RANGE[1]:
                s *= 2.0
                if not ok(s):
                    hi = s
                    break
                lo = s
        else:
            hi = s
            while s > SCALE_RANGE[0]:
                s /= 2.0
                if ok(s):
                    lo = s
                    break
                hi = s
        if lo is None or hi is None:
            return lo
        for _ in range(SEARCH_STEPS):
            mid = float(np.sqrt(lo * hi))
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        return lo

    def refine(self, scale: float) -> None:
        """Per track, most bytes first: loosen its tolerance alone while the measured bound holds."""
        cand = self.candidate(scale)
        cost = [_choice(t, m, self.quantize)[1] for t, m in zip(*cand, strict=True)]
        best = self.build(cand)[1]
        for i in np.argsort(cost)[::-1]:
            track = self.tracks[i]
            if cand[1][i].sum() <= 1:
                continue
            for f in REFINE_FACTORS:
                old = track.factor
                track.factor = old * f
                trial = self.candidate(scale)
                size = self.build(trial)[1]
                if size < best and self.passes(trial):
                    cand, best = trial, size
                    break
                track.factor = old


def optimum(search: Search, scale: float, cand: Candidate) -> tuple[list[np.ndarray | None], int, int, int]:
    """Per track the exact fewest keys under its final tolerance (None where not computed).

    Returns (masks, keys by RDP, keys of the optimum, tracks computed), the counts
    over the tracks computed.
    """
    out: list[np.ndarray | None] = []
    rdp = best = computed = 0
    for track, mask in zip(*cand, strict=True):
        keys = track.keys
        opt: np.ndarray | None = mask  # held constant (mask.sum() <= 1): one key is the least there is
        if mask.sum() > 1:
            opt = optimal_keep(keys.times, track.stored, search.tolerance(track, scale), track.rotation,
                               step=keys.interpolation == "STEP", known=int(mask.sum()))
        out.append(opt)
        if opt is not None:
            rdp, best, computed = rdp + int(mask.sum()), best + int(opt.sum()), computed + 1
    return out, rdp, best, computed


def take_optimal(search: Search, cand: Candidate, opt: list[np.ndarray | None]) -> Candidate:
    """The optimum's keys where they are fewer: all tracks at once when the bound holds so, else
    track by track (most keys saved first), each kept only if the measured bound still holds."""
    tracks, masks = cand
    better = {i: o for i, (o, m) in enumerate(zip(opt, masks, strict=True)) if o is not None and o.sum() < m.sum()}
    if not better:
        return cand
    trial = (tracks, [better.get(i, m) for i, m in enumerate(masks)])
    if search.passes(trial):
        return trial
    out = list(masks)
    for i in sorted(better, key=lambda i: int(better[i].sum()) - int(masks[i].sum())):
        candidate = out[:i] + [better[i]] + out[i + 1:]
        if search.passes((tracks, candidate)):
            out = candidate
    return tracks, out


def compress_clip(scene: Scene, animation: Animation, max_error: float | None = None,
                  shell_distance: float | np.ndarray | None = None, quantize: bool = True,
                  refine: bool = True, optimal: bool = True, mesh: bool = True,
                  times: np.ndarray | None = None, compensate: bool = False,
                  share: bool = True, fit: bool = False,
                  fps: float | None = None) -> tuple[Animation, ClipReport]:
    """``animation`` compressed so that no virtual vertex moves more than ``max_error`` (see the module docstring).

    max_error : scene units (default 0.03 % of ``pose_error.skeleton_size``);
    shell_distance : scalar or (N,) (default 3/170 of the size); quantize : 16-bit
    rotations (falls back to float32 when quantisation alone breaks the bound);
    refine : the per-track loosening pass; optimal : find the exact optimum under
    the final per-track tolerances, report it, and write its keys where the bound
    holds with them; mesh : also measure mesh vertices; times : sample times
    (default: every key time, ``pose_error.evaluation_times``); compensate :
    children re-targeted to their parent's approximation (``Compensation``), where
    the skeleton allows it and it writes fewer bytes; share : the tracks that keep
    their own key times moved onto keys chosen jointly (``shared_keys``) where
    that writes fewer bytes and the bound holds; fit : tracks also tried with
    least-squares fitted key values (``ops.fit``, ``fit_search``), written where the
    clip is smaller so and the bound holds; fps : the clip resampled to this rate
    first (``resampled``; ACL's CMU figures are on 24 fps data), the bound then
    holds against the resampled clip and the report states the error against
    the clip as loaded too (``ClipReport.source_error``).
    """
    start = time.perf_counter()
    source = animation
    if fps is not None:
        animation = resampled(animation, fps)
    meter = ErrorMeter(scene, animation, times, shell_distance)
    bound = ERROR_FRACTION * meter.size if max_error is None else float(max_error)
    if not bound > 0:
        raise ValueError(f"compress_clip: max_error must be > 0, got {bound}")
    best: tuple[int, Search, float, Candidate] | None = None
    searches: list[Search] = []
    for comp in ((True, False) if compensate else (False,)):
        for q in ((True, False) if quantize else (False,)):
            search = Search(animation, make_tracks(scene, animation, meter, q, comp), meter, bound, q, comp)
            if comp and search.compensation is None:
                break
            searches.append(search)
            scale = search.best_scale()
            if scale is not None:
                if refine and search.tracks:
                    search.refine(scale)
                cand = search.candidate(scale)
                size = search.build(cand)[1]
                if best is None or size < best[0]:
                    best = (size, search, scale, cand)
                break
    if best is None:  # not even every key passes: the source is kept (error 0)
        search, scale = Search(animation, [], meter, bound, False), 0.0
        cand = ([], [])
    else:
        _, search, scale, cand = best
    masks = cand[1]
    if optimal and search.tracks:
        opt, keys_rdp, keys_opt, computed = optimum(search, scale, cand)
        written = take_optimal(search, cand, opt) if computed else cand
    else:
        keys_rdp, keys_opt, computed, written = int(sum(int(m.sum()) for m in masks)), 0, 0, cand
    optimal_used = any(w is not m for w, m in zip(written[1], masks, strict=True))
    if share and search.tracks:
        grouped = shared_keys(search, scale, written)
        if grouped is not written and search.build(grouped)[1] < search.build(written)[1] and search.passes(grouped):
            written = grouped
    if fit and search.tracks and search.compensation is None:
        trial = fit_search(search, scale)
        if trial is not None and search.build(trial)[1] < search.build(written)[1]:
            written = trial
    result, after = search.build(written)
    full = result
    rest = rest_tracks(scene, search, written, scale)
    if rest:
        slim = without_samplers(result, rest)
        if meter.measure(slim).max <= PLAYER_MARGIN * bound:
            result, after = slim, animation_bytes(slim, search.quantize)
        else:
            rest = set()
    error = meter.measure(result, mesh=mesh)
    report = ClipReport(
        animation.name, animation.num_keys, result.num_keys, raw_bytes(animation),
        qvv_bytes(animation, meter.times.shape[0]),
        animation_bytes(animation),
        after, bound, error.max, error.p99, meter.size, float(meter.shell.max(initial=0.0)), search.quantize,
        keys_rdp=keys_rdp, keys_optimal=keys_opt if computed else None,
        keys_written_rdp=int(sum(int(m.sum()) for m in masks)), tracks=len(search.tracks), tracks_optimal=computed,
        optimal_used=optimal_used, budget_scale=scale,
        evaluations=sum(s.evaluations for s in searches) + (search not in searches) * search.evaluations,
        compensated=search.compensation is not None,
        mesh_error=error.mesh, worst=error.worst() if error.per_node.size else None,
        bytes_by_kind=bytes_by_kind(result, search.quantize), tracks_rest=len(rest),
        tracks_joint=sum(t.joint for t in written[0]), tracks_fitted=sum(t.fitted for t in written[0]))
    _count_kinds(report, search, written, full, rest)
    if fps is not None:
        against = ErrorMeter(scene, source, None, shell_distance).measure(result)
        report.fps, report.raw_bytes_source, report.source_error = float(fps), raw_bytes(source), \
            (against.max, against.p99)
    report.seconds = time.perf_counter() - start
    return result, report


def _count_kinds(report: ClipReport, search: Search, cand: Candidate, result: Animation, rest: set[int]) -> None:
    """Fill the report's per-path key counts and how many tracks were dense, constant or kept as splines
    (``result`` before the ``rest`` samplers' channels were dropped: they count 0 keys)."""
    paths = {c.sampler: c.path for c in result.channels}
    for i, (a, b) in enumerate(zip(search.animation.samplers, result.samplers, strict=True)):
        before, after = report.by_path.get(paths.get(i, "?"), (0, 0))
        report.by_path[paths.get(i, "?")] = (before + a.num_keys, after + (0 if i in rest else b.num_keys))
    for track, mask in zip(*cand, strict=True):
        written = result.samplers[track.sampler]
        report.tracks_constant += int(written.num_keys == 1 and track.sampler not in rest)
        report.tracks_spline_kept += int(written is track.source and track.keys is not track.source)
        report.tracks_dense += int(written.num_keys == track.keys.num_keys > mask.sum())


def shared_keys(search: Search, scale: float, cand: Candidate) -> Candidate:
    """The tracks that write their own key times, per set of source times, moved onto one set of keys
    chosen for all of them (``reduce.joint_keep_mask``: each within its own tolerance), so they share
    one time accessor; a track leaves the set when the joint keys cost it more than its own keys and
    times did.  ``cand`` itself where no set writes fewer bytes."""
    tracks, masks = list(cand[0]), list(cand[1])
    vb = [t.value_bytes(search.quantize) for t in tracks]
    groups: dict[bytes, list[int]] = {}
    for k, (track, mask) in enumerate(zip(tracks, masks, strict=True)):
        n = int(mask.sum())
        if n <= 1 or track.keys.interpolation not in ("LINEAR", "STEP"):
            continue
        written = _choice(track, mask, search.quantize)[0]
        if written is track.source and track.keys is not track.source or written.num_keys == track.keys.num_keys > n:
            continue  # a spline kept as it is, or all keys on the shared clip times
        groups.setdefault(track.keys.times.tobytes() + track.keys.interpolation.encode(), []).append(k)
    changed = False
    for members in groups.values():
        joint = None
        for _ in range(SHARE_ROUNDS):
            if len(members) < 2:
                break
            first = tracks[members[0]].keys
            joint = joint_keep_mask(first.times, [(tracks[k].stored, search.tolerance(tracks[k], scale),
                                                   tracks[k].rotation) for k in members], first.interpolation == "STEP")
            n = int(joint.sum())
            stay = [k for k in members if n * vb[k] < int(masks[k].sum()) * (4 + vb[k])]
            if stay == members:
                break
            members, joint = stay, None
        if joint is None or len(members) < 2:
            continue
        n = int(joint.sum())
        if 4 * n + sum(n * vb[k] for k in members) < sum(int(masks[k].sum()) * (4 + vb[k]) for k in members):
            for k in members:
                tracks[k], masks[k] = replace(tracks[k], joint=True), joint
            changed = True
    return (tracks, masks) if changed else cand


# -- fitted key values ------------------------------------------------------------------------------

#: the fitted knots start from RDP's keys at this multiple of the track's tolerance (then split where off)
FIT_START = 1.5
#: a fitted track on the chain of the worst error refits at this fraction of its tolerance ...
FIT_TIGHTEN = 0.75
#: ... down to this fraction, past which it keeps its RDP keys; and the repairs tried at most
FIT_LOOSEST = 0.3
FIT_REPAIRS = 80


def fitted_track(track: Track, tol: float, quantize: bool) -> Track | None:
    """``track`` with least-squares fitted keys within ``tol`` of every sample (``ops.fit.fit_keys``), on
    its own key times; None where that does not apply (STEP, splines kept, constant, two keys or fewer)."""
    keys = track.keys
    if keys.interpolation != "LINEAR" or keys.num_keys <= 2 or constant_within(track.stored, tol, track.rotation):
        return None
    loose = FIT_START * tol
    start = track.thresholds > loose if track.thresholds is not None else \
        keep_mask(keys.times, track.stored, loose, track.rotation)
    mask, values = fit_keys(keys.times, keys.values, tol, track.rotation, quantize and track.rotation, start=start)
    stored = values.astype(np.float32)
    return replace(track, keys=Sampler(keys.times[mask], stored, "LINEAR"), stored=stored, thresholds=None,
                   shared_times=False, joint=False, fitted=True)


class FitCache:
    """``fitted_track`` per (sampler, tolerance), so a bisection that comes back to a budget fits once."""

    def __init__(self, quantize: bool) -> None:
        self.quantize = quantize
        self._cache: dict[tuple[int, float], Track | None] = {}

    def get(self, track: Track, tol: float) -> Track | None:
        key = (track.sampler, tol)
        if key not in self._cache:
            self._cache[key] = fitted_track(track, tol, self.quantize)
        return self._cache[key]


def fit_candidate(search: Search, scale: float, cache: FitCache, local: np.ndarray | None = None) -> Candidate:
    """The candidate of ``scale`` (RDP keys) with each track replaced by its fitted keys where those write
    fewer bytes; ``local`` (tracks,) multiplies each track's tolerance for its fit (0 keeps it unfitted)."""
    rdp_tracks, rdp_masks = search.candidate(scale)
    tracks, masks = list(rdp_tracks), list(rdp_masks)
    for k, (track, mask) in enumerate(zip(tracks, masks, strict=True)):
        if mask.sum() <= 2 or (local is not None and not local[k] > 0):
            continue
        tol = search.tolerance(track, scale) * (1.0 if local is None else float(local[k]))
        fitted = cache.get(track, tol)
        if fitted is not None and fitted.keys.num_keys * (4 + track.value_bytes(search.quantize)) < \
                _choice(track, mask, search.quantize)[1]:
            tracks[k], masks[k] = fitted, np.ones(fitted.keys.num_keys, dtype=bool)
    return tracks, masks


def sampler_nodes(animation: Animation) -> dict[int, list[int]]:
    """sampler -> the nodes its channels drive (channel order)."""
    nodes: dict[int, list[int]] = {}
    for ch in animation.channels:
        nodes.setdefault(ch.sampler, []).append(ch.node)
    return nodes


def fit_search(search: Search, scale: float) -> Candidate | None:
    """The fitted candidate of the RDP search's budget ``scale``, repaired until its measured error is within
    the bound: the fitted tracks on the chain of the worst (time, node) get a tighter tolerance
    (``FIT_TIGHTEN``), and fall back to their RDP keys past ``FIT_LOOSEST`` tightenings.  A fitted curve
    is off by nearly its tolerance at many samples where RDP's is off at a few, so errors down a chain
    meet more often than the budget of the RDP clip allowed; the repair pays that where it happens."""
    cache = FitCache(search.quantize)
    local = np.ones(len(search.tracks))
    parents = search.meter.scene.parents
    nodes = sampler_nodes(search.animation)
    for _ in range(FIT_REPAIRS):
        cand = fit_candidate(search, scale, cache, local)
        search.evaluations += 1
        error = search.meter.measure(search.build(cand)[0])
        if error.max <= PLAYER_MARGIN * search.bound:
            return cand
        chain = set(ancestors(parents, error.worst()[1]))
        guilty = [k for k, t in enumerate(cand[0]) if t.fitted and not chain.isdisjoint(nodes[t.sampler])]
        if not guilty:
            return None
        for k in guilty:
            local[k] = local[k] * FIT_TIGHTEN if local[k] * FIT_TIGHTEN >= FIT_LOOSEST else 0.0
    return None


def rest_tracks(scene: Scene, search: Search, cand: Candidate, scale: float) -> set[int]:
    """Samplers of the tracks written as one key whose every node's rest value is within the track's
    tolerance of all its keys: their channels can go (the node then shows its rest value)."""
    nodes = sampler_nodes(search.animation)
    out = set()
    for track, mask in zip(*cand, strict=True):
        if int(mask.sum()) != 1:
            continue
        tol = search.tolerance(track, scale)
        ok = True
        for n in nodes[track.sampler]:
            rest = np.asarray(getattr(scene.nodes[n], track.path), np.float64)[None]
            err = quat_angle_deg(track.stored, rest) if track.rotation else np.linalg.norm(track.stored - rest, axis=1)
            ok = ok and bool(err.max(initial=0.0) <= tol)
        if ok:
            out.add(track.sampler)
    if out and len(out) == len({c.sampler for c in search.animation.channels}):  # the clip would vanish: keep one
        out.discard(min(out))
    return out


def without_samplers(animation: Animation, drop: set[int]) -> Animation:
    """``animation`` without the samplers ``drop`` and their channels (the others re-indexed)."""
    keep = [i for i in range(len(animation.samplers)) if i not in drop]
    index = {old: new for new, old in enumerate(keep)}
    channels = [replace(c, sampler=index[c.sampler]) for c in animation.channels if c.sampler not in drop]
    return Animation(animation.name, [animation.samplers[i] for i in keep], channels, dict(animation.extras))


def with_animations(scene: Scene, animations: list[Animation]) -> Scene:
    """A shallow copy of ``scene`` holding ``animations`` (nodes, meshes, skins shared)."""
    return replace(scene, animations=animations, runtime_cache={})


def resampled(animation: Animation, fps: float) -> Animation:
    """``animation`` with every TRS sampler of two keys or more sampled at ``fps`` over the clip
    (``bake.frame_times``: start + k / fps, the end time added), as LINEAR (STEP stays STEP)."""
    from animkit.ops.bake import frame_times

    if not fps > 0:
        raise ValueError(f"resampled: fps must be > 0, got {fps}")
    times = frame_times(animation.start, animation.duration, fps)
    paths = {c.sampler: c.path for c in animation.channels}
    samplers = []
    for i, smp in enumerate(animation.samplers):
        if paths.get(i) not in TRS or smp.num_keys < 2:
            samplers.append(smp)
            continue
        values = sample(smp, times, rotation=paths[i] == "rotation").astype(np.float32)
        samplers.append(Sampler(times.copy(), values, "STEP" if smp.interpolation == "STEP" else "LINEAR"))
    return Animation(animation.name, samplers, list(animation.channels), dict(animation.extras))


def compress_animations(scene: Scene, max_error: float | None = None, **options: Any) -> tuple[Scene, list[ClipReport]]:
    """Every clip of ``scene`` through ``compress_clip`` (clips with no TRS channel are kept as they are)."""
    out, reports = [], []
    for anim in scene.animations:
        if not any(c.path in TRS for c in anim.channels):
            out.append(anim)
            continue
        reduced, report = compress_clip(scene, anim, max_error, **options)
        out.append(reduced)
        reports.append(report)
    return with_animations(scene, out), reports


__all__ = ["ClipReport", "animation_bytes", "compress_animations", "compress_clip", "evaluation_times", "raw_bytes"]
