"""Limb slicing: a closed two-bone tube loses its upper half and stays closed."""

from __future__ import annotations

import numpy as np

import animkit
from animkit import Animation, Channel, Mesh, Node, Sampler, Scene, Skin
from animkit.ops.slice import slice_limb
from animkit.scene.transforms import quat_from_axis_angle


def closed_tube(rings: int = 9, sides: int = 12, length: float = 2.0) -> Mesh:
    """A capped cylinder along +Y, outward-facing counter-clockwise triangles."""
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ys = np.linspace(0, length, rings)
    ring = np.stack([np.cos(a), np.zeros(sides), -np.sin(a)], axis=1) * 0.2
    pos = np.concatenate([ring + [0, y, 0] for y in ys] + [[[0, 0, 0]], [[0, length, 0]]])
    tris = []
    for r in range(rings - 1):
        for s in range(sides):
            a0, a1 = r * sides + s, r * sides + (s + 1) % sides
            b0, b1 = a0 + sides, a1 + sides
            tris += [[a0, a1, b1], [a0, b1, b0]]
    bottom, top = rings * sides, rings * sides + 1
    for s in range(sides):
        tris.append([bottom, (s + 1) % sides, s])
        tris.append([top, (rings - 1) * sides + s, (rings - 1) * sides + (s + 1) % sides])
    y = pos[:, 1]
    upper = np.clip((y - 0.9) / 0.2, 0, 1)  # blend across y = 0.9 .. 1.1
    joints = np.tile([0, 1], (pos.shape[0], 1))
    weights = np.stack([1 - upper, upper], axis=1)
    return Mesh("tube", positions=pos, indices=tris, joints=joints, weights=weights,
                uvs=np.stack([a.repeat(1)[np.arange(pos.shape[0]) % sides] / (2 * np.pi), y / length], axis=1))


def arm_scene() -> Scene:
    nodes = [Node("upper"), Node("fore", parent=0, translation=[0, 1, 0]), Node("skin", mesh=0, skin=0)]
    ib = np.tile(np.eye(4), (2, 1, 1))
    ib[1, 1, 3] = -1.0
    bend = Animation("bend", [Sampler([0.0, 1.0], [[0, 0, 0, 1], quat_from_axis_angle([0, 0, 1], np.pi / 2)])],
                     [Channel(0, 0, "rotation")])
    return Scene(nodes, [closed_tube()], [Skin([0, 1], ib)], [bend])


def directed_edges(indices: np.ndarray) -> set[tuple[int, int]]:
    tri = indices.astype(int)
    return {(int(a), int(b)) for t in tri for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}


def test_tube_is_closed_before_slicing():
    mesh = closed_tube()
    edges = directed_edges(mesh.indices)
    assert len(edges) == 3 * mesh.num_triangles and all((b, a) in edges for a, b in edges)


def test_slicing_removes_the_forearm_and_caps_the_hole():
    scene = arm_scene()
    animkit.validate(scene)
    sliced, report = slice_limb(scene, "fore")
    animkit.validate(sliced)
    mesh = sliced.meshes[0]
    # rings at y = 1.25 .. 2.0 (4 rings of 12) and the top centre go: 49 vertices
    assert report.removed_vertices == {0: 49}
    assert report.holes == {0: 1} and report.cap_triangles == {0: 12}
    assert mesh.num_vertices == scene.meshes[0].num_vertices - 49 + 1
    assert mesh.positions[:, 1].max() <= 1.0 + 1e-6
    np.testing.assert_allclose(mesh.positions[-1], [0, 1, 0])  # the cap centre is the cut joint's pivot
    # still closed and consistently wound: every directed edge has its reverse exactly once
    edges = directed_edges(mesh.indices)
    assert len(edges) == 3 * mesh.num_triangles and all((b, a) in edges for a, b in edges)
    # the stump follows the upper arm: after a 90 degree bend about Z the cap centre sits at (-1, 0, 0)
    moved = animkit.evaluate(sliced, "bend", 1.0).meshes[0].positions
    np.testing.assert_allclose(moved[-1], [-1, 0, 0], atol=1e-6)


def test_slicing_a_joint_that_drives_nothing_changes_nothing():
    scene = arm_scene()
    scene.meshes[0].weights[:] = [1.0, 0.0]
    sliced, report = slice_limb(scene, 1)
    assert report.removed_vertices == {}
    assert sliced.meshes[0] is scene.meshes[0]


def test_demo_character_loses_its_left_forearm_and_hand():
    scene = animkit.demo_character()
    mesh, skin = scene.meshes[0], scene.skins[0]
    limb = {scene.node_index("forearm_l"), scene.node_index("hand_l")}
    in_limb = np.isin(skin.joints[mesh.joints], list(limb))
    expected = int(((mesh.weights * in_limb).sum(axis=1) > 0.5).sum())
    sliced, report = slice_limb(scene, "forearm_l")
    animkit.validate(sliced)
    assert report.removed_vertices == {0: expected} and expected > 300
    out = sliced.meshes[0]
    holes = report.holes[0]
    assert out.num_vertices == mesh.num_vertices - expected + holes
    # the cap centres sit at the elbow's bind position and follow the upper arm
    elbow = np.linalg.inv(skin.inverse_bind[np.flatnonzero(skin.joints == scene.node_index("forearm_l"))[0]])[:3, 3]
    np.testing.assert_allclose(out.positions[-holes:], np.tile(elbow, (holes, 1)), atol=1e-6)
    upper = int(np.flatnonzero(skin.joints == scene.node_index("upper_arm_l"))[0])
    assert np.all(out.joints[-holes:, 0] == upper) and np.all(out.weights[-holes:, 0] == 1.0)
    # nothing left of the forearm: no remaining vertex is mostly driven by the limb
    left = np.isin(skin.joints[out.joints], list(limb))
    assert ((out.weights * left).sum(axis=1) > 0.5).sum() == 0
    wave = animkit.evaluate(sliced, "wave", 1.0).meshes[0].positions
    assert wave.shape == (out.num_vertices, 3) and np.all(np.isfinite(wave))
