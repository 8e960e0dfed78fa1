"""FBX features past the first layer of a 7.x stack: 6.x ``Takes`` (ASCII and binary), animation layers
blended by BlendMode / Weight / accumulation modes, and in-between blend shapes.  Every expected number is
worked out by hand in the test (files from tests/fbx_writer.py)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import animkit
import fbx_writer as fw
from animkit.errors import FormatError
from animkit.io.fbx import from_bytes

TICKS = 46186158000
C = fw.Char


def load(data: bytes, **options) -> animkit.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return from_bytes(data, "model.fbx", **options)


def pose_at(scene: animkit.Scene, t: float, name: str = "Tri") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = animkit.evaluate(scene, 0, t).pose
    i = scene.node_index(name)
    return p.translation[i], p.rotation[i], p.scale[i]


# -- 6.x Takes ------------------------------------------------------------------------------------------------


def _axis(name: str, default: float, keys: list, key_ver: int = 4005, count: int | None = None) -> tuple:
    n = sum(1 for k in keys if isinstance(k, C) and k in "LCU") if count is None else count
    return ("Channel", [name], [fw.field("Default", default), fw.field("KeyVer", key_ver), fw.field("KeyCount", n),
                                ("Key", list(keys), [])])


def _take61(t_axes: list[tuple], r_axes: list[tuple] = (), local: tuple[int, int] = (0, TICKS)) -> list[tuple]:
    """A 6.1 document: Model "Tri" at (1, 2, 3) under the scene root, and one Take "Walk" animating it."""
    model = ("Model", ["Tri\x00\x01Model", "Null"], [
        fw.field("Version", 232),
        ("Properties60", [], [("Property", ["Lcl Translation", "Lcl Translation", "A+", 1.0, 2.0, 3.0], [])])])
    channels = [("Channel", ["T"], [*t_axes, fw.field("LayerType", 1)])]
    if r_axes:
        channels.append(("Channel", ["R"], [*r_axes, fw.field("LayerType", 2)]))
    take = ("Take", ["Walk"], [fw.field("FileName", "Walk.tak"), fw.field("LocalTime", fw.L(local[0]), fw.L(local[1])),
                               ("Model", ["Tri\x00\x01Model"], [fw.field("Version", 1.1),
                                                                ("Channel", ["Transform"], channels)])])
    return [("FBXHeaderExtension", [], [fw.field("FBXHeaderVersion", 1003), fw.field("FBXVersion", 6100)]),
            ("Objects", [], [model]),
            ("Connections", [], [("Connect", ["OO", "Tri\x00\x01Model", "Scene\x00\x01Model"], [])]),
            ("Takes", [], [fw.field("Current", "Walk"), take])]


def _encodings(nodes: list[tuple]) -> list[bytes]:
    return [fw.ascii(nodes, 6100), fw.binary(nodes, 6100)]


H = TICKS // 2  # half a second in ticks

KEYS_X = [fw.L(0), 1.0, C("L"), fw.L(H), 5.0, C("C"), C("n"), fw.L(TICKS), 3.0, C("L")]
KEYS_Y = [fw.L(0), 0.0, C("U"), C("s"), 0.0, 0.0, C("n"), fw.L(TICKS), 1.0, C("U"), C("s"), 0.0, 0.0, C("n")]
KEYS_Z = [fw.L(0), 7.0, C("C"), C("s"), fw.L(H), 9.0, C("L")]


@pytest.mark.parametrize("encoding", [0, 1], ids=["ascii", "binary"])
def test_take_keys_linear_constant_and_cubic(encoding: int) -> None:
    """X: linear 1 -> 5 over 0.5 s, then C,n (holds the next key, 3); Y: U,s with slopes 0 (smoothstep 0 -> 1);
    Z: C,s holds 7 until 0.5 s, then 9; R.Z linear 90 -> 180 degrees."""
    nodes = _take61([_axis("X", 1.0, KEYS_X), _axis("Y", 2.0, KEYS_Y), _axis("Z", 3.0, KEYS_Z)],
                    [_axis("Z", 90.0, [fw.L(0), 90.0, C("L"), fw.L(TICKS), 180.0, C("L")])])
    scene = load(_encodings(nodes)[encoding])
    (anim,) = scene.animations
    assert anim.name == "Walk" and {c.path for c in anim.channels} == {"translation", "rotation"}
    info = scene.extras["info"]["fbx"]
    assert info["version"] == 6100 and info["objects"] == 1
    for t, x, z in ((0.0, 1.0, 7.0), (0.25, 3.0, 7.0), (0.4999, 1.0 + 8.0 * 0.4999, 7.0), (0.6, 3.0, 9.0),
                    (1.0, 3.0, 9.0)):
        u = t
        tr, rot, _ = pose_at(scene, t)
        np.testing.assert_allclose(tr, [x, 3 * u * u - 2 * u ** 3, z], atol=2e-5)
        half = np.radians(90.0 + 90.0 * t) / 2
        np.testing.assert_allclose(np.abs(rot), [0, 0, np.sin(half), np.cos(half)], atol=2e-5)


def test_take_explicit_slopes_and_automatic_tangents() -> None:
    """U,s slopes 2 and -2 (value per second) over one second: Hermite 2u - 2u^2 ... ; U,a keys (0,0) (1,1) (2,3):
    the middle key's slope is (3 - 0) / 2 = 1.5 (within the clamp: 1 / (1/3) and 2 / (1/3)), the first key's 0."""
    keys_x = [fw.L(0), 0.0, C("U"), C("s"), 2.0, -2.0, C("n"), fw.L(TICKS), 0.0, C("L")]
    keys_y = [fw.L(0), 0.0, C("U"), C("a"), C("n"), fw.L(TICKS), 1.0, C("U"), C("a"), C("n"),
              fw.L(2 * TICKS), 3.0, C("L")]
    keys_z = [fw.L(0), 0.0, C("U"), C("a"), C("n"), fw.L(TICKS), 1.0, C("U"), C("a"), C("n"),
              fw.L(2 * TICKS), 0.0, C("U"), C("a"), C("n")]  # an extremum: clamped flat
    nodes = _take61([_axis("X", 0.0, keys_x), _axis("Y", 0.0, keys_y), _axis("Z", 0.0, keys_z)],
                    local=(0, 2 * TICKS))
    for data in _encodings(nodes):
        scene = load(data, tolerance=1e-7)
        for u in (0.25, 0.5, 0.75):
            h00, h10, h01, h11 = 2 * u ** 3 - 3 * u * u + 1, u ** 3 - 2 * u * u + u, 3 * u * u - 2 * u ** 3, u ** 3 - u * u
            tr, _, _ = pose_at(scene, u)
            assert tr[0] == pytest.approx(h10 * 2.0 + h11 * -2.0, abs=1e-5)
            assert tr[1] == pytest.approx(h01 * 1.0 + h11 * 1.5, abs=1e-5)  # m0 = 0, m1 = 1.5 * 1 s
            assert tr[2] == pytest.approx(h01 * 1.0, abs=1e-5)  # both slopes 0
            tr2, _, _ = pose_at(scene, 1.0 + u)
            assert tr2[1] == pytest.approx(h00 * 1.0 + h10 * 1.5 + h01 * 3.0, abs=1e-5)  # into a linear key: m1 0
            assert tr2[2] == pytest.approx(h00 * 1.0, abs=1e-5)


def test_take_local_time_window_and_old_key_versions() -> None:
    """LocalTime 0.5 s .. 1 s: keys outside are cut and the start moved to 0; KeyVer 4003 constants have no letter."""
    keys = [fw.L(0), 0.0, C("L"), fw.L(TICKS), 10.0, C("C"), fw.L(2 * TICKS), 4.0, C("L")]
    scene = load(fw.ascii(_take61([_axis("X", 0.0, keys, key_ver=4003)], local=(H, 2 * TICKS)), 6100))
    anim = scene.animations[0]
    assert anim.extras["fbx_start_seconds"] == pytest.approx(0.5)
    assert pose_at(scene, 0.0)[0][0] == pytest.approx(5.0, abs=1e-5)
    assert pose_at(scene, 0.75)[0][0] == pytest.approx(10.0, abs=1e-5)  # 1.25 s: held at 10
    assert anim.duration == pytest.approx(1.5, abs=1e-6)


@pytest.mark.parametrize("keys, match", [
    ([fw.L(0), 0.0, C("L"), fw.L(TICKS), 1.0, C("L")], "KeyCount 3"),
    ([fw.L(0), 0.0, C("U"), C("z"), fw.L(TICKS), 1.0, C("L")], "slope mode"),
    ([fw.L(0), 0.0, C("U"), C("s"), 1.0, C("n"), fw.L(TICKS), 1.0, C("L")], "does not fit"),
    ([fw.L(0), 0.0, C("C"), fw.L(TICKS), 1.0, C("L")], "constant key"),
    ([0.5, fw.L(0), 0.0, C("L")], "does not start"),
])
def test_take_key_lists_that_do_not_decode_are_format_errors(keys: list, match: str) -> None:
    count = 3 if match == "KeyCount 3" else None
    for encoding, data in enumerate(_encodings(_take61([_axis("X", 0.0, keys, count=count)]))):
        with pytest.raises(FormatError, match=match) as err:
            load(data)
        assert (err.value.offset if encoding else err.value.line) is not None


def test_7x_takes_section_is_not_read_as_animation() -> None:
    """7.x files keep a Takes section of names and times only; their stacks are the AnimationStack objects."""
    nodes = fw.scene([fw.obj("Model", 10, "Box", "Null")], [(10, 0)])
    nodes.append(("Takes", [], [("Take", ["Take 001"], [fw.field("LocalTime", fw.L(0), fw.L(TICKS))])]))
    assert load(fw.binary(nodes)).animations == []
