"""The command line: tables, --json, .npz output, one-line errors with exit status 2."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import numpy as np
import pytest

import animkit
from animkit.cli import main
from test_bvh import MINIMAL


def test_info_json_is_one_stable_object(tmp_path, capsys):
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    assert main(["info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert set(info) >= {"format", "meshes", "num_nodes", "skins", "animations", "materials", "memory_bytes"}
    assert info["format"] == "bvh" and info["num_nodes"] == 3
    assert info["animations"] == [{"name": "Motion", "duration_s": 0.033333, "num_channels": 3, "num_keys": 6}]


def test_info_table_is_readable(tmp_path, capsys):
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "Motion" in out and "3 nodes" in out


def test_sample_writes_node_world_matrices(tmp_path):
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    out = tmp_path / "pose.npz"
    assert main(["sample", str(path), "--time", "0.0333333", "-o", str(out)]) == 0
    data = np.load(out)
    assert data["node_world"].shape == (3, 4, 4)
    np.testing.assert_allclose(data["node_world"][1, :3, 3], [1, 35, 10], atol=1e-9)
    # never overwrites without --force
    assert main(["sample", str(path), "--time", "0", "-o", str(out)]) == 2
    assert main(["sample", str(path), "--time", "0", "-o", str(out), "--force"]) == 0


def test_errors_are_one_line_with_status_2(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\nOFFSET 0 x 0\n}\nMOTION\n")
    proc = subprocess.run([sys.executable, "-m", "animkit", "info", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "line 4" in lines[0] and "not a number" in lines[0]
    proc = subprocess.run([sys.executable, "-m", "animkit", "info", str(tmp_path / "nope.x")], capture_output=True, text=True)
    assert proc.returncode == 2 and "no such file" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "animkit", "sample", "--demo", "--time", "0", "-o", str(tmp_path / "a.npz"),
                           "--animation", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2 and "nope" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_sample_writes_exactly_the_name_given_with_names_and_triangles(tmp_path, capsys):
    out = tmp_path / "pose.txt"  # np.savez alone would write pose.txt.npz
    assert main(["sample", "--demo", "--time", "0.5", "-o", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out} (an .npz archive): 1 mesh, 20 nodes at t=0.5 s")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pose.txt"]
    data = np.load(out)
    assert data["node_names"][0] == "pelvis" and data["node_names"].shape == (data["node_world"].shape[0],)
    assert data["mesh_0_triangles"].shape[1] == 3 and data["mesh_0_triangles"].max() == data["mesh_0_positions"].shape[0] - 1
    assert str(data["mesh_0_name"]) == "body"


def test_sample_makes_a_missing_output_folder(tmp_path, capsys):
    out = tmp_path / "no" / "dir" / "pose.npz"
    assert main(["sample", "--demo", "--time", "0", "-o", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}: ")
    assert np.load(out)["node_world"].ndim == 3


FRAMES_X = """xof 0303txt 0032
Frame Top {
 FrameTransformMatrix { 1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0;; }
 Mesh Tri { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3; 0,1,2;; }
}
AnimationSet Wave {
 Animation {
  AnimationKey { 0; 2; 0; 4; 1,0,0,0;;, 54; 4; 0.707107,0,0,0.707107;;; }
  { Top }
 }
}
"""
"""A .x clip keyed 0..54 with no AnimTicksPerSecond: 11 ms at D3DX's 4800 ticks/s, surely 54 frames."""


def test_warnings_are_one_line_each_and_the_frames_hint_names_the_option(tmp_path, capsys):
    path = tmp_path / "frames.x"
    path.write_text(FRAMES_X)
    assert main(["info", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["animations"][0]["duration_s"] == 0.01125  # 54 / 4800
    (line,) = captured.err.splitlines()  # no source line, no category name
    assert line.startswith(f"animkit info: warning: {path}: animation set 'Wave': no AnimTicksPerSecond; using 4800")
    assert "lasts 11.2 ms, so its 54 ticks are almost surely frames" in line and "--ticks-per-second N" in line
    assert "30 makes it 1.8 s" in line


def test_ticks_per_second_reaches_the_x_loader_in_every_command(tmp_path, capsys):
    path = tmp_path / "frames.x"
    path.write_text(FRAMES_X)
    assert main(["info", str(path), "--json", "--ticks-per-second", "30"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["animations"][0]["duration_s"] == 1.8 and captured.err == ""
    assert main(["sample", str(path), "--time", "1.8", "-o", str(tmp_path / "p.npz"), "--ticks-per-second", "30"]) == 0
    np.testing.assert_allclose(np.load(tmp_path / "p.npz")["node_world"][0, :3, :3],
                               [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], atol=1e-5)  # the end key's quarter turn (mirrored)
    assert capsys.readouterr().err == ""
    if importlib.util.find_spec("pygltflib") is not None:
        assert main(["convert", str(path), str(tmp_path / "f.glb"), "--ticks-per-second", "30"]) == 0
        assert animkit.load(tmp_path / "f.glb").animations[0].duration == pytest.approx(1.8)


def test_ticks_per_second_is_refused_for_other_formats(tmp_path, capsys):
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    assert main(["info", str(path), "--ticks-per-second", "30"]) == 2
    assert capsys.readouterr().err.strip() == (f"animkit info: error: {path}: --ticks-per-second is for .x files; "
                                               "this is a bvh file")
    assert main(["info", str(path), "--ticks-per-second", "0"]) == 2


def test_demo_and_a_file_together_is_an_error(tmp_path, capsys):
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    assert main(["info", "--demo", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"animkit info: error: give FILE or --demo, not both (FILE {str(path)!r} would be ignored)"


def test_info_text_counts_joints_singulars_and_skips_empty_tables(tmp_path, capsys):
    assert main(["info", "--demo"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("demo character: demo, 20 nodes, 1 skin of 19 joints, ")
    assert "│ body │    4,071 │     6,416 │" in out  # counts with separators
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith(f"{path}: bvh, 3 nodes, 0 skins, ")
    assert "meshes" not in out and "animations" in out  # a BVH has no meshes: no empty table
    one = tmp_path / "one.x"
    one.write_text(FRAMES_X)
    assert main(["info", str(one), "--ticks-per-second", "30"]) == 0
    assert capsys.readouterr().out.splitlines()[0].startswith(f"{one}: x, 1 node, 0 skins, ")


def test_tables_are_never_cut_and_format_numbers(capsys):
    from animkit.cli.tables import cell_text, print_table

    headers = [f"a_rather_long_column_name_{i}" for i in range(8)]  # ~260 columns wide
    print_table("wide", headers, [[1891440, 53.33333206176758, 45.000001072883634, True, "x", 0.033333, 2e-7, 0]])
    out = capsys.readouterr().out
    assert "…" not in out and all(h.replace("_", " ") in out for h in headers)
    assert [cell_text(v) for v in (1891440, 53.33333206176758, 45.000001072883634, True, 0.033333, 2e-7, np.int64(5))] == \
        ["1,891,440", "53.3333", "45", "True", "0.033333", "2e-07", "5"]


def test_info_shows_one_duration_per_clip_and_readable_cameras(capsys):
    from helpers import corpus_dir

    assert main(["info", str(corpus_dir() / "assimp" / "MD2" / "faerie.md2"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    clips = {c["name"]: c["duration_s"] for c in info["details"]["clips"]}
    assert clips["stand"] == 3.9  # 40 frames at 10 fps, not looped: the last key is at 3.9 s (it said 4.0)
    assert clips == {a["name"]: a["duration_s"] for a in info["animations"]}
    assert main(["info", str(corpus_dir() / "assimp" / "3DS" / "CameraRollAnim.3ds"), "--json"]) == 0
    (camera,) = json.loads(capsys.readouterr().out)["details"]["cameras"]
    assert camera == {"name": "Camera01", "lens_mm": 53.3333, "fov_deg": 45.0, "target": "Camera01.Target"}


def test_a_near_miss_clip_name_gets_did_you_mean(tmp_path, capsys):
    out = str(tmp_path / "p.npz")
    assert main(["sample", "--demo", "--time", "0", "-o", out, "--animation", "Wlak"]) == 2
    assert capsys.readouterr().err.strip() == ("animkit sample: error: no animation named 'Wlak'; did you mean 'walk'? "
                                               "(the scene has: walk, wave)")
    assert main(["sample", "--demo", "--time", "0", "-o", out, "--animation", "jump"]) == 2
    assert capsys.readouterr().err.strip() == "animkit sample: error: no animation named 'jump' (the scene has: walk, wave)"
    assert main(["sample", "--demo", "--time", "0", "-o", out, "--animation", "WAVE"]) == 2
    assert "did you mean 'wave'?" in capsys.readouterr().err


def test_formats_lists_readers_writers_and_extras(capsys):
    assert main(["formats", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)["formats"]}
    assert set(rows) == {"x", "3ds", "md2", "md3", "q3player", "bvh", "gltf", "md5", "collada", "fbx"}
    assert {n for n, r in rows.items() if r["writes"]} == {"gltf", "md2", "md3"} and all(r["reads"] for r in rows.values())
    assert rows["gltf"]["write_needs"] == {"extra": "gltf", "module": "pygltflib",
                                           "installed": importlib.util.find_spec("pygltflib") is not None}
    assert rows["gltf"]["read_needs"] is None and rows["gltf"]["extensions"] == [".gltf", ".glb"]
    assert rows["q3player"]["reads_folders"] and not rows["md3"]["reads_folders"] and not rows["md2"]["reads_folders"]
    assert rows["x"]["options"] == ["max_inflated_bytes", "ticks_per_second"]
    assert main(["formats"]) == 0
    lines = capsys.readouterr().out.splitlines()
    gltf = next(line for line in lines if line.startswith("│ gltf "))
    assert ".gltf .glb" in gltf and "write: animkit[gltf]" in gltf
    assert "animkit render writes .png .gif .mp4: needs animkit[render]" in lines


def test_sample_json_names_the_file_its_size_and_counts(tmp_path, capsys):
    out = tmp_path / "pose.npz"
    assert main(["sample", "--demo", "--time", "0.5", "-o", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)  # the one object on stdout
    assert report["files"] == [{"path": str(out), "bytes": out.stat().st_size}]
    data = np.load(out)
    assert report["nodes"] == data["node_world"].shape[0] == 20 and report["meshes"] == 1
    assert report["vertices"] == data["mesh_0_positions"].shape[0]
    assert report["triangles"] == data["mesh_0_triangles"].shape[0]
    assert sorted(data.files) == report["arrays"] and report["animation"] == "walk" and report["time_s"] == 0.5
    assert set(report["seconds"]) == {"load", "evaluate", "write", "total"}


def test_every_command_and_subcommand_prints_its_help(capsys):
    """argparse expands '%' in help texts only when --help is asked for: a stray one fails there and nowhere else."""
    import argparse

    from animkit.cli import build_parser, main

    def commands(parser: argparse.ArgumentParser, path: tuple[str, ...]):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield (*path, name)
                    yield from commands(sub, (*path, name))

    found = list(commands(build_parser(), ()))
    assert {("reduce",), ("batch", "convert"), ("render",)} <= set(found), found
    for path in found:
        assert main([*path, "--help"]) == 0, path
        out = capsys.readouterr().out
        assert out.startswith(f"usage: animkit {' '.join(path)}"), (path, out[:200])
