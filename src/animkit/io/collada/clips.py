"""COLLADA channels -> Scene animations: one per ``<animation_clip>``, else one for the whole document.

Clips: each ``<animation_clip>`` becomes an Animation named after it, holding the channels of
the animations it instances (with their nested animations).  Its ``start`` / ``end`` (seconds,
in the key times' own time base) select the keys: clip time 0 is ``start``, keys outside
[start, end] are dropped and the values at ``start`` and ``end`` become keys (interpolated
the way the baked keys play), so the clip lasts ``end - start``.  Channels that no clip
instances go to one more animation, ``default``.  Without clips every channel is in one
animation named after the only top-level ``<animation>`` (Assimp's name), else ``default``.

Node channels are baked per node (``animation.bake_node``) into translation, rotation and
scale samplers shared by every instance of the node (``instance_node`` copies).  Morph weight
channels (``<morph weights source>(k)`` targets) become one ``weights`` sampler per morph
(the targets' default weights where a target is not animated).  Targets animkit cannot
resolve (an unknown node or sid, material or camera parameters) are counted and reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.collada.animation import (
    TOLERANCE,
    Stack,
    all_step,
    bake_node,
    continuous_runs,
    exact_translation,
    parse_target,
    sample_curve,
    union_times,
)
from animkit.io.collada.animdefs import AnimChannel, AnimSampler
from animkit.io.collada.convert import Builder, warn
from animkit.io.collada.document import Document, NodeDef
from animkit.scene.model import Animation, Channel, ChannelPath, Interpolation, Sampler
from animkit.scene.transforms import decompose

# The clips may name an animation any number of times (each a window of it), but not more channels in all than
# CLIP_CHANNELS_BASE + one a BYTES_PER_CLIP_CHANNEL bytes of the document.
CLIP_CHANNELS_BASE, BYTES_PER_CLIP_CHANNEL = 8192, 32
TRS: tuple[ChannelPath, ChannelPath, ChannelPath] = ("translation", "rotation", "scale")
"""The paths of a baked node's channels, in ``bake_node``'s order (FBX numbers them 0, 1, 2 the same way)."""


@dataclass
class Group:
    """The channels that become one Animation, with the clip's time window (None: all of them)."""

    name: str
    channels: list[AnimChannel]
    window: tuple[float, float | None] | None = None


def groups(doc: Document, path: SourcePath) -> list[Group]:
    """The clips to build, each with its channels and time window."""
    if not doc.clips:
        every = [c for a in doc.animations for c in a.all_channels()]
        name = doc.animations[0].name if len(doc.animations) == 1 else "default"
        return [Group(name or "default", every)] if every else []
    out: list[Group] = []
    used: set[int] = set()
    for clip in doc.clips:
        channels: dict[int, AnimChannel] = {}  # each channel once, however often the clip names it
        for url in dict.fromkeys(clip.animations):
            anim = doc.animations_by_id.get(url)
            if anim is None:
                warn(path, f"animation_clip {clip.name!r} instances animation {url!r}, which the file lacks")
                continue
            channels.update((id(c), c) for c in anim.all_channels())
        used.update(channels)
        out.append(Group(clip.name, list(channels.values()), (clip.start, clip.end)))
    rest = [c for a in doc.animations for c in a.all_channels() if id(c) not in used]
    if rest:
        out.append(Group("default", rest))
    return out


def _resolve(b: Builder, channels: list[AnimChannel], report: dict[str, int]) -> tuple[dict[int, tuple[NodeDef, list[Any]]],
                                                                                 dict[str, dict[int, AnimSampler]]]:
    """Node channels by NodeDef (as Stack input) and morph weight channels by morph id."""
    nodes: dict[int, tuple[NodeDef, list[Any]]] = {}
    weights: dict[str, dict[int, AnimSampler]] = {}
    morph_of = {wid: m.id for m in b.doc.morphs.values() for wid in m.weight_ids}
    for ch in channels:
        target = parse_target(ch.target)
        if target is not None and not target.sid and target.node in morph_of and target.index is not None:
            weights.setdefault(morph_of[target.node], {})[target.index] = ch.sampler
            continue
        nd = b.doc.nodes_by_id.get(target.node) if target is not None else None
        sid = target.sid if target is not None else None
        element = next((e for e, t in enumerate(nd.transforms) if t.sid == sid), None) if nd else None
        if element is None:
            report["unresolved_targets"] += 1
            continue
        assert nd is not None and target is not None  # an element of nd (target's node) was found
        size = nd.transforms[element].values.shape[0]
        if (target.index is not None and target.index >= size) or (
                target.index is None and ch.sampler.output.shape[1] < size):
            report["unresolved_targets"] += 1
            continue
        nodes.setdefault(id(nd), (nd, []))[1].append((element, target.index, ch.sampler))
    return nodes, weights


def _cut(times: np.ndarray, window: tuple[float, float | None], step: bool
         ) -> tuple[list[float], int, int, list[int], list[int], list[float]]:
    """Where a window cuts sorted key times: (the boundaries, the slice of keys inside, and for each boundary its
    key interval i0, i1 and position alpha as ``anim.sampling.segments`` finds them (the same arithmetic, in Python
    floats), alpha 0 for STEP keys)."""
    start, end = window
    end = float(times[-1]) if end is None else end
    if end < start:
        end = start
    bounds = [start, end] if end > start else [start]
    lo, hi = int(np.searchsorted(times, start, side="right")), int(np.searchsorted(times, end, side="left"))
    k = times.shape[0]
    i0, i1, alpha = [], [], []
    for b, at in zip(bounds, np.searchsorted(times, bounds, side="right").tolist(), strict=True):
        a = min(max(at - 1, 0), k - 1)
        z = min(a + 1, k - 1)
        t0, dt = float(times[a]), float(times[z]) - float(times[a])
        i0.append(a)
        i1.append(z)
        alpha.append(0.0 if step or not dt > 0 else min(max((b - t0) / dt, 0.0), 1.0))
    return bounds, lo, max(hi, lo), i0, i1, alpha


def window_keys(times: np.ndarray, tracks: list[tuple[np.ndarray, bool]], step: bool,
                window: tuple[float, float | None] | None) -> tuple[np.ndarray, list[np.ndarray]]:
    """Keys restricted to [start, end] with the boundary values added, times shifted so that start is 0.

    ``times`` are sorted, so the keys inside are one slice (``_cut``)."""
    from animkit.anim.sampling import lerp, slerp  # lazy: loading a file does not load the runtime
    if window is None:
        return times, [v for v, _ in tracks]
    bounds, lo, hi, at0, at1, alpha = _cut(times, window, step)
    i0, i1, weight = np.array(at0, np.int64), np.array(at1, np.int64), np.array(alpha)
    out = []
    for values, rotation in tracks:
        edge = slerp(values[i0], values[i1], weight) if rotation else lerp(values, i0, i1, weight)
        out.append(np.concatenate([edge[:1], values[lo:hi], edge[1:]]))
    return np.concatenate([bounds[:1], times[lo:hi], bounds[1:]]) - window[0], out


def window_trs(bakes: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]],
               window: tuple[float, float | None] | None) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """``window_keys`` of several nodes' (times, T, R, S, STEP) at once: the same keys and values node by node,
    the boundary values of every node from one slerp and two lerps."""
    from animkit.anim.sampling import lerp, slerp  # lazy: loading a file does not load the runtime
    if window is None or not bakes:
        return [(times, [t, r, s]) for times, t, r, s, _ in bakes]
    cuts = [_cut(times, window, step) for times, _, _, _, step in bakes]
    offsets = np.cumsum([0] + [t.shape[0] for _, t, _, _, _ in bakes]).tolist()
    i0 = np.array([o + i for o, c in zip(offsets, cuts, strict=False) for i in c[3]], np.int64)
    i1 = np.array([o + i for o, c in zip(offsets, cuts, strict=False) for i in c[4]], np.int64)
    weight = np.array([a for c in cuts for a in c[5]])
    every = [np.concatenate([b[k] for b in bakes]) for k in (1, 2, 3)]
    edges = [lerp(every[0], i0, i1, weight), slerp(every[1][i0], every[1][i1], weight),
             lerp(every[2], i0, i1, weight)]
    out, e = [], 0
    for (times, *trs, _), (bounds, lo, hi, _, _, _) in zip(bakes, cuts, strict=True):
        n = len(bounds)
        out.append((np.concatenate([bounds[:1], times[lo:hi], bounds[1:]]) - window[0],
                    [np.concatenate([edge[e:e + 1], v[lo:hi], edge[e + 1:e + n]]) for edge, v in zip(edges, trs,
                                                                                                      strict=True)]))
        e += n
    return out


def stack_key(stack: Stack) -> tuple[int, ...]:
    """What a node's bake depends on: the node and its channels (sampler, element, component)."""
    return (id(stack.node), *(id(s) for s in stack.samplers()), *(e for e, _, _ in stack.channels),
            *(-1 if i is None else i for _, i, _ in stack.channels))


def bake_lone_matrices(stacks: list[Stack], baked: dict[tuple[int, ...], tuple[Any, ...]]) -> None:
    """``bake_node`` of every stack that is one ``<matrix>`` driven whole (``Stack.single_matrix``) into ``baked``,
    all in one batch: every key matrix decomposed by one call and made continuous per node by one pass (the same
    values as node by node)."""
    todo: dict[tuple[int, ...], AnimSampler] = {}
    for stack in stacks:
        key = stack_key(stack)
        if key not in baked and key not in todo and stack.single_matrix():
            todo[key] = stack.channels[0][2]
    if not todo:
        return
    keys = [s.output.reshape(-1, 4, 4) for s in todo.values()]
    counts = [k.shape[0] for k in keys]
    t, r, s = decompose(np.concatenate(keys))
    r = continuous_runs(r, counts)
    at = 0
    for (key, sampler), n in zip(todo.items(), counts, strict=True):
        baked[key] = (sampler.input, t[at:at + n], r[at:at + n], s[at:at + n],
                      "STEP" if all_step([sampler]) else "LINEAR", 0)
        at += n


def node_bake(stack: Stack, window: Any, tolerance: float, report: dict[str, int],
              baked: dict[tuple[int, ...], tuple[Any, ...]] | None = None
              ) -> list[tuple[ChannelPath, Sampler]] | tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Interpolation]:
    """A node's exact CUBICSPLINE translation sampler (``exact_translation``), else its baked (times, T, R, S,
    interpolation) before the clip's window is cut; ``baked`` keeps each node's bake (by its channels) for the
    other clips over the same channels, which only cut their windows from it."""
    exact = exact_translation(stack, window)
    if exact is not None:
        times, values, left, right = exact
        report["cubic_translations"] += 1
        return [("translation", Sampler(times, values, "CUBICSPLINE", left, right))]
    key = stack_key(stack)
    baked = {} if baked is None else baked
    if key not in baked:
        baked[key] = bake_node(stack, tolerance)
    times, t, r, s, interp, added = baked[key]
    report["keys_added_by_resampling"] += added
    return times, t, r, s, interp


def node_samplers(stacks: list[Stack], window: Any, tolerance: float, report: dict[str, int],
                  baked: dict[tuple[int, ...], tuple[Any, ...]] | None = None) -> list[list[tuple[ChannelPath, Sampler]]]:
    """The samplers of each node for one clip (``node_bake``, then every bake's window cut at once)."""
    found = [node_bake(stack, window, tolerance, report, baked) for stack in stacks]
    bakes = [f for f in found if isinstance(f, tuple)]
    cut = iter(window_trs([(times, t, r, s, interp == "STEP") for times, t, r, s, interp in bakes], window))
    out = []
    for f in found:
        if isinstance(f, list):
            out.append(f)
            continue
        times, trs = next(cut)
        out.append([(path, Sampler(times, v, f[4])) for path, v in zip(TRS, trs, strict=True)])
    return out


def weight_sampler(defaults: np.ndarray, by_target: dict[int, AnimSampler], window: Any) -> Sampler | None:
    keys = [s for k, s in by_target.items() if k < defaults.shape[0]]
    if not keys:
        return None
    times = union_times([s.input for s in keys])
    values = np.repeat(defaults[None, :], times.shape[0], axis=0)
    for k, s in by_target.items():
        if k < defaults.shape[0]:
            values[:, k] = sample_curve(s, times)[:, 0]
    step = all_step(keys)
    times, (values,) = window_keys(times, [(values, False)], step, window)
    return Sampler(times, values, "STEP" if step and times.shape[0] > 1 else "LINEAR")


def build_animation(b: Builder, group: Group, resolved: tuple[list[Stack], dict[str, dict[int, AnimSampler]]],
                    tolerance: float, report: dict[str, int], baked: dict[tuple[int, ...], tuple[Any, ...]] | None = None
                    ) -> Animation | None:
    """One group's Animation from its ``_resolve``d node channels (as ``Stack``s) and morph weight channels."""
    stacks, weights = resolved
    anim = Animation(group.name, extras={"collada_window": list(group.window) if group.window else None})
    for stack, samplers in zip(stacks, node_samplers(stacks, group.window, tolerance, report, baked), strict=True):
        for path, sampler in samplers:
            anim.samplers.append(sampler)
            anim.channels += [Channel(len(anim.samplers) - 1, n, path) for n in b.instances_of.get(id(stack.node), [])]
    for morph_id, by_target in weights.items():
        weights_sampler = weight_sampler(b.doc.morphs[morph_id].weights, by_target, group.window)
        if weights_sampler is None:
            continue
        anim.samplers.append(weights_sampler)
        anim.channels += [Channel(len(anim.samplers) - 1, n, "weights") for n, _ in b.morph_nodes.get(morph_id, [])]
    return anim if anim.channels else None


def build_animations(b: Builder, tolerance: float = TOLERANCE) -> tuple[list[Animation], dict[str, int]]:
    report = {"unresolved_targets": 0, "keys_added_by_resampling": 0, "cubic_translations": 0}
    out = []
    todo = groups(b.doc, b.path)
    pairs = sum(len(g.channels) for g in todo)
    limit = b.doc.cap(CLIP_CHANNELS_BASE, BYTES_PER_CLIP_CHANNEL)
    if pairs > limit:  # clips that each name the same big animation: the work grows as clips x channels
        raise FormatError(f"<library_animation_clips>: the clips name {pairs} channels in all, more than {limit} "
                          f"for a document of {b.doc.size} bytes", b.path)
    baked: dict[tuple[int, ...], tuple[Any, ...]] = {}
    resolved = []
    for group in todo:
        nodes, weights = _resolve(b, group.channels, report)
        resolved.append(([Stack(nd, chans) for nd, chans in nodes.values()], weights))
    bake_lone_matrices([stack for stacks, _ in resolved for stack in stacks], baked)
    for group, (stacks, weights) in zip(todo, resolved, strict=True):
        anim = build_animation(b, group, (stacks, weights), tolerance, report, baked)
        if anim is not None:
            out.append(anim)
    return out, report
