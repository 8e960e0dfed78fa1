"""Playback time mapping: from a clock to a time inside the clip.

``clip_time(t, duration, mode, speed, start)`` maps wall-clock seconds (any
array shape) to clip seconds in ``[start, start + duration]``:
``once`` clamps, ``loop`` wraps, ``pingpong`` runs forward then backward.
A negative speed plays backwards.
"""

from __future__ import annotations

import numpy as np

MODES = ("once", "loop", "pingpong")


def clip_time(
    t: np.ndarray | float,
    duration: float,
    mode: str = "loop",
    speed: float = 1.0,
    start: float = 0.0,
) -> np.ndarray:
    """Clip-local time in seconds for clock times ``t``."""
    if mode not in MODES:
        raise ValueError(f"clip_time: mode must be one of {MODES}, got {mode!r}")
    if duration < 0:
        raise ValueError(f"clip_time: duration must be >= 0, got {duration}")
    local = np.asarray(t, dtype=np.float64) * speed
    if duration == 0:
        return np.full_like(local, start)
    if mode == "once":
        if speed < 0:
            local = duration + local
        return start + np.clip(local, 0.0, duration)
    if mode == "loop":
        return start + np.mod(local, duration)
    phase = np.mod(local, 2.0 * duration)
    return start + np.where(phase <= duration, phase, 2.0 * duration - phase)
