"""``animkit convert IN OUT``: writes glTF, lists what it could not carry over, never overwrites
without --force, one-line errors with exit status 2, progress on large inputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.cli import main
from animkit.io.gltf.writer import write_gltf
from test_gltf_js import load_corpus, skinned_strip


@pytest.fixture
def source(tmp_path: Path) -> Path:
    path = tmp_path / "strip.glb"
    scene = skinned_strip(6, num_joints=7)
    scene.materials = [animkit.Material("m", textures={"diffuse": "gone.tga", "specular": "s.tga"})]
    scene.meshes[0].material = 0
    write_gltf(scene, path)
    return path


def test_convert_writes_and_lists_losses(tmp_path: Path, source: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out.glb"
    assert main(["convert", str(source), str(out), "--max-influences", "4", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert f"wrote {out}" in text and "not carried over or approximated" in text
    assert "strongest 4" in text
    back = animkit.load(out)
    assert back.meshes[0].joints.shape == (16, 4)
    np.testing.assert_allclose(back.meshes[0].weights.sum(1), 1.0, atol=1e-6)


def test_convert_without_losses_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "plain.glb"
    write_gltf(skinned_strip(2), src)
    assert main(["convert", str(src), str(tmp_path / "plain.gltf")]) == 0
    assert "everything was carried over" in capsys.readouterr().out
    assert (tmp_path / "plain.bin").is_file()


def test_convert_never_overwrites_without_force(tmp_path: Path, source: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out.glb"
    out.write_bytes(b"keep me")
    assert main(["convert", str(source), str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert out.read_bytes() == b"keep me"
    assert main(["convert", str(source), str(out), "--force"]) == 0
    assert out.read_bytes()[:4] == b"glTF"


@pytest.mark.parametrize(("args", "needle"), [
    (["missing.x", "o.glb"], "no such file"),
    (["{src}", "o.obj"], ".glb or .gltf"),
    (["{bad}", "o.glb"], "invalid JSON"),
])
def test_convert_errors_are_one_line(tmp_path: Path, source: Path, capsys: pytest.CaptureFixture[str],
                                     args: list[str], needle: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.gltf").write_text("{nope")
    argv = [a.format(src=source, bad=tmp_path / "bad.gltf") for a in args]
    assert main(["convert", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and err.startswith("animkit convert: error:")
    assert not (tmp_path / "o.glb").exists()


def test_convert_shows_progress_when_asked(tmp_path: Path, source: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["convert", str(source), str(tmp_path / "p.glb"), "--progress"]) == 0
    assert "wrote" in capsys.readouterr().out


@pytest.mark.extra("gltf")
def test_convert_player_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene, path = load_corpus("openarena/models/players/major", "q3player")
    out = tmp_path / "major.glb"
    assert main(["convert", str(path), str(out)]) == 0
    back = animkit.load(out)
    assert len(back.animations) == len(scene.animations) and len(back.meshes) == len(scene.meshes)
    assert [a.name for a in back.animations] == [a.name for a in scene.animations]


@pytest.mark.parametrize("name, written", [("out.glb", ["out.glb"]), ("out.gltf", ["out.bin", "out.gltf"])])
def test_convert_makes_a_missing_output_folder(tmp_path: Path, source: Path, capsys: pytest.CaptureFixture[str],
                                               name: str, written: list[str]) -> None:
    out = tmp_path / "nodir" / name
    assert main(["convert", str(source), str(out), "--no-progress"]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}: ")
    assert sorted(p.name for p in out.parent.iterdir()) == written
    assert animkit.load(out).meshes[0].num_vertices == 16
