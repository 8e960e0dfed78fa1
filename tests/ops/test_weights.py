"""Automatic skin weights (animkit.ops.weights): distances, falloff, top-K, bone segments."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.ops.weights import (
    apply_auto_weights,
    auto_weights,
    bone_radii,
    bone_segments,
    segment_distances,
    top_k_weights,
)
from animkit.scene.model import Mesh, Node, Scene, Skin
from helpers import fuzz_examples


def slow_segment_distance(p: np.ndarray, h: np.ndarray, t: np.ndarray) -> float:
    """Reference: clamp the projection onto the segment, one point and one segment at a time."""
    d = t - h
    len2 = float(d @ d)
    s = 0.0 if len2 == 0 else min(1.0, max(0.0, float((p - h) @ d) / len2))
    return float(np.linalg.norm(p - (h + s * d)))


def chain_scene(extras_tail: tuple[float, float, float] | None = None) -> Scene:
    """Three joints along +Y at y = 0, 1, 2 and a cylinder-ish point cloud around them."""
    nodes = [Node("root", -1, (0, 0, 0)), Node("mid", 0, (0, 1, 0)), Node("tip", 1, (0, 1, 0))]
    if extras_tail is not None:
        nodes[2].extras["bone_tail"] = extras_tail
    world = np.tile(np.eye(4), (3, 1, 1))
    world[:, 1, 3] = [0.0, 1.0, 2.0]
    ring = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    ys = np.linspace(0.0, 2.5, 26)
    pts = np.array([(0.1 * np.cos(a), y, 0.1 * np.sin(a)) for y in ys for a in ring])
    nodes.append(Node("mesh", -1, mesh=0, skin=0))
    return Scene(nodes=nodes, meshes=[Mesh(positions=pts)], skins=[Skin(np.arange(3), np.linalg.inv(world))])


def test_segment_distances_hand_computed() -> None:
    heads = np.array([[0.0, 0.0, 0.0], [5.0, 5.0, 5.0]])
    tails = np.array([[1.0, 0.0, 0.0], [5.0, 5.0, 5.0]])  # the second bone is a point
    pts = np.array([[0.5, 0.3, 0.0], [2.0, 0.0, 0.0], [-3.0, 4.0, 0.0], [5.0, 5.0, 6.0]])
    d = segment_distances(pts, heads, tails)
    assert d.shape == (4, 2)
    np.testing.assert_allclose(d[:, 0], [0.3, 1.0, 5.0, np.sqrt(4**2 + 5**2 + 6**2)], atol=1e-12)
    np.testing.assert_allclose(d[3, 1], 1.0, atol=1e-12)


def test_segment_distances_match_slow_reference() -> None:
    rng = np.random.default_rng(7)
    n = max(5, fuzz_examples(40))
    pts, heads, tails = rng.normal(size=(n, 3)), rng.normal(size=(9, 3)), rng.normal(size=(9, 3))
    tails[3] = heads[3]  # a zero-length bone
    fast = segment_distances(pts, heads, tails)
    slow = np.array([[slow_segment_distance(p, h, t) for h, t in zip(heads, tails, strict=True)] for p in pts])
    np.testing.assert_allclose(fast, slow, atol=1e-9)


def test_top_k_keeps_k_sorted_and_renormalised() -> None:
    raw = np.array([[0.1, 0.5, 0.2, 0.05, 0.3], [1.0, 1.0, 1.0, 1.0, 1.0]])
    joints, weights = top_k_weights(raw, 3)
    assert joints.shape == weights.shape == (2, 3)
    assert joints.dtype == np.uint16 and weights.dtype == np.float32
    assert joints[0].tolist() == [1, 4, 2]
    # the 4th largest (0.1) is subtracted: (0.4, 0.2, 0.1) / 0.7
    np.testing.assert_allclose(weights[0], [0.4 / 0.7, 0.2 / 0.7, 0.1 / 0.7], rtol=1e-6)
    np.testing.assert_allclose(weights[1], [1 / 3] * 3, rtol=1e-6)  # all tied: shared equally
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-6)


def test_top_k_is_continuous_when_bones_swap_rank() -> None:
    """As bone 2 overtakes bone 3 for the last slot, neither weight jumps."""
    s = np.linspace(0.0, 1.0, 101)
    raw = np.stack([np.full_like(s, 1.0), np.full_like(s, 0.8), 0.3 + 0.2 * s, 0.5 - 0.2 * s], axis=1)
    joints, weights = top_k_weights(raw, 3)
    full = np.zeros_like(raw)
    np.put_along_axis(full, joints.astype(np.int64), weights.astype(np.float64), axis=1)
    assert np.max(np.abs(np.diff(full, axis=0))) < 0.02


def test_auto_weights_hand_computed_falloff() -> None:
    heads = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    tails = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    # bone 0 runs along x, bone 1 along z; power 2 makes the weights 1 / d^2, renormalised
    pts = np.array([[0.5, 1.0, 0.0], [-1.0, 0.0, 0.5]])
    joints, weights = auto_weights(pts, heads, tails, max_influences=2, power=2.0, radii=None, eps=1e-12)
    assert joints[0].tolist() == [0, 1]
    # point 0: distance 1 to bone 0, sqrt(0.25 + 1) to bone 1
    w0 = 1.0, 1.0 / 1.25
    np.testing.assert_allclose(weights[0], np.array(w0) / sum(w0), rtol=1e-6)
    # point 1: distance sqrt(1.25) to bone 0 (its head), 1 to bone 1
    assert joints[1].tolist() == [1, 0]
    np.testing.assert_allclose(weights[1], np.array(w0) / sum(w0), rtol=1e-6)


def test_auto_weights_equidistant_split_and_rows_sum_to_one() -> None:
    heads = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    tails = np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])
    joints, weights = auto_weights(np.array([[0.2, 1.0, 0.0]]), heads, tails, max_influences=4)
    assert weights.shape == (1, 2)  # K = min(4, bones)
    np.testing.assert_allclose(weights[0], [0.5, 0.5], atol=1e-6)


def test_auto_weights_rejects_bad_arguments() -> None:
    pts, h = np.zeros((2, 3)), np.zeros((1, 3))
    with pytest.raises(ValueError, match="power"):
        auto_weights(pts, h, h + 1, power=0.0)
    with pytest.raises(ValueError, match="radii"):
        auto_weights(pts, h, h + 1, radii=np.array([1.0, 2.0]))
    with pytest.raises(ValueError, match="max_influences"):
        top_k_weights(np.ones((2, 3)), 0)


def test_bone_segments_children_leaf_and_explicit_tail() -> None:
    heads, tails = bone_segments(chain_scene())
    np.testing.assert_allclose(heads, [[0, 0, 0], [0, 1, 0], [0, 2, 0]], atol=1e-6)
    # root -> its child, mid -> its child, the leaf continues half its parent bone
    np.testing.assert_allclose(tails, [[0, 1, 0], [0, 2, 0], [0, 2.5, 0]], atol=1e-6)
    _, tails = bone_segments(chain_scene(extras_tail=(0.3, 0.0, 0.0)))
    np.testing.assert_allclose(tails[2], [0.3, 2.0, 0.0], atol=1e-6)


def test_bone_radii_estimates_thickness() -> None:
    scene = chain_scene()
    heads, tails = bone_segments(scene)
    radii = bone_radii(segment_distances(scene.meshes[0].positions, heads, tails))
    np.testing.assert_allclose(radii, 0.1, atol=1e-3)  # the point cloud is a 0.1 radius tube


def test_apply_auto_weights_on_a_chain() -> None:
    scene = chain_scene()
    mesh = apply_auto_weights(scene, max_influences=2)
    p = mesh.positions
    assert mesh.joints.shape == mesh.weights.shape == (p.shape[0], 2)
    np.testing.assert_allclose(mesh.weights.sum(axis=1), 1.0, atol=1e-6)
    assert np.all(mesh.weights >= 0)
    # far from the joints a vertex belongs to one bone only
    bottom, top = np.argmin(p[:, 1]), np.argmax(p[:, 1])
    assert mesh.joints[bottom, 0] == 0 and mesh.weights[bottom, 0] > 0.99
    assert mesh.joints[top, 0] == 2 and mesh.weights[top, 0] > 0.99
    # at the middle joint (y = 1) the two bones meeting there share the vertex
    at_joint = np.flatnonzero(np.abs(p[:, 1] - 1.0) < 1e-6)
    np.testing.assert_allclose(mesh.weights[at_joint], 0.5, atol=1e-3)
    heads, tails = bone_segments(scene)
    for b in range(3):
        nearest = np.argmin(np.linalg.norm(p - (heads[b] + tails[b]) / 2, axis=1))
        assert mesh.joints[nearest, 0] == b


def test_demo_character_weights() -> None:
    from animkit.demo.character import build_character

    scene = build_character()
    mesh = scene.meshes[0]
    assert mesh.joints.shape[1] == 4
    np.testing.assert_allclose(mesh.weights.sum(axis=1), 1.0, atol=1e-6)
    assert np.all(np.diff(mesh.weights, axis=1) <= 1e-7)  # heaviest first
    heads, tails = bone_segments(scene)
    p = mesh.positions
    for b in range(scene.skins[0].num_joints):
        nearest = np.argmin(np.linalg.norm(p - (heads[b] + tails[b]) / 2, axis=1))
        assert mesh.joints[nearest, 0] == b, scene.nodes[int(scene.skins[0].joints[b])].name
