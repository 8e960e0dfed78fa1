"""Hand-built .3ds fixtures with known motion, evaluated against hand-computed values (1e-5)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import animkit
import tds_writer as w
from animkit.anim import tcb
from animkit.anim.sampling import sample
from animkit.errors import LossyConversionWarning

FPS = 30.0
S2 = math.sqrt(2.0)


def load(tmp_path, data: bytes, name: str = "fixture.3ds", **kw) -> animkit.Scene:
    p = tmp_path / name
    p.write_bytes(data)
    return animkit.load(p, **kw)


def zup_world(scene: animkit.Scene, frame: float) -> tuple[np.ndarray, list]:
    """Node matrices relative to the Z-up root (3DS coordinates) and mesh frames at ``frame``."""
    fr = animkit.evaluate(scene, None, frame / FPS)
    root_inv = np.linalg.inv(fr.node_world[0])
    return root_inv @ fr.node_world, [(m, (m.positions.astype(np.float64) @ root_inv[:3, :3].T) + root_inv[:3, 3])
                                      for m in fr.meshes]


def mesh_points(scene: animkit.Scene, name: str, frame: float) -> np.ndarray:
    """World points of the object's vertices in the file's order (normals split vertices; map them back)."""
    i = scene.node_index(name)
    _, meshes = zup_world(scene, frame)
    frame_mesh, points = next((m, p) for m, p in meshes if m.node == i)
    source = scene.meshes[frame_mesh.mesh].extras["source_vertex"]
    _, first = np.unique(source, return_index=True)
    return points[first]


def rz(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])


CUBE = np.asarray(w.CUBE_VERTICES, np.float64)


def test_cube_rotates_90_degrees_about_z_in_three_relative_keys(tmp_path):
    # stored angle pi/4 about -Z = +45 degrees about +Z (angle sign rule), each key relative to the last
    keys = [(0, 0.0, (0, 0, 1)), (15, math.pi / 4, (0, 0, -1)), (30, math.pi / 4, (0, 0, -1))]
    scene = load(tmp_path, w.file([w.cube("Cube")], [w.node("Cube", w.rot_track(keys), node_id=0)]))
    for frame, deg in ((0, 0), (7.5, 22.5), (15, 45), (22.5, 67.5), (30, 90), (45, 90)):
        np.testing.assert_allclose(mesh_points(scene, "Cube", frame), CUBE @ rz(deg).T, atol=1e-5)
    np.testing.assert_allclose(mesh_points(scene, "Cube", 30)[1], [1.0, 1.0, -1.0], atol=1e-5)  # (1,-1,-1) -> (1,1,-1)
    ch = scene.animations[0].channels[0]
    assert ch.path == "rotation" and scene.animations[0].samplers[0].times.tolist() == [0.0, 0.5, 1.0]


def test_child_follows_parent(tmp_path):
    parent = w.node("P", w.pos_track([(0, (0, 0, 0)), (30, (10, 0, 0))]),
                    w.rot_track([(0, 0.0, (0, 0, 1)), (30, -math.pi / 2, (0, 0, 1))]), node_id=0)
    child = w.node("C", w.pos_track([(0, (2, 0, 0))]), node_id=1, parent=0)
    scene = load(tmp_path, w.file([w.cube("P"), w.cube("C", (2, 0, 0))], [parent, child]))
    assert scene.nodes[scene.node_index("C")].parent == scene.node_index("P")
    world, _ = zup_world(scene, 30)
    np.testing.assert_allclose(world[scene.node_index("C")][:3, 3], [10, 2, 0], atol=1e-5)
    world, _ = zup_world(scene, 15)
    np.testing.assert_allclose(world[scene.node_index("C")][:3, 3], [5 + S2, S2, 0], atol=1e-5)
    # the child's local vertex (1,1,1) (stored at world (3,1,1)) at frame 30: (10,2,0) + Rz90 (1,1,1)
    pts = mesh_points(scene, "C", 30)
    np.testing.assert_allclose(pts[7], [9, 3, 1], atol=1e-5)


def test_parent_by_order_and_parent_after_child(tmp_path):
    # no NODE_IDs: ids are 0, 1 in order; the child (first chunk) names its parent (second chunk, id 1)
    child = w.node("C", w.pos_track([(0, (1, 0, 0))]), parent=1)
    parent = w.node("P", w.pos_track([(0, (0, 5, 0))]))
    scene = load(tmp_path, w.file([w.cube("C", (1, 5, 0)), w.cube("P", (0, 5, 0))], [child, parent]))
    c, p = scene.node_index("C"), scene.node_index("P")
    assert scene.nodes[c].parent == p and p < c
    world, _ = zup_world(scene, 0)
    np.testing.assert_allclose(world[c][:3, 3], [1, 5, 0], atol=1e-6)


def test_pivot_away_from_origin(tmp_path):
    # cube stored around world (5,0,0) (mesh matrix T(5,0,0)), pivot at mesh-local (1,0,0): node at (6,0,0)
    node = w.node("Cube", w.pos_track([(0, (6, 0, 0))]),
                  w.rot_track([(0, 0.0, (0, 0, 1)), (30, -math.pi / 2, (0, 0, 1))]), node_id=0, pivot=(1, 0, 0))
    scene = load(tmp_path, w.file([w.cube("Cube", (5, 0, 0))], [node]))
    np.testing.assert_allclose(mesh_points(scene, "Cube", 0), CUBE + [5, 0, 0], atol=1e-5)
    end = mesh_points(scene, "Cube", 30)
    np.testing.assert_allclose(end[0], [7, -2, -1], atol=1e-5)  # local (-1,-1,-1): (6,0,0) + Rz90((-2,-1,-1))
    expected = (CUBE - [1, 0, 0]) @ rz(90).T + [6, 0, 0]
    np.testing.assert_allclose(end, expected, atol=1e-5)
    assert scene.meshes[0].extras["pivot"] == [1.0, 0.0, 0.0]


def test_scale_is_applied_before_rotation(tmp_path):
    node = w.node("Cube", w.rot_track([(0, -math.pi / 2, (0, 0, 1))]), w.scl_track([(0, (2, 1, 1))]), node_id=0)
    scene = load(tmp_path, w.file([w.cube("Cube")], [node]))
    pts = mesh_points(scene, "Cube", 0)
    np.testing.assert_allclose(pts, (CUBE * [2, 1, 1]) @ rz(90).T, atol=1e-5)  # T R S: (1,-1,-1) -> (2,-1,-1) -> (1,2,-1)


def tcb_x(tmp_path, values, **tcb_params) -> animkit.Scene:
    keys = [(f, (x, 0, 0)) for f, x in zip((0, 10, 20), values, strict=True)]
    return load(tmp_path, w.file([w.cube("Cube")], [w.node("Cube", w.pos_track(keys, **tcb_params), node_id=0)]))


def x_at(scene, frames) -> np.ndarray:
    anim = scene.animations[0]
    return sample(anim.samplers[0], np.asarray(frames, np.float64) / FPS)[:, 0]


def test_tcb_tension_one_has_no_overshoot(tmp_path):
    scene = tcb_x(tmp_path, (0, 10, 10), tension=1.0)
    # tension 1: all tangents zero, each segment is smoothstep between its keys
    np.testing.assert_allclose(x_at(scene, [0, 2.5, 5, 10, 13.3333333, 15, 20]),
                               [0, 1.5625, 5, 10, 10, 10, 10], atol=1e-5)
    dense = x_at(scene, np.linspace(0, 20, 401))
    assert dense.max() <= 10 + 1e-6 and dense.min() >= -1e-6


def test_tcb_tension_minus_one_overshoots(tmp_path):
    scene = tcb_x(tmp_path, (0, 10, 10), tension=-1.0)
    # tension -1: tm = 1; key 0: ds = dd = 10 + 10 = 20; key 1: 10 + 0 = 10; key 2: 0
    # segment 0 at u=1/2: 10 h2 + 20 h3 + 10 h4 = 5 + 2.5 - 1.25; segment 1 at u=1/3: 10 + 10 h3(1/3) = 10 + 40/27
    np.testing.assert_allclose(x_at(scene, [5, 10 + 10 / 3, 20]), [6.25, 10 + 40 / 27, 10], atol=1e-5)
    assert x_at(scene, np.linspace(10, 20, 201)).max() > 11.4


def test_tcb_default_and_tension_on_a_rising_track(tmp_path):
    t0 = tcb_x(tmp_path, (0, 10, 30))
    # T=0: key tangents 10, 15, 20 -> segment 0 at u=1/2: 5 + 10/8 - 15/8; segment 1 at u=1/2: 20 + 15/8 - 20/8
    np.testing.assert_allclose(x_at(t0, [5, 15]), [4.375, 19.375], atol=1e-5)
    tm1 = tcb_x(tmp_path, (0, 10, 30), tension=-1.0)
    np.testing.assert_allclose(x_at(tm1, [2.5, 5, 15]), [2.96875, 3.75, 18.75], atol=1e-5)
    assert t0.animations[0].samplers[0].interpolation == "CUBICSPLINE"  # exact glTF form


def test_ease_from_is_applied_and_kept_as_tcb(tmp_path):
    keys = [w.key(0, (0, 0, 0), ease_from=1.0), w.key(10, (10, 0, 0))]
    scene = load(tmp_path, w.file([w.cube("Cube")], [w.node("Cube", w.track(0xB020, keys), node_id=0)]))
    smp = scene.animations[0].samplers[0]
    assert smp.interpolation == "TCB"
    np.testing.assert_allclose(x_at(scene, [0, 2.5, 5, 10]), [0, 0.625, 2.5, 10], atol=1e-5)  # x = 10 u^2


def test_to_cubicspline_exact_without_ease_and_bounded_with_it():
    times = np.array([0.0, 0.3, 1.0, 1.2])
    values = np.array([[0.0], [2.0], [-1.0], [4.0]])
    params = np.zeros((4, 5))
    params[:, 0] = [0.3, -0.5, 0.2, 0.0]
    params[:, 1] = [0.0, 0.4, -0.3, 0.0]
    params[:, 2] = [0.1, 0.0, 0.5, -0.2]
    exact_tcb = tcb.make_vector_sampler(times, values, params)
    assert exact_tcb.interpolation == "CUBICSPLINE"
    params[1, 3] = 0.5
    eased = tcb.make_vector_sampler(times, values, params)
    assert eased.interpolation == "TCB"
    probe = np.linspace(-0.1, 1.3, 57)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        same = tcb.to_cubicspline(tcb.Sampler(times, values, "TCB", exact_tcb.in_tangents, exact_tcb.out_tangents,
                                              tcb=np.where(np.arange(5) < 3, params, 0.0)))
    np.testing.assert_allclose(sample(same, probe), sample(exact_tcb, probe), atol=1e-6)
    with pytest.warns(LossyConversionWarning, match="max error"):
        approx = tcb.to_cubicspline(eased, tolerance=1e-3)
    assert approx.interpolation == "CUBICSPLINE"
    assert np.abs(sample(approx, probe) - sample(eased, probe)).max() <= 1e-3


def test_rotation_to_cubicspline_within_bound():
    quats = tcb.accumulate_rotations(np.array([0.0, 1.0, 1.5, 0.7]), np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0], [1, 1, 0]]))
    smp = tcb.make_rotation_sampler(np.array([0.0, 0.5, 1.0, 2.0]), quats, np.array([0.0, 1.0, 1.5, 0.7]), np.zeros((4, 5)))
    with pytest.warns(LossyConversionWarning):
        approx = tcb.to_cubicspline(smp, tolerance=1e-4, rotation=True)
    probe = np.linspace(0, 2, 301)
    a, b = sample(approx, probe, rotation=True), sample(smp, probe, rotation=True)
    angle = 2 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=1)), 0, 1))
    assert angle.max() <= 1e-4
    np.testing.assert_allclose(np.abs(np.sum(b[[0, 75, 150, 300]] * quats[[0, 1, 2, 3]], axis=1)), 1, atol=1e-6)


def test_camera_aims_at_its_target_and_children_follow(tmp_path):
    cam_node = w.node("Cam", w.pos_track([(0, (0, 0, 0))]), kind=0xB003, node_id=0)
    target = w.node("Cam", w.pos_track([(0, (0, 10, 0)), (30, (10, 0, 0))]), kind=0xB004, node_id=1)
    child = w.node("Box", w.pos_track([(0, (0, 0, -10))]), node_id=2, parent=0)
    scene = load(tmp_path, w.file([w.camera("Cam", (0, 0, 0), (0, 10, 0)), w.cube("Box", (0, 10, 0))],
                                  [cam_node, target, child]))
    box = scene.node_index("Box")
    for frame, pos in ((0, [0, 10, 0]), (15, [10 / S2, 10 / S2, 0]), (30, [10, 0, 0])):
        world, _ = zup_world(scene, frame)
        np.testing.assert_allclose(world[box][:3, 3], pos, atol=1e-5)
    world, _ = zup_world(scene, 0)
    cam = world[scene.node_index("Cam")]
    np.testing.assert_allclose(cam[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-6)  # -Z forward = +Y, Y up = +Z
    assert scene.nodes[scene.node_index("Cam.Target")].extras["kind"] == "3ds_camera_target"


def test_camera_roll_turns_about_the_view_axis(tmp_path):
    roll = w.track(0xB024, [w.key(0, (90.0,))])
    nodes = [w.node("Cam", w.pos_track([(0, (0, 0, 0))]), roll, kind=0xB003, node_id=0),
             w.node("Cam", w.pos_track([(0, (0, 10, 0))]), kind=0xB004, node_id=1),
             w.node("Box", w.pos_track([(0, (1, 0, 0))]), node_id=2, parent=0)]
    scene = load(tmp_path, w.file([w.camera("Cam", (0, 0, 0), (0, 10, 0)), w.cube("Box", (0, 0, 1))], nodes))
    world, _ = zup_world(scene, 0)
    np.testing.assert_allclose(world[scene.node_index("Box")][:3, 3], [0, 0, 1], atol=1e-6)  # lib3ds roll sign


def test_dummy_instances_hide_and_materials(tmp_path):
    mats = [w.material("Red", (255, 0, 0), texture="RED.PNG", transparency_pct=25), w.material("Blue", (0, 0, 255))]
    box = w.cube("Box", groups=[("Red", range(6)), ("Blue", range(6, 12))])
    hide = w.track(0xB029, [w.key(10, ()), w.key(20, ())])
    nodes = [w.node("$$$DUMMY", w.pos_track([(0, (0, 0, 3))]), node_id=0, instance="Group"),
             w.node("Box", hide, node_id=1, parent=0),
             w.node("Box", w.pos_track([(0, (5, 0, 0))]), node_id=2, parent=0, instance="copy")]
    scene = load(tmp_path, w.file([*mats, box], nodes))
    names = [n.name for n in scene.nodes]
    assert names[:2] == ["3DS root", "Group"] and "Box" in names and "Box.copy" in names
    assert scene.nodes[1].extras["kind"] == "3ds_dummy"
    a, b = scene.nodes[scene.node_index("Box")], scene.nodes[scene.node_index("Box.copy")]
    assert a.mesh == b.mesh  # one mesh, two instances
    assert [scene.meshes[m].material for m in range(len(scene.meshes))] == [0, 1]
    assert [scene.meshes[m].num_triangles for m in range(2)] == [6, 6]
    assert a.extras["hide_times"] == pytest.approx([10 / 30, 20 / 30])
    from animkit.io.tds import is_hidden

    assert [is_hidden(a, f / 30) for f in (0, 9, 10, 15, 20, 25)] == [False, False, True, True, False, False]
    red = scene.materials[0]
    assert red.textures == {"diffuse": "RED.PNG"} and red.base_color.tolist() == pytest.approx([1, 0, 0, 0.75])
    world, _ = zup_world(scene, 0)
    np.testing.assert_allclose(world[scene.node_index("Box.copy")][:3, 3], [5, 0, 3], atol=1e-6)


def test_fps_option_and_no_keyframer(tmp_path):
    data = w.file([w.cube("Cube")], [w.node("Cube", w.pos_track([(0, (0, 0, 0)), (50, (5, 0, 0))]), node_id=0)])
    assert load(tmp_path, data, fps=25).animations[0].duration == pytest.approx(2.0)
    flat = load(tmp_path, w.file([w.cube("Cube", (3, 0, 0))]), name="flat.3ds")
    assert flat.animations == [] and len(flat.nodes) == 2
    np.testing.assert_allclose(mesh_points(flat, "Cube", 0), CUBE + [3, 0, 0], atol=1e-6)


def _reference_tangents(frames, values, params):
    """lib3ds pos_key_setup, one key at a time (slow loop reference)."""
    n = len(frames)
    ds, dd = np.zeros_like(values), np.zeros_like(values)
    for i in range(n):
        prev, nxt = (i - 1 if i > 0 else None), (i + 1 if i < n - 1 else None)
        t, c, b = params[i, :3]
        fp = fn = 1.0
        if prev is not None and nxt is not None:
            half = 0.5 * (frames[nxt] - frames[prev])
            fp, fn = (frames[i] - frames[prev]) / half, (frames[nxt] - frames[i]) / half
            fp, fn = fp + abs(c) - abs(c) * fp, fn + abs(c) - abs(c) * fn
        delm = values[i] - values[prev] if prev is not None else None
        delp = values[nxt] - values[i] if nxt is not None else None
        delm = delp if delm is None else delm
        delp = delm if delp is None else delp
        tm = 0.5 * (1 - t)
        ds[i] = tm * (1 - c) * (1 + b) * fp * delm + tm * (1 + c) * (1 - b) * fp * delp
        dd[i] = tm * (1 + c) * (1 + b) * fn * delm + tm * (1 - c) * (1 - b) * fn * delp
    return ds, dd


def test_vector_tangents_match_the_per_key_reference():
    rng = np.random.default_rng(3)
    frames = np.cumsum(rng.integers(1, 9, 12)).astype(float)
    values = rng.normal(size=(12, 3))
    params = np.zeros((12, 5))
    params[:, :3] = rng.uniform(-1, 1, (12, 3))
    ds, dd = tcb.vector_tangents(frames, values, params)
    rds, rdd = _reference_tangents(frames, values, params)
    np.testing.assert_allclose(ds, rds, atol=1e-12)
    np.testing.assert_allclose(dd, rdd, atol=1e-12)


def test_lights_are_nodes_and_spotlights_aim(tmp_path):
    spot = w.chunk(0x4000, w.cstr("Spot"), w.chunk(0x4600, np.asarray([0, 0, 5], "<f4").tobytes(),
                                                  w.chunk(0x0010, np.asarray([1, 0.5, 0], "<f4").tobytes()),
                                                  w.chunk(0x4610, np.asarray([0, 0, 0, 20, 30], "<f4").tobytes())))
    omni = w.chunk(0x4000, w.cstr("Omni"), w.chunk(0x4600, np.asarray([1, 2, 3], "<f4").tobytes()))
    nodes = [w.node("Spot", kind=0xB007, node_id=0), w.node("Spot", kind=0xB006, node_id=1),
             w.node("Omni", kind=0xB005, node_id=2)]
    scene = load(tmp_path, w.file([spot, omni], nodes))
    world, _ = zup_world(scene, 0)
    s, o = scene.node_index("Spot"), scene.node_index("Omni")
    np.testing.assert_allclose(world[o][:3, 3], [1, 2, 3], atol=1e-6)
    np.testing.assert_allclose(world[s][:3, 3], [0, 0, 5], atol=1e-6)
    np.testing.assert_allclose(world[s][:3, 2], [0, 0, 1], atol=1e-6)  # local -Z points down at the target
    assert scene.nodes[s].extras["hotspot_deg"] == 20 and scene.nodes[s].extras["color"] == [1, 0.5, 0]


def test_tcb_samplers_pass_through_their_keys():
    rng = np.random.default_rng(7)
    times = np.cumsum(rng.uniform(0.1, 0.5, 6))
    params = np.zeros((6, 5))
    params[:, :3] = rng.uniform(-1, 1, (6, 3))
    params[:, 3:] = rng.uniform(0, 0.5, (6, 2))
    values = rng.normal(size=(6, 3))
    vec = tcb.make_vector_sampler(times, values, params)
    np.testing.assert_allclose(sample(vec, times), values, atol=1e-5)
    angles = rng.uniform(0.1, 2.0, 6)
    quats = tcb.accumulate_rotations(angles, rng.normal(size=(6, 3)))
    rot = tcb.make_rotation_sampler(times, quats, angles, params)
    got = sample(rot, times, rotation=True)
    np.testing.assert_allclose(np.abs(np.sum(got * quats, axis=1)), 1.0, atol=1e-6)
    mid = sample(rot, 0.5 * (times[1:] + times[:-1]), rotation=True)
    np.testing.assert_allclose(np.linalg.norm(mid, axis=1), 1.0, atol=1e-9)


@pytest.mark.parametrize("node_scale", [(1, 1, 1), (-1, 1, 1)])
def test_mirrored_object_rests_where_the_file_stored_it(tmp_path, node_scale):
    """Mesh matrix mirrors X; with a keyframer that lacks the mirror local X is flipped (assimp's rule),
    with one that has it (negative scale) nothing is flipped: either way the rest pose is the stored mesh."""
    m = np.diag([-1.0, 1.0, 1.0, 1.0])
    m[:3, 3] = (4, 0, 0)
    verts = CUBE * [1, 2, 3] + [4, 0, 0]
    obj = w.tri_object("M", verts, w.CUBE_FACES, matrix=m)
    node = w.node("M", w.pos_track([(0, (4, 0, 0))]), w.scl_track([(0, node_scale)]), node_id=0)
    scene = load(tmp_path, w.file([obj], [node]))
    np.testing.assert_allclose(mesh_points(scene, "M", 0), verts, atol=1e-5)
    assert scene.meshes[0].extras["mirror_x"] == (node_scale[0] > 0)


def test_smooth_flag_wraps_neighbours_around_the_loop():
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    values = np.array([[0.0], [1.0], [0.0], [-1.0], [0.0]])  # a closed loop
    smooth = tcb.make_vector_sampler(times, values, np.zeros((5, 5)), smooth=True)
    plain = tcb.make_vector_sampler(times, values, np.zeros((5, 5)))
    # with wrapping, key 0's neighbours are key 3 (shifted back) and key 1: Catmull-Rom slope (1 - (-1)) / 2
    assert smooth.out_tangents[0, 0] == pytest.approx(1.0) and smooth.in_tangents[-1, 0] == pytest.approx(1.0)
    assert plain.out_tangents[0, 0] == pytest.approx(1.0 * 1.0)  # no neighbour: the one difference, (1 - 0)
    # segment 0: dd0 = 1, ds1 = (1 + -1) / 2 = 0 -> 0.5 h2 + 1 h3 = 0.5 + 0.125; segment 3 mirrors it
    np.testing.assert_allclose(sample(smooth, [0.5, 3.5]), [[0.625], [-0.625]], atol=1e-6)
