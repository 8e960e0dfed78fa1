"""When is a foot down?  Stance of each foot over a clip, from its ankle's height and ground speed.

``detect_stance(ankle, times, ...)`` takes ankle positions (T, F, 3) sampled densely over a clip
(metres, the clip's own frame) and returns a ``StanceTrack``: a foot is down from the moment its
ankle is within ``height_on`` of its flat-foot height *and* slower than ``speed_on`` over the ground
until it rises above ``height_off`` or moves faster than ``speed_off`` (hysteresis: no chatter at
the thresholds).  Heights are in leg lengths, speeds in leg lengths per second (``Stance``), so the
same thresholds serve a 1.8 m character in metres and a mocap skeleton in inches; their shape
follows the common foot-contact rule "slow and low" (techniques.md, section 3).

The ground speed adds ``velocity``, the speed at which the clip's origin moves over the ground: an
in-place walk carries no root motion, so its planted foot slides back under the body at walking
speed.  ``ground_velocity`` estimates it as the velocity that best holds the low feet still.

The stance weight is 1 over a stance and eases to 0 (smoothstep) over ``blend_time`` seconds before
it starts and after it ends, so whatever uses it fades in as the foot lands and out as it lifts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stance:
    """Thresholds: heights in leg lengths above the foot's flat height, speeds in leg lengths / s."""

    height_on: float = 0.04
    height_off: float = 0.07
    speed_on: float = 1.0
    speed_off: float = 2.0


@dataclass
class StanceTrack:
    """Each foot's stance over a clip.

    times : (T,) clip seconds of the samples (a looping clip without its repeated last one);
    contact : (T, F) bool, the foot is down; weights : (T, F) in [0, 1], eased over the blend time;
    period : the clip duration when it loops (times wrap), else None; velocity : (3,) m/s ground
    speed of the clip origin that was assumed; edges : sorted clip times of touch-downs and
    lift-offs (and the samples just before them), repeated over two periods either way for a loop.
    """

    times: np.ndarray
    contact: np.ndarray
    weights: np.ndarray
    period: float | None
    velocity: np.ndarray
    edges: np.ndarray

    def at(self, times: np.ndarray | float) -> np.ndarray:
        """(..., F) stance weights at clip times (...) (linear between samples, wrapping a loop)."""
        t = np.asarray(times, dtype=np.float64)
        if self.times.size == 1:
            return np.broadcast_to(self.weights[0], t.shape + self.weights.shape[1:]).copy()
        return np.stack([np.interp(t, self.times, self.weights[:, f], period=self.period)
                         for f in range(self.weights.shape[1])], axis=-1)


def smoothstep(x: np.ndarray) -> np.ndarray:
    """3x^2 - 2x^3 of x clipped to [0, 1]: 0 and 1 with zero slope at both ends."""
    u = np.clip(x, 0.0, 1.0)
    result: np.ndarray = u * u * (3.0 - 2.0 * u)
    return result


def hysteresis(on: np.ndarray, off: np.ndarray, loop: bool) -> np.ndarray:
    """(T, F) bool state: turns on where ``on`` (T, F), off where ``off``, else holds.

    A looping signal runs twice round so its first samples start from the state at its end.
    """
    state = np.zeros(on.shape[1:], dtype=bool)
    out = np.zeros(on.shape, dtype=bool)
    for _ in range(2 if loop else 1):
        for i in range(on.shape[0]):  # once per clip, over its samples
            state = np.where(state, ~off[i], on[i])
            out[i] = state
    return out


def ramp_weights(contact: np.ndarray, times: np.ndarray, blend_time: float, period: float | None) -> np.ndarray:
    """(T, F) weights: 1 where ``contact`` (T, F), easing to 0 over ``blend_time`` seconds away from it.

    times : (T,) seconds, increasing; period : the clip duration when it loops (distances wrap), else None.
    """
    out = np.zeros(contact.shape)
    for f in range(contact.shape[1]):  # per foot
        on = times[contact[:, f]]
        if on.size == 0:
            continue
        if period is not None:
            on = np.concatenate([on - period, on, on + period])
        k = np.clip(np.searchsorted(on, times), 1, max(on.size - 1, 1))
        dist = np.minimum(np.abs(times - on[k - 1]), np.abs(on[np.minimum(k, on.size - 1)] - times))
        out[:, f] = smoothstep(1.0 - dist / blend_time) if blend_time > 0 else (dist <= 0).astype(float)
    return out


def velocities(points: np.ndarray, times: np.ndarray, loop: bool) -> np.ndarray:
    """(T, ..., 3) velocities of points (T, ..., 3) sampled at times (T,), central differences
    (wrapping round a loop sampled evenly without its repeated last sample)."""
    if times.size < 2:
        return np.zeros_like(points)
    if loop:
        wrapped: np.ndarray = (np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)) / (2.0 * (times[1] - times[0]))
        return wrapped
    result: np.ndarray = np.gradient(points, times, axis=0)
    return result


def ground_velocity(height: np.ndarray, velocity: np.ndarray, length: float, thresholds: Stance = Stance()) -> np.ndarray:
    """(3,) horizontal m/s of the clip origin that best holds the feet still while they are low.

    height : (T, F) metres above the flat-foot height; velocity : (T, F, 3) the feet's velocities in
    the clip's frame.  Fixed point: the mean backward velocity of the low feet that are not moving
    faster than ``speed_off`` once it is added (the foot's swing past the body is dropped), trimmed
    by a tenth at either end (the few samples where a foot turns from swing to stance).
    """
    low = height < thresholds.height_on * length
    estimate = np.zeros(3)
    for k in range(8):  # converges in two or three rounds on walk cycles
        fast = np.linalg.norm(velocity + estimate, axis=-1) > thresholds.speed_off * length
        down = low & ~fast if k else low
        if not down.any():
            break
        middle = np.sort(velocity[down], axis=0)  # (D, 3): the mean of the middle 80 % of each component
        cut = middle.shape[0] // 10
        estimate = -middle[cut: middle.shape[0] - cut].mean(axis=0) * np.array([1.0, 0.0, 1.0])
    return estimate


def contact_edges(contact: np.ndarray, times: np.ndarray, period: float | None) -> np.ndarray:
    """Sorted clip times where any foot touches down or lifts off, and the samples just before."""
    change = np.flatnonzero(np.any(contact != np.roll(contact, 1, axis=0), axis=1))
    if period is None:
        change = change[change > 0]
    if change.size == 0:
        return np.zeros(0)
    edges = np.unique(np.concatenate([times[change], times[change - 1]]))
    if period is not None:
        edges = np.concatenate([edges + k * period for k in (-2, -1, 0, 1, 2)])
    return np.sort(edges)


def detect_stance(ankle: np.ndarray, times: np.ndarray, flat_height: np.ndarray, length: float, *,
                  velocity: np.ndarray | None = None, thresholds: Stance = Stance(), blend_time: float = 0.08,
                  loop: bool = False) -> StanceTrack:
    """The stance of F feet from ankle positions (T, F, 3) at clip times (T,) (see the module docstring).

    flat_height : (F,) the ankle's height (y, metres) when its foot is flat on the clip's floor;
    length : the leg length the thresholds scale by; velocity : (3,) m/s, None to estimate it;
    loop : the samples cover one period of a looping clip (evenly spaced, last sample dropped).
    """
    ankle = np.asarray(ankle, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64)
    if ankle.ndim != 3 or ankle.shape[0] != times.shape[0] or ankle.shape[2] != 3:
        raise ValueError(f"detect_stance: ankle must be (T, F, 3) for T = {times.shape[0]} times, got {ankle.shape}")
    if blend_time < 0 or length <= 0:
        raise ValueError(f"detect_stance: blend_time must be >= 0 and length > 0, got {blend_time}, {length}")
    period = float(times[-1] - times[0] + (times[1] - times[0])) if loop and times.size > 1 else None
    speed = velocities(ankle, times, period is not None)
    height = ankle[..., 1] - np.asarray(flat_height, dtype=np.float64)
    v = ground_velocity(height, speed, length, thresholds) if velocity is None else np.asarray(
        velocity, dtype=np.float64).reshape(3)
    over_ground = np.linalg.norm(speed + v, axis=-1)
    t = thresholds
    on = (height < t.height_on * length) & (over_ground < t.speed_on * length)
    off = (height > t.height_off * length) | (over_ground > t.speed_off * length)
    contact = hysteresis(on, off, period is not None) if times.size > 1 else on
    weights = ramp_weights(contact, times, blend_time, period)
    return StanceTrack(times, contact, weights, period, v, contact_edges(contact, times, period))
