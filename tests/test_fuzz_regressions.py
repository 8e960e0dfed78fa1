"""What the fuzz campaign (fuzz/, ``python -m fuzz run``) found, each as a generated file.

Every case names the harness and the outcome it produced before the fix.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import animkit
from animkit.errors import FormatError, LossyConversionWarning
from helpers import load_direct
from test_gltf_reader import document, write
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


# -- glTF: rotations off unit length (harness glb: a loaded Scene with non-unit rotation keys) --------------


def _rotation_doc(node_rotation: list[float], keys: np.ndarray, interpolation: str = "LINEAR") -> dict:
    times = np.array([0.0, 1.0], np.float32)
    buf = times.tobytes() + keys.astype(np.float32).tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": keys.size * 4}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
                 {"bufferView": 1, "componentType": 5126, "count": len(keys), "type": "VEC4"}]
    anim = {"samplers": [{"input": 0, "output": 1, "interpolation": interpolation}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}]}
    return document(buf, bufferViews=views, accessors=accessors, animations=[anim],
                    nodes=[{"name": "a", "rotation": node_rotation}])


def test_gltf_rotations_off_unit_length_are_normalised_with_a_warning(tmp_path):
    keys = np.array([[0, 0, 0, 2], [0, 3, 0, 0]])
    with pytest.warns(LossyConversionWarning, match="not of unit length; normalised"):
        scene = _valid(load_direct(write(tmp_path, _rotation_doc([0, 0, 0.5, 0], keys)), "gltf"))
    np.testing.assert_allclose(scene.nodes[0].rotation, [0, 0, 1, 0])
    np.testing.assert_allclose(scene.animations[0].samplers[0].values, [[0, 0, 0, 1], [0, 1, 0, 0]])


def test_gltf_cubic_rotation_tangents_scale_with_their_key(tmp_path):
    keys = np.array([[0, 0, 0, 0], [0, 0, 0, 2], [0, 0, 2, 0], [0, 0, 4, 0], [0, 2, 0, 0], [0, 0, 0, 0]])
    with pytest.warns(LossyConversionWarning):
        smp = _valid(load_direct(write(tmp_path, _rotation_doc([0, 0, 0, 1], keys, "CUBICSPLINE")), "gltf")
                     ).animations[0].samplers[0]
    np.testing.assert_allclose(smp.values, [[0, 0, 0, 1], [0, 1, 0, 0]])
    np.testing.assert_allclose(smp.out_tangents[0], [0, 0, 1, 0])
    np.testing.assert_allclose(smp.in_tangents[1], [0, 0, 2, 0])


@pytest.mark.parametrize("where", ["node", "key"])
def test_gltf_zero_rotation_is_a_format_error(tmp_path, where):
    node = [0, 0, 0, 0] if where == "node" else [0, 0, 0, 1]
    keys = np.array([[0, 0, 0, 1], [0, 0, 0, 0]] if where == "key" else [[0, 0, 0, 1]] * 2)
    with warnings.catch_warnings(), pytest.raises(FormatError, match="zero-length rotation quaternion") as info:
        load_direct(write(tmp_path, _rotation_doc(node, keys)), "gltf")
    assert info.value.path is not None
