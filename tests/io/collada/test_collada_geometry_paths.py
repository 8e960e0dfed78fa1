"""``geometry``'s leaner steps give what the steps before them gave: ``_unique_keys`` np.unique's index and inverse
(keys increasing, repeated, shuffled), ``fix_concave`` (fans of the bigger polygons picked without the per-triangle
face array) the triangles of the earlier code, kept here as the reference, on random mixed polygons."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io.collada import geometry, xmlsafe
from animkit.io.collada.document import read_document
from animkit.io.collada.geometry import _fan, _unique_keys, fix_concave, unique_rows
from animkit.io.collada.reader import Source
from helpers import corpus_dir


def test_unique_keys_equal_numpy_unique() -> None:
    rng = np.random.default_rng(5)
    cases = [np.arange(7, dtype=np.int64), np.zeros(1, np.int64), np.zeros(5, np.int64), np.array([3, 3], np.int64),
             np.array([1, 2, 2, 3], np.int64), np.arange(10, dtype=np.int64)[::-1].copy()]
    for _ in range(200):
        n = int(rng.integers(1, 300))
        key = rng.integers(0, int(rng.integers(1, 2 * n + 2)), n).astype(np.int64)
        if rng.random() < 0.3:
            key = np.sort(key)
        cases.append(key)
    for key in cases:
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        got_first, got_inverse = _unique_keys(key)
        assert got_first.dtype == first.dtype and got_inverse.dtype == inverse.dtype
        assert np.array_equal(got_first, first) and np.array_equal(got_inverse, inverse.reshape(-1))


def test_unique_rows_of_two_columns() -> None:
    rows = np.array([[2, 0], [1, 1], [2, 0], [0, 5], [1, 1]], np.int64)
    first, inverse = unique_rows(rows)
    assert first.tolist() == [0, 1, 3] and inverse.tolist() == [0, 1, 0, 2, 1]  # keys c0 + 3 c1: 2, 4, 2, 15, 4


def reference_fix_concave(positions: np.ndarray, tri: np.ndarray, sizes: np.ndarray, report: dict[str, int]
                          ) -> np.ndarray:
    """fix_concave as it was (commit 7b6e25c)."""
    if not (sizes > 3).any():
        return tri
    ntri = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(sizes.shape[0]), ntri)
    fans = tri
    if (sizes == 3).any():
        bigger = np.flatnonzero(sizes[face] > 3)
        face, fans = face[bigger], tri.take(bigger, axis=0)
    face_n, facing, scale = geometry.fan_normals(positions, fans, face, sizes.shape[0])
    marked = np.zeros(sizes.shape[0], bool)
    marked[face[facing < -1e-9 * scale]] = True
    folded = np.flatnonzero(marked)
    if folded.size == 0:
        return tri
    budget = geometry.EAR_CLIP_BUDGET
    out = tri.copy()
    starts = np.cumsum(ntri) - ntri
    for f in folded.tolist():
        fan = tri[starts[f]:starts[f] + ntri[f]]
        if sizes[f] > geometry.MAX_EAR_CLIP or sizes[f] > budget:
            report["concave_fans_kept"] = report.get("concave_fans_kept", 0) + 1
            continue
        budget -= int(sizes[f])
        ring = np.concatenate([fan[:1, 0], fan[:, 1], fan[-1:, 2]])
        out[starts[f]:starts[f] + ntri[f]] = ring[geometry.ear_clip(positions[ring], face_n[f])]
        report["ear_clipped"] = report.get("ear_clipped", 0) + 1
    return out


def test_fix_concave_equals_the_earlier_code_on_mixed_polygons() -> None:
    rng = np.random.default_rng(11)
    clipped = 0
    for trial in range(150):
        sizes = rng.choice([3, 3, 3, 4, 5, 7], int(rng.integers(1, 60))).astype(np.int64)
        if trial % 4 == 0:
            sizes[:] = 3
        if trial % 5 == 0:
            sizes[sizes == 3] = 4
        corners = int(sizes.sum())
        angles = rng.random(corners) * 6.3
        radius = rng.random(corners) + 0.2  # star-shaped rings: concave ones too
        positions = np.stack([radius * np.cos(angles), radius * np.sin(angles), rng.random(corners) * 0.01], axis=1)
        tri, _ = _fan(sizes)
        mine: dict[str, int] = {}
        theirs: dict[str, int] = {}
        got = fix_concave(positions, tri, sizes, mine)
        want = reference_fix_concave(positions, tri, sizes, theirs)
        assert got.dtype == want.dtype and np.array_equal(got, want) and mine == theirs
        clipped += mine.get("ear_clipped", 0)
    assert clipped > 50


def test_fan_rows() -> None:
    tri, face = _fan(np.array([3, 5, 0, 4], np.int64))
    assert tri.tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [3, 6, 7], [8, 9, 10], [8, 10, 11]]
    assert face.tolist() == [0, 1, 1, 1, 3, 3]


def test_compiled_fan_equals_the_reference_fan() -> None:
    """``_numtext.dae_fan`` (``fan_triangles``) against ``_fan`` on random polygon sizes (0, 1 and 2 corners among
    them, runs of triangles, big polygons): the same int64 (T, 3) triangles; a negative size, sizes adding up to
    another total, or one past it (2**62, which would overflow a sum): None."""
    if geometry._FAN is None:
        pytest.skip("animkit.io._numtext is not built")
    rng = np.random.default_rng(31)
    cases = [np.zeros(0, np.int64), np.array([3], np.int64), np.array([0, 1, 2], np.int64), np.full(50, 3, np.int64)]
    for _ in range(200):
        pool = [0, 1, 2, 3, 3, 3, 4, 5, 8, int(rng.integers(9, 300))]
        cases.append(rng.choice(pool, int(rng.integers(1, 120))).astype(np.int64))
    for sizes in cases:
        want = _fan(sizes)[0]
        got = geometry.fan_triangles(sizes, int(sizes.sum()))
        assert got is not None and got.dtype == want.dtype and got.shape == want.shape
        assert np.array_equal(got, want)
        if sizes.size:
            assert geometry.fan_triangles(sizes, int(sizes.sum()) + 1) is None
            assert geometry.fan_triangles(sizes, int(sizes.sum()) - 1) is None
    for bad in ([3, -1, 4], [-3, 6], [3, 2**62, -2**62], [2**62, 3]):
        sizes = np.array(bad, np.int64)
        assert geometry.fan_triangles(sizes, int(sizes.sum())) is None
        assert geometry.fan_triangles(sizes, 6) is None
    assert geometry.fan_triangles(np.array([3, 4], np.int32), 7) is None  # (not int64: the NumPy path)
    assert geometry.fan_triangles(np.array([3, 9, 4], np.int64)[::2], 7) is None  # (not contiguous)


def test_compiled_fan_refuses_wrong_arguments() -> None:
    """``_numtext.dae_fan`` given what is not an int64 buffer and a count: TypeError / ValueError, never a crash."""
    from animkit.io import _numtext

    if geometry._FAN is None:
        pytest.skip("animkit.io._numtext is not built")
    sizes = np.array([3, 4], np.int64)
    assert _numtext.dae_fan(sizes, 7) == np.array([[0, 1, 2], [3, 4, 5], [3, 5, 6]], np.int64).tobytes()
    assert _numtext.dae_fan(sizes.tobytes(), 7) is not None and _numtext.dae_fan(b"", 0) == bytearray()
    for args in ((sizes,), (sizes, 7, 1), ("3 4", 7), ([3, 4], 7), (None, 7), (sizes, "7"), (sizes, 7.0),
                 (sizes, 2**70)):
        with pytest.raises((TypeError, OverflowError)):
            _numtext.dae_fan(*args)
    for args in ((sizes.tobytes()[:-1], 7), (sizes, -1)):
        with pytest.raises(ValueError):
            _numtext.dae_fan(*args)
    with pytest.raises((TypeError, BufferError, ValueError)):
        _numtext.dae_fan(np.array([3, 9, 4], np.int64)[::2], 7)


def test_compiled_fan_and_fold_test_leave_unaligned_buffers_to_numpy() -> None:
    """``_numtext.dae_fan`` and ``dae_folded`` given int64 / float64 values that do not start 8-byte aligned (read
    as those C types there): None, the NumPy path then; ``fan_triangles`` then None too."""
    from animkit.io import _numtext

    if geometry._FAN is None or geometry._FOLDED is None:
        pytest.skip("animkit.io._numtext is not built")

    def unaligned(values: np.ndarray) -> np.ndarray:
        raw = bytearray(values.nbytes + 1)
        raw[1:] = values.tobytes()
        out = np.frombuffer(bytes(raw), values.dtype, values.size, 1).reshape(values.shape)
        assert not out.flags.aligned and out.flags.c_contiguous
        return out

    sizes, quad = np.array([3, 4], np.int64), np.array([[0, 1, 2], [0, 2, 3]], np.int64)
    positions, four = np.zeros((4, 3)), np.array([4], np.int64)
    assert _numtext.dae_fan(sizes, 7) is not None and _numtext.dae_fan(unaligned(sizes), 7) is None
    assert geometry.fan_triangles(unaligned(sizes), 7) is None
    assert _numtext.dae_folded(positions, quad, four) == bytearray(1)
    for args in ((unaligned(positions), quad, four), (positions, unaligned(quad), four),
                 (positions, quad, unaligned(four)), (positions, quad, four, unaligned(np.arange(4, dtype=np.int64)))):
        assert _numtext.dae_folded(*args) is None


def test_gather_of_every_row_in_order_is_the_cast_source() -> None:
    """``_gather`` with an index naming every row once, in order (no gather: the source cast), and with any other
    index: the rows of the source cast, float32, the same bytes; an index outside the source: its error."""
    rng = np.random.default_rng(37)
    for n in (0, 1, 2, 7, 40):
        values = rng.random((n, 3)) * 10.0 ** rng.integers(-30, 30, (n, 3))
        src = Source("s", values, None, 3, [], "float")
        for index in (np.arange(n), np.arange(n)[::-1].copy(), np.arange(n)[: max(n - 1, 0)], rng.integers(0, max(n, 1), 3 * n)):
            if n == 0 and index.size:
                continue
            got = geometry._gather(src, index.astype(np.int64), "<p>", None, True)
            want = values.astype(np.float32).take(index, axis=0)
            assert got.dtype == want.dtype and got.shape == want.shape and got.tobytes() == want.tobytes()
            assert np.array_equal(geometry._gather(src, index.astype(np.int64), "<p>", None), values.take(index, axis=0))
    with pytest.raises(FormatError, match="index 3 is outside"):
        geometry._gather(Source("s", np.zeros((3, 3)), None, 3, [], "float"), np.array([0, 1, 3]), "<p>", None, True)


def test_distinct_rows_equal_unique_rows() -> None:
    """Rows in order (each its own vertex: one arange for both), shuffled, repeated, with spans past 2**62 (the
    compiled dedup declines, unique_rows sorts the rows) and negative: unique_rows' values."""
    rng = np.random.default_rng(23)
    cases = [np.stack([np.arange(50), np.arange(50) * 3], axis=1), np.array([[5, -2**61], [4, 2**61]], np.int64)]
    for _ in range(150):
        n, m = int(rng.integers(1, 400)), int(rng.integers(1, 5))
        rows = rng.integers(-5, int(rng.integers(1, 60)), (n, m)).astype(np.int64)
        if rng.random() < 0.3:
            rows = rows[np.lexsort(rows.T)]  # (repeats stay: not strictly in order)
        if rng.random() < 0.2:
            rows[:, 0] *= 2**40
        cases.append(rows)
    for rows in cases:
        want_first, want_inverse = unique_rows(rows)
        first, inverse = geometry.distinct_rows(rows)
        assert np.array_equal(first, want_first) and np.array_equal(inverse, want_inverse)
        assert first.dtype.kind == inverse.dtype.kind == "i"
    same = geometry.distinct_rows(cases[0])
    assert same[0].tolist() == same[1].tolist() == list(range(50))
    if geometry._compiled_unique() is not None:  # the compiled path answers rows in order with one arange
        assert same[0] is same[1]


def test_distinct_rows_of_some_columns_equal_unique_rows_of_them() -> None:
    """``distinct_rows(rows, used)``, the compiled dedup reading the columns in place (strided views of the index
    rows, in any order, repeated), is ``unique_rows(rows[:, used])``; rows in order give one arange for both."""
    rng = np.random.default_rng(29)
    for k in range(200):
        n, m = int(rng.integers(1, 300)), int(rng.integers(1, 6))
        rows = rng.integers(-3, int(rng.integers(1, 40)), (n, m)).astype(np.int64)
        used = sorted({int(c) for c in rng.integers(0, m, int(rng.integers(1, m + 1)))}) if k % 3 else list(range(m))
        if k % 7 == 0:
            rows[:, used[0]] = np.arange(n)  # each row its own
        if k % 11 == 0:
            used = used[::-1]
        want_first, want_inverse = unique_rows(np.ascontiguousarray(rows[:, used]))
        first, inverse = geometry.distinct_rows(rows, used)
        assert np.array_equal(first, want_first) and np.array_equal(inverse, want_inverse)
        if first is inverse:
            assert _increasing_keys(rows[:, used])


def _increasing_keys(rows: np.ndarray) -> bool:
    key = geometry._row_keys(rows)
    return key is not None and geometry._increasing(key)


def test_build_part_is_the_same_without_the_compiled_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every corpus primitive: the same part with the compiled steps (``distinct_rows``' dedup, ``fix_concave``'s
    fold test, ``fan_triangles``) and with the NumPy references alone."""
    folder = corpus_dir() / "assimp" / "Collada"
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".dae", ".zae")) if folder.is_dir() else []
    if not files:
        pytest.skip("no COLLADA corpus")
    built = 0
    for path in files:
        data = Path(path).read_bytes()
        if data[:4] == b"PK\x03\x04":
            data = xmlsafe.read_zae(data, path)[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            root, cut = xmlsafe.parse_document(data, path)
            doc = read_document(root, path, data, cut)
        for geom in doc.geometries.values():
            for prim in geom.primitives:
                with monkeypatch.context() as m:
                    m.setattr(geometry, "_COMPILED", [None])
                    m.setattr(geometry, "_FOLDED", None)
                    m.setattr(geometry, "_FAN", None)
                    want = geometry.build_part(geom, prim, path)
                got = geometry.build_part(geom, prim, path)
                if want is None:
                    assert got is None
                    continue
                assert got is not None
                built += 1
                for name in ("positions", "indices", "source_vertex", "normals", "uvs", "colors"):
                    a, b = getattr(got, name), getattr(want, name)
                    assert (a is None) == (b is None), name
                    if a is not None:
                        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name
                assert [(k, v.tobytes()) for k, v in got.uv_sets] == [(k, v.tobytes()) for k, v in want.uv_sets]
                assert got.report == want.report
    assert built >= 15


def _random_polygons(rng: np.random.Generator, trial: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions, fan triangles, sizes): star-shaped rings (concave ones too), some flat, tiny or huge, some
    with repeated corners (degenerate fans), float32 at times, and polygons of fewer than 3 corners."""
    sizes = rng.choice([0, 1, 2, 3, 3, 4, 4, 5, 6, 9], int(rng.integers(1, 80))).astype(np.int64)
    corners = int(sizes.sum())
    angles = rng.random(corners) * 6.3
    radius = rng.random(corners) + (0.05 if trial % 2 else 0.6)
    z = rng.random(corners) * (0.0 if trial % 3 == 0 else 10.0 ** rng.integers(-12, 1))
    positions = np.stack([radius * np.cos(angles), radius * np.sin(angles), z], axis=1) * 10.0 ** rng.integers(-20, 20)
    if trial % 5 == 0:
        positions[rng.integers(0, max(corners, 1), 4) % max(corners, 1)] = 0.0
    if trial % 4 == 0:
        positions = positions.astype(np.float32)
    tri, _ = _fan(np.where(sizes >= 3, sizes, 0))
    return positions, tri, np.where(sizes >= 3, sizes, 0)


def test_compiled_fold_test_flags_the_polygons_the_reference_flags() -> None:
    """``_numtext.dae_folded`` against ``folded_polygons`` (fan_normals, np.bincount / np.einsum sums), and
    ``fix_concave`` with and without it, in place or not, on random polygons: the same polygons, triangles and
    report."""
    if geometry._FOLDED is None:
        pytest.skip("animkit.io._numtext is not built")
    rng = np.random.default_rng(29)
    flagged = 0
    for trial in range(120):
        positions, tri, sizes = _random_polygons(rng, trial)
        ntri = np.maximum(sizes - 2, 0)
        starts = np.cumsum(ntri) - ntri
        want = geometry.folded_polygons(positions, tri, sizes, ntri, starts)
        got = geometry.folded_compiled(positions, tri, sizes)
        assert got is not None and np.array_equal(got, want), trial
        flagged += want.size
        mine: dict[str, int] = {}
        theirs: dict[str, int] = {}
        a = fix_concave(positions, tri, sizes, mine)
        b = fix_concave(positions, tri, sizes, theirs, compiled=False)
        assert a.dtype == b.dtype and np.array_equal(a, b) and mine == theirs
        for compiled in (True, False):  # written into the caller's own array: the same triangles and report
            own = tri.copy()
            mine_too: dict[str, int] = {}
            d = fix_concave(positions, own, sizes, mine_too, compiled=compiled, in_place=True)
            assert d is own and np.array_equal(d, a) and mine_too == mine
        # through points (each vertex's row of a shuffled, larger table): the same triangles and report
        rows = rng.permutation(positions.shape[0] + 7)
        table = np.zeros((rows.shape[0], 3), positions.dtype)
        table[rows[:positions.shape[0]]] = positions
        for compiled in (True, False):
            through: dict[str, int] = {}
            c = fix_concave(table, tri, sizes, through, compiled=compiled, points=rows[:positions.shape[0]])
            assert c.dtype == a.dtype and np.array_equal(c, a) and through == mine
    assert flagged > 60


def test_compiled_fold_test_declines_what_it_cannot_read() -> None:
    """Vertex numbers outside the positions, or fans that do not add up to the sizes: None (the NumPy path reads
    them, and names the problem); buffers of the wrong shapes: ValueError; no polygon over 3 corners: no flag."""
    from animkit.io import _numtext

    if geometry._FOLDED is None:
        pytest.skip("animkit.io._numtext is not built")
    positions = np.zeros((4, 3))
    quad = np.array([[0, 1, 2], [0, 2, 3]], np.int64)
    four = np.array([4], np.int64)
    assert _numtext.dae_folded(positions, quad, four) == bytearray(1)
    assert _numtext.dae_folded(positions, np.array([[0, 1, 2], [0, 2, 4]], np.int64), four) is None
    assert _numtext.dae_folded(positions, np.array([[0, 1, 2], [0, 2, -1]], np.int64), four) is None
    assert _numtext.dae_folded(positions, quad[:1], four) is None  # 2 fans wanted, 1 there
    assert _numtext.dae_folded(positions, quad, np.array([3], np.int64)) is None  # 1 wanted, 2 there
    assert _numtext.dae_folded(positions, quad, np.array([2**62], np.int64)) is None
    assert _numtext.dae_folded(positions, quad[:1], np.array([-5, 3], np.int64)) == bytearray(2)
    with pytest.raises(ValueError):
        _numtext.dae_folded(positions[:, :2].copy(), quad, four)
    dart = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 0.2, 0]], np.float64)  # its second fan faces down
    assert _numtext.dae_folded(dart, quad, four) == bytearray(b"\x01")
    assert geometry.folded_polygons(dart, quad, four, four - 2, four * 0).tolist() == [0]


def test_small_rings_are_clipped_as_the_array_loop_clips_them(monkeypatch: pytest.MonkeyPatch) -> None:
    """``ear_clip`` of rings of at most ``SMALL_RING`` corners (Python floats) against its NumPy loop: random
    star-shaped, self-intersecting, degenerate, float32 and repeated-corner rings, every normal direction."""
    rng = np.random.default_rng(31)
    cases = []
    for trial in range(600):
        n = int(rng.integers(3, geometry.SMALL_RING + 1))
        angles = np.sort(rng.random(n) * 6.3) if trial % 3 else rng.random(n) * 6.3
        radius = rng.random(n) + 0.1
        points = np.stack([radius * np.cos(angles), radius * np.sin(angles), rng.random(n) * 0.1], axis=1)
        points = points[:, rng.permutation(3)] * 10.0 ** rng.integers(-8, 8)
        if trial % 7 == 0:
            points[rng.integers(0, n)] = points[rng.integers(0, n)]
        if trial % 4 == 0:
            points = points.astype(np.float32)
        normal = rng.standard_normal(3)
        cases.append((points, normal))
    got = [geometry.ear_clip(p, nrm) for p, nrm in cases]
    monkeypatch.setattr(geometry, "SMALL_RING", 0)
    want = [geometry.ear_clip(p, nrm) for p, nrm in cases]
    for a, b in zip(got, want, strict=True):
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    assert sum(not np.array_equal(a, np.stack([np.zeros(len(a), int), np.arange(1, len(a) + 1),
                                               np.arange(2, len(a) + 2)], axis=1)) for a in got) > 100
