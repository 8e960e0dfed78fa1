"""Non-finite numbers never get past a loader or reach a writer (issue: a .3ds or .glb with NaN positions
loaded, validated and then failed in the JSON writer with no file name).  Every case is a generated file."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import animkit
import tds_writer as w
from animkit.cli import main
from animkit.errors import FormatError, ValidationError
from animkit.scene.validate import nonfinite, validate

validate_module = importlib.import_module("animkit.scene.validate")  # the package re-exports the function


def cube_scene() -> animkit.Scene:
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float32)
    mesh = animkit.Mesh("m", positions=pos, indices=[[0, 1, 2], [0, 2, 3]])
    return animkit.Scene(nodes=[animkit.Node("n", mesh=0)], meshes=[mesh])


def test_validate_names_every_non_finite_array() -> None:
    scene = cube_scene()
    scene.meshes[0].positions[2, 1] = np.nan
    scene.nodes[0].translation = np.array([0.0, np.inf, 0.0])
    scene.animations.append(animkit.Animation("a", [animkit.Sampler([0.0, np.nan], [[0.0, 0, 0], [1, 1, 1]])],
                                              [animkit.Channel(0, 0, "translation")]))
    found = list(nonfinite(scene))
    assert found == ["node 0 ('n') translation: 1 non-finite values (first at row 1)",
                     "mesh 0 ('m') positions: 1 non-finite values (first at row 2)",
                     "animation 0 ('a') sampler 0 times: 1 non-finite values (first at row 1)"]
    with pytest.raises(ValidationError, match="positions: 1 non-finite"):
        validate(scene)


def test_writers_refuse_non_finite_scenes(tmp_path) -> None:
    pytest.importorskip("pygltflib")
    scene = cube_scene()
    scene.meshes[0].positions[1, 0] = np.inf
    out = tmp_path / "bad.glb"
    with pytest.raises(ValidationError, match=r"bad\.glb: not written: mesh 0 \('m'\) positions"):
        animkit.save(scene, out)
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def test_a_3ds_with_nan_vertices_is_a_format_error_naming_the_file(tmp_path, capsys) -> None:
    verts = [[0, 0, 0], [1, 0, 0], [0, float("nan"), 0]]
    path = tmp_path / "nan.3ds"
    path.write_bytes(w.file([w.tri_object("tri", verts, [[0, 1, 2]])]))
    with pytest.raises(FormatError, match=r"nan\.3ds, byte \d+: vertex list: record 2 holds a non-finite number") as info:
        animkit.load(path)
    assert path.read_bytes()[info.value.offset:info.value.offset + 12] == np.array(verts[2], "<f4").tobytes()
    assert main(["convert", str(path), str(tmp_path / "out.glb")]) == 2
    err = capsys.readouterr().err
    assert "nan.3ds" in err and "non-finite" in err and len(err.strip().splitlines()) == 1
    assert not any(p.name.startswith("out.glb") for p in tmp_path.iterdir())


def test_a_glb_with_infinite_positions_is_a_format_error(tmp_path) -> None:
    pytest.importorskip("pygltflib")
    scene = cube_scene()
    good = tmp_path / "good.glb"
    animkit.save(scene, good)
    data = bytearray(good.read_bytes())
    vertex = np.array([1, 0, 0], "<f4").tobytes()
    at = bytes(data).index(vertex)  # the second vertex in the binary chunk
    data[at:at + 4] = np.array([np.inf], "<f4").tobytes()
    bad = tmp_path / "inf.glb"
    bad.write_bytes(bytes(data))
    with pytest.raises(FormatError, match=r"inf\.glb: .*positions: 1 non-finite"):
        animkit.load(bad)
    # the registry leaves the check to the reader (checks_finite): the reader alone refuses the file
    from animkit.io import gltf

    assert gltf.FORMAT.checks_finite
    with pytest.raises(FormatError, match=r"inf\.glb: .*positions: 1 non-finite"):
        gltf.load(bad)


@pytest.mark.parametrize("value", ["inf", "nan", "-inf", "1e999"])
def test_bvh_channels_and_offsets_must_be_finite(tmp_path, value: str) -> None:
    for text in (f"HIERARCHY\nROOT Hips\n{{\n OFFSET 0 0 0\n CHANNELS {value} Xposition\n}}\nMOTION\nFrames: 1\n"
                 "Frame Time: 0.033\n0\n",
                 f"HIERARCHY\nROOT Hips\n{{\n OFFSET 0 {value} 0\n CHANNELS 1 Xposition\n}}\nMOTION\nFrames: 1\n"
                 "Frame Time: 0.033\n0\n"):
        path = tmp_path / "bad.bvh"
        path.write_text(text)
        with pytest.raises(FormatError, match="not a finite number") as info:
            animkit.load(path)
        assert "bad.bvh" in str(info.value) and "line" in str(info.value)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_cli_times_must_be_finite(tmp_path, capsys, value: str) -> None:
    for argv in (["sample", "--demo", f"--time={value}", "-o", str(tmp_path / "p.npz")],
                 ["render", "--demo", f"--time={value}", "-o", str(tmp_path / "p.png")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert f"'{value}' is not a finite number" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_a_time_outside_the_clip_says_once_that_it_was_clamped(tmp_path, capsys) -> None:
    out = tmp_path / "p.npz"
    assert main(["sample", "--demo", "--animation", "walk", "--time", "99", "-o", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--time 99 s is outside the clip 'walk'" in err[0] and "clamped, the last key" in err[0]
    assert main(["sample", "--demo", "--animation", "walk", "--time", "0.5", "-o", str(out), "--force"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.skipif(validate_module._native is None, reason="animkit._native is not built")
def test_compiled_all_finite_agrees_with_numpy_on_every_place_and_kind() -> None:
    """_native.all_finite (every array of the scene in one call) against the NumPy path: a NaN or an infinity in
    each array a scene has (node, mesh, sampler; float32 and float64; small and large), integer arrays, and the
    arrays it leaves to NumPy (float16, a strided view) that NumPy then judges."""
    def scenes():
        yield cube_scene()
        for where in ("translation", "positions", "times", "values", "big"):
            for bad in (np.nan, np.inf, -np.inf):
                scene = cube_scene()
                big = np.zeros((5000, 3), np.float32)
                scene.animations.append(animkit.Animation("a", [animkit.Sampler(np.arange(5000.0), big)],
                                                          [animkit.Channel(0, 0, "translation")]))
                smp = scene.animations[0].samplers[0]
                target = {"translation": scene.nodes[0].translation, "positions": scene.meshes[0].positions,
                          "times": smp.times, "values": smp.values[:3], "big": smp.values}[where]
                target.reshape(-1)[-1] = bad
                yield scene
        half = cube_scene()
        half.meshes[0].colors = np.full((4, 4), np.inf, np.float16)  # not a float width the C path reads
        yield half
        strided = cube_scene()
        strided.nodes[0].scale = np.array([1.0, 9.0, 1.0, 9.0, np.nan, 9.0])[::2]
        yield strided
    verdicts = [(validate_module.all_finite(s, compiled=True), validate_module.all_finite(s, compiled=False))
                for s in scenes()]
    assert all(a == b for a, b in verdicts)
    assert [a for a, _ in verdicts].count(True) == 1 and len(verdicts) == 18


def test_line_at_counts_the_newlines_before_an_offset_in_str_and_bytes() -> None:
    """numtext.line_at, the one offset-to-line count of the error paths (registry, .x, BVH)."""
    from animkit.io.numtext import line_at

    text = "a\nbb\n\nccc"
    for offset, line in ((0, 1), (1, 1), (2, 2), (5, 3), (6, 4), (9, 4), (100, 4), (-5, 1)):
        assert line_at(text, offset) == line
        assert line_at(text.encode(), offset) == line
        assert line_at(bytearray(text.encode()), offset) == line
