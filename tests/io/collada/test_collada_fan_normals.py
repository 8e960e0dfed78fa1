"""``geometry.fan_normals`` (over columns) gives the bits the row-wise reference gives: ``cross3`` of the fan edges,
the Newell sums by ``np.bincount``, ``np.einsum`` dot products and ``norm`` lengths, as ``fix_concave`` computed them
before; on random polygons (float64 and float32 positions, degenerate and huge ones) and the corpus meshes' own."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import animkit
from animkit.io.collada.geometry import fan_normals
from animkit.scene.transforms import cross3, norm
from helpers import corpus_dir


def reference(positions: np.ndarray, fans: np.ndarray, face: np.ndarray, faces: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = positions[fans].astype(np.float64, copy=False)
    fan_n = cross3(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    face_n = np.stack([np.bincount(face, fan_n[:, c], faces) for c in range(3)], axis=1)
    facing = np.einsum("ij,ij->i", fan_n, face_n[face])
    scale = norm(fan_n, axis=1) * norm(face_n[face], axis=1)
    return face_n, facing, scale


def same(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> bool:
    return all(x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))


def fans_of(sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    first = np.cumsum(sizes) - sizes
    face = np.repeat(np.arange(sizes.shape[0]), sizes - 2)
    j = np.arange(face.shape[0]) - np.repeat(np.cumsum(sizes - 2) - (sizes - 2), sizes - 2) + 1
    return np.stack([first[face], first[face] + j, first[face] + j + 1], axis=1), face


def test_random_polygons() -> None:
    rng = np.random.default_rng(17)
    for trial in range(300):
        sizes = rng.integers(3, 9, rng.integers(1, 400))
        fans, face = fans_of(sizes)
        positions = rng.standard_normal((int(sizes.sum()), 3)) * 10.0 ** rng.integers(-30, 30, (1, 3))
        if trial % 3 == 0:
            positions = positions.astype(np.float32)
        if trial % 5 == 0:
            positions[rng.integers(0, positions.shape[0], 5)] = 0.0  # degenerate fans
        assert same(fan_normals(positions, fans, face, sizes.shape[0]), reference(positions, fans, face, sizes.shape[0]))


@pytest.mark.parametrize("name", ["COLLADA.dae", "duck.dae", "ConcavePolygon.dae", "Cinema4D.dae"])
def test_corpus_meshes(name: str) -> None:
    path = corpus_dir() / "assimp" / "Collada" / name
    if not path.is_file():
        pytest.skip(f"{name} is not in the corpus")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = animkit.load(path)
    for mesh in scene.meshes:
        tri = mesh.indices.reshape(-1, 3).astype(np.int64)
        face = np.arange(tri.shape[0]) // 2  # pairs of triangles as quads' fans
        faces = int(face.max()) + 1 if face.size else 0
        assert same(fan_normals(mesh.positions, tri, face, faces), reference(mesh.positions, tri, face, faces))
