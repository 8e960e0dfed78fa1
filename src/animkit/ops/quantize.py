"""glTF normalised integers for unit quaternions (animation rotation outputs).

glTF 2.0 lets a rotation sampler's output be a normalised BYTE / UNSIGNED_BYTE /
SHORT / UNSIGNED_SHORT accessor (Specification, "Animations" table).  Signed
16-bit is the useful one: a component c in [-32767, 32767] decodes as
``max(c / 32767, -1)`` (the spec's formula), a step of 3.05e-5 per component,
so rounding moves a quaternion by at most sqrt(4) * 0.5 / 32767 = 3.05e-5,
about 0.0035 degrees, and leaves its length off by up to 2.6e-5.  -32768 is
never written (three.js decodes it as -1.00003, without the clamp).

``quantize(decoded)`` gives back the same codes (decoded values are within
3e-5 of unit length, so they are not renormalised), so a clip that already holds
decoded values is written without a second rounding.
"""

from __future__ import annotations

import numpy as np

SHORT_MAX = 32767
#: length error up to which a quaternion is encoded as it is (decoded codes are within 3.1e-5 of 1)
UNIT_SLACK = 1e-4


def quantize_unit(values: np.ndarray) -> np.ndarray:
    """(K, 4) int16 codes of quaternions: ``round(q * 32767)`` (the nearest codes in angle too).

    Inputs are renormalised first when their length is off by more than 1e-4,
    so codes already decoded come back unchanged.  The decoded quaternion's
    length is off by up to 2.6e-5 (no choice of neighbouring codes does much
    better without turning further); a player that uses it without
    normalising (three.js between keys) sees that as a scale of 1 + 2 x that
    error on the node's rotation about the rest.
    """
    q = np.asarray(values, dtype=np.float64)
    length = np.linalg.norm(q, axis=-1, keepdims=True)
    off = np.abs(length - 1.0) > UNIT_SLACK
    q = np.where(off, q / np.where(length > 0, length, 1.0), q)
    return np.clip(np.rint(q * SHORT_MAX), -SHORT_MAX, SHORT_MAX).astype(np.int16)


def dequantize_unit(codes: np.ndarray) -> np.ndarray:
    """float32 values of int16 codes, glTF's ``max(c / 32767, -1)``."""
    result: np.ndarray = np.maximum(np.asarray(codes, dtype=np.float32) / np.float32(SHORT_MAX), np.float32(-1.0))
    return result


def quantized(values: np.ndarray) -> np.ndarray:
    """(K, 4) float32: what a glTF player reads back after ``quantize_unit``."""
    return dequantize_unit(quantize_unit(values))


def quantization_angle_deg(values: np.ndarray) -> float:
    """Largest rotation angle (degrees) between quaternions and their 16-bit quantised form."""
    from animkit.ops.reduce import quat_angle_deg

    return float(quat_angle_deg(values, quantized(values)).max(initial=0.0))
