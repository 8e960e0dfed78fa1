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


def test_convert_json_lists_every_file_with_its_size_and_the_losses(tmp_path: Path, source: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    import json

    out = tmp_path / "out.gltf"
    assert main(["convert", str(source), str(out), "--max-influences", "4", "--progress", "--json"]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)  # the one object: nothing else on stdout, no progress bar there
    assert [Path(f["path"]).name for f in report["files"]] == ["out.gltf", "out.bin"]
    assert [f["bytes"] for f in report["files"]] == [(tmp_path / n).stat().st_size for n in ("out.gltf", "out.bin")]
    scene = animkit.load(source)
    assert (report["nodes"], report["meshes"], report["skins"], report["joints"]) == (
        len(scene.nodes), 1, 1, scene.skins[0].num_joints)
    assert report["vertices"] == 16 and report["triangles"] == scene.meshes[0].num_triangles
    assert report["lost"] == ["mesh 0 ('strip'): 16 vertices had more than 4 joint influences; kept the strongest 4 "
                              "and renormalised"]
    assert set(report["seconds"]) == {"load", "write", "total"} and report["seconds"]["total"] > 0


def test_convert_json_to_md2(tmp_path: Path, source: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    out = tmp_path / "strip.md2"
    assert main(["convert", str(source), str(out), "--fps", "10", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["files"] == [{"path": str(out), "bytes": out.stat().st_size}]
    back = animkit.load(out)
    assert report["vertices"] == back.meshes[0].num_vertices and report["frames"] == back.meshes[0].num_morph_targets
    assert sum(c["frames"] for c in report["clips"]) == report["frames"] and report["fps"] == 10


def test_convert_json_to_md2_lists_what_the_bake_lost(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from test_cli import FRAMES_X

    long_name = "skins/" + "x" * 70 + ".tga"
    material = ("  MeshMaterialList { 1; 1; 0;;\n   Material M { 1;1;1;1;; 1; 0;0;0;; 0;0;0;; "
                f'TextureFilename {{ "{long_name}"; }} }}\n  }}\n')
    source = tmp_path / "tri.x"
    source.write_text(FRAMES_X.replace("0,1,2;; }", "0,1,2;;\n" + material + " }"))
    out = tmp_path / "tri.md2"
    assert main(["convert", str(source), str(out), "--json"]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert len(report["lost"]) == 2 and "no AnimTicksPerSecond; using 4800" in report["lost"][0]  # the loader's
    assert report["lost"][1] == f"skin name {long_name!r} is longer than MD2's 63 characters; written without a skin"
    assert captured.err == ""  # in the report, not also as warning lines
    assert main(["convert", str(source), str(out), "--force"]) == 0  # without --json: warning lines
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("animkit convert: warning: ") for line in err)
