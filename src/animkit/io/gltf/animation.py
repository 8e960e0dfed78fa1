"""glTF animations: Scene samplers <-> glTF samplers (STEP, LINEAR, CUBICSPLINE).

glTF stores a CUBICSPLINE sampler's output as one accessor of 3 * K elements,
per key ``in-tangent, value, out-tangent`` (for ``weights``: M in-tangents, M
values, M out-tangents, as scalars); the Scene keeps ``values``,
``in_tangents`` and ``out_tangents`` as separate (K, C) arrays.  A one-hot
weights sampler (``Sampler.frames``, frame animation) is written as the dense
(K, M) one-hot weights glTF needs and read back compact when every key is
exactly one 1 and zeros.  Key times are
float32 in the file: keys that collapse onto the same float32 time are merged
(reported), and an animation with negative times is shifted to start at 0
(reported), since glTF requires non-negative, strictly increasing inputs.
LINEAR / STEP rotations are written as normalised SHORT (int16) outputs when
asked (``quantize_rotations``, or a clip marked ``extras["quantized_rotations"]``
by ``animkit.ops.compress``), else float32.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import replace
from typing import Any, cast

import numpy as np

from animkit.anim.sampling import one_hot_frames
from animkit.errors import LossyConversionWarning
from animkit.io.gltf.accessors import COMPILED, NATIVE, BufferBuilder
from animkit.scene.model import ONE_HOT_INTERPOLATIONS, PATH_WIDTH, Animation, ChannelPath, Interpolation, Sampler, Scene

GLTF_INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")
TCB_TOLERANCE = 5e-5  # of a track's size (radians for rotations) when TCB is turned into CUBICSPLINE


def _resample(smp: Sampler, rotation: bool, rate: float, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Dense LINEAR keys of ``smp``: ``rate`` per second, doubled (up to 16x) until the
    midpoints of the linear segments are within ``tol`` (relative to the value range)."""
    from animkit.anim.sampling import sample

    t0, t1 = float(smp.times[0]), float(smp.times[-1])
    v = np.asarray(smp.values, np.float64)
    scale = max(float(np.ptp(v, axis=0).max(initial=0.0)), 1e-12) if not rotation else 1.0
    for step in range(5):
        n = max(2, int(np.ceil((t1 - t0) * rate * 2 ** step)) + 1)
        times = np.union1d(smp.times, np.linspace(t0, t1, n))
        values = sample(smp, times, rotation=rotation)
        mid = 0.5 * (times[1:] + times[:-1])
        exact = sample(smp, mid, rotation=rotation)
        approx = 0.5 * (values[1:] + values[:-1])
        if rotation:
            approx /= np.linalg.norm(approx, axis=1, keepdims=True)
            exact = exact * np.sign(np.sum(exact * approx, axis=1, keepdims=True) + 1e-300)
        if mid.size == 0 or np.abs(exact - approx).max() <= tol * scale:
            break
    return times, values


def _value_scale(smp: Sampler, rotation: bool) -> float:
    """Size of a track's values: 1 for rotations (errors in radians), else the largest range."""
    if rotation:
        return 1.0
    v = np.asarray(smp.values, np.float64)
    return max(float(np.ptp(v, axis=0).max(initial=0.0)), float(np.abs(v).max(initial=0.0)), 1e-12)


def _tcb_to_cubicspline(smp: Sampler, rotation: bool, label: str, lost: list[str]) -> Sampler:
    """``animkit.anim.tcb.to_cubicspline`` within TCB_TOLERANCE of the track's size, its warnings kept in ``lost``."""
    from animkit.anim.tcb import to_cubicspline

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = to_cubicspline(smp, tolerance=TCB_TOLERANCE * _value_scale(smp, rotation), rotation=rotation)
    lost.extend(f"{label}: {w.message}" for w in caught if issubclass(w.category, LossyConversionWarning))
    return out


def convert_unsupported(smp: Sampler, rotation: bool, rate: float, label: str, lost: list[str]) -> Sampler:
    """A sampler glTF can store for one whose interpolation it lacks (TCB ...)."""
    if smp.interpolation == "TCB":
        return _tcb_to_cubicspline(smp, rotation, label, lost)
    try:
        times, values = _resample(smp, rotation, rate)
    except (ValueError, ImportError):
        lost.append(f"{label}: {smp.interpolation} interpolation cannot be evaluated here; written as LINEAR "
                    "between its keys")
        return Sampler(smp.times, smp.values, "LINEAR")
    lost.append(f"{label}: {smp.interpolation} interpolation has no glTF equivalent; resampled as LINEAR "
                f"({times.shape[0]} keys for {smp.num_keys})")
    return Sampler(times, values, "LINEAR")


def _dedupe_times(smp: Sampler, label: str, lost: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """float32 key times and the indices of the keys kept (strictly increasing in float32)."""
    t32 = smp.times.astype(np.float32)
    keep = np.ones(t32.shape[0], bool)
    keep[1:] = np.diff(t32) > 0
    if not keep.all():
        lost.append(f"{label}: {int((~keep).sum())} keys closer than float32 resolution to their neighbour merged")
    return t32[keep], np.flatnonzero(keep)


def quantized_rotation_output(values: np.ndarray, label: str, lost: list[str]) -> np.ndarray:
    """(K, 4) int16 codes of a LINEAR / STEP rotation output (normalised SHORT), the change reported when visible."""
    from animkit.ops.quantize import dequantize_unit, quantize_unit
    from animkit.ops.reduce import quat_angle_deg

    codes = quantize_unit(values)
    if not np.array_equal(dequantize_unit(codes), values):  # not already decoded codes (ops.compress writes those)
        change = float(quat_angle_deg(values, codes.astype(np.float64)).max(initial=0.0))
        lost.append(f"{label}: rotations written as normalised 16-bit integers (up to {change:.2g} degrees off)")
    return codes


def sampler_output(smp: Sampler, path: str, label: str, lost: list[str],
                   quantize: bool = False) -> tuple[np.ndarray, np.ndarray, str]:
    """(times float32 (K,), output (n, C) or (n,) for weights, interpolation) of one sampler.

    The output is float32, or int16 codes (to be written normalised) for a LINEAR /
    STEP rotation when ``quantize`` (glTF allows normalised SHORT rotation outputs).
    """
    times, keep = _dedupe_times(smp, label, lost)
    values = smp.dense_values(keep).astype(np.float32, copy=False)  # glTF weights are dense: a one-hot sampler's (K, M) rows
    mode = smp.interpolation
    if path == "rotation" and quantize and mode in ONE_HOT_INTERPOLATIONS:
        return times, quantized_rotation_output(values, label, lost), mode
    if path == "rotation":
        values = (values / np.linalg.norm(values.astype(np.float64), axis=1, keepdims=True)).astype(np.float32)
    if mode == "CUBICSPLINE" and times.shape[0] < 2:
        mode = "LINEAR"  # one key: the value is all there is
    if mode == "CUBICSPLINE":
        assert smp.in_tangents is not None and smp.out_tangents is not None  # a CUBICSPLINE sampler has both
        stacked = np.stack([smp.in_tangents[keep], values, smp.out_tangents[keep]], axis=1).astype(np.float32)
        out = stacked.reshape(-1) if path == "weights" else stacked.reshape(-1, values.shape[1])
    else:
        out = values.reshape(-1) if path == "weights" else values
    return times, out, mode


def _shift(anim: Animation, label: str, lost: list[str]) -> list[Sampler]:
    start = min((float(s.times[0]) for s in anim.samplers if s.num_keys), default=0.0)
    if start >= 0:
        return anim.samplers
    lost.append(f"{label}: keys start at {start:g} s; glTF needs times >= 0, so the clip is shifted by {-start:g} s")
    return [replace(s, times=s.times - start) for s in anim.samplers]


class _Inputs:
    """Shares one input accessor between samplers with identical key times."""

    def __init__(self, builder: BufferBuilder) -> None:
        self.builder = builder
        self.cache: dict[bytes, int] = {}

    def get(self, times: np.ndarray) -> int:
        key = times.tobytes()
        if key not in self.cache:
            self.cache[key] = self.builder.add_accessor(times, min_max=True)
        return self.cache[key]


def _target(scene: Scene, ch: Any, carrier: dict[int, int], label: str, lost: list[str]) -> int | None:
    if ch.path == "weights":
        node = scene.nodes[ch.node]
        if ch.node not in carrier or node.mesh is None or not scene.meshes[node.mesh].num_morph_targets:
            lost.append(f"{label}: weights channel of node {ch.node} whose mesh has no morph targets; dropped")
            return None
        return carrier[ch.node]
    target: int = ch.node
    return target


def write_animation(gltf: Any, inputs: _Inputs, scene: Scene, a: int, carrier: dict[int, int],
                    options: dict[str, Any], lost: list[str]) -> bool:
    """One glTF animation for ``scene.animations[a]`` (skipped, reported, when it has no channel left)."""
    import pygltflib

    anim = scene.animations[a]
    label = f"animation {a} ({anim.name!r})"
    samplers = _shift(anim, label, lost)
    quantize = options.get("quantize_rotations")
    quantize = bool(anim.extras.get("quantized_rotations", False)) if quantize is None else bool(quantize)
    out = pygltflib.Animation(name=anim.name or None)
    written: dict[int, int] = {}
    targets: set[tuple[int, str]] = set()
    for c, ch in enumerate(anim.channels):
        clabel = f"{label} channel {c} ({ch.path})"
        node = _target(scene, ch, carrier, clabel, lost)
        if node is None:
            continue
        if (node, ch.path) in targets:
            lost.append(f"{clabel}: a second channel for node {ch.node} {ch.path}; dropped (glTF allows one)")
            continue
        smp = samplers[ch.sampler]
        width = PATH_WIDTH.get(ch.path)
        if smp.num_keys == 0 or (width is not None and smp.width != width):
            lost.append(f"{clabel}: sampler has no keys or the wrong width; dropped")
            continue
        targets.add((node, ch.path))
        key = ch.sampler if ch.path != "weights" else -1 - ch.sampler
        if key not in written:
            if smp.interpolation not in GLTF_INTERPOLATIONS:
                smp = convert_unsupported(smp, ch.path == "rotation", options["resample_rate"], clabel, lost)
            times, output, mode = sampler_output(smp, ch.path, clabel, lost, quantize)
            accessor = inputs.builder.add_accessor(output, normalized=output.dtype == np.int16)
            out.samplers.append(pygltflib.AnimationSampler(input=inputs.get(times), output=accessor,
                                                           interpolation=mode))
            written[key] = len(out.samplers) - 1
        out.channels.append(pygltflib.AnimationChannel(sampler=written[key],
                                                       target=pygltflib.AnimationChannelTarget(node=node, path=ch.path)))
    if not out.channels:
        lost.append(f"{label}: no channel could be written; animation dropped")
        return False
    gltf.animations.append(out)
    return True


def write_animations(gltf: Any, builder: BufferBuilder, scene: Scene, carrier: dict[int, int],
                     options: dict[str, Any], lost: list[str],
                     progress: Callable[[str, int, int], None] | None) -> list[int]:
    """Every animation of ``scene``; returns the Scene index of each glTF animation written.

    Input (time) accessors are shared between samplers with the same key times."""
    inputs = _Inputs(builder)
    written = []
    for a in range(len(scene.animations)):
        if progress:
            progress("animations", a, len(scene.animations))
        if write_animation(gltf, inputs, scene, a, carrier, options, lost):
            written.append(a)
    return written


# -- reading ------------------------------------------------------------------------------------


def split_output(output: np.ndarray, count: int, mode: str, path: str) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(values, in_tangents, out_tangents) as (K, C) arrays from a glTF sampler output."""
    flat = np.asarray(output, dtype=np.float32)
    per_key = 3 if mode == "CUBICSPLINE" else 1
    if path == "weights":
        width = flat.size // max(count * per_key, 1)
    else:
        width = PATH_WIDTH[cast(ChannelPath, path)]
    if count == 0 or flat.size != count * per_key * width:
        raise ValueError(f"{flat.size} output values for {count} keys of {width} components ({mode})")
    rows = flat.reshape(count, per_key, width)
    if mode == "CUBICSPLINE":
        return rows[:, 1].copy(), rows[:, 0].copy(), rows[:, 2].copy()
    return rows[:, 0].copy(), None, None


def read_sampler(times: np.ndarray, output: np.ndarray, mode: str, path: str, compiled: bool | None = None) -> Sampler:
    """The Scene sampler of one glTF sampler; exactly one-hot STEP / LINEAR weights come back compact.

    ``compiled``: None finds one-hot weights with ``_native.one_hot_rows`` (one pass over the output, no copy of
    it) when ``COMPILED``; False, or where it declines, ``split_output`` and ``one_hot_frames`` decide."""
    count = times.shape[0]
    if (path == "weights" and mode in ONE_HOT_INTERPOLATIONS and count and (COMPILED if compiled is None else compiled)
            and (found := NATIVE.one_hot_rows(output, count)) is not None):
        return Sampler.one_hot(times, np.frombuffer(found, np.int32), output.size // count, mode)
    values, tin, tout = split_output(output, count, mode, path)
    frames = one_hot_frames(values) if path == "weights" and mode in ONE_HOT_INTERPOLATIONS else None
    if frames is not None:
        return Sampler.one_hot(times, frames, values.shape[1], cast(Interpolation, mode))
    return Sampler(times, values, cast(Interpolation, mode), tin, tout)  # the reader checked mode (Sampler does too)
