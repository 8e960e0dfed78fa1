"""Outputs are written atomically, with their sidecars, and never over an existing file without --force.

Regressions: ``convert model.x out/model.gltf`` replaced an existing ``model.bin`` and textures (``--force``
guarded OUT only) and wrote the .bin under its final name first; two runs to one output raced on one fixed
``OUT.part``; an interrupt left ``OUT.glb.part`` behind.  The interrupt tests send a real SIGINT to a
subprocess in the middle of its write and check that nothing new is left and the old file is intact.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from animkit.cli import main
from animkit.io.atomic import Outputs, atomic_file
from helpers import REPO, default_sigint

MINIMAL_BVH = """HIERARCHY
ROOT Hips
{
 OFFSET 0 0 0
 CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
 JOINT Leg
 {
  OFFSET 0 -1 0
  CHANNELS 3 Zrotation Xrotation Yrotation
  End Site
  {
   OFFSET 0 -1 0
  }
 }
}
MOTION
Frames: 3
Frame Time: 0.1
0 0 0 0 0 0 0 0 0
0 0 0 10 0 0 20 0 0
0 0 0 20 0 0 40 0 0
"""


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".part" in p.name)


def test_outputs_commit_sidecars_first_and_discard_on_any_exception(tmp_path: Path) -> None:
    main_file, side = tmp_path / "a" / "m.gltf", tmp_path / "a" / "m.bin"
    with Outputs() as out:
        tm = out.reserve(main_file)
        ts = out.reserve(side)
        assert tm.parent == main_file.parent and tm.name.startswith(".m.") and tm.name.endswith(".part.gltf")
        tm.write_text("main")
        ts.write_text("side")
    assert out.written == [side, main_file]  # the main file appears last
    for exc in (RuntimeError("boom"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), Outputs(overwrite=True) as again:
            again.reserve(main_file).write_text("new")
            raise exc
        assert main_file.read_text() == "main" and leftovers(main_file.parent) == []


def test_existing_targets_are_refused_before_anything_is_written(tmp_path: Path) -> None:
    (tmp_path / "m.bin").write_text("old")
    out = Outputs()
    out.reserve(tmp_path / "m.gltf")
    with pytest.raises(FileExistsError, match=r"m\.bin exists; pass --force"):
        out.reserve(tmp_path / "m.bin")
    out.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.bin"]


def test_two_writers_of_one_target_never_share_a_temporary(tmp_path: Path) -> None:
    target = tmp_path / "x.npz"
    with atomic_file(target, overwrite=True) as a, atomic_file(target, overwrite=True) as b:
        assert a != b
        a.write_text("a")
        b.write_text("b")
    assert target.read_text() == "a" and leftovers(tmp_path) == []  # the outer one commits last


def test_convert_gltf_refuses_an_existing_bin_sidecar(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("pygltflib")
    model = tmp_path / "m.bvh"
    model.write_text(MINIMAL_BVH)
    out = tmp_path / "out" / "m.gltf"
    out.parent.mkdir()
    (out.parent / "m.bin").write_bytes(b"precious")
    assert main(["convert", str(model), str(out)]) == 2
    assert "m.bin exists; pass --force" in capsys.readouterr().err
    assert (out.parent / "m.bin").read_bytes() == b"precious" and not out.exists() and leftovers(out.parent) == []
    assert main(["convert", str(model), str(out), "--force"]) == 0
    assert (out.parent / "m.bin").read_bytes() != b"precious" and out.exists() and leftovers(out.parent) == []


def interrupted(code: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    """Run ``code`` (which runs an animkit command that sends itself SIGINT mid-write) in a subprocess."""
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env,
                          cwd=tmp_path, timeout=300, check=False, preexec_fn=default_sigint)


def test_sigint_during_convert_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    pytest.importorskip("pygltflib")
    (tmp_path / "m.bvh").write_text(MINIMAL_BVH)
    (tmp_path / "out.glb").write_bytes(b"old glb")
    done = interrupted("""
        import os, signal, sys
        import animkit.io.gltf.writer as writer
        from animkit.cli import main
        real = writer.build
        def build(*args, **kw):  # the model is built, its temporary exists: Ctrl-C now
            result = real(*args, **kw)
            os.kill(os.getpid(), signal.SIGINT)
            return result
        writer.build = build
        sys.exit(main(["convert", "m.bvh", "out.glb", "--force"]))
    """, tmp_path)
    assert done.returncode == 130, done.stderr
    assert "interrupted" in done.stderr
    assert (tmp_path / "out.glb").read_bytes() == b"old glb" and leftovers(tmp_path) == []


def test_sigint_during_render_leaves_no_frames_and_no_temporary(gl: None, tmp_path: Path) -> None:
    (tmp_path / "m.bvh").write_text(MINIMAL_BVH)
    (tmp_path / "clip.gif").write_bytes(b"old gif")
    done = interrupted("""
        import os, signal, sys
        import animkit.render.video as video
        from animkit.cli import main
        real = video._Writer.append
        def append(self, image):
            real(self, image)
            if self.index == 2:  # two frames written to the temporaries: Ctrl-C now
                os.kill(os.getpid(), signal.SIGINT)
        video._Writer.append = append
        code = main(["render", "m.bvh", "-o", "clip.gif", "--size", "32x32", "--fps", "30", "--force", "--quiet"])
        code2 = main(["render", "m.bvh", "-o", "f.png", "--start", "0", "--end", "0.2", "--fps", "20",
                      "--size", "32x32", "--quiet"])
        sys.exit(code * 1000 + code2)
    """, tmp_path)
    assert done.returncode % 256 == (130 * 1000 + 130) % 256, done.stderr
    assert (tmp_path / "clip.gif").read_bytes() == b"old gif"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.gif", "m.bvh"]  # no f_0000.png ... and no .part


def test_two_converts_to_one_output_both_succeed(tmp_path: Path) -> None:
    pytest.importorskip("pygltflib")
    (tmp_path / "m.bvh").write_text(MINIMAL_BVH)
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    cmd = [sys.executable, "-m", "animkit", "convert", "m.bvh", "same.glb", "--force"]
    runs = [subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for _ in range(3)]
    errors = [p.communicate(timeout=300)[1] for p in runs]  # communicate also closes the pipes
    results = [(p.returncode, err) for p, err in zip(runs, errors, strict=True)]
    assert all(code == 0 for code, _ in results), results
    import animkit

    assert len(animkit.load(tmp_path / "same.glb").nodes) >= 2 and leftovers(tmp_path) == []


def test_outputs_get_the_mode_open_gives_not_mkstemps(tmp_path: Path) -> None:
    from animkit.io.atomic import FILE_MODE, atomic_file

    mask = os.umask(0o022)
    os.umask(mask)
    assert FILE_MODE == 0o666 & ~mask
    with atomic_file(tmp_path / "out.bin") as tmp:
        tmp.write_bytes(b"x")
    assert (tmp_path / "out.bin").stat().st_mode & 0o777 == FILE_MODE
    (tmp_path / "plain.bin").write_bytes(b"x")
    assert (tmp_path / "plain.bin").stat().st_mode & 0o777 == FILE_MODE  # the same as a plain write
