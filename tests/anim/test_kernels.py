"""The vectorised NumPy path, the compiled path (animkit._native, C built at install) and
the slow loops of tests/reference.py agree within 1e-5 on random inputs: sampling
(segments, STEP, LINEAR, slerp, CUBICSPLINE), pose, world matrices, batched world /
palettes, linear blend skinning with any K, morph, frame lerp, clip time.  Also: the
fallback is automatic (extension missing or ANIMKIT_NO_NATIVE=1, with one warning when
missing) and ``import animkit`` loads no kernels.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import reference as ref
from animkit.anim import kernels, playback, sampling
from animkit.anim.hierarchy import world_matrices
from animkit.anim.morph import MIN_KERNEL_SIZE, frame_lerp, morph
from animkit.anim.pose import PosePlan
from animkit.anim.skinning import dual_quaternion, linear_blend, skin_palette
from animkit.errors import MissingDependencyError
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import compose, quat_from_axis_angle
from helpers import REPO, fuzz_examples

TOL = 1e-5
CASES = max(1, fuzz_examples(6))
#: the compiled pose keeps each slerp segment's constants in float32 (half the cache footprint of a crowd):
#: world matrices agree with the float64 NumPy path to about 1e-7
SLERP_F32 = 1e-6
needs_native = pytest.mark.skipif(not kernels.available(),
                                  reason="animkit._native is not built (no C compiler at install) or ANIMKIT_NO_NATIVE is set")
BACKENDS = ["numpy", pytest.param("native", marks=needs_native)]


# --------------------------------------------------------------------------- random inputs


def rand_quats(rng: np.random.Generator, n: int, flip: bool = True) -> np.ndarray:
    """(n, 4) unit quaternions; with ``flip`` every other one is negated (negative dots between keys)."""
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    if flip:
        q[1::2] *= -1.0
    return q


def rand_sampler(rng: np.random.Generator, path: str, mode: str, keys: int) -> Sampler:
    """A sampler on [0.2, 1.5] seconds: quaternion keys for rotations, tangents for CUBICSPLINE."""
    times = np.sort(rng.choice(np.linspace(0.2, 1.5, 200), size=keys, replace=False))
    width = {"translation": 3, "rotation": 4, "scale": 3}[path]
    values = rand_quats(rng, keys) if path == "rotation" else rng.uniform(0.5, 1.5, size=(keys, width))
    tangents = {}
    if mode == "CUBICSPLINE":
        tangents = {"in_tangents": rng.normal(scale=0.3, size=(keys, width)),
                    "out_tangents": rng.normal(scale=0.3, size=(keys, width))}
        if path == "rotation":  # keep Hermite rotations away from zero length
            values = np.abs(values)
    return Sampler(times, values, mode, **tangents)


def rand_scene(rng: np.random.Generator, num_nodes: int = 12, num_channels: int = 24) -> tuple[Scene, Animation]:
    """Random hierarchy (parent[i] < i), rest TRS, a clip mixing every mode, a skin over some nodes."""
    nodes = []
    for i in range(num_nodes):
        parent = -1 if i == 0 or rng.random() < 0.1 else int(rng.integers(0, i))
        nodes.append(Node(f"n{i}", parent, rng.normal(scale=0.5, size=3), rand_quats(rng, 1, False)[0],
                          rng.uniform(0.7, 1.3, size=3)))
    samplers, channels = [], []
    for _ in range(num_channels):
        path = ["translation", "rotation", "scale"][int(rng.integers(0, 3))]
        mode = ["STEP", "LINEAR", "CUBICSPLINE"][int(rng.integers(0, 3))]
        keys = 1 if rng.random() < 0.15 else int(rng.integers(2, 9))
        samplers.append(rand_sampler(rng, path, mode, keys))
        channels.append(Channel(len(samplers) - 1, int(rng.integers(0, num_nodes)), path))
    joints = rng.choice(num_nodes, size=min(num_nodes, 7), replace=False)
    ibind = compose(rng.normal(size=(joints.size, 3)), rand_quats(rng, joints.size, False),
                    rng.uniform(0.8, 1.2, size=(joints.size, 3)))
    anim = Animation("clip", samplers, channels)
    return Scene(nodes=nodes, skins=[Skin(joints, ibind)], animations=[anim]), anim


def rand_times(rng: np.random.Generator, n: int) -> np.ndarray:
    """Times before, inside and after the keys [0.2, 1.5], including exact key times."""
    return np.concatenate([rng.uniform(-0.5, 2.0, size=n), [0.2, 1.5, -1.0, 3.0]])


def rand_skin_input(rng: np.random.Generator, v: int, k: int, j: int) -> tuple[np.ndarray, ...]:
    """positions, normals (V, 3) float32, joints (V, K) uint16, weights (V, K) summing to 1, palette (J, 4, 4)."""
    positions = rng.normal(size=(v, 3)).astype(np.float32)
    normals = rng.normal(size=(v, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    joints = rng.integers(0, j, size=(v, k)).astype(np.uint16)
    weights = rng.random((v, k)).astype(np.float32) + 0.05
    weights /= weights.sum(axis=1, keepdims=True)
    palette = compose(rng.normal(size=(j, 3)), rand_quats(rng, j, False), rng.uniform(0.5, 2.0, size=(j, 3)))
    return positions, normals, joints, weights, palette


# --------------------------------------------------------------------------- sampling


def test_segments_match_reference() -> None:
    rng = np.random.default_rng(1)
    for keys in (1, 2, 5, 17):
        times = np.sort(rng.choice(np.linspace(0, 3, 300), size=keys, replace=False))
        t = np.concatenate([rng.uniform(-1, 4, 50), times])
        got, want = sampling.segments(times, t), ref.segments(times, t)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_allclose(g, w, atol=1e-12)


@pytest.mark.parametrize("mode", ["STEP", "LINEAR", "CUBICSPLINE"])
@pytest.mark.parametrize("path", ["translation", "rotation"])
@pytest.mark.parametrize("keys", [1, 2, 9])
def test_sample_matches_reference(mode: str, path: str, keys: int) -> None:
    rng = np.random.default_rng(keys * 7 + len(mode) + len(path))
    for _ in range(CASES):
        smp = rand_sampler(rng, path, mode, keys)
        t = rand_times(rng, 40)
        got = sampling.sample(smp, t, rotation=path == "rotation")
        np.testing.assert_allclose(got, ref.sample(smp, t, rotation=path == "rotation"), atol=TOL)


def test_slerp_negative_dot_takes_short_way_and_matches_reference() -> None:
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    q90 = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), np.pi / 2)
    half = sampling.slerp(q0, -q90, np.array(0.5))
    np.testing.assert_allclose(half, [0.0, np.sin(np.pi / 8), 0.0, np.cos(np.pi / 8)], atol=1e-12)  # 45 deg about +Y
    np.testing.assert_allclose(half, ref.quat_slerp(list(q0), list(-q90), 0.5), atol=1e-12)
    rng = np.random.default_rng(3)
    a, b = rand_quats(rng, 200), -rand_quats(rng, 200)
    alpha = rng.random(200)
    want = np.array([ref.quat_slerp(list(x), list(y), float(s)) for x, y, s in zip(a, b, alpha, strict=True)])
    np.testing.assert_allclose(sampling.slerp(a, b, alpha), want, atol=TOL)


def test_clip_time_matches_reference() -> None:
    rng = np.random.default_rng(4)
    t = rng.uniform(-7, 9, size=64)
    for mode in playback.MODES:
        for speed in (1.0, 2.5, -0.75):
            for duration, start in ((2.0, 0.0), (1.3, 0.4), (0.0, 0.1)):
                got = playback.clip_time(t, duration, mode, speed, start)
                np.testing.assert_allclose(got, ref.clip_time(t, duration, mode, speed, start), atol=1e-12)


# --------------------------------------------------------------------------- pose and hierarchy


def test_pose_matches_reference() -> None:
    rng = np.random.default_rng(5)
    for _ in range(CASES):
        scene, anim = rand_scene(rng)
        plan = PosePlan(scene, anim)
        times = rand_times(rng, 6)
        pose = plan.sample(times)
        for c, t in enumerate(times):
            tr, rot, sc, _ = ref.pose(scene, anim, float(t))
            np.testing.assert_allclose(pose.translation[c], tr, atol=TOL)
            np.testing.assert_allclose(pose.rotation[c], rot, atol=TOL)
            np.testing.assert_allclose(pose.scale[c], sc, atol=TOL)


def test_world_matrices_match_reference() -> None:
    rng = np.random.default_rng(6)
    for _ in range(CASES):
        n = int(rng.integers(1, 20))
        parents = np.array([-1] + [int(rng.integers(-1, i)) for i in range(1, n)])
        local = compose(rng.normal(size=(n, 3)), rand_quats(rng, n, False), rng.uniform(0.5, 1.5, size=(n, 3)))
        np.testing.assert_allclose(world_matrices(local, parents), ref.world_matrices(local, parents), atol=1e-10)


@pytest.mark.parametrize("backend", BACKENDS)
def test_world_batch_and_palettes_match_reference(backend: str) -> None:
    rng = np.random.default_rng(7)
    for _ in range(CASES):
        scene, anim = rand_scene(rng)
        plan = PosePlan(scene, anim)
        times = rand_times(rng, 5)
        world = plan.world_batch(times, backend=backend)
        pal = plan.palettes(times, 0, backend=backend)
        skin = scene.skins[0]
        assert world.shape == (times.size, len(scene.nodes), 4, 4) and pal.shape == (times.size, skin.num_joints, 4, 4)
        for c, t in enumerate(times):
            want = ref.pose_world(scene, anim, float(t))
            np.testing.assert_allclose(world[c], want, atol=TOL)
            np.testing.assert_allclose(pal[c], ref.palette(want, skin.joints, skin.inverse_bind), atol=TOL)


@needs_native
def test_world_batch_native_equals_numpy_on_a_crowd() -> None:
    rng = np.random.default_rng(8)
    scene, anim = rand_scene(rng, num_nodes=40, num_channels=90)
    plan = PosePlan(scene, anim)
    times = rng.uniform(-0.3, 1.8, size=300)
    np.testing.assert_allclose(plan.world_batch(times, backend="native"), plan.world_batch(times, backend="numpy"),
                               atol=SLERP_F32)
    out = np.full((times.size, 7, 4, 4), np.nan)
    got = plan.palettes(times, scene.skins[0], out=out, backend="native")
    assert got is out
    want = skin_palette(plan.world(plan.sample(times)), scene.skins[0].joints, scene.skins[0].inverse_bind)
    np.testing.assert_allclose(out, want, atol=SLERP_F32)
    np.testing.assert_allclose(plan.world_batch(0.9, backend="native")[0], ref.pose_world(scene, anim, 0.9), atol=TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_rest_pose_and_bad_skin_joints(backend: str) -> None:
    rng = np.random.default_rng(9)
    scene, _ = rand_scene(rng)
    plan = PosePlan(scene, None)  # no animation: the rest pose at every time
    np.testing.assert_allclose(plan.world_batch([0.0, 5.0], backend=backend)[1], ref.pose_world(scene, None, 0.0), atol=TOL)
    bad = Skin(np.array([0, len(scene.nodes)]), np.tile(np.eye(4), (2, 1, 1)))
    with pytest.raises(ValueError, match="skin joints"):
        plan.palettes([0.0], bad, backend=backend)


def test_clips_the_kernel_cannot_pack_fall_back_to_numpy() -> None:
    rng = np.random.default_rng(10)
    scene, _ = rand_scene(rng, num_nodes=3, num_channels=0)
    rest = scene.rest_trs()
    tcb = Sampler([0.0, 1.0], [[0.0, 0, 0], [1.0, 0, 0]], "TCB")
    assert kernels.pack_clip([(tcb, 1, "translation")], rest, scene.parents) is None
    no_tangents = Sampler([0.0, 1.0], [[0.0, 0, 0], [1.0, 0, 0]], "CUBICSPLINE")
    anim = Animation("bad", [no_tangents], [Channel(0, 1, "translation")])
    with pytest.raises(ValueError, match="CUBICSPLINE"):
        PosePlan(scene, anim).world_batch([0.5])  # the NumPy path reports it, whatever the backend


# --------------------------------------------------------------------------- skinning


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("k", [1, 4, 7])
def test_linear_blend_matches_reference(backend: str, k: int) -> None:
    rng = np.random.default_rng(k)
    positions, normals, joints, weights, palette = rand_skin_input(rng, 300, k, 9)
    p, n = linear_blend(positions, joints, weights, palette, normals, backend=backend)
    rp, rn = ref.linear_blend(positions, joints, weights, palette, normals)
    assert p.dtype == np.float32 and n.dtype == np.float32
    np.testing.assert_allclose(p, rp, atol=TOL * 10, rtol=TOL)  # float32 positions of magnitude ~10
    np.testing.assert_allclose(n, rn, atol=TOL)
    p2, n2 = linear_blend(positions, joints.astype(np.int64), weights, palette, backend=backend)
    np.testing.assert_allclose(p2, p, atol=1e-6)
    assert n2 is None


@needs_native
@pytest.mark.parametrize("k", [1, 4, 7])
def test_linear_blend_native_equals_numpy(k: int) -> None:
    rng = np.random.default_rng(10 + k)
    positions, normals, joints, weights, palette = rand_skin_input(rng, 20_000, k, 64)
    got = linear_blend(positions, joints, weights, palette, normals, backend="native")
    want = linear_blend(positions, joints, weights, palette, normals, backend="numpy")
    np.testing.assert_allclose(got[0], want[0], atol=TOL * 10, rtol=TOL)
    np.testing.assert_allclose(got[1], want[1], atol=TOL)
    auto = linear_blend(positions, joints.astype(np.uint8 if k == 1 else np.int32) % 64, weights, palette)
    np.testing.assert_allclose(auto[0], got[0], atol=1e-6)


def rigid_scaled_palette(rng: np.random.Generator, j: int) -> np.ndarray:
    """(J, 4, 4) rotations times a uniform scale of its own per joint, and translations: what DQS represents."""
    return compose(rng.normal(size=(j, 3)), rand_quats(rng, j, False), np.repeat(rng.uniform(0.5, 2.0, (j, 1)), 3, axis=1))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("k", [1, 3, 4, 7])
def test_dual_quaternion_matches_reference(backend: str, k: int) -> None:
    rng = np.random.default_rng(40 + k)
    positions, normals, joints, weights, _ = rand_skin_input(rng, 303, k, 9)  # 303: a tail after 4-vertex blocks
    palette = rigid_scaled_palette(rng, 9)
    p, n = dual_quaternion(positions, joints, weights, palette, normals, backend=backend)
    rp, rn = ref.dual_quaternion(positions, joints, weights, palette, normals)
    assert p.dtype == np.float32 and n is not None and n.dtype == np.float32
    np.testing.assert_allclose(p, rp, atol=TOL * 10, rtol=TOL)
    np.testing.assert_allclose(n, rn, atol=TOL)


@needs_native
@pytest.mark.parametrize("k", [2, 4, 5])
def test_dual_quaternion_native_equals_numpy(k: int) -> None:
    rng = np.random.default_rng(50 + k)
    positions, normals, joints, weights, _ = rand_skin_input(rng, 20_003, k, 64)
    palette = rigid_scaled_palette(rng, 64)
    got = dual_quaternion(positions, joints, weights, palette, normals, backend="native")
    want = dual_quaternion(positions, joints, weights, palette, normals, backend="numpy")
    np.testing.assert_allclose(got[0], want[0], atol=TOL * 10, rtol=TOL)
    np.testing.assert_allclose(got[1], want[1], atol=TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_linear_blend_rejects_bad_joint_indices(backend: str) -> None:
    rng = np.random.default_rng(11)
    positions, normals, joints, weights, palette = rand_skin_input(rng, 50, 4, 5)
    joints[17, 2] = 5
    with pytest.raises(ValueError, match="joint ind"):
        linear_blend(positions, joints, weights, palette, normals, backend=backend)
    signed = joints.astype(np.int64) % 5
    signed[3, 0] = -1
    with pytest.raises(ValueError, match="joint ind"):
        linear_blend(positions, signed, weights, palette, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_bone_offset_worked_example(backend: str) -> None:
    """The study's example: a bone at (0,50,0) moved to (0,51,0) carries the vertex at (0,51,0) to (0,52,0)."""
    bind = np.eye(4)
    bind[1, 3] = 50.0
    moved = np.eye(4)
    moved[1, 3] = 51.0
    palette = (moved @ np.linalg.inv(bind))[None]
    p, _ = linear_blend(np.array([[0.0, 51.0, 0.0]]), np.zeros((1, 1), np.uint16), np.ones((1, 1)), palette, backend=backend)
    np.testing.assert_allclose(p, [[0.0, 52.0, 0.0]], atol=1e-5)


# --------------------------------------------------------------------------- vertex animation


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("renormalize", [False, True])
def test_morph_matches_reference(backend: str, renormalize: bool) -> None:
    rng = np.random.default_rng(12)
    base = rng.normal(size=(400, 3)).astype(np.float32)
    targets = rng.normal(scale=0.3, size=(6, 400, 3)).astype(np.float32)
    for weights in ([0, 0.25, 0, 0.75, 0, 0], [0, 0, 0, 0, 1.0, 0], [0] * 6, list(rng.normal(size=6))):
        w = np.array(weights)
        got = morph(base, targets, w, renormalize=renormalize, backend=backend)
        np.testing.assert_allclose(got, ref.morph(base, targets, w, renormalize), atol=TOL)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("renormalize", [False, True])
def test_frame_lerp_matches_reference(backend: str, renormalize: bool) -> None:
    rng = np.random.default_rng(13)
    frames = rng.normal(size=(5, 300, 3)).astype(np.float32)
    for i0, i1, alpha in ((0, 1, 0.0), (1, 2, 0.37), (3, 4, 1.0), (4, 0, 0.5)):
        out = np.empty((300, 3), np.float32)
        got = frame_lerp(frames, i0, i1, alpha, renormalize=renormalize, out=out, backend=backend)
        assert got is out
        np.testing.assert_allclose(got, ref.frame_lerp(frames, i0, i1, alpha, renormalize), atol=TOL)


@needs_native
def test_large_morph_and_frame_lerp_auto_equals_numpy() -> None:
    rng = np.random.default_rng(14)
    v = MIN_KERNEL_SIZE // 3 + 1000  # above the size where "auto" picks the kernel
    frames = rng.normal(size=(4, v, 3)).astype(np.float32)
    for renormalize in (False, True):
        np.testing.assert_allclose(frame_lerp(frames, 1, 3, 0.6, renormalize),
                                   frame_lerp(frames, 1, 3, 0.6, renormalize, backend="numpy"), atol=1e-6)
        w = np.array([0.0, 0.3, 0.0, 0.7])
        np.testing.assert_allclose(morph(frames[0], frames, w, renormalize),
                                   morph(frames[0], frames, w, renormalize, backend="numpy"), atol=1e-6)


# --------------------------------------------------------------------------- selection and laziness


def test_environment_switch_selects_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(15)
    positions, normals, joints, weights, palette = rand_skin_input(rng, 100, 4, 6)
    before = linear_blend(positions, joints, weights, palette, normals)
    monkeypatch.setenv("ANIMKIT_NO_NATIVE", "1")
    kernels.refresh()  # read at import; refresh() reads it again
    try:
        assert not kernels.available() and kernels.select("auto") is None
        with pytest.raises(MissingDependencyError, match="_native"):
            kernels.select("native")
        after = linear_blend(positions, joints, weights, palette, normals)
    finally:
        monkeypatch.undo()
        kernels.refresh()
    np.testing.assert_allclose(after[0], before[0], atol=TOL * 10, rtol=TOL)
    with pytest.raises(ValueError, match="backend"):
        kernels.select("cuda")


def _run_python(code: str, **env: str) -> str:
    full_env = {**os.environ, "PYTHONPATH": str(REPO / "src"), **env}
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env=full_env, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_import_animkit_compiles_nothing() -> None:
    """No JIT: importing animkit loads the prebuilt extension (when built) and never imports numba."""
    out = _run_python("""
        import sys, time
        t0 = time.perf_counter()
        import animkit, animkit.anim
        from animkit.anim import kernels
        print('numba' in sys.modules, time.perf_counter() - t0 < 5.0)
    """)
    assert out == "False True"


def test_without_the_extension_everything_falls_back_with_one_warning() -> None:
    out = _run_python("""
        import sys, warnings
        sys.modules['animkit._native'] = None  # importing it now raises ImportError, as when it was not built
        import numpy as np
        from animkit.anim import kernels
        from animkit.anim.skinning import linear_blend
        from animkit.anim.morph import frame_lerp
        from animkit.errors import SlowPathWarning
        assert not kernels.available()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            p, _ = linear_blend(np.array([[0.0, 51.0, 0.0]]), np.zeros((1, 1), np.uint16), np.ones((1, 1)),
                                np.array([[[1.0, 0, 0, 0], [0, 1, 0, 1], [0, 0, 1, 0], [0, 0, 0, 1]]]))
            f = frame_lerp(np.arange(2 * 20000 * 3, dtype=np.float32).reshape(2, 20000, 3), 0, 1, 0.5)
            linear_blend(np.zeros((1, 3)), np.zeros((1, 1), np.uint16), np.ones((1, 1)), np.eye(4)[None])
        slow = [w for w in caught if issubclass(w.category, SlowPathWarning)]
        print(p[0, 1], f[0, 0], len(slow))
    """)
    assert out == "52.0 30000.0 1"


def test_morph_from_a_scene_mesh_uses_float32_targets() -> None:
    mesh = Mesh("m", positions=np.zeros((2, 3)), indices=np.zeros((0, 3)), morph_targets=np.ones((3, 2, 3)))
    got = morph(mesh.positions, mesh.morph_targets, np.array([0.0, 0.5, 0.25]))
    np.testing.assert_allclose(got, np.full((2, 3), 0.75), atol=1e-7)


@needs_native
def test_serial_and_threaded_kernels_agree() -> None:
    """threads=1 runs on the calling thread, more split the loop: the numbers must not change."""
    rng = np.random.default_rng(16)
    positions, normals, joints, weights, palette = rand_skin_input(rng, 1001, 3, 8)
    pal = np.ascontiguousarray(palette[:, :3, :], dtype=np.float32)
    outs = []
    for threads in (1, 3):
        p, pn, n = (np.empty_like(positions) for _ in range(3))
        kernels.skin_job(positions, None, joints, weights, pal, p, None).run(threads)
        assert kernels.skin_job(positions, normals, joints, weights, pal, pn, n).run(threads) == 2  # not rigid
        dp, dn = np.empty_like(positions), np.empty_like(positions)
        assert kernels.skin_job(positions, normals, joints, weights, pal, dp, dn, "dqs").run(threads) == 3
        a, b = rng.normal(size=(2, 3001)).astype(np.float32)
        lerp, mix = np.empty_like(a), np.empty_like(a)
        kernels.lerp(a, b, 0.3, lerp, threads)
        kernels.morph_job(a, np.stack([b, a]), mix).run(0, 0.5, 1, -0.25, threads)
        np.testing.assert_allclose(lerp, (b - a) * np.float32(0.3) + a, atol=1e-6)
        np.testing.assert_allclose(mix, a + 0.5 * b - 0.25 * a, atol=1e-6)
        outs.append((p, pn, n, dp, dn))
    for x, y in zip(*outs, strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(outs[0][0], outs[0][1])  # positions are the same with or without normals
    scene, anim = rand_scene(rng)
    plan, times = PosePlan(scene, anim), rand_times(rng, 37)
    skin = scene.skins[0]
    worlds = []
    for threads in (1, 2):
        world = np.empty((times.size, len(scene.nodes), 4, 4))
        pal_out = np.empty((times.size, skin.num_joints, 4, 4))
        kernels.pose_job(plan.packed(), times, world, None, None, None, None, threads).run(threads)
        kernels.pose_job(plan.packed(), times, None, skin.joints, skin.inverse_bind.astype(np.float64), None, pal_out,
                         threads).run(threads)
        worlds.append((world, pal_out))
    np.testing.assert_array_equal(worlds[0][0], worlds[1][0])
    np.testing.assert_array_equal(worlds[0][1], worlds[1][1])
    np.testing.assert_allclose(worlds[0][0], plan.world_batch(times, backend="numpy"), atol=SLERP_F32)


@needs_native
def test_jobs_refuse_arrays_of_the_wrong_kind_or_size() -> None:
    """The C side checks every buffer it binds: a wrong dtype, size or index is a ValueError, never a bad read."""
    rng = np.random.default_rng(17)
    positions, normals, joints, weights, palette = rand_skin_input(rng, 10, 4, 3)
    pal = np.ascontiguousarray(palette[:, :3, :], dtype=np.float32)
    out = np.empty_like(positions)
    with pytest.raises(ValueError, match="positions"):
        kernels.skin_job(positions.astype(np.float64), None, joints, weights, pal, out, None)
    with pytest.raises(ValueError, match="weights"):
        kernels.skin_job(positions, None, joints, weights[:5], pal, out, None)
    with pytest.raises(ValueError, match="out_pos"):
        kernels.skin_job(positions, None, joints, weights, pal, out[:, :2].copy(), None)
    with pytest.raises(ValueError, match="writable"):
        ro = out.copy()
        ro.flags.writeable = False
        kernels.skin_job(positions, None, joints, weights, pal, ro, None)
    bad = joints.copy()
    bad[3, 1] = 3
    with pytest.raises(ValueError, match="joint indices"):
        kernels.skin_job(positions, None, bad, weights, pal, out, None)
    scene, anim = rand_scene(rng)
    packed = list(PosePlan(scene, anim).packed())
    packed[1] = packed[1].copy()
    packed[1][2, 1] = 10**6  # a track that does not exist
    with pytest.raises(ValueError, match="track_of"):
        kernels.pose_job(tuple(packed), np.zeros(1), np.empty((1, len(scene.nodes), 4, 4)), None, None, None, None)
    job = kernels.morph_job(positions, np.stack([positions, positions]), out)
    with pytest.raises(IndexError):
        job.run(2, 1.0, -1, 0.0)


def test_one_table_of_modes_drives_every_path() -> None:
    """sampling.MODES is read by sample(), the grouped NumPy path and the compiled packing alike."""
    from animkit.anim import grouped

    sampling.mode("TCB")  # registered by animkit.anim.tcb on first use
    assert set(sampling.MODES) == {"STEP", "LINEAR", "CUBICSPLINE", "TCB"}
    assert grouped.grouped_modes() == ("STEP", "LINEAR", "CUBICSPLINE")
    assert kernels.native_modes() == {"STEP": 0, "LINEAR": 1, "CUBICSPLINE": 2}  # the codes of _native.c
    with pytest.raises(ValueError, match="unknown interpolation"):
        sampling.mode("BEZIER")
