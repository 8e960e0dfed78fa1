"""Vertex normals from smoothing groups (3D Studio's rule)."""

from __future__ import annotations

import numpy as np
import pytest

import animkit
import reference
from animkit import Mesh
from animkit.ops import normals as ops_normals
from animkit.ops.normals import compute_normals
from helpers import corpus_dir


def cube() -> Mesh:
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return Mesh("cube", positions=v, indices=faces, uvs=v[:, :2])


def test_one_group_gives_smooth_corner_normals():
    out = compute_normals(cube(), np.ones(12, int))
    assert out.num_vertices == 8
    # area-weighted over the triangles at each corner: vertex 0 touches two triangles of each side
    np.testing.assert_allclose(out.normals[0], [-np.sqrt(1 / 3)] * 3, atol=1e-6)
    outward = (out.positions - 0.5) / np.linalg.norm(out.positions - 0.5, axis=1)[:, None]
    assert np.all(np.sum(out.normals * outward, axis=1) > 0.9)
    np.testing.assert_allclose(np.linalg.norm(out.normals, axis=1), 1.0, atol=1e-6)


def test_a_group_per_side_or_none_gives_flat_sides():
    for groups in (np.repeat(1 << np.arange(6), 2), np.zeros(12, int)):
        out = compute_normals(cube(), groups)
        assert out.num_vertices == 24  # each corner of the cube split three ways
        tri = out.indices.astype(int)
        n = out.normals[tri]
        assert np.allclose(n[:, 0], n[:, 1]) and np.allclose(n[:, 0], n[:, 2])
        assert np.unique(np.round(out.normals, 6), axis=0).shape[0] == 6
        # the uvs follow the split vertices
        np.testing.assert_array_equal(out.uvs, cube().uvs[out.extras["source_vertex"]])


def test_shared_bit_smooths_only_those_faces():
    # top (+Z) and front (+X) sides share bit 1; the others are flat
    groups = np.zeros(12, int)
    groups[[2, 3]] = 0b10  # the quad (4, 6, 7, 5): x = 1 side
    groups[[10, 11]] = 0b11  # the quad (1, 5, 7, 3): z = 1 side
    out = compute_normals(cube(), groups)
    corner = np.flatnonzero((out.positions == [1, 1, 1]).all(axis=1))
    normals = out.normals[corner].astype(np.float64)
    s = np.sqrt(0.5)
    assert np.any(np.abs(normals - [s, 0, s]).max(axis=1) < 1e-6)  # the two smoothed sides meet half-way
    assert np.any(np.abs(normals - [0, 1, 0]).max(axis=1) < 1e-6)  # the flat y = 1 side keeps its own
    assert len(corner) == 2


def test_3ds_corpus_meshes_get_unit_normals():
    scene = animkit.load(corpus_dir() / "assimp" / "3DS" / "nonbsd" / "jeep1.3ds")
    for mesh in scene.meshes:
        assert mesh.normals is not None and mesh.normals.shape == mesh.positions.shape
        np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
        assert mesh.extras["source_vertex"].shape == (mesh.num_vertices,)


def _random_mesh(rng: np.random.Generator, vertices: int, faces: int, fan: bool) -> tuple[np.ndarray, np.ndarray]:
    positions = rng.normal(size=(vertices, 3))
    indices = rng.integers(0, vertices, size=(faces, 3))
    if fan:  # one vertex in every face: the high-valence case the padded table was quadratic in
        indices[:, 0] = 0
    return positions, indices


def test_corner_normals_match_the_loop_reference():
    rng = np.random.default_rng(11)
    for fan in (False, True):
        positions, indices = _random_mesh(rng, 40, 120, fan)
        choices = np.array([0, 1, 2, 4, 3, 6, 0x80000000, 0xFFFFFFFF])
        for groups in (None, choices[rng.integers(0, choices.size, 120)], np.ones(120, np.int64), np.zeros(120, np.int64)):
            got = ops_normals.corner_normals(positions, indices, groups)
            np.testing.assert_allclose(got, reference.corner_normals(positions, indices, groups), rtol=0, atol=1e-9)


def test_split_vertices_follow_the_rounded_normals():
    """Each new vertex is one (source vertex, normal rounded to 1e-5) of the corners, in that order."""
    rng = np.random.default_rng(12)
    positions, indices = _random_mesh(rng, 30, 80, True)
    groups = rng.choice([0, 1, 2, 3], 80)
    out = compute_normals(Mesh("m", positions=positions, indices=indices), groups)
    corners = reference.corner_normals(positions.astype(np.float32), indices, groups).reshape(-1, 3)
    rows = sorted({(int(v), *np.round(n * 1e5).astype(int).tolist()) for v, n in zip(indices.reshape(-1), corners, strict=True)})
    assert out.extras["source_vertex"].tolist() == [r[0] for r in rows]
    np.testing.assert_allclose(out.normals, np.array([r[1:] for r in rows]) / 1e5, atol=2e-5)
    np.testing.assert_allclose(out.positions[out.indices], positions.astype(np.float32)[indices])


def _both(mesh: Mesh, groups: np.ndarray | None, monkeypatch, max_steps: float | None = None) -> tuple[Mesh, Mesh]:
    """compute_normals compiled (where built) and through NumPy."""
    got = compute_normals(mesh, groups, max_steps)
    with monkeypatch.context() as m:
        m.setattr(ops_normals, "COMPILED", False)
        return got, compute_normals(mesh, groups, max_steps)


def _assert_identical(a: Mesh, b: Mesh) -> None:
    for name in ("positions", "normals", "indices", "uvs"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert x.dtype == y.dtype and x.shape == y.shape, name
            np.testing.assert_array_equal(x, y, err_msg=name, strict=True)
    np.testing.assert_array_equal(a.extras["source_vertex"], b.extras["source_vertex"], strict=True)


def test_compiled_split_is_the_numpy_one_bit_for_bit_on_random_meshes(monkeypatch):
    """smooth_normals against the NumPy code: random meshes (float32 and float64, degenerate faces, high
    valence, integer positions giving equal normals), no groups, few masks, one-bit masks and any 64-bit
    numbers; NaN positions take NumPy's path and give the same."""
    rng = np.random.default_rng(13)
    for t in range(400):
        nv, nf = int(rng.integers(1, 40)), int(rng.integers(1, 90))
        positions = rng.standard_normal((nv, 3)) * 10.0 ** int(rng.integers(-3, 4))
        if t % 5 == 0:
            positions = np.round(positions)
        if t % 7 == 0:
            positions = positions.astype(np.float32)
        if t % 11 == 0:
            positions[0, 0] = np.nan
        indices = rng.integers(0, nv, (nf, 3))
        if t % 3 == 0:
            indices[:, 1] = indices[:, 0]
        groups = [None, rng.integers(0, 4, nf), np.left_shift(1, rng.integers(0, 32, nf)) | rng.integers(0, 2, nf),
                  rng.integers(-2 ** 40, 2 ** 40, nf)][t % 4]
        mesh = Mesh("m", positions=positions, indices=indices, uvs=rng.random((nv, 2)))
        with np.errstate(invalid="ignore"):
            _assert_identical(*_both(mesh, groups, monkeypatch))


def test_compiled_split_is_the_numpy_one_bit_for_bit_on_the_3ds_corpus(monkeypatch):
    from animkit.io.tds import meshes as tds_meshes

    for path in sorted((corpus_dir() / "assimp" / "3DS").rglob("*.[3]*")):
        if path.suffix.lower() != ".3ds" or path.stat().st_size == 0:
            continue
        scene = animkit.load(path)
        for mesh in scene.meshes:  # the loader's meshes before their split: the source vertices, one per vertex
            src = mesh.extras["source_vertex"]
            keep = np.unique(src, return_index=True)[1]
            base = Mesh("m", positions=mesh.positions[keep], indices=np.searchsorted(src[keep], src[mesh.indices]))
            for groups in (None, tds_meshes._groups(mesh)):
                _assert_identical(*_both(base, groups, monkeypatch))


def test_split_normals_of_other_integer_vertex_types_is_the_numpy_split(monkeypatch):
    """split_normals with the corners' vertices as int32 / uint16 / uint32 (not the int64 smooth_normals takes):
    the compiled call declines and NumPy answers, rather than smooth_normals raising ValueError."""
    rng = np.random.default_rng(3)
    positions = rng.standard_normal((20, 3))
    vertex = rng.integers(0, 20, 60)
    groups = rng.integers(0, 4, 20)
    with monkeypatch.context() as m:
        m.setattr(ops_normals, "COMPILED", False)
        want = ops_normals.split_normals(positions, vertex, groups)
    for dtype in (np.int32, np.uint16, np.uint32):
        got = ops_normals.split_normals(positions, vertex.astype(dtype), groups)
        for x, y in zip(got, want, strict=True):
            np.testing.assert_array_equal(x, y)


def _fan_of_masks(n: int) -> tuple[Mesh, np.ndarray]:
    """n - 1 faces round vertex 0, each its own smoothing mask (1 .. n - 1)."""
    a = np.linspace(0, 6.0, n + 1)
    positions = np.vstack([[0, 0, 1], np.column_stack([np.cos(a), np.sin(a), 0.1 * a])])
    faces = np.column_stack([np.zeros(n - 1, int), np.arange(1, n), np.arange(2, n + 1)])
    return Mesh("fan", positions=positions, indices=faces), np.arange(1, n)


def test_pair_work_past_the_limit_is_a_smoothing_cost_error_compiled_or_not(monkeypatch):
    """1,499 masks at one vertex: 1,499^2 + 2 + 4 x 1,498 pair steps (the ring's vertices have 1 or 2) pass the
    default limit (2^20: 4,497 corners x 64 is less), so compute_normals, split_normals and corner_normals raise
    SmoothingCostError (a ValueError) naming the vertex, with or without the compiled path; with max_steps at the
    work, or math.inf, the normals are computed, compiled and in NumPy the same."""
    import math

    mesh, groups = _fan_of_masks(1500)
    vertex = mesh.indices.reshape(-1).astype(np.int64)
    steps = 1499 ** 2 + 2 + 4 * 1498
    for compiled in (True, False):
        with monkeypatch.context() as m:
            m.setattr(ops_normals, "COMPILED", compiled and ops_normals.COMPILED)
            for call in (lambda: compute_normals(mesh, groups), lambda: ops_normals.split_normals(mesh.positions, vertex, groups),
                         lambda: ops_normals.corner_normals(mesh.positions, mesh.indices, groups),
                         lambda: compute_normals(mesh, groups, steps - 1)):
                with pytest.raises(ops_normals.SmoothingCostError) as err:
                    call()
                assert isinstance(err.value, ValueError)
                assert (err.value.vertex, err.value.masks, err.value.steps) == (0, 1499, steps)
            assert str(err.value) == ("vertex 0 has 1,499 different smoothing masks among its faces; the normals would "
                                      "take 2.3e6 steps (at most 2.3e6)")
    _assert_identical(*_both(mesh, groups, monkeypatch, steps))
    _assert_identical(compute_normals(mesh, groups, steps), compute_normals(mesh, groups, math.inf))
    assert ops_normals.step_budget(4497) == 1 << 20 and ops_normals.step_budget(20_000) == 1_280_000


def test_high_valence_with_few_masks_is_within_the_limit():
    """5,000 faces round one vertex in two masks: the corners per vertex (25 million squared) do not bound the work
    under the limit, the distinct pairs (4 at the hub) do: computed, not refused."""
    mesh, _ = _fan_of_masks(5001)
    groups = 1 + np.arange(5000) % 2
    ops_normals.check_steps(mesh.indices.reshape(-1).astype(np.int64), groups, None, mesh.num_vertices)
    assert compute_normals(mesh, groups).num_vertices > mesh.num_vertices


def test_smooth_normals_out_of_memory_is_a_memory_error():
    """Each allocation in turn made to fail (``_testcapi.set_nomemory``) around smooth_normals: a MemoryError or
    the answer, never the ValueError of a wrong argument (a failed buffer request lost its MemoryError)."""
    testcapi = pytest.importorskip("_testcapi")
    if not ops_normals.COMPILED or not hasattr(testcapi, "set_nomemory"):
        pytest.skip("animkit._native not built, or no _testcapi.set_nomemory")
    rng = np.random.default_rng(0)
    vertex = rng.integers(0, 50, 300)
    for positions in (rng.standard_normal((50, 3)), rng.standard_normal((50, 3)).astype(np.float32)):
        for groups in (None, rng.integers(0, 8, 100)):
            for k in range(24):
                out = np.empty((300, 3)), np.empty(300, np.int64), np.empty(300, np.int64)
                testcapi.set_nomemory(k, k + 1)
                try:
                    ops_normals._native.smooth_normals(positions, vertex, groups, *out)
                except MemoryError:
                    pass
                finally:
                    testcapi.remove_mem_hooks()
