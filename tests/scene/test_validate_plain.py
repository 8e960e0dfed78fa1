"""validate's all-at-once pre-check of an animation (``_plainly_fine``) skips only animations in which the
checks one by one find nothing: every defect ``_check_animations`` names is still named, with the same
message, in the same order, as with the pre-check off."""

from __future__ import annotations

import importlib
from collections.abc import Callable

import numpy as np
import pytest

import animkit
from animkit import Animation, Channel, Mesh, Node, Sampler, Scene

validate = importlib.import_module("animkit.scene.validate")  # the module (animkit.scene exports the function)


def _scene() -> Scene:
    """Three nodes (the last with a mesh of two morph targets), TRS tracks of every kind, a one-hot weights track."""
    mesh = Mesh("m", positions=np.zeros((3, 3)), indices=[[0, 1, 2]])
    mesh.set_morph_targets(np.ones((2, 3, 3), np.float32), None, None)
    t = [0.0, 0.5, 1.0]
    unit = np.tile(np.float32([0, 0, 0, 1]), (3, 1))
    samplers = [Sampler(t, unit), Sampler(t, np.zeros((3, 3)), "STEP"),
                Sampler(t, np.ones((3, 3)), "CUBICSPLINE", np.zeros((3, 3)), np.zeros((3, 3))),
                Sampler.one_hot(t, [0, 1, 0], 2, "STEP"), Sampler(t, unit, "CUBICSPLINE", unit * 0, unit * 0)]
    channels = [Channel(0, 1, "rotation"), Channel(1, 0, "translation"), Channel(2, 1, "scale"),
                Channel(3, 2, "weights"), Channel(4, 0, "rotation")]
    plain = Animation("plain", [Sampler(t, np.zeros((3, 3)))], [Channel(0, 2, "translation")])
    return Scene([Node("a"), Node("b", parent=0), Node("c", parent=1, mesh=0)], [mesh],
                 animations=[plain, Animation("all", samplers, channels)])


def _set(attr: str, value: object, s: int = 0, a: int = 1) -> Callable[[Scene], None]:
    return lambda scene: setattr(scene.animations[a].samplers[s], attr, value)


def _chan(attr: str, value: object, c: int = 0, a: int = 1) -> Callable[[Scene], None]:
    return lambda scene: setattr(scene.animations[a].channels[c], attr, value)


DEFECTS: dict[str, Callable[[Scene], None]] = {
    "unknown interpolation": _set("interpolation", "BEZIER"),
    "no keys": lambda s: s.animations[1].samplers.__setitem__(1, Sampler([], np.zeros((0, 3)))),
    "times not increasing": _set("times", np.array([0.0, 1.0, 1.0])),
    "one-hot frames out of range": _set("frames", np.array([0, 5, 0], np.int32), 3),
    "one-hot frames per key": _set("frames", np.array([0, 1], np.int32), 3),
    "one-hot cubic": _set("interpolation", "CUBICSPLINE", 3),
    "cubic without tangents": _set("in_tangents", None, 2),
    "tcb without parameters": _set("interpolation", "TCB", 2),
    "sampler out of range": _chan("sampler", 9),
    "node out of range": _chan("node", 3),
    "negative node": _chan("node", -1, 0, 0),
    "unknown path": _chan("path", "color"),
    "one-hot drives TRS": _chan("sampler", 3, 1),
    "wrong width": _chan("sampler", 1, 0),
    "rotation not unit": _set("values", np.tile(np.float32([0, 0, 0, 2]), (3, 1))),
    "weights on a node without a mesh": _chan("node", 1, 3),
    "weights of the wrong width": _set("num_targets", 3, 3),
    "weights channel through a TRS sampler": _chan("sampler", 1, 3),
    "numpy int sampler index": _chan("sampler", np.int64(1), 1),  # no defect: the checks one by one pass it
}


def _findings(scene: Scene, pre_check: bool, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    with monkeypatch.context() as m:
        if not pre_check:
            m.setattr(validate, "_plainly_fine", lambda anim, n: False)
        return animkit.validate(scene, raise_errors=False)


def test_the_clean_scene_is_plainly_fine(monkeypatch: pytest.MonkeyPatch) -> None:
    scene = _scene()
    assert _findings(scene, True, monkeypatch) == _findings(scene, False, monkeypatch) == []
    assert validate._plainly_fine(scene.animations[0], 3)
    assert not validate._plainly_fine(scene.animations[1], 3)  # a one-hot sampler: checked one by one


@pytest.mark.parametrize("defect", sorted(DEFECTS))
def test_every_defect_is_still_found(monkeypatch: pytest.MonkeyPatch, defect: str) -> None:
    scene = _scene()
    scene.animations[1].samplers.pop(3)  # no one-hot sampler: the pre-check would pass the clean scene ...
    scene.animations[1].channels.pop(3)
    scene.animations[1].channels[3].sampler = 3
    assert validate._plainly_fine(scene.animations[1], 3)  # ... so each defect below is the pre-check's to see
    scene = _scene() if "one-hot" in defect or "weights" in defect else scene
    DEFECTS[defect](scene)
    found = _findings(scene, True, monkeypatch)
    assert found == _findings(scene, False, monkeypatch)
    assert bool(found) is (defect != "numpy int sampler index")


def test_row_sums_are_numpys_casting_sums_bit_for_bit() -> None:
    """``row_sums`` (column additions for fewer than 8 influences) against ``w.sum(axis=1, dtype=np.float64)``:
    float32 and float64 weights of every width 1..11, tiny and huge values, negative zeros, NaN, strided."""
    rng = np.random.default_rng(5)
    for trial in range(2000):
        k, v = int(rng.integers(1, 12)), int(rng.integers(0, 30))
        w = (rng.random((v, k)) * rng.choice([1e-8, 1.0, 1e8], size=(v, k))).astype([np.float32, np.float64][trial % 2])
        if trial % 7 == 0 and v:
            w[0] = -0.0
        if trial % 11 == 0 and v:
            w[-1, 0] = np.nan
        if trial % 13 == 0:
            w = w[:, ::-1]
        got, want = validate.row_sums(w), w.sum(axis=1, dtype=np.float64)
        assert got.dtype == want.dtype and got.shape == want.shape and got.tobytes() == want.tobytes()
