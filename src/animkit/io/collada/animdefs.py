"""COLLADA ``<library_animations>`` and ``<library_animation_clips>`` in the file's terms.

Nested ``<animation>`` elements are walked with an explicit stack; each ``<channel>`` keeps
its ``<sampler>`` (INPUT times in seconds, OUTPUT values, per-key INTERPOLATION names,
IN_TANGENT / OUT_TANGENT) and its target string, resolved later by ``animation``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.etree.ElementTree import Element

import numpy as np

from animkit.io.collada.reader import Reader, Source, children, read_inputs, source_map


@dataclass
class AnimSampler:
    """input (K,) seconds, output (K, n), interpolation K names, tangents (K, n) or (K, 2n) or None."""

    id: str
    input: np.ndarray
    output: np.ndarray
    interpolation: list[str]
    in_tangent: np.ndarray | None
    out_tangent: np.ndarray | None


@dataclass
class AnimChannel:
    """One ``<channel>``: its sampler, the target path it drives (``node/sid.member``) and the animation it is in."""

    sampler: AnimSampler
    target: str
    animation: str


@dataclass
class AnimationDef:
    """One ``<animation>`` with its channels and nested animations."""

    id: str
    name: str
    channels: list[AnimChannel]
    children: list[AnimationDef] = field(default_factory=list)

    def all_channels(self) -> list[AnimChannel]:
        out, stack = [], [self]
        while stack:
            a = stack.pop()
            out.extend(a.channels)
            stack.extend(reversed(a.children))
        return out


@dataclass
class Clip:
    """One ``<animation_clip>``: a named time window over some animations (end None: to their end)."""

    id: str
    name: str
    start: float
    end: float | None
    animations: list[str]


# -- animations -------------------------------------------------------------------------------


def read_sampler(r: Reader, el: Element, sources: dict[str, Source]) -> AnimSampler:
    inputs = read_inputs(r, el)
    found = {i.semantic: sources.get(i.source) for i in inputs}
    keyed: list[np.ndarray] = []
    for semantic in ("INPUT", "OUTPUT"):
        given = found.get(semantic)
        if given is None or given.values is None:
            raise r.error(el, f"has no numeric {semantic} source")
        keyed.append(given.values)
    times = keyed[0][:, 0]
    out = keyed[1]
    k = times.shape[0]
    if out.shape[0] != k:
        raise r.error(el, f"INPUT has {k} keys, OUTPUT {out.shape[0]}")
    if k > 1 and bool((times[1:] < times[:-1]).any()):
        raise r.error(el, "INPUT times decrease")
    interp = found.get("INTERPOLATION")
    names = [n.upper() for n in interp.names] if interp is not None and interp.names is not None else ["LINEAR"] * k
    if len(names) < k:
        names += [names[-1] if names else "LINEAR"] * (k - len(names))
    tangents: list[np.ndarray | None] = []
    for semantic in ("IN_TANGENT", "OUT_TANGENT"):
        t = found.get(semantic)
        if t is not None and (t.values is None or t.values.shape[0] != k):
            raise r.error(el, f"{semantic} does not have one value per key")
        tangents.append(None if t is None else t.values)
    return AnimSampler(el.get("id", ""), times, out, names[:k], tangents[0], tangents[1])


def read_animations(r: Reader, library: Element, index: dict[str, AnimationDef]) -> list[AnimationDef]:
    top: list[AnimationDef] = []
    stack = [(el, top) for el in reversed(children(library, "animation"))]
    while stack:
        el, siblings = stack.pop()
        sources = source_map(r, el)
        samplers = {s.get("id", ""): s for s in children(el, "sampler")}
        anim = AnimationDef(el.get("id", ""), el.get("name", "") or el.get("id", ""), [])
        read: dict[str, AnimSampler] = {}  # a sampler several channels share is read once
        for ch in children(el, "channel"):
            sid = r.ref(ch.get("source"), ch)
            if sid not in samplers:
                raise r.error(ch, f"names sampler {sid!r}, which this animation lacks")
            if sid not in read:
                read[sid] = read_sampler(r, samplers[sid], sources)
            anim.channels.append(AnimChannel(read[sid], ch.get("target", ""), anim.id))
        siblings.append(anim)
        if anim.id:
            index.setdefault(anim.id, anim)
        stack.extend((c, anim.children) for c in reversed(children(el, "animation")))
    return top


def read_clips(r: Reader, library: Element) -> list[Clip]:
    clips = []
    for el in children(library, "animation_clip"):
        end = el.get("end")
        try:
            start, stop = float(el.get("start", "0")), (None if end is None else float(end))
        except ValueError:
            raise r.error(el, "start / end are not numbers") from None
        urls = [r.ref(i.get("url"), i) for i in children(el, "instance_animation")]
        clips.append(Clip(el.get("id", ""), el.get("name", "") or el.get("id", ""), start, stop, urls))
    return clips


