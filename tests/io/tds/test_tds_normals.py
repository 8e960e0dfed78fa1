"""The .3ds loader's batched normals (io.tds.meshes.with_normals) against compute_normals per mesh, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from animkit.io.tds import meshes as tm
from animkit.ops.normals import compute_normals
from animkit.scene.model import Mesh
from helpers import corpus_dir

FIELDS = ("positions", "normals", "indices", "uvs")


def _same(a: Mesh, b: Mesh) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), name
    x, y = a.extras.get("source_vertex"), b.extras.get("source_vertex")  # none on a mesh without faces
    assert (x is None) == (y is None) and (x is None or x.tobytes() == y.tobytes())
    assert a.extras.keys() == b.extras.keys()


def _mesh(rng: np.random.Generator, groups: np.ndarray | None, vertices: int = 30, faces: int = 40) -> Mesh:
    extras = {} if groups is None else {"smoothing_groups": groups}
    return Mesh(name="m", positions=rng.normal(size=(vertices, 3)), indices=rng.integers(0, vertices, (faces, 3)),
                uvs=rng.random((vertices, 2)), extras=extras)


def test_batched_normals_equal_one_call_per_mesh():
    """Uniform, mixed, flat (0), absent groups, a mesh without faces and one with NaN: each as its own call gives."""
    rng = np.random.default_rng(11)
    nan = _mesh(rng, None)
    nan.positions[3, 1] = np.nan
    meshes = [_mesh(rng, np.full(40, 1, np.uint32)), _mesh(rng, rng.integers(0, 8, 40).astype(np.uint32)),
              _mesh(rng, np.zeros(40, np.uint32)), _mesh(rng, None), _mesh(rng, np.full(40, 6, np.uint32)),
              dataclasses.replace(_mesh(rng, None), indices=np.zeros((0, 3), np.uint32)), nan,
              _mesh(rng, (1 << rng.integers(0, 32, 40)).astype(np.uint32), vertices=8)]
    with np.errstate(invalid="ignore"):
        got = tm.with_normals(meshes)
        for mesh, out in zip(meshes, got, strict=True):
            _same(out, compute_normals(mesh, tm._groups(mesh)))


@pytest.mark.parametrize("name", ["nonbsd/jeep1.3ds", "fels.3ds", "test1.3ds", "CameraRollAnimWithChildObject.3ds"])
def test_corpus_meshes_equal_one_call_per_mesh(name, monkeypatch):
    """A loaded corpus file's meshes are those of one compute_normals call per mesh."""
    import animkit

    path = corpus_dir() / "assimp" / "3DS" / name
    batched = animkit.load(path)
    monkeypatch.setattr(tm, "with_normals", lambda ms, *_: [compute_normals(m, tm._groups(m)) for m in ms])
    import animkit.io.tds.convert as conv

    monkeypatch.setattr(conv, "with_normals", tm.with_normals)
    single = animkit.load(path)
    assert len(batched.meshes) == len(single.meshes) > 0
    for a, b in zip(batched.meshes, single.meshes, strict=True):
        _same(a, b)


def test_uniform_masks_compared_as_bytes_are_the_elementwise_test():
    """meshes._uniform (the masks' bytes against the first mask's, repeated) against ``groups[0] != 0 and all equal``."""
    rng = np.random.default_rng(3)
    for trial in range(3000):
        dtype = (np.uint32, np.int64, np.uint8)[trial % 3]
        n = int(rng.integers(0, 6))
        groups = rng.choice(np.array([0, 1, 256, 2**31], dtype=np.int64), size=n).astype(dtype)
        if trial % 4 == 0 and n:
            groups[:] = groups[0]
        want = bool(groups.size) and groups[0] != 0 and bool((groups == groups[0]).all())
        assert tm._uniform(groups) == want, groups
    assert tm._uniform(np.arange(10, dtype=np.uint32)[::3] * 0 + 7)  # a strided view
