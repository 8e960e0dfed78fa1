"""The md3 format checks NaN and infinity itself (``md3.checked_finite``, ``Format.checks_finite``): on the
arrays that can hold them (node rotations, sampler times and values), with the error ``animkit.load``'s own
check gives (``validate.nonfinite`` names the array)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import animkit
from animkit.io.quake import md3
from animkit.io.registry import nonfinite_error
from animkit.scene.validate import nonfinite
from helpers import corpus_dir

UPPER = "openarena/models/players/gargoyle/upper_2.md3"


def _file(rel: str):
    path = corpus_dir() / rel
    if not path.is_file():
        pytest.skip(f"{rel} is not in the corpus")
    return path


def test_a_rate_that_makes_key_times_nan_is_the_error_animkit_load_gave():
    path = _file(UPPER)
    with pytest.warns(RuntimeWarning), pytest.raises(animkit.FormatError) as info:  # 0 * inf in the key times
        animkit.load(path, fps=1e-310)
    assert str(info.value) == (f"{path}: non-finite numbers: animation 0 ('frames') sampler 0 times: "
                               "181 non-finite values (first at row 0)")


@pytest.mark.parametrize(("where", "named"), [("tag node rotation", "rotation"), ("tag translation keys", "sampler 3 values"),
                                              ("tag rotation keys", "sampler 4 values"), ("weights times", "sampler 0 times")])
def test_a_nan_where_one_can_arise_is_named_as_nonfinite_names_it(where: str, named: str):
    path = _file(UPPER)
    scene = md3.to_scene(md3.read(path), path)
    assert md3.checked_finite(scene, path) is scene
    samplers = scene.animations[0].samplers  # weights, then translation and rotation per tag
    target = {"tag node rotation": scene.nodes[-1].rotation, "tag translation keys": samplers[3].values,
              "tag rotation keys": samplers[4].values, "weights times": samplers[0].times}[where]
    target.reshape(-1)[-1] = math.nan
    expected = nonfinite_error(f"non-finite numbers: {next(nonfinite(scene))}", path)
    with pytest.raises(animkit.FormatError) as info:
        md3.checked_finite(scene, path)
    assert str(info.value) == str(expected) and f"{named}: 1 non-finite values" in str(info.value)


def test_what_it_skips_is_finite_on_every_corpus_md3():
    files = sorted(corpus_dir().rglob("*.md3"))
    if not files:
        pytest.skip("no .md3 in the corpus")
    for path in files:
        scene = animkit.load(path)
        assert next(nonfinite(scene), None) is None, path
        for mesh in scene.meshes:  # finite by construction (int16 / 64, the table) or checked (uvs)
            assert all(np.isfinite(a).all() for a in (mesh.positions, mesh.normals, mesh.uvs)), path
