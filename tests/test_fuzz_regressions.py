"""What the fuzz campaign (fuzz/, ``python -m fuzz run``) found, each as a generated file.

Every case names the harness and the outcome it produced before the fix.
"""

from __future__ import annotations

import numpy as np
import pytest

import animkit
from helpers import load_direct
from test_md3 import surface, write_md3


def _valid(scene: animkit.Scene) -> animkit.Scene:
    assert animkit.validate(scene, raise_errors=False) == []
    return scene


# -- md3: tag axes that lerp through zero (harness md3: LinAlgError "SVD did not converge") ----------------


@pytest.mark.parametrize("axes", [np.zeros((2, 3, 3)), np.stack([np.eye(3), -np.eye(3)])],
                         ids=["all-zero", "turning-half-way-through-zero"])
def test_md3_tag_axes_through_zero_load_with_unit_rotations(tmp_path, axes):
    """Quake 3's VectorNormalize leaves a zero axis row zero; the lerp divided by zero and the SVD got NaN."""
    tri = surface("body", np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]] * 2), [(0, 1, 2)])
    path = tmp_path / "tag.md3"
    path.write_bytes(write_md3(2, {"tag_weapon": np.zeros((2, 3))}, [tri], axes={"tag_weapon": axes}))
    scene = _valid(load_direct(path, "md3"))
    rotations = [s.values for s in scene.animations[0].samplers if s.values.shape[1:] == (4,)]
    assert rotations and np.allclose(np.linalg.norm(rotations[0], axis=1), 1.0, atol=1e-6)
