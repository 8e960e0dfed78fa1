"""Quake 3 .md3 files on their own: corpus vs the Assimp oracle, frames, tags, playback, bad input."""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.anim.evaluate import evaluate
from animkit.anim.morph import morph
from animkit.io.quake import md3, normals, tags
from animkit.io.quake.common import Clip
from animkit.io.quake.tags import q3_lerp_tag, tag_lerp_deviation, tag_rotations, tag_samplers
from animkit.io.report import MD3Report
from animkit.scene.model import MorphSource
from animkit.scene.transforms import quat_to_matrix3
from helpers import corpus_dir, fuzz_examples

IDENTITY = np.eye(3)


# -- a fixture writer (formats.md 4.1 / 4.5) --------------------------------------------------------------


def surface(name: str, xyz: np.ndarray, tris: list[tuple[int, int, int]], st: np.ndarray | None = None,
            shader: bytes = b"models/players/test/skin.tga", normal: np.ndarray | None = None) -> dict:
    """A surface description for ``write_md3``; xyz : (F, V, 3) int16 (1/64 units)."""
    xyz = np.asarray(xyz, np.int16)
    nv = xyz.shape[1]
    return {"name": name, "xyz": xyz, "tris": np.asarray(tris, np.int32).reshape(-1, 3),
            "st": np.zeros((nv, 2), np.float32) if st is None else np.asarray(st, np.float32),
            "normal": np.zeros(xyz.shape[:2], np.uint16) if normal is None else np.asarray(normal, np.uint16),
            "shader": shader}


def _surface_bytes(s: dict, num_frames: int) -> bytes:
    nv, nt = s["xyz"].shape[1], len(s["tris"])
    shaders = s["shader"].ljust(64, b"\0")[:64] + struct.pack("<i", 0) if s["shader"] is not None else b""
    ofs_shaders = 108
    ofs_tris = ofs_shaders + len(shaders)
    ofs_st = ofs_tris + 12 * nt
    ofs_xyz = ofs_st + 8 * nv
    xn = np.zeros((num_frames, nv), md3.XYZ_NORMAL)
    xn["xyz"], xn["normal"] = s["xyz"], s["normal"]
    end = ofs_xyz + xn.nbytes
    head = struct.pack("<4s64s10i", b"IDP3", s["name"].encode(), 0, num_frames, 1 if shaders else 0, nv, nt,
                       ofs_tris, ofs_shaders, ofs_st, ofs_xyz, end)
    return head + shaders + s["tris"].tobytes() + s["st"].tobytes() + xn.tobytes()


def write_md3(num_frames: int, tags: dict[str, np.ndarray], surfaces: list[dict],
              axes: dict[str, np.ndarray] | None = None) -> bytes:
    """An .md3: tags name -> (F, 3) origins (axes identity unless given as (F, 3, 3))."""
    frames = b"".join(struct.pack("<3f3f3ff16s", -1, -1, -1, 1, 1, 1, 0, 0, 0, 2, f"frame{i}".encode())
                      for i in range(num_frames))
    tag_blob = b""
    for f in range(num_frames):
        for name, origins in tags.items():
            ax = (axes or {}).get(name)
            m = IDENTITY if ax is None else ax[f]
            tag_blob += struct.pack("<64s3f9f", name.encode(), *np.asarray(origins[f], float), *np.asarray(m, float).ravel())
    surf_blob = b"".join(_surface_bytes(s, num_frames) for s in surfaces)
    ofs_frames = 108
    ofs_tags = ofs_frames + len(frames)
    ofs_surf = ofs_tags + len(tag_blob)
    end = ofs_surf + len(surf_blob)
    head = struct.pack("<4si64si8i", b"IDP3", 15, b"test", 0, num_frames, len(tags), len(surfaces), 0,
                       ofs_frames, ofs_tags, ofs_surf, end)
    return head + frames + tag_blob + surf_blob


def minimal_md3() -> bytes:
    """The verified 704-byte single model of formats.md 4.5."""
    xyz = np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]] * 2)
    st = np.array([[0, 0], [1, 0], [0, 1]])
    return write_md3(2, {"tag_weapon": np.array([[1, 0, 0]] * 2)}, [surface("body", xyz, [(0, 1, 2)], st)])


def _write(tmp_path: Path, data: bytes, name: str = "model.md3") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


# -- the minimal file -------------------------------------------------------------------------------------


def test_minimal_file(tmp_path):
    data = minimal_md3()
    assert len(data) == 704
    scene = animkit.load(_write(tmp_path, data))
    animkit.validate(scene)
    mesh = scene.meshes[0]
    np.testing.assert_array_equal(mesh.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (3, 1)), atol=1e-7)
    np.testing.assert_array_equal(mesh.uvs, [[0, 0], [1, 0], [0, 1]])
    np.testing.assert_array_equal(mesh.indices, [[0, 2, 1]])  # clockwise in Quake 3 -> counter-clockwise
    tag = scene.nodes[scene.node_index("model:tag_weapon")]
    np.testing.assert_array_equal(tag.translation, [1, 0, 0])
    assert scene.materials[0].textures["diffuse"] == "models/players/test/skin.tga"
    assert [a.name for a in scene.animations] == ["frames"]
    assert mesh.target_names == ["frame0", "frame1"]
    part = scene.nodes[1].extras
    assert part["kind"] == "md3_part" and part["frame_maxs"].shape == (2, 3)
    np.testing.assert_array_equal(part["frame_radius"], [2, 2])


def test_normals_decode_lat_long(tmp_path):
    # lat (high byte) 64 = 90 deg azimuth, lng (low byte) 64 = 90 deg from +Z -> +Y; lng 128 -> -Z
    xyz = np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]])
    normal = np.array([[64 << 8 | 64, 128, 0 << 8 | 64]])
    scene = animkit.load(_write(tmp_path, write_md3(1, {}, [surface("s", xyz, [(0, 1, 2)], normal=normal)])))
    np.testing.assert_allclose(scene.meshes[0].normals, [[0, 1, 0], [0, 0, -1], [1, 0, 0]], atol=1e-6)


def test_latlong_table_is_the_per_vertex_trigonometry():
    """The 65,536-entry table the loader gathers from equals tr_surface.c's decode of every code, bit for bit."""
    codes = np.arange(65536, dtype=np.uint16)
    lat = (codes >> 8).astype(np.float64) * (2.0 * np.pi / 256.0)
    lng = (codes & 0xFF).astype(np.float64) * (2.0 * np.pi / 256.0)
    slow = np.stack([np.cos(lat) * np.sin(lng), np.sin(lat) * np.sin(lng), np.cos(lng)], -1).astype(np.float32)
    table = normals.latlong_normals()
    assert table.dtype == np.float32 and not table.flags.writeable
    assert table.tobytes() == slow.tobytes()
    np.testing.assert_allclose(table[(64 << 8) | 64], [0.0, 1.0, 0.0], atol=1e-7)  # lat 90, lng 90: +Y
    np.testing.assert_array_equal(table[0], [0.0, 0.0, 1.0])
    some = np.random.default_rng(3).integers(0, 65536, (40, 7)).astype(np.uint16)  # the loader's 12-byte gather
    surface = md3.MD3Surface("s", [], np.zeros((0, 3), np.int64), np.zeros((7, 2), np.float32),
                             np.zeros((40, 7, 3), np.int16), some)
    assert surface.normals().tobytes() == table[some].tobytes()


def test_morph_targets_decode_on_first_read_and_equal_the_file(tmp_path):
    """A load decodes frame 0 only; the morph targets decode when first read, to every frame's displacement
    from frame 0 (int16 / 64 and the per-vertex lat/long trigonometry, computed here from the raw codes)."""
    rng = np.random.default_rng(11)
    xyz = rng.integers(-3000, 3000, (5, 4, 3))
    codes = rng.integers(0, 65536, (5, 4))
    data = write_md3(5, {"tag_weapon": np.zeros((5, 3))}, [surface("s", xyz, [(0, 1, 2), (1, 2, 3)], normal=codes)])
    scene = animkit.load(_write(tmp_path, data))
    mesh = scene.meshes[0]
    assert mesh.morph_pending and mesh.num_morph_targets == 5 and mesh.target_names == [f"frame{i}" for i in range(5)]
    lat, lng = (codes >> 8) * (2.0 * np.pi / 256.0), (codes & 0xFF) * (2.0 * np.pi / 256.0)
    slow = np.stack([np.cos(lat) * np.sin(lng), np.sin(lat) * np.sin(lng), np.cos(lng)], -1).astype(np.float32)
    np.testing.assert_array_equal(mesh.positions, xyz[0] / 64.0)
    np.testing.assert_array_equal(mesh.normals, slow[0])
    np.testing.assert_array_equal(mesh.morph_targets, (xyz / 64.0 - xyz[0] / 64.0).astype(np.float32))
    assert not mesh.morph_pending
    np.testing.assert_array_equal(mesh.morph_normals, slow - slow[0])
    animkit.validate(scene)


def test_pending_morph_source_on_a_mesh():
    """Mesh.set_morph_source: counted without decoding, decoded once, replaced by an assignment."""
    calls = []

    def decode():
        calls.append(1)
        return np.ones((2, 3, 3)), None

    mesh = animkit.Mesh(positions=np.zeros((3, 3)), indices=[[0, 1, 2]])
    mesh.set_morph_source(MorphSource(2, decode), ["a", "b"])
    assert mesh.num_morph_targets == 2 and mesh.morph_pending and calls == []
    assert mesh.morph_normals is None and calls == [1]
    assert mesh.morph_targets.dtype == np.float32 and mesh.morph_targets.shape == (2, 3, 3) and calls == [1]
    mesh.set_morph_source(MorphSource(2, decode))
    mesh.morph_targets = np.zeros((1, 3, 3), np.float32)  # an assignment settles the pending source first
    assert not mesh.morph_pending and mesh.morph_targets.shape == (1, 3, 3) and mesh.num_morph_targets == 1


def test_nearest_rotations_match_the_svd():
    """Newton's polar iteration against the SVD on tag-like, random, mirrored and singular matrices."""
    rng = np.random.default_rng(7)
    turns = quat_to_matrix3(rng.normal(size=(200, 4)) / 1.0)
    nearly = turns + rng.normal(scale=1e-6, size=turns.shape)  # float32-rounded tag axes look like this
    wild = rng.normal(size=(200, 3, 3))
    wild[0] = 0.0  # singular
    wild[1, 2] = wild[1, 1]  # rank 2
    wild[2] = np.diag([1.0, 1.0, -1.0])  # a mirror: its nearest rotation is not its polar factor
    for m in (nearly, wild, wild[:5]):
        got = tags.nearest_rotations(m)
        expected = tags._svd_rotations(m.copy())
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.einsum("nji,njk->nik", got, got), np.broadcast_to(IDENTITY, got.shape), atol=1e-12)
        assert np.all(np.linalg.det(got) > 0)


@pytest.mark.skipif(not tags.COMPILED, reason="animkit._native is not built")
def test_compiled_tag_rotations_equal_the_numpy_path():
    """_native.tag_quats (Newton steps and Shepperd's quaternion per matrix, in C) against the NumPy path on
    random, nearly orthonormal, mirrored and singular axes, and on every corpus tag."""
    rng = np.random.default_rng(5)
    turns = np.swapaxes(quat_to_matrix3(rng.normal(size=(300, 4))), 1, 2)
    wild = rng.normal(size=(100, 3, 3))
    wild[0] = 0.0
    wild[1] = np.diag([1.0, 1.0, -1.0])
    wild[3] = [[0, 1, 0], [1, 0, 0], [0, 0, 1]]  # a mirror
    cases = [turns, turns + rng.normal(scale=1e-6, size=turns.shape), wild, turns[:3], turns[0]]
    cases += [f.tags["axis"][:, t].astype(np.float64) for f in map(md3.read, _corpus_md3()) for t in range(f.tags.shape[1])]
    for axes in cases:
        got, ref = tags.tag_rotations(axes, compiled=True), tags.tag_rotations(axes, compiled=False)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def _part_clips(num_frames: int) -> list[Clip]:
    clips = [Clip("frames", 0, num_frames, 0, 1 / 15, False, 15), Clip("short", 0, min(5, num_frames), 0, 0.05, False, 20)]
    if num_frames >= 5:
        clips.append(Clip("loop", 1, num_frames - 3, 2, 0.1, True, 10))
    return clips


def _corpus_tags() -> Iterator[tuple[md3.MD3File, np.ndarray, np.ndarray]]:
    """(file, origins (F, T, 3), axes (F, T, 3, 3) float64) of every corpus .md3 with tags."""
    for path in _corpus_md3():
        f = md3.read(path)
        if f.tag_names:
            yield (f, *f.tags_float64(f.tag_names))


def _same_samplers(got: list, ref: list) -> None:
    assert len(got) == len(ref)
    for pair, want in zip(got, ref, strict=True):
        for g, r in zip(pair, want, strict=True):
            assert g.interpolation == r.interpolation
            for a, b in ((g.times, r.times), (g.values, r.values)):
                assert a.dtype == b.dtype and a.shape == b.shape
                assert np.array_equal(a, b)  # the same operations in the same order: the same numbers


@pytest.mark.skipif(not tags.COMPILED, reason="animkit._native is not built")
def test_compiled_part_tag_samplers_equal_the_per_tag_numpy_path_on_the_corpus():
    """_native.tag_steps / tag_fill (every tag of a part in two calls) against ``tag_samplers`` tag by tag, on
    every corpus tag, for whole, short and reversed looping clips and several key densities: equal to the bit."""
    checked = 0
    for f, origins, axes in _corpus_tags():
        for clip in _part_clips(f.num_frames):
            for substeps, max_step in ((1, tags.TAG_MAX_STEP_DEG), (3, 2.0), (1, None), (2, 0.0)):
                got = tags.part_tag_samplers(origins, axes, clip, "LINEAR", substeps, max_step, compiled=True)
                ref = tags.part_tag_samplers(origins, axes, clip, "LINEAR", substeps, max_step, compiled=False)
                _same_samplers(got, ref)
                checked += len(got)
    assert checked > 200
    # a subset of the tags (a player part skipping the tag it hangs from) takes the same columns
    f = md3.read(corpus_dir() / "openarena/models/players/gargoyle/upper.md3")
    origins, axes = f.tags_float64(["tag_weapon"])
    assert origins.shape[1:] == (1, 3)
    np.testing.assert_array_equal(axes[:, 0], f.tag("tag_weapon")[1])


@pytest.mark.skipif(not tags.COMPILED, reason="animkit._native is not built")
def test_compiled_tag_steps_bounds_give_the_counts_of_the_quaternions_at_every_boundary():
    """``_native.tag_steps`` decides most frame steps from bounds on the raw axes (no quaternion): tags turning by
    multiples of the step limit plus or minus 1e-9 to 1e-3 degrees, on exact, float32-rounded and perturbed
    (orthonormal to 1e-6 .. 2e-3: near and past ``tag_near``'s 1e-3) axes, with a mirrored frame, random key orders
    and several limits (0, 180, huge): the same counts and samplers as the NumPy path."""
    rng = np.random.default_rng(17)
    num_frames, num_tags = 40, 3
    checked = 0
    for trial in range(24):
        axis = rng.normal(size=(num_tags, 3))
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        limit = float(rng.choice([10.0, 2.0, 7.5, 45.0, 90.0]))
        offsets = rng.choice([0.0, 1e-9, -1e-9, 1e-6, -1e-6, 3e-5, -3e-5, 1e-4, -1e-4, 1e-3], size=(num_frames, num_tags))
        turns = np.minimum(rng.integers(0, 19, size=(num_frames, num_tags)) * limit + offsets, 180.0)
        half = np.radians(np.cumsum(turns, axis=0)) / 2
        quats = np.concatenate([axis * np.sin(half)[..., None], np.cos(half)[..., None]], axis=-1)
        axes = np.swapaxes(quat_to_matrix3(quats.reshape(-1, 4)), 1, 2).reshape(num_frames, num_tags, 3, 3)
        if trial % 3 == 1:
            axes = axes.astype(np.float32).astype(np.float64)
        elif trial % 3 == 2:
            axes = axes + rng.normal(scale=float(rng.choice([1e-6, 1e-4, 5e-4, 2e-3])), size=axes.shape)
        if trial % 8 == 7:
            axes[5, 1] = np.diag([1.0, 1.0, -1.0])
        origins = rng.normal(size=(num_frames, num_tags, 3))
        start = int(rng.integers(0, 10))
        clip = Clip("c", start, num_frames - start, 0, 0.1, trial % 2 == 1, 10)
        for substeps, max_step in ((1, limit), (2, limit), (3, limit / 2), (1, 0.0), (1, 180.0), (1, 1e9)):
            got = tags.part_tag_samplers(origins, axes, clip, "LINEAR", substeps, max_step, compiled=True)
            ref = tags.part_tag_samplers(origins, axes, clip, "LINEAR", substeps, max_step, compiled=False)
            _same_samplers(got, ref)
            checked += 1
    assert checked == 24 * 6


def _newton_to_1e15(m: np.ndarray) -> np.ndarray:
    """The polar iteration as it stood before ``tags.NEWTON_DONE``: divide by the determinant, iterate every matrix
    until no entry of any moves more than 1e-15 (one step past convergence), the SVD for the rest."""
    m = np.asarray(m, dtype=np.float64)
    if m.shape[0] < tags.NEWTON_MIN:
        return tags._svd_rotations(m.copy())
    r = m.copy()
    det0 = np.linalg.det(r)
    done = np.zeros(len(r), bool)
    with np.errstate(all="ignore"):
        for _ in range(30):
            cof = np.stack([np.cross(r[:, (i + 1) % 3], r[:, (i + 2) % 3]) for i in range(3)], axis=1)
            det = np.einsum("nj,nj->n", r[:, 0], cof[:, 0])
            step = 0.5 * (cof / det[:, None, None] - r)
            r += step
            done = np.abs(step).max(axis=(1, 2)) <= 1e-15
            if done.all():
                break
    redo = ~(done & (det0 > 0) & np.isfinite(r).all(axis=(1, 2)))
    r[redo] = tags._svd_rotations(m[redo])
    return r


def test_newton_stop_after_a_small_step_stays_within_1e_15_of_iterating_to_1e_15(monkeypatch):
    """``NEWTON_DONE`` (stop after a step of 1.49e-8: quadratic convergence leaves at most 4.5 x 1.49e-8^2 = 1e-15)
    against the iteration run to a step of 1e-15, on every corpus tag: the frames' axes, the lerped keys of every
    clip (compiled and NumPy paths, float32 samplers within 1e-7), and random near-rotations (well conditioned: in
    an ill-conditioned matrix both stand some ulps times its condition number off the SVD, see the test above)."""
    rng = np.random.default_rng(3)
    turns = quat_to_matrix3(rng.normal(size=(400, 4)))
    for scale in (1e-7, 1e-4, 1e-2):
        m = turns + rng.normal(scale=scale, size=turns.shape)
        np.testing.assert_allclose(tags.nearest_rotations(m), _newton_to_1e15(m), rtol=0, atol=1e-15)
    checked = 0
    for f, origins, axes in _corpus_tags():
        flat = np.swapaxes(axes.reshape(-1, 3, 3), 1, 2)
        np.testing.assert_allclose(tags.nearest_rotations(flat), _newton_to_1e15(flat), rtol=0, atol=1e-15)
        for clip in _part_clips(f.num_frames):
            with monkeypatch.context() as patch:
                patch.setattr(tags, "nearest_rotations", lambda m, iterations=30: _newton_to_1e15(m))
                ref = tags.part_tag_samplers(origins, axes, clip, "LINEAR", compiled=False)
            for compiled in (False, True) if tags.COMPILED else (False,):
                got = tags.part_tag_samplers(origins, axes, clip, "LINEAR", compiled=compiled)
                for pair, want in zip(got, ref, strict=True):
                    for g, r in zip(pair, want, strict=True):
                        np.testing.assert_array_equal(g.times, r.times)
                        np.testing.assert_allclose(g.values, r.values, rtol=0, atol=1e-7)
                        checked += len(g.times)
    assert checked > 10000


@pytest.mark.skipif(not tags.COMPILED, reason="animkit._native is not built")
def test_compiled_part_tag_samplers_leave_mirrors_and_bad_arguments_to_numpy_or_refuse():
    """A mirrored or singular frame (the SVD's case) sends the whole part to the NumPy path (same samplers);
    frames outside the axes and mismatched buffers are refused with ValueError, never read out of bounds."""
    rng = np.random.default_rng(11)
    axes = np.swapaxes(quat_to_matrix3(rng.normal(size=(12, 4))), 1, 2).reshape(6, 2, 3, 3).copy()
    axes[3, 1] = np.diag([1.0, 1.0, -1.0])
    origins = rng.normal(size=(6, 2, 3))
    clip = Clip("frames", 0, 6, 0, 0.1, False, 10)
    _same_samplers(tags.part_tag_samplers(origins, axes, clip, "LINEAR", compiled=True),
                   tags.part_tag_samplers(origins, axes, clip, "LINEAR", compiled=False))
    counts = np.empty((2, 5), np.int64)
    frames = np.array([0, 1, 2, 3, 4, 6])
    with pytest.raises(ValueError, match="outside"):
        tags._native.tag_steps(axes, frames, counts, 1, 10.0)
    with pytest.raises(ValueError):
        tags._native.tag_steps(axes, frames[:5], counts, 1, 10.0)
    frames = np.arange(6)
    total = tags._native.tag_steps(axes, frames, counts, 1, 0.0)
    assert total == 12 and counts.tolist() == [[1] * 5] * 2
    outs = np.empty(total), np.empty((total, 3), np.float32), np.empty((total, 4), np.float32)
    with pytest.raises(ValueError, match="do not agree"):
        tags._native.tag_fill(origins, axes, frames, np.arange(6.0), counts * 2, *outs)
    with pytest.raises(ValueError):
        tags._native.tag_fill(origins.astype(np.float32), axes, frames, np.arange(6.0), counts, *outs)


def test_tree_root_is_the_folder_above_models_of_the_resolved_path(tmp_path):
    """tree_root (os.path) against its pathlib statement, for corpus files, a folder, a file outside any
    models/ folder and a link from outside into the corpus (the link is resolved first)."""
    from animkit.io.quake.skins import tree_root

    def by_pathlib(path: Path) -> Path:
        p = path.resolve()
        folder = p if p.is_dir() else p.parent
        return next((q.parent for q in (folder, *folder.parents) if q.name.lower() == "models"), folder)

    link = tmp_path / "linked.md3"
    link.symlink_to(_corpus_md3()[-1])
    (tmp_path / "loose.md3").write_bytes(b"")
    cases = [*_corpus_md3(), corpus_dir() / "openarena/models/players/gargoyle", link, tmp_path / "loose.md3", tmp_path]
    for path in cases:
        assert tree_root(path) == by_pathlib(path)
    assert tree_root(link).name != tmp_path.name


def test_real_path_is_os_path_realpath(tmp_path, monkeypatch):
    """paths.real_path (libc realpath(3) when compiled) gives what os.path.realpath gives: corpus files, relative
    paths, '..', repeated slashes, a folder with a trailing slash, links to a file and to a folder, a link loop
    and missing paths (these two fall back to os.path.realpath), and the same without the C call."""
    from animkit.io import paths

    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "f.md3").write_bytes(b"")
    (tmp_path / "to_sub").symlink_to(tmp_path / "sub")
    (tmp_path / "to_f").symlink_to(tmp_path / "sub" / "f.md3")
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    corpus = _corpus_md3()
    assert (paths._C_REALPATH is not None) == tags.COMPILED  # the C call is there whenever _native is
    cases = [*corpus, os.path.relpath(corpus[0]), f"{tmp_path}//sub/../sub/./f.md3", f"{tmp_path}/sub/",
             tmp_path / "to_sub" / "f.md3", tmp_path / "to_f", tmp_path / "loop", tmp_path / "missing" / "x.md3"]
    if paths._C_REALPATH is not None:  # libc answers all but the loop and the missing path itself
        answered = [paths._C_REALPATH(os.fsencode(p)) for p in cases]
        assert [a is None for a in answered] == [False] * (len(cases) - 2) + [True, True]
        assert [os.fsdecode(a) for a in answered[:-2]] == [os.path.realpath(p) for p in cases[:-2]]
    for compiled in (True, False):
        if not compiled:
            monkeypatch.setattr(paths, "_C_REALPATH", None)
        for path in cases:
            assert paths.real_path(path) == os.path.realpath(path), path
    assert paths.real_path(tmp_path / "to_f") == str(tmp_path.resolve() / "sub" / "f.md3")


def test_tag_only_file_and_zero_vertex_surface_load(tmp_path):
    tags = {"tag_weapon": np.array([[0, 0, 0], [1, 2, 3]])}
    scene = animkit.load(_write(tmp_path, write_md3(2, tags, [])))
    assert scene.meshes == [] and len(scene.animations) == 1
    frame = evaluate(scene, "frames", scene.animations[0].duration)
    world = frame.node_world[scene.node_index("model:tag_weapon")]
    np.testing.assert_allclose(world[:3, 3], [2, 3, 1], atol=1e-6)  # Quake (1,2,3) in glTF axes
    empty = surface("empty", np.zeros((2, 0, 3)), [])
    body = surface("body", np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]] * 2), [(0, 1, 2)])
    scene = animkit.load(_write(tmp_path, write_md3(2, tags, [empty, body]), "two.md3"))
    animkit.validate(scene)
    assert [m.num_vertices for m in scene.meshes] == [0, 3]
    evaluate(scene, "frames", 0.05)


# -- the corpus against the oracle -----------------------------------------------------------------------


def _corpus_md3() -> list[Path]:
    root = corpus_dir()
    return sorted(p for p in root.rglob("*.md3") if "oracle" not in p.parts)


def test_one_frame_positions_are_those_of_all_frames_to_the_bit():
    """``positions(frame)`` (one multiply cast to float32) against ``positions()`` (6-byte copy-out, then converted)
    on every frame of every corpus surface."""
    checked = 0
    for path in _corpus_md3():
        for surf in md3.read(path).surfaces:
            every = surf.positions()
            assert every.dtype == np.float32 and every.shape == (*surf.xyz.shape[:2], 3)
            for frame in range(every.shape[0]):
                one = surf.positions(frame)
                assert one.dtype == np.float32 and one.tobytes() == every[frame].tobytes(), (path, surf.name, frame)
            checked += every.shape[0]
    assert checked > 1000, checked


def _oracle_for(path: Path) -> dict:
    root = corpus_dir()
    rel = path.relative_to(root)
    return json.loads((root / "oracle" / rel.parent / f"{path.name}.json").read_text())


def _unique_used(mesh: animkit.Mesh) -> int:
    return len(np.unique(mesh.positions[np.unique(mesh.indices)], axis=0)) if mesh.num_triangles else 0


def test_every_corpus_md3_loads_and_frame0_matches_oracle():
    paths = _corpus_md3()
    assert len(paths) == 20
    for path in paths:
        scene = animkit.load(path)
        animkit.validate(scene)
        parsed = md3.read(path)
        assert all(m.num_morph_targets in (0, parsed.num_frames) for m in scene.meshes), path
        assert isinstance(scene.source, MD3Report) and scene.source.frames == parsed.header["num_frames"]
        oracle = _oracle_for(path)
        if oracle["status"] != "ok":  # assimp rejects the tag-only shotgun_hand.md3; animkit loads it
            assert path.name == "shotgun_hand.md3" and scene.meshes == [] and parsed.num_frames > 1
            continue
        # assimp lists surfaces in another order: pair them by (triangles, unique positions, rounded bbox)
        ours = sorted((((m.num_triangles, _unique_used(m)), m) for m in scene.meshes if m.num_triangles),
                      key=lambda km: (km[0], tuple(np.round(km[1].positions.min(axis=0), 2))))
        theirs = sorted((((m["faces"], m["unique_positions"]), m) for m in oracle["meshes"]),
                        key=lambda km: (km[0], tuple(np.round(km[1]["aabb"]["min"], 2))))
        assert [k for k, _ in ours] == [k for k, _ in theirs], path
        for (_, mine), (_, om) in zip(ours, theirs, strict=True):
            used = mine.positions[np.unique(mine.indices)]
            np.testing.assert_allclose(used.min(axis=0), om["aabb"]["min"], atol=1e-4, rtol=1e-6)
            np.testing.assert_allclose(used.max(axis=0), om["aabb"]["max"], atol=1e-4, rtol=1e-6)


def test_tags_at_frame0_match_oracle_nodes():
    path = corpus_dir() / "openarena" / "models" / "players" / "major" / "upper.md3"
    oracle = {n["name"]: np.array(n["transform"]).reshape(4, 4) for n in _oracle_for(path)["nodes"]}
    parsed = md3.read(path)
    for tag in ("tag_weapon", "tag_head"):
        origins, axes = parsed.tag(tag)
        np.testing.assert_allclose(origins[0], oracle[tag][:3, 3], atol=1e-4)
        rot = quat_to_matrix3(tag_rotations(axes[0]))
        np.testing.assert_allclose(rot, oracle[tag][:3, :3], atol=1e-4)  # columns = axis rows


# -- playback -----------------------------------------------------------------------------------------------


def _lower() -> tuple[Path, animkit.Scene]:
    path = corpus_dir() / "openarena" / "models" / "players" / "gargoyle" / "lower.md3"
    return path, animkit.load(path)


def test_keyframe_lerp_halfway_is_the_mean_and_step_is_exact():
    path, scene = _lower()
    decoded = md3.read(path).surfaces[0].positions()
    mesh = scene.meshes[0]
    frame_s = 1.0 / md3.FPS
    pose = evaluate(scene, "frames", 10.5 * frame_s).pose
    halfway = morph(mesh.positions, mesh.morph_targets, pose.weights[scene.node_index("lower:l_legs")])
    np.testing.assert_allclose(halfway, 0.5 * (decoded[10] + decoded[11]), atol=1e-5)
    assert np.abs(decoded[10] - decoded[11]).max() > 0.1
    step = animkit.load(path, interpolation="STEP")
    pose = evaluate(step, "frames", 10.7 * frame_s).pose
    exact = morph(mesh.positions, mesh.morph_targets, pose.weights[step.node_index("lower:l_legs")])
    np.testing.assert_array_equal(exact, decoded[10])  # int16 / 64 arithmetic is exact in float32


def _tag_local(scene: animkit.Scene, name: str, t: float, anim: str = "frames") -> np.ndarray:
    frame = evaluate(scene, anim, t)
    i = scene.node_index(name)
    return np.linalg.inv(frame.node_world[scene.nodes[i].parent]) @ frame.node_world[i]


def test_tags_exact_at_frames_and_match_q3_lerp_between():
    path = corpus_dir() / "openarena" / "models" / "players" / "gargoyle" / "lower.md3"
    sparse = animkit.load(path, tag_max_step_deg=None)  # keys at frames only
    origins, axes = md3.read(path).tag("tag_torso")
    frame_s = 1.0 / md3.FPS
    at7 = _tag_local(sparse, "lower:tag_torso", 7 * frame_s)
    np.testing.assert_allclose(at7[:3, 3], origins[7], atol=1e-5)
    np.testing.assert_allclose(at7[:3, :3], axes[7].T, atol=1e-5)
    # between frames the origin is Quake 3's lerp exactly; slerped axes differ from R_LerpTag's normalised lerp
    q_origin, q_axes = q3_lerp_tag(origins[7], axes[7], origins[8], axes[8], 0.5)
    mid = _tag_local(sparse, "lower:tag_torso", 7.5 * frame_s)
    np.testing.assert_allclose(mid[:3, 3], q_origin, atol=1e-5)
    # tag_substeps=2 puts a Quake 3 key exactly halfway
    dense = animkit.load(path, tag_substeps=2)
    mid = _tag_local(dense, "lower:tag_torso", 7.5 * frame_s)
    np.testing.assert_allclose(mid[:3, :3], q_axes.T, atol=1e-5)
    # over the whole file: keys at frames only are off by degrees where the tag turns fast; the default
    # densification (a Quake 3 key wherever a frame step turns more than 10 degrees) stays under 0.5 degree
    clip = Clip("frames", 0, len(origins), 0, frame_s, False, md3.FPS)
    plain = tag_samplers(origins, axes, clip, "LINEAR", 1, None)
    densified = tag_samplers(origins, axes, clip, "LINEAR")
    dist, angle = tag_lerp_deviation(origins, axes, clip, *plain)
    assert dist < 1e-5 and angle > 1.0
    dist, angle = tag_lerp_deviation(origins, axes, clip, *densified)
    assert dist < 1e-5 and angle < 0.5
    assert densified[1].num_keys < 2 * plain[1].num_keys


# -- bad input ------------------------------------------------------------------------------------------------


def _patch(data: bytes, offset: int, fmt: str, *values) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, *values)
    return bytes(out)


SURF = 444  # the minimal file's surface offset


def test_empty_file(tmp_path):
    with pytest.raises(animkit.FormatError, match="empty") as info:
        md3.load(_write(tmp_path, b""))
    assert info.value.offset == 0


def test_truncation_at_every_byte():
    data = minimal_md3()
    for n in range(len(data)):
        with pytest.raises(animkit.FormatError) as info:
            md3.parse(data[:n], "x.md3")
        assert info.value.offset is not None and 0 <= info.value.offset <= n, (n, info.value.offset)


@pytest.mark.parametrize(("offset", "fmt", "value", "match"), [
    (0, "<4s", b"IDP2", "not an MD3"),
    (4, "<i", 16, "version"),
    (76, "<i", 0, "numFrames"),
    (80, "<i", 17, "numTags"),
    (84, "<i", 40, "numSurfaces"),
    (92, "<i", 10000, "frames"),  # ofsFrames past the end
    (96, "<i", 690, "tags"),
    (100, "<i", 700, "surface header"),
    (104, "<i", 5000, "truncated"),
    (SURF, "<4s", b"XXXX", "surface magic"),
    (SURF + 72, "<i", 3, "numFrames"),
    (SURF + 80, "<i", 0, "no vertices"),  # zero vertices with triangles
    (SURF + 84, "<i", 9000, "numTriangles"),
    (SURF + 96, "<i", 100000, "st"),
    (SURF + 100, "<i", -4, "negative"),
    (SURF + 104, "<i", 0, "ofsEnd"),
    (SURF + 176, "<i", 7, "triangle 0"),
])
def test_bad_fields_are_format_errors_with_offsets(offset, fmt, value, match):
    with pytest.raises(animkit.FormatError, match=match) as info:
        md3.parse(_patch(minimal_md3(), offset, fmt, value), "x.md3")
    assert info.value.offset is not None


def test_shader_name_without_terminating_zero():
    data = bytearray(minimal_md3())
    data[SURF + 108:SURF + 172] = b"s" * 64
    with pytest.raises(animkit.FormatError, match="NUL") as info:
        md3.parse(bytes(data), "x.md3")
    assert info.value.offset == SURF + 108


def test_non_finite_tag_is_a_format_error():
    data = _patch(minimal_md3(), 220 + 64, "<f", float("nan"))
    with pytest.raises(animkit.FormatError, match="tag origins"):
        md3.parse(data, "x.md3")


def test_fuzzed_corpus_files_raise_only_format_errors(tmp_path):
    rng = np.random.default_rng(3)
    root = corpus_dir() / "openarena" / "models"
    sources = [(root / rel).read_bytes() for rel in ("weapons2/shotgun/shotgun_flash.md3",
                                                     "weapons2/shotgun/shotgun_hand.md3", "players/major/head.md3")]
    sources.append(minimal_md3())
    header_ints = list(range(76, 108, 4))
    for case in range(fuzz_examples(60)):
        data = bytearray(sources[case % len(sources)])
        kind = case % 4
        if kind == 0:
            struct.pack_into("<i", data, int(rng.choice(header_ints)), int(rng.integers(-(1 << 16), 1 << 20)))
        elif kind == 1:
            for pos in rng.integers(0, len(data), size=8):
                data[pos] = int(rng.integers(0, 256))
        elif kind == 2:
            data = data[: int(rng.integers(0, len(data)))]
        else:  # a surface-header int replaced
            at = struct.unpack_from("<i", data, 100)[0]
            if 0 <= at <= len(data) - 108:
                struct.pack_into("<i", data, at + int(rng.choice(range(72, 108, 4))), int(rng.integers(-100, 1 << 16)))
        try:
            md3.load(_write(tmp_path, bytes(data), "fuzz.md3"))
        except animkit.FormatError:
            pass


def test_surface_blocks_read_in_place_equal_read_array_on_the_corpus(monkeypatch):
    """parse_surface's blocks (np.frombuffer after its own range check) are the arrays read_array gives."""
    from animkit.io.binary import read_array

    fast = {p: md3.read(p) for p in _corpus_md3()}

    def reference(data, start, s, key, dtype, count, path):
        if s[key] < 0:
            raise animkit.FormatError(f"surface {key} = {s[key]} is negative", path, offset=start)
        return read_array(data, start + s[key], dtype, count, f"surface at byte {start}: {key[4:]}", path)

    monkeypatch.setattr(md3, "_surface_block", reference)
    checked = 0
    for path, got in fast.items():
        ref = md3.read(path)
        assert len(got.surfaces) == len(ref.surfaces), path
        for a, b in zip(got.surfaces, ref.surfaces, strict=True):
            for attr in ("triangles", "st", "xyz", "normal"):
                x, y = getattr(a, attr), getattr(b, attr)
                assert x.dtype == y.dtype and np.array_equal(x, y), (path, attr)
                checked += 1
            assert a.shaders == b.shaders and a.name == b.name
    assert checked >= 4 * 20


def test_a_surface_block_past_the_end_names_its_range():
    want = rf"surface at byte {SURF}: st \(6 x 4 bytes\) needs 24 bytes at byte {SURF + 100000}"
    with pytest.raises(animkit.FormatError, match=want) as info:
        md3.parse(_patch(minimal_md3(), SURF + 96, "<i", 100000), "x.md3")
    assert info.value.offset == SURF + 100000


@pytest.mark.skipif(not tags.COMPILED, reason="animkit._native is not built")
def test_compiled_md3_records_equal_the_numpy_path_on_the_corpus_and_damaged_records(monkeypatch):
    """``_native.latin1_names`` (frame and tag names), ``tag_records`` (float64 tag origins and axes, and their
    finiteness) and ``md3_frame`` (one frame's positions and normals) against the NumPy path, on every corpus
    file (every frame of every surface) and on random records: odd bytes in names (latin-1, NULs inside and
    at the end, no NUL), non-finite tag floats, every lat/long code."""
    def numpy_names(md3file: md3.MD3File) -> tuple[list[str], list[str]]:
        monkeypatch.setattr(tags, "COMPILED", False)
        try:
            return md3file.frame_names, md3file.tag_names
        finally:
            monkeypatch.undo()

    def same_records(md3file: md3.MD3File) -> None:
        assert (md3file.frame_names, md3file.tag_names) == numpy_names(md3file)
        got, got_finite = md3.tag_arrays(md3file.tags)
        ref, ref_finite = md3.tag_arrays(md3file.tags, compiled=False)
        assert got_finite == ref_finite
        out = (np.empty(md3file.tags.shape + (3,)), np.empty(md3file.tags.shape + (3, 3)))
        assert tags._native.tag_records(md3file.tags, *out) == int(ref_finite)  # (the C path ran, not a fallback)
        for a, b in zip(got, ref, strict=True):
            assert a.dtype == b.dtype and a.shape == b.shape and a.flags.c_contiguous
            assert a.tobytes() == b.tobytes()

    for path in _corpus_md3():
        md3file = md3.read(path)
        same_records(md3file)
        for surf in md3file.surfaces:
            for f in range(md3file.num_frames):
                pos, nrm = surf.frame(f)
                assert pos.tobytes() == surf.positions(f).tobytes() and pos.shape == (surf.xyz.shape[1], 3)
                assert nrm.tobytes() == surf.normals(f).tobytes() and nrm.shape == pos.shape
    rng = np.random.default_rng(5)
    frames = np.zeros(40, md3.FRAME)
    frames["name"] = [bytes(rng.integers(0, 256, rng.integers(0, 17)).astype(np.uint8)) for _ in range(40)]
    frames["name"][:4] = [b"", b"a\0b", b"\xff" * 16, b"x\0\0"]
    tag_records = np.zeros((40, 3), md3.TAG)
    tag_records["name"][0] = [b"tag_\xe9\0x", b"t" * 64, b""]
    tag_records["origin"] = rng.normal(size=(40, 3, 3)) * 100
    tag_records["axis"] = rng.normal(size=(40, 3, 3, 3))
    same_records(md3.MD3File("r", frames, tag_records))
    for bad in (np.nan, np.inf, -np.inf):
        damaged = tag_records.copy()
        damaged["axis"][7, 2, 1, 0] = bad
        same_records(md3.MD3File("r", frames, damaged))
        assert not md3.tag_arrays(damaged)[1]
    records = np.zeros((2, 65536), md3.XYZ_NORMAL)
    records["xyz"] = rng.integers(-32768, 32768, (2, 65536, 3))
    records["normal"] = np.arange(65536)
    surf = md3.MD3Surface("s", [], np.zeros((0, 3), np.int64), np.zeros((65536, 2), np.float32),
                          records["xyz"], records["normal"])
    for f in range(2):
        pos, nrm = np.empty((65536, 3), np.float32), np.empty((65536, 3), np.float32)
        assert tags._native.md3_frame(surf.xyz[f], surf.normal[f], normals.latlong_normals(), pos, nrm) is True
        assert pos.tobytes() == surf.positions(f).tobytes() and nrm.tobytes() == surf.normals(f).tobytes()
        assert [x.tobytes() for x in surf.frame(f)] == [pos.tobytes(), nrm.tobytes()]


@pytest.mark.skipif(not tags.COMPILED, reason="animkit._native is not built")
def test_compiled_md3_record_readers_refuse_wrong_arguments():
    """Wrong counts, types, sizes, layouts and ranges: TypeError or ValueError, never a crash or a read out of
    bounds."""
    native = tags._native
    table = normals.latlong_normals()
    recs = np.zeros(4, md3.TAG)
    frames = np.zeros(3, md3.FRAME)
    xyz = np.zeros((2, 5), md3.XYZ_NORMAL)
    f32 = np.zeros((5, 3), np.float32)
    for call in (lambda: native.latin1_names(), lambda: native.latin1_names(frames, 56, 40),
                 lambda: native.latin1_names(frames, "56", 40, 16), lambda: native.tag_records(recs),
                 lambda: native.md3_frame(xyz["xyz"][0], xyz["normal"][0], table, f32)):
        with pytest.raises(TypeError):
            call()
    for args in ((frames, 0, 0, 1), (frames, 56, -1, 16), (frames, 56, 41, 16), (frames, 56, 40, -1),
                 (frames, 55, 0, 1), (frames[::2], 56, 40, 16), (3.0, 56, 40, 16)):
        with pytest.raises(ValueError):
            native.latin1_names(*args)
    assert native.latin1_names(frames, 56, 56, 0) == ["", "", ""] and native.latin1_names(b"", 9, 0, 9) == []
    o, a = np.empty((4, 3)), np.empty((4, 3, 3))
    for args in ((recs, o[:3], a[:3]), (recs[:3], o, a), (recs, o.astype(np.float32), a), (recs, o, a[:, :2]),
                 (recs, o[:, :2], a), (recs[::2], o[:2], a[:2]), (recs, o.T, a), (recs, o, np.empty((4, 3, 3), np.int64)),
                 (None, o, a), (recs, table, a)):
        with pytest.raises(ValueError):
            native.tag_records(*args)
    read_only = np.empty((4, 3))
    read_only.setflags(write=False)
    with pytest.raises(ValueError):
        native.tag_records(recs, read_only, a)
    pos, nrm = xyz["xyz"][0], xyz["normal"][0]
    for args in ((pos, nrm, table, f32[:4], f32), (pos, nrm, table, f32, f32[:, :2]), (pos, nrm[:4], table, f32, f32),
                 (pos.astype(np.int32), nrm, table, f32, f32), (pos, nrm.astype(np.int16), table, f32, f32),
                 (pos, nrm, table[:100], f32, f32), (pos, nrm, table.astype(np.float64), f32, f32),
                 (pos[:, :2], nrm, table, f32, f32), (pos.reshape(-1), nrm, table, f32, f32),
                 (pos, nrm, table, f32.T, f32), (pos, nrm, table, f32.astype(np.float64), f32), (1, nrm, table, f32, f32),
                 (pos, nrm, table, table, f32)):
        with pytest.raises(ValueError):
            native.md3_frame(*args)
    assert native.md3_frame(xyz["xyz"][0, :0], xyz["normal"][0, :0], table, f32[:0], f32[:0]) is True
