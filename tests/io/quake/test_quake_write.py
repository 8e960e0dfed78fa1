"""MD2 / MD3 writers: any animated model baked into valid Quake files.

Round trips through animkit's own readers reproduce the bake within the
quantisation step (MD2: half of each frame's box / 255 per axis; MD3: 1/128
unit), normals come back as the nearest table entry (MD2) or within half a
lat/long step (MD3), clips come back by their frame names, tags by name and
place; assimp (``assimp info``, when installed) loads the files with the
vertex and triangle counts written; the formats' limits fail clearly.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.errors import FormatLimitError
from animkit.io.quake import md2, md2_write, md3, md3_write
from animkit.io.quake.bake import TO_QUAKE, bake_quake, clip_stem, frame_names
from animkit.io.quake.normals import ANORMS
from animkit.ops.bake import frame_times, sample_instances
from helpers import corpus_dir


def load_quiet(path: Path) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return animkit.load(path)


def assimp_meshes(path: Path) -> list[tuple[int, int]] | None:
    """(vertices, faces) per mesh as ``assimp info FILE -r`` (no post-processing) prints them."""
    if shutil.which("assimp") is None:
        return None
    out = subprocess.run(["assimp", "info", str(path), "-r"], capture_output=True, text=True, timeout=120).stdout
    return [(int(v), int(f)) for v, f in re.findall(r"^\s+\d+ \(.*\): \[(\d+) / \d+ / (\d+) \|", out, re.M)]


def test_frame_names_come_back_as_the_clips():
    taken: set[str] = set()
    assert [clip_stem(n, taken) for n in ("Take 001", "walk", "walk", "3ds max")] == ["Take", "walk", "walk_b", "3ds_max"]
    names = frame_names("run", 6) + frame_names("death", 120)
    assert names[:2] == ["run01", "run02"] and names[6:8] == ["death0001", "death0002"]
    assert [c.name for c in md2.group_clips(names)] == ["run", "death"]
    assert [c.count for c in md2.group_clips(names)] == [6, 120]


@pytest.fixture(scope="module")
def cylinder() -> animkit.Scene:
    return load_quiet(corpus_dir() / "assimp" / "X" / "anim_test.x")  # skinned, 1720 vertices, one 1 s clip


def test_md2_round_trip_is_within_half_a_step(cylinder: animkit.Scene, tmp_path: Path):
    out = tmp_path / "cyl.md2"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        baked = md2_write.save(cylinder, out, fps=10)
    parsed = md2.parse(out.read_bytes())
    hdr = parsed.header
    assert (hdr["num_xyz"], hdr["num_tris"], hdr["num_frames"]) == (1720, 840, 11)
    assert hdr["framesize"] == 40 + 4 * 1720 and hdr["ofs_end"] == out.stat().st_size
    assert hdr["num_glcmds"] == 10 * 840 + 1 and hdr["ofs_glcmds"] > hdr["ofs_frames"]
    assert parsed.names[:3] == ["cylinder_te01", "cylinder_te02", "cylinder_te03"]
    got, want = parsed.positions().astype(np.float64), baked.surfaces[0].positions
    step = parsed.scale.astype(np.float64)[:, None, :]
    assert np.all(np.abs(got - want) <= step / 2 + 1e-5 * np.abs(want).max())
    assert float(step.max()) < 0.1  # the cylinder is about 20 units long: 255 steps per frame and axis
    # normals: the nearest of the 162 (largest dot product), never more than the table's spacing away
    table = parsed.normals()[0].astype(np.float64)
    ours = baked.surfaces[0].normals[0]
    np.testing.assert_array_equal(parsed.packed[0, :, 3], np.argmax(ours @ ANORMS.T, axis=1))
    assert np.degrees(np.arccos(np.clip(np.sum(table * ours, 1), -1, 1))).max() < 12.0


def test_md2_loads_back_as_the_baked_clip_in_the_scene(cylinder: animkit.Scene, tmp_path: Path):
    out = tmp_path / "cyl.md2"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        animkit.save(cylinder, out, fps=10)
        back = animkit.load(out)
        times = frame_times(0.0, cylinder.animations[0].duration, 10)
        ours = sample_instances(cylinder, cylinder.animations[0], times)[0]
    assert [a.name for a in back.animations] == ["cylinder_te"]
    assert back.meshes[0].num_triangles == 840
    step = float(np.abs(md2.parse(out.read_bytes()).scale).max())
    for k in (0, 5, 10):  # the loaded clip at the frame times, in the Scene's +Y up world, against the bake
        frame = animkit.evaluate(back, back.animations[0], float(k) / 10).meshes[0].positions
        source = back.meshes[0].extras["source_vertex"]
        assert np.abs(frame - ours.positions[k][source]).max() <= step / 2 + 1e-4


def test_md2_to_md2_keeps_the_clips_and_frames(tmp_path: Path):
    src = corpus_dir() / "assimp" / "MD2" / "sydney.md2"
    scene = load_quiet(src)
    out = tmp_path / "sydney.md2"
    animkit.save(scene, out)  # 10 fps, Quake 2's rate: one baked frame per stored frame, clips in file order
    back = load_quiet(out)
    assert [a.name for a in back.animations] == [a.name for a in scene.animations]
    assert [a.duration for a in back.animations] == pytest.approx([a.duration for a in scene.animations])
    before, after = scene.meshes[0], back.meshes[0]
    assert after.num_morph_targets == before.num_morph_targets == 198
    assert after.num_vertices == before.num_vertices == 482  # one xyz and one st per render vertex, same order
    step = md2.parse(out.read_bytes()).scale.astype(np.float64)[:, None, :]
    want = before.positions[None] + before.morph_targets
    got = after.positions[None] + after.morph_targets
    assert np.all(np.abs(got - want) <= step / 2 + 1e-4)
    np.testing.assert_array_equal(after.indices, before.indices)  # clockwise in the file both times


def test_md2_limits_fail_clearly(cylinder: animkit.Scene, tmp_path: Path):
    bcn = load_quiet(corpus_dir() / "assimp" / "X" / "BCN_Epileptic.X")
    with pytest.raises(FormatLimitError, match="at most 2048 vertices .* has 3014"):
        md2_write.save(bcn, tmp_path / "bcn.md2")
    with pytest.raises(FormatLimitError, match="at most 512 frames .* has 601"):
        md2_write.save(cylinder, tmp_path / "fast.md2", fps=600)
    assert not list(tmp_path.iterdir())  # nothing written, no temporary file left


def test_md3_round_trip_is_within_half_a_step(tmp_path: Path):
    bcn = load_quiet(corpus_dir() / "assimp" / "X" / "BCN_Epileptic.X")
    out = tmp_path / "bcn.md3"
    with pytest.warns(UserWarning, match="ioq3's renderer refuses"):  # mesh_Head: 1196 vertices
        baked = md3_write.save(bcn, out, fps=15)
    parsed = md3.read(out)
    assert parsed.num_frames == 51 and [s.name for s in parsed.surfaces] == ["mesh_Torso", "mesh_Head", "mesh_Legs"]
    for surf, ours in zip(parsed.surfaces, baked.surfaces, strict=True):
        assert np.abs(surf.positions().astype(np.float64) - ours.positions).max() <= 1 / 128 + 1e-6
        dots = np.sum(surf.normals().astype(np.float64) * ours.normals, axis=-1)
        assert np.degrees(np.arccos(np.clip(dots, -1, 1))).max() < 1.3  # half a 1.4 degree step on each angle
    assert parsed.frames["radius"].min() > 0 and np.all(parsed.frames["maxs"] > parsed.frames["mins"])


def test_md3_normals_decode_axis_directions_exactly():
    axes = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0], [0, 0, -1]])
    codes = md3_write.encode_normals(axes)
    surf = md3.MD3Surface("s", [], np.zeros((0, 3), np.int64), np.zeros((6, 2), np.float32),
                          np.zeros((1, 6, 3), np.int16), codes[None])
    np.testing.assert_allclose(surf.normals()[0], axes, atol=1e-6)


def test_md3_tags_follow_the_attachment_node(tmp_path: Path):
    scene = animkit.demo_character()
    out = tmp_path / "demo.md3"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        baked = md3_write.save(scene, out, fps=15, animations=["wave"], tags={"hand_r": "tag_weapon"})
        back = animkit.load(out)
    parsed = md3.read(out)
    assert parsed.tag_names == ["tag_weapon"]
    origins, axes = parsed.tag("tag_weapon")
    times = frame_times(0.0, scene.animation("wave").duration, 15)
    from animkit.anim.pose import PosePlan

    plan = PosePlan(scene, scene.animation("wave"))
    hand = plan.world(plan.sample(times))[:, scene.node_index("hand_r")]
    np.testing.assert_allclose(origins, hand[:, :3, 3] @ TO_QUAKE.T, atol=1e-5)
    np.testing.assert_allclose(np.einsum("fij,fkj->fik", axes, axes), np.broadcast_to(np.eye(3), axes.shape), atol=1e-5)
    # in the loaded Scene the tag node sits where the hand is, at every frame
    tag = next(i for i, n in enumerate(back.nodes) if n.name.endswith("tag_weapon"))
    for k in (0, len(times) // 2, len(times) - 1):
        world = animkit.evaluate(back, back.animations[0], float(k) / 15).node_world[tag]
        np.testing.assert_allclose(world[:3, 3], hand[k, :3, 3], atol=1e-4)
    assert baked.clips == [("wave", 0, len(times))]


def test_md3_limits_fail_clearly(tmp_path: Path):
    scene = animkit.demo_character()
    with pytest.raises(FormatLimitError, match="int16 / 64 holds"), pytest.warns(UserWarning, match="4071 vertices"):
        md3_write.save(scene, tmp_path / "big.md3", scale=1000.0)
    baked = bake_quake(scene, 15, ["walk"])
    baked.tags = {f"tag_{i}": baked.tags.get("x", (np.zeros((baked.num_frames, 3)),
                                                     np.zeros((baked.num_frames, 3, 3)))) for i in range(17)}
    with pytest.raises(FormatLimitError, match="at most 16 tags"):
        md3_write.encode(baked)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("name", ["cyl.md2", "bcn.md3"])
def test_assimp_loads_the_written_files_with_their_counts(tmp_path: Path, name: str):
    src = corpus_dir() / "assimp" / "X" / ("anim_test.x" if name.endswith("md2") else "BCN_Epileptic.X")
    writer = md2_write if name.endswith("md2") else md3_write
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        baked = writer.save(load_quiet(src), tmp_path / name)
    meshes = assimp_meshes(tmp_path / name)
    if meshes is None:
        pytest.skip("the assimp command is not installed (Debian: assimp-utils)")
    triangles = [s.triangles.shape[0] for s in baked.surfaces]
    if name.endswith("md2"):
        triangles = [sum(triangles)]
    # assimp's Quake readers give every triangle its own three vertices (MD3 surfaces come in reverse order)
    assert sorted(meshes) == sorted((3 * t, t) for t in triangles)


def test_convert_command_bakes_to_quake_files(tmp_path: Path, capsys: pytest.CaptureFixture):
    from animkit.cli import main

    src = corpus_dir() / "openarena" / "models" / "weapons2" / "shotgun" / "shotgun.md3"
    out = tmp_path / "gun.md3"
    assert main(["convert", str(src), str(out)]) == 0
    text = capsys.readouterr().out
    assert "1 frames at 15 fps, 667 vertices, 591 triangles in 2 surface(s)" in text
    assert "tags tag_flash.001, tag_weapon.001, tag_weapon, tag_flash" in text
    a, b = md3.read(src), md3.read(out)
    for tag in a.tag_names:
        np.testing.assert_allclose(b.tag(tag)[0], a.tag(tag)[0], atol=1e-5)
        np.testing.assert_allclose(b.tag(tag)[1], a.tag(tag)[1], atol=1e-5)
    assert main(["convert", str(src), str(out)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert main(["convert", str(src), str(tmp_path / "gun.md2"), "--tag", "a=b"]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gun.md3"]
