"""Typed source reports (``Scene.source``, ``animkit.io.report``): every loader fills its own, ``info`` prints it
(tables and --json) in the key layout the old ``extras["info"]`` dicts had, plus ``changes`` with reasons."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import animkit
import dae_writer as w
from animkit.cli import main
from animkit.info import describe
from animkit.io import report as r
from animkit.ops.slice import slice_limb
from animkit.scene.report import Change, SourceReport
from helpers import corpus_dir
from test_bvh import MINIMAL
from test_md5 import write as write_md5

# one corpus file per format: its report class and the sections ``info --json`` has always printed for it
CORPUS = [
    ("assimp/X/test.x", r.XReport, ["x_file", "x_skipped_objects"]),
    ("assimp/3DS/CameraRollAnim.3ds", r.TDSReport, ["3ds", "cameras"]),
    ("assimp/MD2/faerie.md2", r.MD2Report, ["md2", "clips", "memory"]),
    ("assimp/BVH/01_01.bvh", r.BVHReport, ["motion"]),
    ("assimp/FBX/box.fbx", r.FBXReport, ["fbx"]),
    ("assimp/Collada/duck.dae", r.ColladaReport, ["collada"]),
]


def _corpus(rel: str) -> Path:
    path = corpus_dir() / rel
    if not path.exists():
        pytest.skip(f"{rel} is not in this corpus")
    return path


@pytest.mark.filterwarnings("ignore::animkit.LossyConversionWarning")
@pytest.mark.parametrize(("rel", "cls", "sections"), CORPUS, ids=[c[0].split("/")[-1] for c in CORPUS])
def test_each_loader_fills_its_report_in_the_old_layout(rel: str, cls: type[SourceReport], sections: list[str]) -> None:
    path = _corpus(rel)
    scene = animkit.load(path)
    assert type(scene.source) is cls and cls.format == scene.source_format and scene.source.file == str(path)
    details = describe(scene)["details"]
    assert list(details) == sections + (["changes"] if scene.source.changes else [])
    assert details.get("changes", []) == [c.to_json() for c in scene.source.changes]
    assert "extras" not in details and "info" not in scene.extras


def test_md3_report() -> None:
    md3 = min((corpus_dir() / "assimp" / "MD3").rglob("*.md3"))
    scene = animkit.load(md3)
    assert isinstance(scene.source, r.MD3Report)
    src = scene.source
    assert src.frames == sum(c.frames for c in src.clips) and src.surfaces == len(src.surface_rows)
    assert list(src.to_json()) == ["md3", "surfaces", "clips", "memory"]
    assert src.to_json()["memory"]["frames"] == src.frames  # a MemoryComparison row has no part for one file


def test_x_skipped_templates_are_dropped_changes_with_reasons(tmp_path: Path) -> None:
    from test_x_encodings import QUIRKS, load_bytes

    scene = load_bytes(tmp_path, QUIRKS.encode(), "q.x", ticks_per_second=10)
    user = scene.source.change("UserThing")
    assert user == Change("UserThing", 1, "dropped", user.reason) and "template" in user.reason
    assert scene.source.to_json()["x_skipped_objects"] == [{"template": c.what, "count": c.count}
                                                          for c in scene.source.changes]


def test_changes_from_counts_keeps_order_drops_zeros_and_lists_names() -> None:
    reasons = {"a_dropped": ("dropped", "why a")}
    got = r.changes_from_counts({"z_zero": 0, "a_dropped": 3, "names": ["j1", "j2"], "empty": []}, reasons)
    assert got == [Change("a_dropped", 3, "dropped", "why a"), Change("names", 2, "converted", "", ("j1", "j2"))]
    assert got[1].to_json() == {"what": "names", "count": 2, "action": "converted", "reason": "", "names": ["j1", "j2"]}


def test_every_counter_the_loaders_keep_has_a_reason() -> None:
    """The counters the FBX and COLLADA builders start at 0 (and add) all have an action and a sentence."""
    import inspect

    from animkit.io.collada import clips as dae_clips
    from animkit.io.collada import convert as dae_convert
    from animkit.io.fbx import animation as fbx_animation
    from animkit.io.fbx import convert as fbx_convert

    def keys(module: object) -> set[str]:
        import re
        return set(re.findall(r'report\["(\w+)"\]', inspect.getsource(module)))  # type: ignore[arg-type]

    assert keys(fbx_convert) | keys(fbx_animation) <= set(r.FBX_CHANGES)
    assert keys(dae_convert) - {"missing_joints"} | keys(dae_clips) <= set(r.COLLADA_CHANGES)
    assert all(reason for _, reason in [*r.FBX_CHANGES.values(), *r.COLLADA_CHANGES.values()])


def _lossy_dae(tmp_path: Path) -> Path:
    """A concave hexagon (ear-clipped), a polygon with a hole (dropped) and a line (dropped)."""
    ell = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], np.float64)
    vi = w.vertex_input("g")
    prims = (f'<polylist count="1">{vi}<vcount>6</vcount><p>1 2 3 4 5 0</p></polylist>'
             f'<polygons count="1">{vi}<ph><p>0 1 2 5</p><h>3 4</h></ph></polygons>'
             f'<lines count="1">{vi}<p>0 1</p></lines>')
    path = tmp_path / "lossy.dae"
    path.write_text(w.document(geometries=w.geometry("g", ell, prims), nodes='<node id="n"><instance_geometry url="#g"/></node>'))
    return path


def test_info_prints_the_changes_table_and_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _lossy_dae(tmp_path)
    assert main(["info", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    assert "not carried over: holes_dropped 1, lines_dropped 1" in captured.err  # the loader's warning, unchanged
    details = json.loads(captured.out)["details"]
    assert details["collada"]["report"] == {"holes_dropped": 1, "lines_dropped": 1, "ear_clipped": 1}
    assert [(c["what"], c["count"], c["action"]) for c in details["changes"]] == [
        ("holes_dropped", 1, "dropped"), ("lines_dropped", 1, "dropped"), ("ear_clipped", 1, "converted")]
    assert details["changes"][1]["reason"] == r.COLLADA_CHANGES["lines_dropped"][1]
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "dropped or converted" in out and r.COLLADA_CHANGES["holes_dropped"][1] in out
    assert "up_axis" in out and "Y_UP" in out  # the collada section, a what | value table
    assert "holes_dropped': 1" not in out  # its counter dict (kept in the JSON) is not repeated as a row


def test_md5_skipped_anim_and_replace_do_not_repeat_changes(tmp_path: Path) -> None:
    from test_md5 import ANIM

    path = write_md5(tmp_path)
    (tmp_path / "other.md5anim").write_text(ANIM.replace('"arm"', '"leg"'))
    with pytest.warns(animkit.LossyConversionWarning):
        scene = animkit.load(path)
    src = scene.source
    assert isinstance(src, r.MD5Report)
    assert src.changes == [Change("other.md5anim", 1, "dropped", src.animations[1].skipped)]
    assert replace(src, joints=src.joints).changes == src.changes  # a copy repeats no change
    rows = src.to_json()["md5"]["animations"]
    assert "skipped" not in rows[0] and rows[1]["skipped"] == src.animations[1].skipped


def test_md5_anim_alone_keeps_its_short_row(tmp_path: Path) -> None:
    from test_md5 import ANIM

    path = tmp_path / "alone.md5anim"
    path.write_text(ANIM)
    scene = animkit.load(path)
    assert scene.source.to_json() == {"md5": {"joints": len(scene.nodes) - 1, "meshes": 0, "animations": [
        {"name": "alone", "frames": scene.animations[0].extras["num_frames"]}]}}


def test_bvh_report_numbers(tmp_path: Path) -> None:
    path = tmp_path / "m.bvh"
    path.write_text(MINIMAL)
    src = animkit.load(path).source
    assert isinstance(src, r.BVHReport)
    # MINIMAL: 2 frames of 0.0333333 s, Hips' 6 channels and Spine's 3, two joints (the End Site is none)
    assert src.to_json() == {"motion": {"frames": 2, "frame_time_s": 0.0333333, "fps": 30.00003, "channels": 9,
                                        "joints": 2}}
    assert src.changes == []


def test_a_scene_built_in_code_has_no_report_and_ops_keep_it(tmp_path: Path) -> None:
    assert animkit.Scene().source is None and "details" not in describe(animkit.Scene())
    scene = animkit.load(write_md5(tmp_path))
    out, _ = slice_limb(scene, "arm")
    assert out.source is scene.source and out.source is not None
