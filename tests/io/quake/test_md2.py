"""Quake 2 .md2: normal table, corpus vs the Assimp oracle, clips, frame/keyframe playback, bad input."""

from __future__ import annotations

import hashlib
import json
import struct

import numpy as np
import pytest

import animkit
from animkit.anim.evaluate import evaluate
from animkit.io.quake import md2
from animkit.io.quake.common import with_interpolation
from animkit.io.quake.normals import ANORMS
from helpers import bbox_diagonal, corpus_dir, fuzz_examples, point_set_distance

MD2_FILES = ("faerie.md2", "sydney.md2", "nonbsd/dolphin.md2", "nonbsd/flag.md2")


# -- a fixture writer (formats.md 3.5) ------------------------------------------------------------------


def write_md2(frames: list[tuple[tuple[float, float, float], tuple[float, float, float], str, np.ndarray]],
              st: list[tuple[int, int]], tris: list[tuple[int, int, int, int, int, int]],
              skins: list[bytes] = (b"models/test/skin.pcx",), skin_size: tuple[int, int] = (64, 64),
              glcmds: list[int] | None = None) -> bytes:
    """An .md2: frames = [(scale, translate, name, packed (V, 4) uint8)], st pixels, tris (xyz3, st3)."""
    nv = len(frames[0][3])
    framesize = 40 + 4 * nv
    skin_blob = b"".join(s.ljust(64, b"\0")[:64] for s in skins)
    st_blob = b"".join(struct.pack("<hh", *x) for x in st)
    tri_blob = b"".join(struct.pack("<6h", *t) for t in tris)
    frame_blob = b"".join(struct.pack("<3f3f16s", *sc, *tr, nm.encode()) + np.asarray(pk, np.uint8).tobytes()
                          for sc, tr, nm, pk in frames)
    gl_blob = b"".join(struct.pack("<i", w) for w in (glcmds or [0]))
    ofs_skins = 68
    ofs_st = ofs_skins + len(skin_blob)
    ofs_tris = ofs_st + len(st_blob)
    ofs_frames = ofs_tris + len(tri_blob)
    ofs_gl = ofs_frames + len(frame_blob)
    end = ofs_gl + len(gl_blob)
    head = struct.pack("<4s16i", b"IDP2", 8, skin_size[0], skin_size[1], framesize, len(skins), nv, len(st), len(tris),
                       len(gl_blob) // 4, len(frames), ofs_skins, ofs_st, ofs_tris, ofs_frames, ofs_gl, end)
    return head + skin_blob + st_blob + tri_blob + frame_blob + gl_blob


def minimal_md2() -> bytes:
    """The verified 304-byte file of formats.md 3.5."""
    packed = np.array([[0, 0, 0, 5], [255, 0, 0, 5], [0, 255, 0, 5]], np.uint8)
    s = 10.0 / 255.0
    gl = [-3]
    for a, b, i in ((0.0, 0.0, 0), (1.0, 0.0, 1), (0.0, 1.0, 2)):
        gl += [struct.unpack("<i", struct.pack("<f", a))[0], struct.unpack("<i", struct.pack("<f", b))[0], i]
    return write_md2([((s, s, s), (0, 0, 0), "stand01", packed), ((s, s, s), (1, 0, 0), "stand02", packed)],
                     [(0, 0), (63, 0), (0, 63)], [(0, 1, 2, 0, 1, 2)], glcmds=gl + [0])


@pytest.fixture()
def tiny(tmp_path):
    path = tmp_path / "tiny.md2"
    path.write_bytes(minimal_md2())
    return path


# -- the normal table -----------------------------------------------------------------------------------


def test_normal_table_matches_the_published_checks():
    assert ANORMS.shape == (162, 3)
    assert np.all(np.abs(np.linalg.norm(ANORMS, axis=1) - 1.0) <= 5e-7)
    np.testing.assert_array_equal(ANORMS[0], [-0.525731, 0.0, 0.850651])
    np.testing.assert_array_equal(ANORMS[161], [-0.688191, -0.587785, -0.425325])
    for i, axis in ((5, [0, 0, 1]), (32, [0, 1, 0]), (52, [1, 0, 0]), (84, [0, 0, -1]), (104, [0, -1, 0]), (143, [-1, 0, 0])):
        np.testing.assert_array_equal(ANORMS[i], axis)
    assert np.all(np.abs(ANORMS.sum(axis=0)) < 1e-14)
    assert abs(np.abs(ANORMS).sum() - 240.941868) < 1e-6
    rows = {tuple(r) for r in np.round(ANORMS, 6)}
    assert all(tuple(-np.round(r, 6) + 0.0) in rows for r in ANORMS)
    text = ";".join(",".join(f"{v:.6f}" for v in r) for r in ANORMS)
    assert hashlib.sha256(text.encode()).hexdigest() == "cccd512d5d4f9bc2ea8f9943dc2950a8ad4005696db99309a1d0719a17228f44"


# -- the minimal file -----------------------------------------------------------------------------------


def test_minimal_file_decodes_positions_normals_uvs(tiny):
    assert len(minimal_md2()) == 304
    scene = animkit.load(tiny)
    assert scene.source_format == "md2"
    mesh = scene.meshes[0]
    order = np.lexsort(mesh.positions.T[::-1])
    np.testing.assert_allclose(mesh.positions[order], [[0, 0, 0], [0, 10, 0], [10, 0, 0]], atol=1e-6)
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (3, 1)))
    np.testing.assert_allclose(mesh.morph_targets[1], np.tile([1, 0, 0], (3, 1)), atol=1e-6)
    uv_of = {tuple(np.round(p, 4)): tuple(uv) for p, uv in zip(mesh.positions, mesh.uvs, strict=True)}
    assert uv_of[(10.0, 0.0, 0.0)] == pytest.approx((63 / 64, 0.0))
    assert mesh.target_names == ["stand01", "stand02"]
    assert [a.name for a in scene.animations] == ["stand"]
    assert scene.materials[0].textures["diffuse"] == "models/test/skin.pcx"
    # counter-clockwise in the Scene: Quake's (0, 1, 2) winding reversed -> normal along -Z
    p = mesh.positions[mesh.indices[0]]
    assert np.cross(p[1] - p[0], p[2] - p[0])[2] < 0


def test_root_turns_z_up_into_y_up_facing_plus_z(tiny):
    scene = animkit.load(tiny)
    frame = evaluate(scene, animkit.Animation("rest"), 0.0)
    world = frame.meshes[0].positions
    raw = scene.meshes[0].positions
    # Quake: Z up, facing +X, left +Y  ->  glTF: Y up, facing +Z, left +X
    np.testing.assert_allclose(world, np.stack([raw[:, 1], raw[:, 2], raw[:, 0]], axis=1), atol=1e-6)


# -- the corpus against the oracle ---------------------------------------------------------------------


def _oracle(rel: str) -> dict:
    return json.loads((corpus_dir() / "oracle" / "assimp" / "MD2" / f"{rel}.json").read_text())


def _unique_used(mesh: animkit.Mesh, positions: np.ndarray | None = None) -> int:
    p = mesh.positions if positions is None else positions
    return len(np.unique(p[np.unique(mesh.indices)], axis=0))


@pytest.mark.parametrize("rel", MD2_FILES)
def test_corpus_frame0_matches_oracle(rel):
    path = corpus_dir() / "assimp" / "MD2" / rel
    scene = animkit.load(path)
    animkit.validate(scene)
    oracle = _oracle(rel)
    mesh, om = scene.meshes[0], oracle["meshes"][0]
    header = md2.parse_header(path.read_bytes())
    assert mesh.num_morph_targets == header["num_frames"] == oracle["frame_probe"]["frames_in_header"]
    assert mesh.num_triangles == om["faces"]
    assert _unique_used(mesh) == om["unique_positions"]
    # within 1e-4, or the oracle's 6 significant digits for coordinates of magnitude > 100
    np.testing.assert_allclose(mesh.positions.min(axis=0), om["aabb"]["min"], atol=1e-4, rtol=1e-6)
    np.testing.assert_allclose(mesh.positions.max(axis=0), om["aabb"]["max"], atol=1e-4, rtol=1e-6)
    clips = scene.source.clips
    assert sum(c.frames for c in clips) == header["num_frames"]


@pytest.mark.parametrize("name", ["faerie.md2", "flag.md2"])
def test_corpus_frames_match_oracle_poses(name):
    rel = name if name == "faerie.md2" else f"nonbsd/{name}"
    scene = animkit.load(corpus_dir() / "assimp" / "MD2" / rel, interpolation="STEP")
    poses = json.loads((corpus_dir() / "oracle" / "poses" / "MD2" / f"{name}.frames.json").read_text())
    mesh = scene.meshes[0]
    clip_of = [(a, a.extras["clip"]) for a in scene.animations]
    for pose in poses["poses"]:
        k = pose["frame"]
        expected = np.array(pose["meshes"][0]["positions"])
        ours = mesh.positions + mesh.morph_targets[k]
        assert point_set_distance(ours, expected) <= 1e-5 * bbox_diagonal(expected)
        # the same frame through the runtime: its clip at the frame's time, under the root turn.
        # Assimp's root only turns Z up into Y up (the model then faces +X); animkit also turns
        # it -90 degrees about Y to face +Z as glTF assets do: (x, y, z) -> (-z, y, x) after Assimp's.
        anim, clip = next((a, c) for a, c in clip_of if c["first"] <= k <= c["last"])
        world = evaluate(scene, anim, (k - clip["first"]) * 0.1).meshes[0].positions
        root = np.array(pose["nodes"][""]).reshape(4, 4)
        yaw = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float)
        expected_world = (expected @ root[:3, :3].T + root[:3, 3]) @ yaw.T
        assert point_set_distance(world, expected_world) <= 1e-5 * bbox_diagonal(expected)


def test_faerie_clips_are_the_classic_quake2_list():
    scene = animkit.load(corpus_dir() / "assimp" / "MD2" / "faerie.md2")
    expected = [("stand", 0, 39), ("run", 40, 45), ("attack", 46, 53), ("pain1", 54, 57), ("pain2", 58, 61),
                ("pain3", 62, 65), ("jump", 66, 71), ("flip", 72, 83), ("salute", 84, 94), ("taunt", 95, 111),
                ("wave", 112, 122), ("point", 123, 134), ("crstnd", 135, 153), ("crwalk", 154, 159),
                ("crattak", 160, 168), ("crpain", 169, 172), ("crdeath", 173, 177), ("death1", 178, 183),
                ("death2", 184, 189), ("death3", 190, 197)]
    clips = scene.source.clips
    assert [(c.name, c.first, c.last) for c in clips] == expected
    assert all(c.fps == 10.0 for c in clips)
    assert [a.name for a in scene.animations] == [e[0] for e in expected]
    run = scene.animation("run")
    np.testing.assert_allclose(run.samplers[0].times, np.arange(6) * 0.1)
    assert run.duration == pytest.approx(0.5)


def test_clip_rate_and_list_are_overridable():
    path = corpus_dir() / "assimp" / "MD2" / "faerie.md2"
    scene = animkit.load(path, fps=20.0, clips=[("walk", 40, 6), ("idle", 0, 40)])
    assert [a.name for a in scene.animations] == ["walk", "idle"]
    np.testing.assert_allclose(scene.animation("walk").samplers[0].times, np.arange(6) * 0.05)
    with pytest.raises(animkit.FormatError):
        animkit.load(path, clips=[("bad", 190, 20)])


def test_clip_base_keeps_pain_and_death_sequences_apart():
    assert md2.clip_base("stand01") == "stand"
    assert md2.clip_base("pain203") == "pain2"
    assert md2.clip_base("death308") == "death3"
    assert md2.clip_base("run001") == "run"
    assert md2.clip_base("crattak9") == "crattak"
    assert md2.clip_base(" 042 ") == "042" and md2.clip_base("") == "frames" and md2.clip_base("a\n1\n") == "a\n"


def test_clip_base_is_the_frame_number_rule_on_random_names():
    """The rstrip form against the rule written as a regular expression (digits: the ASCII run ending the name)."""
    import random
    import re

    rule = re.compile(r"(.*?)([0-9]*)", re.DOTALL)

    def reference(name: str) -> str:
        match = rule.fullmatch(name.strip())
        assert match is not None
        prefix, digits = match.groups()
        if len(digits) == 3 and digits[0] != "0":
            prefix += digits[0]
        return prefix or name.strip() or "frames"

    rng = random.Random(7)
    alphabet = "ab0123456789 \t\n\x00\xa0\u0663_"  # \u0663: a digit to str.isdigit, not to [0-9]
    for _ in range(5000):
        name = "".join(rng.choice(alphabet) for _ in range(rng.randint(0, 9)))
        assert md2.clip_base(name) == reference(name), repr(name)


def test_clip_bases_in_one_pass_are_clip_base_name_by_name():
    """clip_bases (strip, digit cut, three-digit and empty cases over all names at once) against clip_base."""
    import random

    rng = random.Random(11)
    alphabet = "ab0123456789 \t\n\x0b\x1c\x85\xa0\xe9_\u0663\x00"
    for _ in range(5000):
        names = ["".join(rng.choice(alphabet) for _ in range(rng.randint(0, 9))) for _ in range(rng.randint(0, 6))]
        assert md2.clip_bases(names) == [md2.clip_base(n) for n in names], names


def test_frame_names_are_the_bytes_before_each_first_nul():
    """frame_names (one S16 read, joined and split) against each field cut at its first NUL, garbage after it too."""
    rng = np.random.default_rng(5)
    for trial in range(2000):
        frames = rng.integers(0, 256, size=(int(rng.integers(1, 6)), 40), dtype=np.uint8)
        frames[rng.random(frames.shape) < 0.3] = 0
        if trial % 2:  # NUL-padded names, as files have them
            for row in frames:
                row[24 + int(rng.integers(0, 17)):] = 0
        fields = frames[:, 24:40]  # a strided view, as parse passes it
        assert md2.frame_names(fields) == [bytes(f).decode("latin-1").split("\0", 1)[0] for f in fields]


def test_run_samplers_are_weights_samplers_of_the_grouped_clips():
    """run_samplers (the frames of clips laid end to end as one arange) gives what weights_samplers gives for the
    clips group_clips makes, field for field."""
    import random

    from animkit.io.quake.common import weights_samplers

    rng = random.Random(4)
    for _ in range(200):
        counts = [rng.randint(1, 30) for _ in range(rng.randint(1, 9))]
        fps = rng.choice([10.0, 15.0, 7.0, 20.0])
        clips = md2.group_clips([f"c{k}x{i:02d}" for k, c in enumerate(counts) for i in range(c)], fps)
        for interpolation in ("LINEAR", "STEP"):
            want = weights_samplers(clips, sum(counts), interpolation)
            got = md2.run_samplers([c.count for c in clips], sum(counts), 1.0 / fps, interpolation)
            for a, b in zip(want, got, strict=True):
                assert list(a.__dict__) == list(b.__dict__)
                for name in ("times", "values", "frames"):
                    x, y = getattr(a, name), getattr(b, name)
                    assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), name
                assert (a.interpolation, a.num_targets) == (b.interpolation, b.num_targets)


def test_grouped_clips_are_clips_made_one_by_one():
    from animkit.io.quake.common import Clip

    clips = md2.group_clips(["a1", "a2", "b1", "a3"], 20.0)
    want = [Clip("a", 0, 2, 0, 0.05, False, 20.0), Clip("b", 2, 1, 0, 0.05, False, 20.0),
            Clip("a_2", 3, 1, 0, 0.05, False, 20.0)]
    assert clips == want and [list(vars(c)) for c in clips] == [list(vars(c)) for c in want]
    assert hash(clips[0]) == hash(want[0])


def test_unique_inverse_is_numpy_unique():
    rng = np.random.default_rng(9)
    for bound in (1, 7, 1000, 2**20, 2**31 + 5, 2**62):
        for n in (1, 2, 3, 100, 2049):
            values = rng.integers(0, bound, size=n, dtype=np.int64)
            keys, inverse = md2.unique_inverse(values, bound)
            want_keys, want_inverse = np.unique(values, return_inverse=True)
            assert keys.dtype == want_keys.dtype and inverse.dtype == want_inverse.dtype
            assert np.array_equal(keys, want_keys) and np.array_equal(inverse, want_inverse)


def test_one_hot_samplers_in_bulk_are_the_samplers_one_by_one():
    """weights_samplers (all clips' keys in one block) gives what weights_sampler gives per clip, field for field."""
    import random

    from animkit.io.quake.common import Clip, weights_sampler, weights_samplers

    rng = random.Random(3)
    assert weights_samplers([], 5, "LINEAR") == []
    for _ in range(200):
        clips = []
        for k in range(rng.randint(1, 8)):
            count = rng.randint(1, 40)
            clips.append(Clip(f"c{k}", rng.randint(0, 100), count, rng.choice([0, 0, rng.randint(1, count)]),
                              rng.choice([0.1, 1 / 15, 0.05, 1 / 7]), rng.random() < 0.3, 10.0))
        for interpolation in ("LINEAR", "STEP"):
            one = [weights_sampler(c, 200, interpolation) for c in clips]
            bulk = weights_samplers(clips, 200, interpolation)
            for a, b in zip(one, bulk, strict=True):
                assert list(a.__dict__) == list(b.__dict__)
                for name in ("times", "values", "frames"):
                    x, y = getattr(a, name), getattr(b, name)
                    assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), name
                    assert y.flags.c_contiguous
                assert (a.interpolation, a.num_targets, a.in_tangents, a.out_tangents, a.tcb) == \
                    (b.interpolation, b.num_targets, b.in_tangents, b.out_tangents, b.tcb)
    with pytest.raises(ValueError, match="STEP or LINEAR"):
        weights_samplers(clips, 200, "CUBICSPLINE")


# -- playback -------------------------------------------------------------------------------------------


def test_keyframe_lerp_halfway_is_the_mean_of_two_frames():
    path = corpus_dir() / "assimp" / "MD2" / "faerie.md2"
    scene = animkit.load(path)
    decoded = md2.parse(path.read_bytes()).positions()[:, scene.meshes[0].extras["source_vertex"]]
    frame = evaluate(scene, "run", 0.25)  # halfway between run frames 2 and 3 (model frames 42, 43)
    raw = _unrotate(frame.meshes[0].positions)
    np.testing.assert_allclose(raw, 0.5 * (decoded[42] + decoded[43]), atol=2e-5)
    assert np.abs(decoded[42] - decoded[43]).max() > 0.5  # the two frames really differ


def test_decoded_positions_and_normals_are_the_plain_formula():
    """The batched decode (one matrix product per frame, one table gather) against x * scale + translate."""
    path = corpus_dir() / "assimp" / "MD2" / "sydney.md2"
    parsed = md2.parse(path.read_bytes())
    packed = parsed.packed
    slow = packed[..., :3].astype(np.float32) * parsed.scale[:, None, :] + parsed.translate[:, None, :]
    assert parsed.positions().tobytes() == slow.tobytes()
    some = np.array([5, 0, 17, 5, parsed.header["num_xyz"] - 1])
    assert parsed.positions(some).tobytes() == slow[:, some].tobytes()
    normals = ANORMS[np.minimum(packed[..., 3], 161)].astype(np.float32)
    assert parsed.normals(some).tobytes() == normals[:, some].tobytes()
    mesh = animkit.load(path).meshes[0]
    source = mesh.extras["source_vertex"]
    np.testing.assert_array_equal(mesh.morph_targets[7], slow[7, source] - slow[0, source])
    np.testing.assert_array_equal(mesh.morph_normals[0], 0.0)


@pytest.mark.parametrize("path", sorted((corpus_dir() / "assimp" / "MD2").rglob("*.md2")), ids=lambda p: p.name)
def test_load_decodes_frame0_and_the_morph_targets_on_first_read_bit_for_bit(path):
    """A load decodes frame 0 only (the morph targets are pending); when read they equal the eager decode of
    every frame (x * scale + translate and the table normals, from the raw bytes here), bit for bit."""
    parsed = md2.parse(path.read_bytes())
    packed = parsed.packed
    slow = packed[..., :3].astype(np.float32) * parsed.scale[:, None, :] + parsed.translate[:, None, :]
    table = ANORMS[np.minimum(packed[..., 3], 161)].astype(np.float32)
    mesh = animkit.load(path).meshes[0]
    assert mesh.morph_pending and mesh.num_morph_targets == parsed.num_frames
    assert mesh.target_names == parsed.names
    source = mesh.extras["source_vertex"]
    assert mesh.positions.tobytes() == slow[0, source].tobytes()
    assert mesh.normals.tobytes() == table[0, source].tobytes()
    assert mesh.morph_targets.tobytes() == (slow[:, source] - slow[0, source]).tobytes()
    assert not mesh.morph_pending
    assert mesh.morph_normals.tobytes() == (table[:, source] - table[0, source]).tobytes()
    assert mesh.morph_targets.shape == mesh.morph_normals.shape == (parsed.num_frames, mesh.num_vertices, 3)


def test_frame_animation_returns_a_stored_frame_exactly():
    path = corpus_dir() / "assimp" / "MD2" / "faerie.md2"
    scene = animkit.load(path, interpolation="STEP")
    mesh = scene.meshes[0]
    plan_frame = evaluate(scene, "run", 0.27)  # STEP holds run frame 2 = model frame 42
    pose_weights = plan_frame.pose.weights[0]
    assert np.flatnonzero(pose_weights).tolist() == [42]
    stored = mesh.positions + mesh.morph_targets[42]
    from animkit.anim.morph import morph

    np.testing.assert_array_equal(morph(mesh.positions, mesh.morph_targets, pose_weights), stored)
    decoded = md2.parse(path.read_bytes()).positions()[42, mesh.extras["source_vertex"]]
    np.testing.assert_allclose(stored, decoded, rtol=0, atol=4e-6)  # one float32 rounding of base + delta
    lerp_scene = animkit.load(path)
    as_frames = with_interpolation(lerp_scene.animation("run"), "STEP")
    assert as_frames.samplers[0].interpolation == "STEP"


def _unrotate(world: np.ndarray) -> np.ndarray:
    """glTF axes (Y up, facing +Z) back to Quake's (Z up, facing +X): inverse of the root turn."""
    return np.stack([world[:, 2], world[:, 0], world[:, 1]], axis=1)


# -- bad input ------------------------------------------------------------------------------------------


def _load_bytes(tmp_path, data: bytes, name: str = "bad.md2") -> animkit.Scene:
    path = tmp_path / name
    path.write_bytes(data)
    return md2.load(path)


def _patch(data: bytes, offset: int, fmt: str, *values) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, *values)
    return bytes(out)


def test_empty_file_is_a_format_error(tmp_path):
    with pytest.raises(animkit.FormatError, match="empty") as info:
        _load_bytes(tmp_path, b"")
    assert info.value.offset == 0


def test_truncation_at_every_byte_is_a_format_error(tmp_path):
    data = minimal_md2()
    for n in range(len(data)):
        with pytest.raises(animkit.FormatError) as info:
            md2.parse(data[:n], "x.md2")
        assert info.value.offset is not None and 0 <= info.value.offset <= n, (n, info.value.offset)


@pytest.mark.parametrize(("offset", "fmt", "value", "match"), [
    (0, "<4s", b"IDP3", "not an MD2"),
    (4, "<i", 7, "version"),
    (24, "<i", 0, "num_xyz"),  # zero vertices with triangles
    (32, "<i", 0, "num_tris"),
    (40, "<i", 0, "num_frames"),
    (16, "<i", 12, "framesize"),
    (56, "<i", 300, "ofs_frames"),  # frames block runs past the end
    (32, "<i", 100000, "ofs_tris"),  # a count past the end
    (64, "<i", 1 << 20, "truncated"),
    (20, "<i", -1, "num_skins"),
    (144, "<h", 3, "triangle 0"),  # an xyz index outside the vertices
    (150, "<h", -1, "triangle 0"),  # a negative st index
])
def test_bad_header_fields_name_field_and_offset(offset, fmt, value, match):
    data = _patch(minimal_md2(), offset, fmt, value)
    with pytest.raises(animkit.FormatError, match=match) as info:
        md2.parse(data, "x.md2")
    assert info.value.offset is not None


def test_skin_name_without_terminating_zero(tmp_path):
    data = bytearray(minimal_md2())
    data[68:132] = b"A" * 64
    with pytest.raises(animkit.FormatError, match="NUL") as info:
        _load_bytes(tmp_path, bytes(data))
    assert info.value.offset == 68


def test_registry_detects_md2_by_content(tmp_path):
    path = tmp_path / "model.bin"
    path.write_bytes(minimal_md2())
    assert animkit.load(path).source_format == "md2"


def test_fuzzed_corpus_files_raise_only_format_errors(tmp_path):
    rng = np.random.default_rng(5)
    sources = [(corpus_dir() / "assimp" / "MD2" / rel).read_bytes() for rel in ("nonbsd/flag.md2", "faerie.md2")]
    header_ints = [o for o in range(4, 68, 4)]
    for case in range(fuzz_examples(60)):
        data = bytearray(sources[case % 2])
        if case % 3 == 0:  # an int field of the header replaced
            struct.pack_into("<i", data, int(rng.choice(header_ints)), int(rng.integers(-(1 << 20), 1 << 20)))
        elif case % 3 == 1:  # random bytes flipped anywhere
            for pos in rng.integers(0, len(data), size=8):
                data[pos] = int(rng.integers(0, 256))
        else:  # cut short
            data = data[: int(rng.integers(0, len(data)))]
        try:
            mesh = _load_bytes(tmp_path, bytes(data), "fuzz.md2").meshes[0]
        except animkit.FormatError:
            continue
        # the deferred frames decode without error, finite (what MorphSource promises: a load does not look)
        assert np.isfinite(mesh.morph_targets).all() and np.isfinite(mesh.morph_normals).all()


def test_frame_scale_that_overflows_float32_is_a_format_error(tmp_path):
    packed = np.array([[255, 255, 255, 0]] * 3, np.uint8)
    data = write_md2([((3e38, 1, 1), (0, 0, 0), "stand01", packed)], [(0, 0), (63, 0), (0, 63)], [(0, 1, 2, 0, 1, 2)])
    with pytest.raises(animkit.FormatError, match="frame 0 has a non-finite or out-of-range scale"):
        _load_bytes(tmp_path, data)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf"), 2e38])
@pytest.mark.parametrize("field", range(6))
def test_a_frame_scale_or_translate_not_finite_names_its_frame(tmp_path, bad: float, field: int):
    """parse's one reduction over every frame's reach: the first bad frame is named, whichever of the six fields."""
    packed = np.array([[255, 255, 255, 0]] * 3, np.uint8)
    good = ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
    head = [*good[0], *good[1]]
    head[field] = bad if field < 3 or bad != 2e38 else 3.3e38  # a translate alone past half float32's range
    frames = [(*good, "stand01", packed), ((tuple(head[:3]), tuple(head[3:])) + ("stand02", packed)),
              (*good, "stand03", packed)]
    data = write_md2(frames, [(0, 0), (63, 0), (0, 63)], [(0, 1, 2, 0, 1, 2)])
    with pytest.raises(animkit.FormatError, match="frame 1 has a non-finite or out-of-range scale"):
        _load_bytes(tmp_path, data)


@pytest.mark.parametrize("options", [{"fps": float("nan")}, {"fps": 1e-310}, {"clips": [("a", 0, 5)], "fps": float("nan")},
                                     {"clips": [md2.Clip("a", 0, 5, 0, float("nan"), False, 10.0)]}])
def test_non_finite_key_times_are_the_registry_s_error(options):
    """md2 checks its own key times (its format's checks_finite): an fps or a given Clip whose times are not finite
    gives animkit.load's non-finite error, naming the sampler; an infinite fps (all times 0) loads."""
    path = corpus_dir() / "assimp" / "MD2" / "faerie.md2"
    with np.errstate(invalid="ignore", over="ignore"), pytest.raises(animkit.FormatError, match=r"non-finite numbers: "
                                                                     r"animation 0 \('(stand|a)'\) sampler 0 times"):
        animkit.load(path, **options)
    assert animkit.load(path, fps=float("inf")).animations[0].duration == 0.0
    assert animkit.formats()["md2"].checks_finite


def test_compiled_clip_bases_and_frame_names_are_the_python_passes():
    """_native.md2_clip_bases (one C pass; None declines: whitespace, non-ASCII, empty bases) and frame_names through
    _native.latin1_names give what the Python passes give; a wrong argument is a TypeError."""
    import random

    if md2._NATIVE is None:
        pytest.skip("animkit._native not built")
    rng = random.Random(13)
    for alphabet in ("ab0123456789_-xZ", "a01", "019", "ab0123456789 \t\n\x0b\x1c\x85\xa0\xe9_\u0663\x00\x01\x7f~!"):
        for _ in range(4000):
            names = ["".join(rng.choice(alphabet) for _ in range(rng.randint(0, 9))) for _ in range(rng.randint(0, 6))]
            assert md2.clip_bases(names) == md2.clip_bases(names, compiled=False) == [md2.clip_base(n) for n in names]
    assert md2._NATIVE.md2_clip_bases(["run1", 3]) is None and md2._NATIVE.md2_clip_bases([]) == []
    for bad in (None, 3, ("a",), b"ab", {"a": 1}):
        with pytest.raises(TypeError):
            md2._NATIVE.md2_clip_bases(bad)
    np_rng = np.random.default_rng(5)
    for trial in range(2000):
        frames = np_rng.integers(0, 256, size=(int(np_rng.integers(1, 6)), 44), dtype=np.uint8)
        if trial % 2:
            frames[:, 24:40] = np_rng.choice(np.frombuffer(b"ab09\0\0\0", np.uint8), size=(frames.shape[0], 16))
        assert md2.frame_names(frames[:, 24:40], frames) == md2.frame_names(frames[:, 24:40])
