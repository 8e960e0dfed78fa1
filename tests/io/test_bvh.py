"""BVH reader: the minimal file by hand, the corpus against Assimp's poses, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

import animkit
from animkit import FormatError
from animkit.scene.transforms import quat_from_axis_angle
from helpers import assert_quat_close, corpus_dir, fuzz_examples, load_direct

MINIMAL = """HIERARCHY
ROOT Hips
{
\tOFFSET 0.0 0.0 0.0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Spine
\t{
\t\tOFFSET 0.0 10.0 0.0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0.0 5.0 0.0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.0333333
0.0 35.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0
1.0 35.0 0.0 0.0 90.0 0.0 45.0 0.0 0.0
"""


@pytest.fixture
def minimal(tmp_path):
    path = tmp_path / "minimal.bvh"
    path.write_text(MINIMAL)
    return path


def test_minimal_file_by_hand(minimal):
    scene = animkit.load(minimal)
    assert [n.name for n in scene.nodes] == ["Hips", "Spine", "EndSite_Spine"]
    assert [n.parent for n in scene.nodes] == [-1, 0, 1]
    anim = scene.animations[0]
    assert anim.name == "Motion" and anim.duration == pytest.approx(0.0333333)
    frame = animkit.evaluate(scene, "Motion", 0.0333333)
    np.testing.assert_allclose(frame.node_world[0, :3, 3], [1, 35, 0], atol=1e-9)
    pose = frame.pose
    assert_quat_close(pose.rotation[0], quat_from_axis_angle([1, 0, 0], np.pi / 2))
    assert_quat_close(pose.rotation[1], quat_from_axis_angle([0, 0, 1], np.pi / 4))
    # the spine sits 10 up the hips' rotated Y axis (+90 about X turns +Y into +Z)
    np.testing.assert_allclose(frame.node_world[1, :3, 3], [1, 35, 10], atol=1e-9)
    # halfway: slerp of the hips' rotation, lerp of its position
    half = animkit.evaluate(scene, "Motion", 0.0333333 / 2)
    np.testing.assert_allclose(half.node_world[0, :3, 3], [0.5, 35, 0], atol=1e-9)
    assert_quat_close(half.pose.rotation[0], quat_from_axis_angle([1, 0, 0], np.pi / 4))


def test_channel_order_is_respected(tmp_path):
    text = MINIMAL.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Xrotation Zrotation Yrotation")
    text = text.replace("1.0 35.0 0.0 0.0 90.0 0.0 45.0 0.0 0.0", "1.0 35.0 0.0 0.0 0.0 0.0 90.0 90.0 0.0")
    path = tmp_path / "order.bvh"
    path.write_text(text)
    rot = animkit.evaluate(animkit.load(path), 0, 0.0333333).pose.rotation[1]
    expected = animkit.scene.transforms.quat_mul(quat_from_axis_angle([1, 0, 0], np.pi / 2),
                                                 quat_from_axis_angle([0, 0, 1], np.pi / 2))
    assert_quat_close(rot, expected)


@pytest.mark.parametrize("name", ["01_01.bvh", "Boxing_Toes.bvh"])
def test_corpus_counts_match_assimp(name):
    root = corpus_dir()
    scene = animkit.load(root / "assimp" / "BVH" / name)
    oracle = json.loads((root / "oracle" / "assimp" / "BVH" / f"{name}.json").read_text())
    assert [n.name for n in scene.nodes] == [n["name"] for n in oracle["nodes"]]
    ours = {scene.nodes[c.node].name: s.num_keys for c, s in
            ((c, scene.animations[0].samplers[c.sampler]) for c in scene.animations[0].channels) if c.path == "rotation"}
    theirs = {c["node"]: c["rotation"]["count"] for c in oracle["animations"][0]["channels"]}
    assert ours == theirs
    tps = oracle["animations"][0]["ticks_per_second"]
    assert scene.animations[0].duration == pytest.approx(oracle["animations"][0]["duration"] / tps, rel=1e-5)


def test_corpus_poses_match_assimp():
    root = corpus_dir()
    scene = animkit.load(root / "assimp" / "BVH" / "01_01.bvh")
    ref = json.loads((root / "oracle" / "poses" / "BVH" / "01_01.bvh.anim0.json").read_text())
    tps = ref["animation"]["ticks_per_second_used"]
    for pose in ref["poses"]:
        frame = animkit.evaluate(scene, "Motion", pose["ticks"] / tps)
        for name, matrix in pose["nodes"].items():
            np.testing.assert_allclose(frame.node_world[scene.node_index(name)], np.reshape(matrix, (4, 4)),
                                       atol=5e-5, err_msg=f"{name} at {pose['ticks']} ticks")


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "empty"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\n", "no MOTION"),
        (MINIMAL.replace("Zrotation Xrotation Yrotation\n\t\tEnd", "Zrotation Xrotation Wiggle\n\t\tEnd"), "unknown channel"),
        (MINIMAL.replace("Frames: 2", "Frames: 3"), "need 27"),
        (MINIMAL.replace("Frames: 2", "Frames: 900000000"), "more numbers than the file holds"),
        (MINIMAL.replace("45.0 0.0 0.0\n", "45.0 0.0 abc\n"), "not a number"),
        (MINIMAL.replace("Frame Time: 0.0333333", "Frame Time: 0"), "out of range"),
        (MINIMAL.replace("OFFSET 0.0 10.0 0.0", "OFFSET 0.0 ten 0.0"), "line 8"),
        (MINIMAL.replace("CHANNELS 6", "CHANNELS 60"), "channel count"),
        (MINIMAL.replace("\t\t}\n\t}\n}\n", "\t\t}\n\t}\n"), "expected"),
    ],
)
def test_bad_input_is_a_format_error(tmp_path, text, reason):
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(FormatError, match=reason) as err:
        load_direct(path, "bvh")
    assert str(path) in str(err.value)


def test_truncation_at_every_byte(tmp_path):
    data = MINIMAL.encode()
    path = tmp_path / "cut.bvh"
    last_value = data.rindex(b" ") + 1  # a cut inside the last number still leaves a number
    for n in range(len(data)):
        path.write_bytes(data[:n])
        try:
            scene = load_direct(path, "bvh")
        except FormatError as exc:
            assert exc.line is not None or exc.offset is not None, n
            continue
        assert n >= last_value, f"a file cut at byte {n} of {len(data)} loaded"
        animkit.validate(scene)
        assert scene.animations[0].samplers[0].num_keys == 2


def test_nesting_10000_deep_does_not_recurse(tmp_path):
    depth = 10_000
    text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
    text += "JOINT j\n{\nOFFSET 0 1 0\n" * depth + "}\n" * depth + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 90\n"
    path = tmp_path / "deep.bvh"
    path.write_text(text)
    scene = animkit.load(path)
    assert len(scene.nodes) == depth + 1 and scene.nodes[-1].parent == depth - 1


def test_fuzz_mutated_corpus_never_crashes(tmp_path):
    data = (corpus_dir() / "assimp" / "BVH" / "01_01.bvh").read_bytes()[:6000]
    rng = np.random.default_rng(7)
    path = tmp_path / "fuzz.bvh"
    for _ in range(fuzz_examples(60)):
        buf = bytearray(data)
        for pos in rng.integers(0, len(buf), size=rng.integers(1, 8)):
            buf[pos] = rng.choice([ord(c) for c in "{} \n0123456789.-abcXYZ"]) if rng.random() < 0.8 else rng.integers(256)
        cut = len(buf) if rng.random() < 0.5 else int(rng.integers(1, len(buf)))
        path.write_bytes(bytes(buf[:cut]))
        try:
            load_direct(path, "bvh")
        except FormatError:
            pass


def test_euler_to_quat_equals_the_product_of_axis_rotations():
    """The one-axis product in euler_to_quat gives, bit for bit, quat_mul of quat_from_axis_angle per axis."""
    from animkit.io.bvh import euler_to_quat
    from animkit.scene.transforms import quat_mul

    rng = np.random.default_rng(7)
    degrees = np.where(rng.random((4000, 3)) < 0.2, rng.choice([0.0, -0.0, 90.0, -180.0], (4000, 3)),
                       rng.uniform(-720.0, 720.0, (4000, 3)))
    axes = {"x": [1.0, 0.0, 0.0], "y": [0.0, 1.0, 0.0], "z": [0.0, 0.0, 1.0]}
    for order in ("zxy", "zyx", "xyz", "yzx", "xxz", "y"):
        want = np.broadcast_to([0.0, 0.0, 0.0, 1.0], (4000, 4))
        for k, axis in enumerate(order):
            want = quat_mul(want, quat_from_axis_angle(np.array(axes[axis]), np.radians(degrees[:, k])))
        got = euler_to_quat(degrees[:, :len(order)], list(order))
        assert np.array_equal(got.view(np.int64), want.view(np.int64)), order


def test_compiled_motion_numbers_equal_the_numpy_path(monkeypatch):
    """Motion read by the compiled .x tokenizer (when built) has the NumPy converter's values, bit for bit."""
    from animkit.io import bvh
    from animkit.io.x import tokens

    if not tokens.COMPILED:
        pytest.skip("animkit.io.x._xtext is not built")
    path = corpus_dir() / "assimp" / "BVH" / "01_01.bvh"
    text = path.read_text("latin-1")
    joints, start = bvh.parse_hierarchy(text, path)
    count = sum(len(j.channels) for j in joints)
    compiled, _ = bvh.parse_motion(text, start, count, path)
    monkeypatch.setattr(tokens, "COMPILED", False)
    reference, _ = bvh.parse_motion(text, start, count, path)
    assert compiled.shape == (2752, count) and np.array_equal(compiled.view(np.int64), reference.view(np.int64))
    for junk in ("1e5", "1,5", "0.1234567890123456"):  # not plain decimals: both take the word-by-word path
        body = "\nFrames: 1\nFrame Time: 0.1\n" + " ".join(["0.5"] * (count - 1) + [junk])
        monkeypatch.setattr(tokens, "COMPILED", True)
        try:
            a = bvh.parse_motion(body, 0, count, path)[0]
        except FormatError as exc:
            a = str(exc)
        monkeypatch.setattr(tokens, "COMPILED", False)
        try:
            b = bvh.parse_motion(body, 0, count, path)[0]
        except FormatError as exc:
            b = str(exc)
        assert type(a) is type(b) and (a == b if isinstance(a, str) else np.array_equal(a, b)), junk
