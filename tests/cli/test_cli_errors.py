"""No command ends in a traceback (issue 18): a failure nobody expected is one line with exit status 1.

Each sub-command gets a failure injected into a function it calls; the line must name
the model and the exception, and ``--debug`` (before or after the command) must show
the traceback.  Expected errors (``FormatError`` ...) keep their one line and status 2.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

import animkit.cli
from animkit.cli import main
from test_bvh import MINIMAL

INJECTED = "RuntimeError: injected failure"


def _fail(*args: object, **kwargs: object) -> None:
    raise RuntimeError("injected\nfailure")  # a message over two lines still gives one line


def _model(tmp_path: Path) -> Path:
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    return path


# command, where the failure is injected, argv after the command ({m}: the model, {t}: tmp_path), what is named
COMMANDS = [
    ("info", "animkit.info.describe", ["{m}"], "{m}"),
    ("sample", "animkit.anim.evaluate.evaluate", ["{m}", "--time", "0", "-o", "{t}/pose.npz", "--json"], "{m}"),
    ("demo", "animkit.demo.run.build_character", ["--out", "{t}/demo", "--no-video", "--json"], "the demo character"),
    ("compare", "animkit.compare.compare_scene", ["{m}", "--repeats", "1"], "{m}"),
    ("convert", "animkit.io.gltf.writer.write_gltf", ["{m}", "{t}/m.glb", "--json"], "{m}"),
    ("render", "animkit.render.video.check_output", ["{m}", "-o", "{t}/m.png", "--json", "--yaw", "30",
                                                     "--background", "transparent"], "{m}"),
    ("view", "animkit.render.viewer.Viewer", ["{m}", "--frames", "1", "--yaw", "30", "--background", "#ffffff"], "{m}"),
    ("formats", "animkit.io.registry.describe_formats", [], "no model"),
    ("retarget", "animkit.ops.retarget.retarget", ["{m}", "--demo", "{t}/r.glb"], "{m}"),
    ("reduce", "animkit.ops.frames.compress_scene", ["{m}", "{t}/r.glb"], "{m}"),
    ("batch", "animkit.batch.engine.discover", ["convert", "{m}", "{t}/b", "--to", "glb", "--in-process"], "{m}"),
    ("batch", "animkit.batch.engine.discover", ["info", "{m}", "--in-process"], "{m}"),
    ("batch", "animkit.batch.engine.discover", ["sample", "{m}", "{t}/b", "--times", "0", "--in-process"], "{m}"),
    ("batch", "animkit.batch.report.write_report", ["report", "{m}"], "{m}"),
]
IDS = [f"batch {c[2][0]}" if c[0] == "batch" else c[0] for c in COMMANDS]  # batch ACTION


def test_every_command_is_covered() -> None:
    assert sorted(animkit.cli.COMMANDS) == sorted({c[0] for c in COMMANDS})
    assert sorted(i.removeprefix("batch ") for i in IDS if i.startswith("batch ")) == ["convert", "info", "report", "sample"]


@pytest.mark.parametrize(("command", "target", "argv", "named"), COMMANDS, ids=IDS)
def test_unexpected_failure_is_one_line_with_status_1(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                      monkeypatch: pytest.MonkeyPatch, command: str, target: str,
                                                      argv: list[str], named: str) -> None:
    model = _model(tmp_path)
    args = [a.format(m=model, t=tmp_path) for a in argv]
    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(importlib.import_module(module), name, _fail)  # animkit.anim.evaluate is also a function
    assert main([command, *args]) == 1
    out, err = capsys.readouterr()
    assert out == ""  # with --json too: no half report on stdout
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"animkit {command}: unexpected error on {named.format(m=model)}: {INJECTED} (at animkit/")
    assert lines[0].endswith("; --debug shows the traceback)")
    for debug_argv in (["--debug", command, *args], [command, *args, "--debug"]):
        assert main(debug_argv) == 1
        err = capsys.readouterr().err
        assert err.startswith("Traceback (most recent call last):") and "RuntimeError: injected" in err
        assert err.strip().splitlines()[-1] == lines[0]


def test_expected_errors_keep_one_line_and_status_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\nOFFSET 0 x 0\n}\nMOTION\n")
    assert main(["info", str(bad)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("animkit info: error:") and "line 4" in lines[0]
    assert main(["--debug", "info", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "Traceback (most recent call last):" in err and "FormatError" in err
    assert err.strip().splitlines()[-1] == lines[0]


def test_the_reported_crash_is_one_line(gl: None, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """The traceback of issue 18 (an empty surface sent to the GPU) as it would read now."""
    import animkit.render.renderer
    from test_render_cli import write_hollow_player

    player = write_hollow_player(tmp_path / "models" / "players" / "hollow")
    monkeypatch.setattr(animkit.render.renderer, "drawable", lambda mesh: True)  # undo the fix
    assert main(["render", str(player), "-o", str(tmp_path / "p.png"), "--size", "32x32", "--quiet"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "unexpected error on" in lines[0] and str(player) in lines[0]
    assert "the buffer cannot be empty (at animkit/render/renderer.py:" in lines[0]
