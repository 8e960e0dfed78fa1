"""The shortcuts of the FBX reader's per-model and per-mesh steps (issue 17, the small binary files) against the
steps they stand for: ``TransformTable.rest`` (Rpre, Rpost and the rest R in one ``euler_matrices`` call) against
each Model's own ``ModelTransform.local``, ``has_geometric`` against ``np.any``, a layer's values without their
zero row copied in (``geometry._values``), ``array_of``'s float32 range check without an ``abs`` temporary, and
mesh parts that use every vertex (no rows taken) against the taken rows, never sharing the cached MeshData's
memory."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io.fbx import geometry, meshes
from animkit.io.fbx.document import Obj
from animkit.io.fbx.transform import ModelTransform, TransformTable, rest_locals
from animkit.io.fbx.tree import FLOAT32_MAX, FBXNode, Where, array_of


def _random_transforms(rng: np.random.Generator, n: int, order: int | None) -> list[ModelTransform]:
    def vec(scale: float) -> np.ndarray:
        return rng.normal(size=3) * scale if rng.random() < 0.5 else np.zeros(3)

    return [ModelTransform(vec(5), vec(90), np.abs(rng.normal(size=3)) + 0.5, vec(60), vec(60), vec(2), vec(2), vec(2),
                           vec(2), int(rng.integers(0, 7)) if order is None else order, 1, vec(1), vec(30), np.ones(3))
            for _ in range(n)]


def test_transform_table_rest_is_each_models_local_bit_for_bit() -> None:
    """``rest_locals`` (one ``euler_matrices`` call for every Model's Rpre, Rpost and, all orders XYZ, its rest R)
    gives the bytes ``ModelTransform.local`` gives each Model alone and ``TransformTable.local`` gives them together,
    zero signs included: 200 random sets of 1 to 8 Models, one order for all or mixed."""
    rng = np.random.default_rng(11)
    for trial in range(200):
        order = [0, None, int(rng.integers(0, 7))][trial % 3]
        mts = _random_transforms(rng, int(rng.integers(1, 9)), order)
        got = rest_locals(mts)
        alone = np.concatenate([mt.local() for mt in mts])
        table = TransformTable(mts)
        together = table.local(np.arange(len(mts)), *(table.vectors[:, k] for k in range(3)))
        assert got.tobytes() == alone.tobytes() == together.tobytes()
        assert (table.rest_rotation is not None) == (table.one_order == 0)
    empty = TransformTable([])
    assert empty.rest().shape == (0, 4, 4) and empty.pre.shape == empty.post.shape == (0, 3, 3)


@pytest.mark.parametrize("value", [0.0, -0.0, 1e-300, -2.0, np.nan, np.inf])
@pytest.mark.parametrize("slot", range(9))
def test_has_geometric_is_numpy_any(value: float, slot: int) -> None:
    """``has_geometric`` (Python floats) says what ``np.any`` of the geometric T, R and S != 1 says, NaN included."""
    vectors = [np.zeros(3), np.zeros(3), np.ones(3)]
    vectors[slot // 3][slot % 3] = value if slot < 6 else value + 1.0
    mt = _random_transforms(np.random.default_rng(0), 1, 0)[0]
    mt.geo_translation, mt.geo_rotation, mt.geo_scaling = vectors
    want = bool(np.any(vectors[0]) or np.any(vectors[1]) or np.any(vectors[2] != 1))
    assert mt.has_geometric() is want


def test_layer_values_take_the_zero_row_only_when_asked() -> None:
    """``geometry._values(data, rows)``: ``data`` with a zero row appended, rows taken, whether a row asks for the
    zero row (the copy then made) or not (no copy); and row D + 1 is an IndexError as before."""
    rng = np.random.default_rng(5)
    for width in (2, 3, 4):
        data = rng.normal(size=(7, width))
        padded = np.concatenate([data, np.zeros((1, width))])
        for rows in (np.array([0, 6, 3, 3]), np.array([7, 0, 7]), np.zeros(0, np.int64), np.array([7])):
            got = geometry._values(data, rows)
            assert got.dtype == np.float64 and got.tobytes() == padded.take(rows, axis=0).tobytes()
        with pytest.raises(IndexError):
            geometry._values(data, np.array([8]))


@pytest.mark.parametrize("size", [1, 5, 4096, 4097, 40000])
def test_array_of_float32_range_check(size: int) -> None:
    """``array_of`` passes every float64 within +-FLOAT32_MAX (-0.0 and the bounds too) and names the first value
    past them, NaN and the infinities included, as the ``abs(out).max()`` check did."""
    where = Where("x.fbx", True)
    fine = np.full(size, -0.0)
    fine[0], fine[-1] = FLOAT32_MAX, -FLOAT32_MAX
    assert array_of(FBXNode("Vertices", [fine]), np.float64, where, "Vertices").tobytes() == fine.tobytes()
    for bad in (np.nan, np.inf, -np.inf, 3.5e38, -3.5e38):
        values = np.zeros(size)
        values[size // 2] = bad
        with pytest.raises(FormatError, match=rf"Vertices\[{size // 2}\] = .*not a finite float32"):
            array_of(FBXNode("Vertices", [values]), np.float64, where, "Vertices")


def _mesh_data(rng: np.random.Generator, used: int, count: int, slots: int) -> geometry.MeshData:
    tri = rng.permutation(np.resize(np.arange(used), 3 * max(used, 4))).reshape(-1, 3)
    return geometry.MeshData(rng.normal(size=(count, 3)), rng.integers(0, count, count), tri,
                             rng.integers(0, slots, tri.shape[0]), rng.normal(size=(count, 3)),
                             [("a", rng.random((count, 2))), ("b", rng.random((count, 2)))], rng.random((count, 4)),
                             num_points=count)


def test_mesh_parts_of_every_vertex_equal_the_taken_rows_and_copy_them() -> None:
    """A part whose triangles use every vertex stores the MeshData's rows as they are (float32 copies, none sharing
    its memory), what taking ``arange(count)`` of them stored; parts using some vertices take them."""
    rng = np.random.default_rng(2)
    for used, count, slots in ((9, 9, 1), (6, 9, 1), (12, 12, 3), (30, 30, 2)):
        md = _mesh_data(rng, used, count, slots)
        for slot, mesh in meshes.mesh_parts("m", md, None, None):
            tri = md.triangles if slots == 1 else md.triangles[md.material == slot]
            keep, local = np.unique(tri, return_inverse=True)
            assert np.array_equal(mesh.indices, local.reshape(-1, 3))
            for got, rows in ((mesh.positions, md.positions), (mesh.normals, md.normals), (mesh.uvs, md.uvs[0][1]),
                              (mesh.colors, md.colors), (mesh.extras["uv_sets"]["b"], md.uvs[1][1])):
                assert got.tobytes() == rows[keep].astype(np.float32).tobytes()
                assert not np.shares_memory(got, rows)
            assert not np.shares_memory(mesh.indices, md.triangles)


@pytest.mark.parametrize("order", [float("nan"), float("inf"), -float("inf"), 1e30, 2**70, -3, 9, 7.5])
def test_rotation_order_and_inherit_type_past_their_enums_are_xyz(order: float) -> None:
    """A RotationOrder that is no order (NaN, infinite, too big for int64, negative, past SphericXYZ) is read as
    XYZ, the order every reader of ``ModelTransform.order`` gave it, and a NaN / infinite InheritType as 0: no
    ValueError or OverflowError (they were).  A fractional order keeps its integer part."""
    def model(props: dict) -> Obj:
        return Obj(1, "Model", "m", "Null", FBXNode("Model"), {"RotationActive": [1], "Lcl Rotation": [10.0, 20.0, 30.0],
                                                               "PreRotation": [5.0, 0.0, 0.0], **props})

    mt = ModelTransform.of(model({"RotationOrder": [order], "InheritType": [order]}))
    xyz = ModelTransform.of(model({"RotationOrder": [0]}))
    assert mt.order == 0 and isinstance(mt.inherit, int)
    assert rest_locals([mt]).tobytes() == rest_locals([xyz]).tobytes()
    assert ModelTransform.of(model({"RotationOrder": [4.9]})).order == 4
