"""The per-track .x animation conversion that ``animkit.io.x.convert.convert_animation`` replaced (the reference).

Each Animation's tracks from ``convert.key_tracks``, sorted, converted and
made into samplers track by track through ``Sampler.__init__``: the fast path
(whole-set blocks, ``Sampler.from_blocks``) must give the same arrays, bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit.errors import SourcePath
from animkit.io.x.convert import _sorted_keys, _warn, key_tracks, to_rh_quat
from animkit.io.x.keys import cut
from animkit.io.x.parser import XAnimationSet
from animkit.scene.model import Animation, Channel, Sampler


def _sort_tracks(tracks: list[list[Any]]) -> int:
    """Sort the keys of every track whose times do not rise (``_sorted_keys``); returns how many were.

    One comparison over all tracks' times finds them; only those are touched.
    """
    ticks = np.concatenate([t[2] for t in tracks])
    ends = np.cumsum([t[2].shape[0] for t in tracks])
    falls = np.flatnonzero(~(ticks[1:] > ticks[:-1]))
    owner = np.searchsorted(ends, falls, side="right")
    falling = sorted(set(owner[falls + 1 < ends[owner]].tolist()))
    for i in falling:
        tracks[i][2], tracks[i][3], _ = _sorted_keys(tracks[i][2], tracks[i][3])
    return len(falling)


def _samplers(tracks: list[list[Any]], rate: float) -> list[Sampler]:
    """LINEAR samplers of all tracks: seconds and float32 values converted in one step per width, then cut."""
    seconds = cut(np.concatenate([t[2] for t in tracks]) / rate, [t[2].shape[0] for t in tracks])
    values: list[Any] = [None] * len(tracks)
    for width in sorted({t[3].shape[1] for t in tracks}):
        pick = [i for i, t in enumerate(tracks) if t[3].shape[1] == width]
        block = np.concatenate([tracks[i][3] for i in pick]).astype(np.float32)
        for i, v in zip(pick, cut(block, [tracks[i][3].shape[0] for i in pick]), strict=True):
            values[i] = v
    return [Sampler(t, v, "LINEAR") for t, v in zip(seconds, values, strict=True)]


def convert_animation(xs: XAnimationSet, node_by_name: dict[str, int], rate: float, path: SourcePath) -> Animation:
    """One AnimationSet -> Animation: a LINEAR sampler per animated path (slerp for rotations)."""
    anim = Animation(xs.name, extras={"ticks_per_second": rate})
    tracks: list[list[Any]] = []  # [node, path, ticks, values]
    for xa in xs.animations:
        node = node_by_name.get(xa.frame) if xa.frame is not None else None
        if node is None:
            _warn(path, f"animation {xa.name!r} in set {xs.name!r} names no frame ({xa.frame!r}); skipped")
            continue
        tracks.extend([node, target, ticks, values] for target, (ticks, values) in key_tracks(xa).items()
                      if ticks.shape[0])
        if xa.open_closed is not None:
            anim.extras.setdefault("x_options", []).append(
                {"node": node, "open_closed": xa.open_closed, "position_quality": xa.position_quality})
    if not tracks:
        return anim
    reordered = _sort_tracks(tracks)
    if reordered:
        _warn(path, f"animation set {xs.name!r}: {reordered} key lists were out of order or repeated a time; "
              "sorted, last key per time kept")
    raw = [t[3] for t in tracks if t[1] == "rotation_wxyz"]
    quats = iter(cut(to_rh_quat(np.concatenate(raw)), [len(r) for r in raw]) if raw else [])
    for t in tracks:
        if t[1] == "rotation_wxyz":
            t[1], t[3] = "rotation", next(quats)
    anim.samplers = _samplers(tracks, rate)
    anim.channels = [Channel(i, t[0], t[1]) for i, t in enumerate(tracks)]
    return anim
