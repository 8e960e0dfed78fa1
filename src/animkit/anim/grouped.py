"""The NumPy pose path: every channel of one kind sampled in one vectorised step.

Channels are grouped by (vector or rotation, interpolation).  A group's key
times are laid end to end on one axis — channel c's keys shifted to start at
``c * stride`` — so that a single ``searchsorted`` finds the key interval of
every (time, channel) pair at once; the per-mode kernels of
``animkit.anim.sampling`` then interpolate all of them together.  This is the
fallback when the compiled kernels are unavailable, and the reference they are
tested against; it gives the same numbers as sampling channel by channel.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from animkit.anim.sampling import MODES
from animkit.scene.model import PATH_WIDTH, ChannelPath, Sampler


def grouped_modes() -> tuple[str, ...]:
    """Modes of the table the grouped path takes: those interpolated after one interval search."""
    return tuple(name for name, m in MODES.items() if m.kernel is not None)


class TrackGroup:
    """Samplers of one interpolation mode, packed for one interval search."""

    def __init__(self, samplers: list[Sampler], rotation: bool, mode: str) -> None:
        self.rotation = rotation
        self.mode = mode
        counts = np.array([s.num_keys for s in samplers], dtype=np.int64)
        self.starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        self.ends = self.starts + counts - 1
        self.first = np.array([s.times[0] for s in samplers])
        self.last = np.array([s.times[-1] for s in samplers])
        self.stride = float(np.max(self.last - self.first)) + 1.0
        self.shift = np.arange(len(samplers)) * self.stride - self.first
        self.times = np.concatenate([s.times + self.shift[c] for c, s in enumerate(samplers)])
        self.values = np.concatenate([s.values for s in samplers]).astype(np.float64)
        self.in_tangents = self.out_tangents = None
        if MODES[mode].tangents:
            self.in_tangents = np.concatenate([s.in_tangents for s in samplers]).astype(np.float64)
            self.out_tangents = np.concatenate([s.out_tangents for s in samplers]).astype(np.float64)

    def sample(self, t: np.ndarray) -> np.ndarray:
        """(T, C, width) values of the C samplers at the T times (clamped to each sampler's keys)."""
        q = np.clip(t[:, None], self.first, self.last) + self.shift  # (T, C) on the shared axis
        g0 = np.searchsorted(self.times, q.ravel(), side="right").reshape(q.shape) - 1
        np.clip(g0, self.starts, self.ends, out=g0)
        g1 = np.minimum(g0 + 1, self.ends)
        dt = self.times[g1] - self.times[g0]
        alpha = np.where(dt > 0, (q - self.times[g0]) / np.where(dt > 0, dt, 1.0), 0.0)
        i0, i1, a, d = g0.ravel(), g1.ravel(), np.clip(alpha, 0.0, 1.0).ravel(), dt.ravel()
        kernel = MODES[self.mode].kernel
        if kernel is None:
            raise ValueError(f"track group: mode {self.mode} has no interval kernel")
        out = kernel(self.values, self.in_tangents, self.out_tangents, i0, i1, a, d, self.rotation)
        return out.reshape(q.shape + (self.values.shape[1],))


def group_channels(channels: Sequence[tuple[Sampler, int, ChannelPath]]
                   ) -> tuple[list[tuple[TrackGroup, np.ndarray, ChannelPath]], list[tuple[Sampler, int, ChannelPath]]]:
    """Split (sampler, node, path) channels into packed groups and the rest.

    Returns [(group, nodes, path)] for the TRS channels the groups handle (the
    last channel on a node and path wins) and the remaining channels (weights,
    TCB, empty samplers, malformed widths) for per-channel sampling.
    """
    last: dict[tuple[int, ChannelPath], int] = {}
    for k, (_smp, node, path) in enumerate(channels):
        last[(node, path)] = k
    buckets: dict[tuple[ChannelPath, str], list[tuple[Sampler, int]]] = {}
    rest: list[tuple[Sampler, int, ChannelPath]] = []
    modes = grouped_modes()
    for k, (smp, node, path) in enumerate(channels):
        if last[(node, path)] != k:
            continue
        ok = (path in PATH_WIDTH and smp.interpolation in modes and smp.num_keys > 0 and smp.frames is None
              and smp.values.shape[1] == PATH_WIDTH[path]
              and (not MODES[smp.interpolation].tangents or (smp.in_tangents is not None and smp.out_tangents is not None)))
        if ok:
            buckets.setdefault((path, smp.interpolation), []).append((smp, node))
        else:
            rest.append((smp, node, path))
    groups = [(TrackGroup([s for s, _ in items], path == "rotation", mode), np.array([n for _, n in items]), path)
              for (path, mode), items in buckets.items()]
    return groups, rest
