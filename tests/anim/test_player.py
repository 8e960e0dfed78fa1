"""animkit.Player: the compiled runtime against the NumPy reference, buffers it owns, crowds, DQS.

Every comparison runs the same Player on the compiled jobs and with backend="numpy"
(the reference path, itself checked against tests/reference.py in test_kernels) and
asserts agreement within 1e-5 of the model's size, on real corpus files and on
random scenes; plus the properties the runtime promises: no allocation per frame,
one Frame object reused, O(1) per frame in the number of stored frames, a crowd
equal to its characters posed one by one, and dual-quaternion skinning keeping the
volume of a twisted joint where linear blend collapses it.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import animkit
from animkit.anim import kernels
from animkit.anim.player import Player
from animkit.anim.pose import PosePlan
from animkit.anim.skinning import dual_quaternion, linear_blend
from animkit.demo.character import build_character
from animkit.ops.bake import bake
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import quat_from_axis_angle
from helpers import corpus_dir

#: the compiled pose keeps each slerp segment's constants in float32 (half the cache footprint of a crowd):
#: world matrices agree with the float64 NumPy path to about 1e-7
SLERP_F32 = 1e-6
needs_native = pytest.mark.skipif(not kernels.available(), reason="animkit._native is not built (no C compiler at install)")


def max_diff(a: animkit.Frame, b: animkit.Frame) -> float:
    d = float(np.abs(a.node_world - b.node_world).max(initial=0.0))
    for ma, mb in zip(a.meshes, b.meshes, strict=True):
        d = max(d, float(np.abs(ma.positions - mb.positions).max(initial=0.0)))
        if ma.normals is not None:
            d = max(d, float(np.abs(ma.normals - mb.normals).max(initial=0.0)))
    return d


def size_of(scene: Scene) -> float:
    pts = np.concatenate([m.positions for m in scene.meshes if m.num_vertices] or [np.zeros((1, 3))])
    return float(np.linalg.norm(np.ptp(pts, axis=0))) or 1.0


CORPUS = [("assimp/X/BCN_Epileptic.X", None), ("assimp/X/Testwuson.X", "Wuson_Walk"), ("assimp/MD2/faerie.md2", "run"),
          ("assimp/MD3/nonbsd/watercan.md3", None), ("openarena/models/players/major", None),
          ("assimp/3DS/CameraRollAnimWithChildObject.3ds", None), ("assimp/BVH/01_01.bvh", None)]


@needs_native
@pytest.mark.parametrize(("rel", "clip"), CORPUS)
def test_compiled_player_equals_numpy_on_corpus_files(rel: str, clip: str | None) -> None:
    path = corpus_dir() / rel
    if not path.exists():
        pytest.skip(f"{rel} is not in this corpus")
    scene = animkit.load(path)
    fast, ref = Player(scene, clip), Player(scene, clip, backend="numpy")
    duration = fast.animation.duration if fast.animation is not None else 1.0
    tol = 1e-5 * size_of(scene)
    for t in np.linspace(-0.1, duration + 0.1, 9):
        assert max_diff(fast.evaluate(t), ref.evaluate(t)) <= tol, (rel, t)


@needs_native
def test_blend_shapes_with_many_targets_in_play_and_a_rigid_mesh() -> None:
    """Dense morph weights (glTF blend shapes): three targets at once (one pair, then one more in place),
    on a mesh under a moving rigid node."""
    rng = np.random.default_rng(8)
    mesh = Mesh("m", positions=rng.normal(size=(40, 3)), indices=np.zeros((0, 3)), normals=rng.normal(size=(40, 3)),
                morph_targets=rng.normal(scale=0.1, size=(4, 40, 3)), morph_normals=rng.normal(scale=0.1, size=(4, 40, 3)))
    nodes = [Node("root", translation=[1.0, 0, 0]), Node("shape", 0, mesh=0)]
    weights = Sampler([0.0, 1.0], [[0.2, 0.5, 0.0, 0.9], [1.0, 0.0, 0.3, 0.1]], "LINEAR")
    turn = Sampler([0.0, 1.0], quat_from_axis_angle([0, 1, 0], np.array([0.0, 2.0])), "LINEAR")
    scene = Scene(nodes=nodes, meshes=[mesh], animations=[Animation("a", [weights, turn], [Channel(0, 1, "weights"),
                                                                                              Channel(1, 0, "rotation")])])
    fast, ref = Player(scene), Player(scene, backend="numpy")
    for t in (0.0, 0.25, 0.8):
        assert max_diff(fast.evaluate(t), ref.evaluate(t)) <= 1e-5 * size_of(scene)
        np.testing.assert_allclose(fast.frame.weights[1], weights.values[0] * (1 - t) + weights.values[1] * t, atol=1e-6)


def test_player_reuses_one_frame_and_evaluate_returns_a_copy() -> None:
    scene = build_character()
    player = Player(scene, "walk")
    a = player.evaluate(0.1)
    positions = a.meshes[0].positions.copy()
    b = player.evaluate(0.4)
    assert a is b and b.time == 0.4
    assert not np.allclose(positions, b.meshes[0].positions)  # overwritten in place
    one, two = animkit.evaluate(scene, "walk", 0.1), animkit.evaluate(scene, "walk", 0.4)
    np.testing.assert_array_equal(one.meshes[0].positions, positions)  # the one-call form keeps its own arrays
    assert one.meshes[0].positions is not two.meshes[0].positions
    assert len(scene.runtime_cache) == 1  # one cached Player for (walk, lbs)
    np.testing.assert_allclose(one.pose.rotation, PosePlan(scene, scene.animation("walk")).sample(0.1).rotation)


def test_evaluate_notices_replaced_arrays() -> None:
    scene = build_character()
    before = animkit.evaluate(scene, "walk", 0.2).meshes[0].positions
    scene.meshes[0].positions = scene.meshes[0].positions + np.float32(1.0)  # a new array: the cache is stale
    after = animkit.evaluate(scene, "walk", 0.2).meshes[0].positions
    assert np.abs(after - before).max() > 0.5


@needs_native
@pytest.mark.parametrize("explicit", [False, True])
def test_no_allocation_per_frame(explicit: bool) -> None:
    scene = build_character()
    player = Player(bake(scene, scene.animation("walk"), fps=30.0)) if explicit else Player(scene, "walk")
    assert bool(player._frame_runs) == explicit  # baked frames play through one frames job
    player.evaluate(0.05)
    tracemalloc.start()
    try:
        for t in np.linspace(0.0, 1.0, 50).tolist():
            player.evaluate(t)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    vertex_bytes = scene.meshes[0].positions.nbytes
    assert peak < vertex_bytes / 10, peak  # a few small Python objects, never an array of the mesh


@needs_native
def test_vertex_animation_costs_the_two_frames_in_play() -> None:
    """3,000 stored frames: every evaluate reads two of them (the weights vector holds 2 non-zeros) and
    agrees with the NumPy reference; the weights of the previous frame are cleared (O(1) update)."""
    scene = build_character()
    walk = scene.animation("walk")
    baked = bake(scene, walk, fps=3000.0 / walk.duration, normals=True)
    assert baked.meshes[0].num_morph_targets == 3001
    assert baked.animations[0].samplers[0].frames is not None  # the compact one-hot form
    fast, ref = Player(baked), Player(baked, backend="numpy")
    for t in (0.0, 0.3337, 0.5, walk.duration):
        frame = fast.evaluate(t)
        (w,) = frame.weights.values()
        assert 1 <= np.count_nonzero(w) <= 2 and abs(w.sum() - 1.0) < 1e-9
        assert max_diff(frame, ref.evaluate(t)) <= 1e-5 * size_of(scene)


@needs_native
@pytest.mark.parametrize("linear", [True, False])
def test_frames_job_equals_numpy_lerp_of_two_frames(linear: bool) -> None:
    """The frames job's weights, positions and unit normals against NumPy at times forward, back, on keys
    and outside the clip; 1 and 3 threads give the same bits (1,003 rows: not a multiple of 4)."""
    rng = np.random.default_rng(8)
    m, v = 7, 1003
    base, nbase = rng.normal(size=(2, v, 3)).astype(np.float32)
    targets, ntargets = rng.normal(size=(2, m, v, 3)).astype(np.float32)
    ntargets[3, :5] = -nbase[:5]  # rows that lerp to zero length stay zero
    times = np.array([0.0, 0.1, 0.1, 0.25, 0.5, 0.8])  # a repeated key time
    frames = np.array([0, 3, 5, 1, 6, 2])
    results = []
    for threads in (1, 3):
        weights = np.full(m, 0.5)  # a default that the first run clears
        out, nout = np.empty((v, 3), np.float32), np.empty((v, 3), np.float32)
        job = kernels.frames_job(times, frames, linear, weights, base, targets, out, nbase, ntargets, nout)
        runs = []
        for t in (0.05, 0.06, 0.1, 0.3, 0.0, 0.7, -1.0, 0.8, 2.0, 0.12, 0.1 + 1 / 60):
            job.run(t, threads)
            i0 = min(max(int(np.searchsorted(times, t, side="right")) - 1, 0), len(times) - 1)
            i1 = min(i0 + 1, len(times) - 1)
            dt = times[i1] - times[i0]
            a = min(max((t - times[i0]) / dt, 0.0), 1.0) if dt > 0 and linear else 0.0
            expect_w = np.zeros(m)
            expect_w[frames[i0]] += 1.0 - a
            expect_w[frames[i1]] += a if frames[i1] != frames[i0] else 0.0
            if frames[i1] == frames[i0]:
                expect_w[frames[i0]] = 1.0
            np.testing.assert_allclose(weights, expect_w, atol=1e-12)
            p = base + (1.0 - a) * targets[frames[i0]] + a * targets[frames[i1]]
            n = nbase + (1.0 - a) * ntargets[frames[i0]] + a * ntargets[frames[i1]]
            length = np.linalg.norm(n, axis=1, keepdims=True)
            n = np.where(length > 1e-6, n / np.where(length > 0, length, 1.0), n)
            np.testing.assert_allclose(out, p, atol=2e-6)
            np.testing.assert_allclose(nout, n, atol=2e-6)
            runs.append((out.copy(), nout.copy(), weights.copy()))
        results.append(runs)
    for one, three in zip(*results, strict=True):
        for x, y in zip(one, three, strict=True):
            np.testing.assert_array_equal(x, y)
    w, o = np.zeros(m), np.empty((v, 3), np.float32)
    with pytest.raises(ValueError, match="frames"):
        kernels.frames_job(times, np.array([0, 1, 2, 3, 4, m]), True, w, base, targets, o)
    with pytest.raises(ValueError, match="decrease"):
        kernels.frames_job(times[::-1].copy(), frames, True, w, base, targets, o)
    with pytest.raises(ValueError, match="targets"):
        kernels.frames_job(times, frames, True, np.zeros(m + 1), base, targets, o)


def random_rig(rng: np.random.Generator, joints: int = 12, vertices: int = 500) -> Scene:
    """A chain-ish skeleton with rotation, translation and scale tracks and a mesh skinned to it."""
    nodes = [Node(f"j{i}", -1 if i == 0 else int(rng.integers(0, i)), rng.normal(scale=0.3, size=3)) for i in range(joints)]
    times = np.linspace(0.0, 2.0, 9)
    samplers, channels = [], []
    for i in range(joints):
        samplers.append(Sampler(times, quat_from_axis_angle(rng.normal(size=3), rng.normal(scale=0.8, size=9)), "LINEAR"))
        channels.append(Channel(len(samplers) - 1, i, "rotation"))
        samplers.append(Sampler(times, rng.normal(scale=0.2, size=(9, 3)), "STEP" if i % 3 else "LINEAR"))
        channels.append(Channel(len(samplers) - 1, i, "translation"))
    w = rng.random((vertices, 4)) + 0.05
    mesh = Mesh("skin", positions=rng.normal(size=(vertices, 3)), indices=np.zeros((0, 3)),
                normals=rng.normal(size=(vertices, 3)), joints=rng.integers(0, joints, (vertices, 4)),
                weights=w / w.sum(axis=1, keepdims=True))
    mesh.normals /= np.linalg.norm(mesh.normals, axis=1, keepdims=True)
    nodes.append(Node("body", mesh=0, skin=0))
    ib = np.tile(np.eye(4, dtype=np.float32), (joints, 1, 1))
    ib[:, :3, 3] = rng.normal(scale=0.2, size=(joints, 3))
    return Scene(nodes=nodes, meshes=[mesh], skins=[Skin(np.arange(joints), ib)],
                 animations=[Animation("a", samplers, channels)])


@needs_native
@pytest.mark.parametrize("skinning", ["lbs", "dqs"])
def test_random_rigs_compiled_equals_numpy(skinning: str) -> None:
    rng = np.random.default_rng(3)
    for _ in range(4):
        scene = random_rig(rng)
        fast, ref = Player(scene, skinning=skinning), Player(scene, skinning=skinning, backend="numpy")
        for t in rng.uniform(-0.2, 2.2, 6):
            assert max_diff(fast.evaluate(t), ref.evaluate(t)) <= 1e-5 * size_of(scene)


def test_crowd_equals_characters_one_by_one() -> None:
    rng = np.random.default_rng(4)
    scene = random_rig(rng, joints=20, vertices=300)
    player = Player(scene)
    times = rng.uniform(0.0, 2.0, 40)
    crowd = player.pose_batch(times)
    assert crowd.world.shape == (40, len(scene.nodes), 4, 4) and crowd.palettes[0].shape == (40, 20, 3, 4)
    np.testing.assert_allclose(crowd.world, PosePlan(scene, scene.animations[0]).world_batch(times, backend="numpy"),
                               atol=SLERP_F32)
    positions, normals = player.skin_batch(crowd, 0)
    for c in (0, 17, 39):
        frame = player.evaluate(times[c])
        np.testing.assert_allclose(positions[c], frame.meshes[0].positions, atol=1e-5)
        np.testing.assert_allclose(normals[c], frame.meshes[0].normals, atol=1e-5)
    again = player.pose_batch(times[::-1].copy(), threads=2)
    assert again is crowd  # the same buffers while the crowd size stays
    np.testing.assert_allclose(again.world[0], PosePlan(scene, scene.animations[0]).world_batch(times[-1:])[0], atol=SLERP_F32)


@pytest.mark.parametrize("backend", ["auto", "numpy"])
def test_crowd_world_layouts_hold_the_same_matrices(backend: str) -> None:
    """world="3x4" writes the float32 rows of the (4, 4) matrices, world=None only the palettes; the palettes
    are the same whatever the layout, and 1 or 2 threads give the same bits."""
    rng = np.random.default_rng(6)
    scene = random_rig(rng, joints=24, vertices=50)
    player = Player(scene, backend=backend)
    times = rng.uniform(-0.2, 2.2, 33)
    ref = PosePlan(scene, scene.animations[0]).world_batch(times, backend="numpy")
    full = player.pose_batch(times, world="4x4")
    pal = full.palettes[0].copy()
    rows = player.pose_batch(times, threads=1, world="3x4")
    assert rows.world.shape == (33, len(scene.nodes), 3, 4) and rows.world.dtype == np.float32
    np.testing.assert_allclose(rows.world, ref[:, :, :3, :], rtol=1e-6, atol=SLERP_F32)
    np.testing.assert_array_equal(rows.palettes[0], pal)
    w1 = rows.world.copy()
    np.testing.assert_array_equal(player.pose_batch(times, threads=2, world="3x4").world, w1)
    bare = player.pose_batch(times, world=None)
    assert bare.world is None
    np.testing.assert_array_equal(bare.palettes[0], pal)
    with pytest.raises(ValueError, match="world"):
        player.pose_batch(times, world="4x3")


@needs_native
def test_cached_key_intervals_do_not_change_results() -> None:
    """The pose job starts its search from each character's last key interval: times moving forward by a
    frame, jumping back, repeating or landing on a key give the bits of a fresh job (which searches)."""
    rng = np.random.default_rng(7)
    scene = random_rig(rng, joints=16, vertices=20)
    plan = PosePlan(scene, scene.animations[0])
    keys = plan.channels[0][0].times
    times = rng.uniform(0.0, 2.0, 12)
    job_times, world = times.copy(), np.empty((12, len(scene.nodes), 4, 4))
    job = kernels.pose_job(plan.packed(), job_times, world, None, None, None, None, 2)
    steps = [1 / 60] * 5 + [-1.3, 0.0, 2.5, -5.0, 0.31]
    for k, step in enumerate(steps):
        job_times += step
        if k == 6:
            job_times[:3] = keys[[0, 4, -1]]  # exactly on keys: the interval after the key (side="right")
        job.run(2 if k % 2 else 1)
        fresh = np.empty_like(world)
        kernels.pose_job(plan.packed(), job_times.copy(), fresh, None, None, None, None, 1).run(1)
        np.testing.assert_array_equal(world, fresh)
    np.testing.assert_allclose(world, plan.world_batch(job_times, backend="numpy"), atol=SLERP_F32)


def test_tcb_clips_play_through_the_numpy_pose_path() -> None:
    """3D Studio TCB keys are not packed for the compiled pose: the Player poses in NumPy, skins compiled."""
    scene = random_rig(np.random.default_rng(5), joints=3, vertices=50)
    tcb = Sampler([0.0, 1.0, 2.0], [[0.0, 0, 0], [1.0, 0, 0], [0.0, 2, 0]], "TCB",
                  in_tangents=np.zeros((3, 3)), out_tangents=np.zeros((3, 3)), tcb=np.zeros((3, 5)))
    scene.animations[0].samplers.append(tcb)
    scene.animations[0].channels.append(Channel(len(scene.animations[0].samplers) - 1, 1, "translation"))
    player = Player(scene)
    assert player._pose is None
    ref = Player(scene, backend="numpy")
    assert max_diff(player.evaluate(0.7), ref.evaluate(0.7)) <= 1e-5 * size_of(scene)


def test_nan_time_is_refused() -> None:
    player = Player(build_character(), "walk")
    with pytest.raises(ValueError, match="NaN"):
        player.evaluate(float("nan"))
    with pytest.raises(ValueError, match="finite"):
        player.pose_batch(np.array([0.0, np.inf]))


# --------------------------------------------------------------------------- dual quaternions


def twisted_cylinder(twist_deg: float, skinning: str) -> np.ndarray:
    """A cylinder along x from 0 to 2 bound to two joints (at 0 and 1) with a smooth weight ramp; the
    second joint twisted about x.  Returns the (rings, segments, 3) skinned positions."""
    rings, segments = 41, 32
    x = np.linspace(0.0, 2.0, rings)
    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    pos = np.stack(np.broadcast_arrays(x[:, None], np.cos(a)[None] * 0.3, np.sin(a)[None] * 0.3), axis=-1).reshape(-1, 3)
    w1 = np.clip((pos[:, 0] - 0.5) / 1.0, 0.0, 1.0)
    weights = np.stack([1.0 - w1, w1], axis=1)
    joints = np.tile(np.array([0, 1], np.uint16), (pos.shape[0], 1))
    twist = np.eye(4)
    c, s = np.cos(np.radians(twist_deg)), np.sin(np.radians(twist_deg))
    twist[1:3, 1:3] = [[c, -s], [s, c]]
    to, back = np.eye(4), np.eye(4)
    to[0, 3], back[0, 3] = -1.0, 1.0
    palette = np.stack([np.eye(4), back @ twist @ to])
    blend = dual_quaternion if skinning == "dqs" else linear_blend
    p, _ = blend(pos, joints, weights, palette)
    return p.reshape(rings, segments, 3)


def cross_section_area(ring: np.ndarray) -> float:
    """Area of a closed (S, 3) ring projected on the y-z plane (shoelace)."""
    y, z = ring[:, 1], ring[:, 2]
    return 0.5 * abs(float(np.dot(y, np.roll(z, -1)) - np.dot(z, np.roll(y, -1))))


def test_dqs_keeps_a_180_degree_twist_where_linear_blend_collapses() -> None:
    rest = cross_section_area(twisted_cylinder(0.0, "lbs")[20])
    lbs = cross_section_area(twisted_cylinder(180.0, "lbs")[20])  # the middle ring: weights 0.5 / 0.5
    dqs = min(cross_section_area(r) for r in twisted_cylinder(180.0, "dqs"))
    assert lbs < 0.05 * rest  # the candy wrapper: linear blend collapses the middle to (nearly) a line
    assert abs(dqs - rest) <= 0.05 * rest  # every ring keeps its area within 5 %


@pytest.mark.parametrize("backend", ["numpy", pytest.param("native", marks=needs_native)])
def test_dqs_equals_linear_blend_on_rigid_single_influence_vertices(backend: str) -> None:
    rng = np.random.default_rng(6)
    pal = np.tile(np.eye(4), (5, 1, 1))
    for j in range(5):
        q = quat_from_axis_angle(rng.normal(size=3), rng.uniform(-3, 3))
        from animkit.scene.transforms import quat_to_matrix3

        pal[j, :3, :3] = quat_to_matrix3(q)
        pal[j, :3, 3] = rng.normal(size=3)
    pos = rng.normal(size=(200, 3))
    nrm = rng.normal(size=(200, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    joints = rng.integers(0, 5, (200, 4)).astype(np.uint16)
    weights = np.zeros((200, 4))
    weights[:, 0] = 1.0
    a = dual_quaternion(pos, joints, weights, pal, nrm, backend=backend)
    b = linear_blend(pos, joints, weights, pal, nrm, backend=backend)
    np.testing.assert_allclose(a[0], b[0], atol=1e-5)
    np.testing.assert_allclose(a[1], b[1], atol=1e-5)


@needs_native
def test_dqs_compiled_equals_numpy_on_random_blends() -> None:
    rng = np.random.default_rng(7)
    pal = np.tile(np.eye(4), (9, 1, 1))
    for j in range(9):
        from animkit.scene.transforms import quat_to_matrix3

        pal[j, :3, :3] = quat_to_matrix3(quat_from_axis_angle(rng.normal(size=3), rng.uniform(-3, 3))) * 1.3
        pal[j, :3, 3] = rng.normal(size=3)
    pos = rng.normal(size=(2001, 3))
    nrm = rng.normal(size=(2001, 3))
    joints = rng.integers(0, 9, (2001, 3))
    w = rng.random((2001, 3))
    w /= w.sum(axis=1, keepdims=True)
    a = dual_quaternion(pos, joints, w, pal, nrm, backend="native")
    b = dual_quaternion(pos, joints, w, pal, nrm, backend="numpy")
    np.testing.assert_allclose(a[0], b[0], atol=1e-5)
    np.testing.assert_allclose(a[1], b[1], atol=1e-5)
