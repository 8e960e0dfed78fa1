"""animkit batch (issue 16): discovery, byte equality with the single-file commands, the manifest, resuming, errors.

The corpus is built in tmp_path from a handful of ../shared/corpus files, a generated bad file,
a model without its extension and a pk3 (a model with its texture, a Quake 3 player folder, a
bad member and one whose path would leave the archive).  Runs use Dask's in-process cluster,
except the test that kills a worker process of a LocalCluster.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import zipfile
from pathlib import Path

import pytest

from animkit.batch.discover import Item, discover, extract, safe_member_name
from animkit.cli import main
from animkit.errors import FormatError
from helpers import REPO, corpus_dir

PLAYER = ["lower.md3", "upper.md3", "head.md3", "animation.cfg", "lower_default.skin", "upper_default.skin",
          "head_default.skin"]
BAD_MD2 = b"IDP2" + b"\x08\x00\x00\x00" + b"\xff" * 20  # a header cut short: FormatError at byte 0


@pytest.fixture
def dask() -> None:
    pytest.importorskip("dask.distributed", reason="dask not installed: pip install 'animkit[batch]'")


def build_corpus(root: Path) -> Path:
    """SRC: files by extension and without one, a player folder, a bad file, a pk3, files that are no models."""
    corpus = corpus_dir()
    src = root / "src"
    (src / "sub").mkdir(parents=True)
    shutil.copy(corpus / "assimp/MD2/nonbsd/flag.md2", src / "flag.md2")
    shutil.copy(corpus / "assimp/X/test_cube_text.x", src / "cube.x")
    shutil.copy(corpus / "assimp/MD3/nonbsd/watercan.md3", src / "sub" / "watercan.md3")
    shutil.copy(corpus / "assimp/MD3/nonbsd/water_can.tga", src / "sub" / "water_can.tga")
    shutil.copy(corpus / "assimp/3DS/fels.3ds", src / "sub" / "rock")  # no extension: found by its content
    (src / "sub" / "bad.md2").write_bytes(BAD_MD2)
    (src / "readme.txt").write_text("not a model\n")
    player = corpus / "openarena/models/players/major"
    (src / "players" / "major").mkdir(parents=True)
    for name in PLAYER:
        shutil.copy(player / name, src / "players" / "major" / name)
    with zipfile.ZipFile(src / "pak0.pk3", "w", zipfile.ZIP_DEFLATED) as zf:
        zf.write(corpus / "assimp/MD3/nonbsd/watercan.md3", "models/mapobjects/watercan.md3")
        zf.write(corpus / "assimp/MD3/nonbsd/water_can.tga", "models/mapobjects/water_can.tga")
        for name in PLAYER:
            zf.write(player / name, f"models/players/major/{name}")
        zf.writestr("models/broken.md2", BAD_MD2)
        zf.writestr("../escape.md2", (corpus / "assimp/MD2/nonbsd/flag.md2").read_bytes())
    return src


@pytest.fixture
def src(tmp_path: Path) -> Path:
    return build_corpus(tmp_path)


EXPECTED = [  # rel, kind, format
    ("cube.x", "file", "x"),
    ("flag.md2", "file", "md2"),
    ("pak0.pk3/models/broken.md2", "member", "md2"),
    ("pak0.pk3/models/mapobjects/watercan.md3", "member", "md3"),
    ("pak0.pk3/models/players/major", "member-folder", "q3player"),
    ("players/major", "folder", "q3player"),
    ("sub/bad.md2", "file", "md2"),
    ("sub/rock", "file", "3ds"),
    ("sub/watercan.md3", "file", "md3"),
]


def test_discovery_sniffs_files_takes_player_folders_whole_and_reads_archives(src: Path) -> None:
    items, notes = discover(src)
    assert [(i.rel, i.kind, i.format) for i in items] == EXPECTED
    assert notes == ["pak0.pk3: member '../escape.md2' passed over (its path leaves the archive's folder)"]
    folder = next(i for i in items if i.kind == "member-folder")
    assert folder.files == tuple(f"models/players/major/{n}" for n in sorted(PLAYER))
    assert folder.size == sum((src / "players/major" / n).stat().st_size for n in PLAYER)


def test_member_names_that_leave_the_folder_are_refused(tmp_path: Path) -> None:
    for bad in ("../x.md3", "a/../../x.md3", "/etc/passwd", "C:/x.md3", "a\\..\\x.md3", ""):
        assert safe_member_name(bad) is None, bad
    assert str(safe_member_name("./models//a.md3")) == "models/a.md3"
    archive = tmp_path / "evil.pk3"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("../evil.md3", b"IDP3")
    item = Item("evil.pk3/x", "member", str(archive), "md3", 4, 0, "../evil.md3", ("../evil.md3",))
    with pytest.raises(FormatError, match="outside the extraction folder"):
        extract(item, tmp_path / "dest")
    assert not (tmp_path / "evil.md3").exists()


def test_extraction_caps_the_bytes_actually_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import animkit.batch.discover as discover_module

    archive = tmp_path / "bomb.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("big.md3", b"IDP3" + b"\0" * 300_000)  # deflates to a few hundred bytes
    monkeypatch.setattr(discover_module, "MAX_MEMBER_BYTES", 100_000)
    item = Item("bomb.zip/big.md3", "member", str(archive), "md3", 300_004, 0, "big.md3", ("big.md3",))
    with pytest.raises(FormatError, match="more than 100,000 bytes once uncompressed"):
        extract(item, tmp_path / "dest")


def single(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 0, capsys.readouterr().err
    return capsys.readouterr().out


def unpacked(src: Path, tmp_path: Path) -> Path:
    """The pk3 extracted whole by zipfile (which drops the escaping member's '..'), as a user would before `animkit convert`."""
    dest = tmp_path / "unpacked"
    with zipfile.ZipFile(src / "pak0.pk3") as zf:
        zf.extractall(dest)
    return dest


def single_source(rel: str, src: Path, tmp_path: Path) -> Path:
    if rel.startswith("pak0.pk3/"):
        return unpacked(src, tmp_path) / rel.removeprefix("pak0.pk3/")
    return src / rel


def batch_json(argv: list[str], capsys: pytest.CaptureFixture[str], status: int = 0) -> dict:
    assert main(["batch", *argv, "--in-process", "--json"]) == status
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("to", ["glb", "md3"])
def test_batch_convert_gives_the_single_file_commands_bytes(dask: None, src: Path, tmp_path: Path, to: str,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    summary = batch_json(["convert", str(src), str(out), "--to", to], capsys)
    failed = {f["source"]: f for f in summary["failures"]}
    assert sorted(failed) == ["pak0.pk3/models/broken.md2", "sub/bad.md2"]
    assert summary["models"] == len(EXPECTED) and summary["done"] == len(EXPECTED) - 2 and summary["skipped"] == 0
    assert summary["failed_by_reason"] == {"FormatError": 2}
    assert failed["sub/bad.md2"]["error"].startswith(f"{src / 'sub/bad.md2'}, byte 0: MD2 header")
    assert failed["pak0.pk3/models/broken.md2"]["error"].startswith("pak0.pk3/models/broken.md2, byte 0: MD2 header")
    for rel, _kind, _fmt in EXPECTED:
        if rel in failed:
            assert not (out / f"{rel}.{to}").exists()
            continue
        alone = tmp_path / "alone" / f"{rel}.{to}"
        alone.parent.mkdir(parents=True, exist_ok=True)
        single(["convert", str(single_source(rel, src, tmp_path)), str(alone)], capsys)
        assert (out / f"{rel}.{to}").read_bytes() == alone.read_bytes(), rel
    rows = [json.loads(line) for line in (out / "animkit-batch.jsonl").read_text().splitlines()]
    assert sorted(r["source"] for r in rows if r["status"] == "started") == sorted(r[0] for r in EXPECTED)
    done = {r["source"]: r for r in rows if r["status"] == "done"}
    assert done["flag.md2"]["sha256"] == __import__("hashlib").sha256((src / "flag.md2").read_bytes()).hexdigest()
    assert done["flag.md2"]["size"] == (src / "flag.md2").stat().st_size and done["flag.md2"]["seconds"] > 0
    assert not [p for p in out.rglob("*") if ".part" in p.name]


def test_batch_sample_and_info_give_the_single_file_commands_bytes(dask: None, src: Path, tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "poses"
    summary = batch_json(["sample", str(src), str(out), "--times", "0", "0.25"], capsys)
    assert summary["done"] == len(EXPECTED) - 2
    for rel in ("flag.md2", "players/major", "pak0.pk3/models/mapobjects/watercan.md3"):
        for t in ("0", "0.25"):
            alone = tmp_path / f"alone-{t}.npz"
            single(["sample", str(single_source(rel, src, tmp_path)), "--time", t, "-o", str(alone), "--force"], capsys)
            assert (out / f"{rel}@{t}s.npz").read_bytes() == alone.read_bytes(), (rel, t)
    info_out = tmp_path / "info"
    summary = batch_json(["info", str(src), str(info_out)], capsys)
    by_source = {r["source"]: r["info"] for r in summary["results"]}
    assert by_source["flag.md2"]["format"] == "md2" and by_source["players/major"]["animations"] > 0
    for rel in ("flag.md2", "sub/rock", "pak0.pk3/models/players/major"):
        text = single(["info", str(single_source(rel, src, tmp_path)), "--json"], capsys)
        assert (info_out / f"{rel}.json").read_text() == text, rel
        assert by_source[rel]["vertices"] == sum(m["num_vertices"] for m in json.loads(text)["meshes"])


def test_a_rerun_skips_what_is_done_and_refuses_to_overwrite_without_force(dask: None, src: Path, tmp_path: Path,
                                                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    batch_json(["convert", str(src), str(out), "--to", "glb"], capsys)
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in out.rglob("*.glb")}
    os.utime(src / "flag.md2", ns=(1, 1))  # touched, same bytes: the sha256 says unchanged
    again = batch_json(["convert", str(src), str(out), "--to", "glb"], capsys)
    assert (again["done"], again["skipped"], again["failed"]) == (0, len(EXPECTED) - 2, 2)  # the bad files are tried again
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in out.rglob("*.glb")} == before
    data = (src / "cube.x").read_text().replace("   -1.000000;-1.000000;1.000000;,", "   -1.500000;-1.000000;1.000000;,", 1)
    assert data != (src / "cube.x").read_text()  # a vertex moved: its output is refused
    (src / "cube.x").write_text(data)
    changed = batch_json(["convert", str(src), str(out), "--to", "glb"], capsys)
    assert changed["failed_by_reason"] == {"OutputExistsError": 1, "FormatError": 2}
    refusal = next(f for f in changed["failures"] if f["reason"] == "OutputExistsError")
    assert refusal["source"] == "cube.x" and "its source changed" in refusal["error"] and "--force" in refusal["error"]
    assert (out / "cube.x.glb").read_bytes() == before[out / "cube.x.glb"][1]
    forced = batch_json(["convert", str(src), str(out), "--to", "glb", "--force"], capsys)
    assert forced["done"] == 1 and forced["skipped"] == len(EXPECTED) - 3
    alone = tmp_path / "cube.glb"
    single(["convert", str(src / "cube.x"), str(alone)], capsys)
    assert (out / "cube.x.glb").read_bytes() == alone.read_bytes() != before[out / "cube.x.glb"][1]


def test_an_output_that_exists_is_never_overwritten_without_force(dask: None, src: Path, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "flag.md2.glb").write_bytes(b"mine")
    stale = out / "sub" / ".watercan.md3.abcd_123.part.glb"  # what a killed worker leaves
    stale.parent.mkdir()
    stale.write_bytes(b"half")
    summary = batch_json(["convert", str(src), str(out), "--to", "glb"], capsys)
    assert (out / "flag.md2.glb").read_bytes() == b"mine"
    assert {f["source"]: f["reason"] for f in summary["failures"]}["flag.md2"] == "OutputExistsError"
    assert not stale.exists() and any("1 unfinished temporary" in n for n in summary["notes"])


def test_interrupted_run_resumes_with_nothing_lost_or_duplicated(dask: None, src: Path, tmp_path: Path) -> None:
    from animkit.batch import run_batch

    out = tmp_path / "out"
    seen: list[str] = []

    def stop_after_three(row: dict) -> None:
        seen.append(row["source"])
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as stopped:
        run_batch(src, "convert", {"to": "glb"}, out=out, in_process=True, on_result=stop_after_three)
    first = stopped.value.summary
    assert first["interrupted"] and first["done"] + first["failed"] == 3 and first["not_run"] == len(EXPECTED) - 3
    resumed = run_batch(src, "convert", {"to": "glb"}, out=out, in_process=True)
    assert resumed["done"] + resumed["failed"] == len(EXPECTED) - resumed["skipped"]
    assert_complete(out, len(EXPECTED))


def assert_complete(out: Path, models: int) -> None:
    """Every model has exactly one final row (done or failed) in the manifest, and no temporary is left."""
    rows = [json.loads(line) for line in (out / "animkit-batch.jsonl").read_text().splitlines()]
    finals = [r["source"] for r in rows if r["status"] in ("done", "failed")]
    final_state = {r["source"]: r["status"] for r in rows}
    assert len(final_state) == models and "started" not in final_state.values()
    done = [s for s in finals if final_state[s] == "done"]
    assert len(done) == len(set(done)), "a model was done twice"
    for r in rows:
        if r["status"] == "done":
            assert all((out / o).is_file() for o in r["outputs"])
    assert not [p for p in out.rglob("*") if ".part" in p.name]


def test_a_killed_worker_loses_nothing(dask: None, tmp_path: Path) -> None:
    """Two worker processes; one is killed (SIGKILL) as the first result arrives, the run is stopped two
    results later; the resumed run completes and every model was converted once, as it would be alone."""
    from dask.distributed import Client, LocalCluster

    from animkit.batch import run_batch

    corpus = corpus_dir()
    src = tmp_path / "src"
    src.mkdir()
    for k in range(8):
        shutil.copy(corpus / "assimp/MD2/nonbsd/dolphin.md2", src / f"dolphin{k}.md2")
    out = tmp_path / "out"
    seen: list[str] = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
                      silence_logs=50) as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)

        def kill_then_stop(row: dict) -> None:
            seen.append(row["source"])
            if len(seen) == 1:
                os.kill(next(iter(pids.values())), signal.SIGKILL)
            if len(seen) == 3:
                raise KeyboardInterrupt

        with pytest.raises(KeyboardInterrupt):
            run_batch(src, "convert", {"to": "glb"}, out=out, client=client, on_result=kill_then_stop)
        wait_idle(client)  # a cancelled task already running still finishes (its atomic write, same bytes)
        resumed = run_batch(src, "convert", {"to": "glb"}, out=out, client=client)
        wait_idle(client)
    assert resumed["failed"] == 0 and resumed["skipped"] + resumed["done"] == 8, resumed["failures"]
    assert_complete(out, 8)
    for k in range(8):  # the scene is named after the file: each is compared with its own conversion
        reference = tmp_path / f"alone{k}.glb"
        assert main(["convert", str(src / f"dolphin{k}.md2"), str(reference)]) == 0
        assert (out / f"dolphin{k}.md2.glb").read_bytes() == reference.read_bytes(), k


def wait_idle(client, timeout: float = 60.0) -> None:
    import time

    deadline = time.monotonic() + timeout
    while any(client.processing().values()) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(client.processing().values()), "the cluster is still busy"


def test_batch_command_line(dask: None, src: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["batch", "convert", str(src), str(out), "--to", "glb", "--in-process"]) == 0  # failed models: still 0
    captured = capsys.readouterr()
    assert "converted" in captured.out and "FormatError" in captured.out and "sub/bad.md2" in captured.out
    assert f"batch convert: {len(EXPECTED)}/{len(EXPECTED)} (" in captured.err and "files/s" in captured.err
    assert "MB/s" in captured.err and "left)" in captured.err
    assert main(["batch", "info", str(src), "--in-process"]) == 0
    assert "flag.md2" in capsys.readouterr().out
    for argv, message in [(["convert", str(tmp_path / "nowhere"), str(out), "--to", "glb"], "no such file or folder"),
                          (["convert", str(src), str(out), "--to", "glb", "--workers", "0"], "--workers must be at least 1"),
                          (["convert", str(src), str(out), "--to", "glb", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
                           "give no --workers"),
                          (["convert", str(src), str(out), "--to", "obj"], "invalid choice"),
                          (["report", str(tmp_path / "src")], "no batch manifest here")]:
        assert main(["batch", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err


def test_without_dask_the_command_says_how_to_install_it(src: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    assert main(["batch", "convert", str(src), str(tmp_path / "out"), "--to", "glb"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("animkit batch: error: animkit batch needs the optional package 'dask.distributed': "
                   "pip install 'animkit[batch]'")


def test_the_batch_extra_is_installed_by_the_test_installer() -> None:
    import tomllib

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert any(d.startswith("dask[distributed]") for d in project["optional-dependencies"]["batch"])
    assert "batch" in project["optional-dependencies"]["all"][0]  # tools/install-test-deps.sh installs all,test
    assert "all,test" in (REPO / "tools/install-test-deps.sh").read_text()


def test_scheduler_address_runs_on_an_existing_cluster(dask: None, src: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    from dask.distributed import LocalCluster

    out = tmp_path / "out"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None, silence_logs=50) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert main(["batch", "info", str(src), str(out), "--scheduler", cluster.scheduler_address, "--json"]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["workers"] == 1 and summary["done"] == len(EXPECTED) - 2
        assert len(cluster.scheduler.workers) == 1  # the cluster is left running for its owner
    assert (out / "flag.md2.json").is_file()


def test_throughput_in_a_pipe_prints_a_line_every_tenth_with_rates_and_time_left() -> None:
    import io

    from animkit.cli.progress import throughput

    stream = io.StringIO()
    with throughput("batch convert", 20, 20 * 1_000_000, stream=stream) as advance:
        for _ in range(20):
            advance(1_000_000)
    lines = stream.getvalue().splitlines()
    assert [line.split(" (")[0] for line in lines] == [f"batch convert: {k}/20" for k in range(2, 21, 2)]
    assert all(" files/s, " in line and " MB/s, " in line and " s left)" in line for line in lines)
    assert lines[-1].endswith(", 0 s left)")


@pytest.mark.extra("gltf")
@pytest.mark.parametrize("to", ["glb", "gltf"])
def test_a_task_run_again_after_its_worker_died_keeps_its_own_outputs(tmp_path: Path, to: str) -> None:
    """Dask runs a task again when its worker dies; the first attempt may have written (part of) its outputs.
    The second attempt finds them: the same bytes are its own (kept, the missing sidecar moved into place),
    different bytes are someone else's (OutputExistsError, nothing touched). This failed the killed-worker
    test on a loaded machine: 'dolphin1.md2.glb exists; pass --force to overwrite it'."""
    from animkit.batch.engine import plan
    from animkit.batch.tasks import run_job

    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(corpus_dir() / "assimp/MD2/nonbsd/dolphin.md2", src / "dolphin.md2")
    out = tmp_path / "out"
    out.mkdir()
    (job,), _, _ = plan(discover(src)[0], "convert", {"to": to}, out, False, {})
    first = run_job(job)
    assert first["status"] == "done", first
    files = {p.name: p.read_bytes() for p in out.iterdir()}
    assert len(files) == (1 if to == "glb" else 2)  # .gltf + .bin
    if to == "gltf":
        (out / "dolphin.md2.bin").unlink()  # the worker died between the two writes
    again = run_job(job)
    assert again["status"] == "done", again
    assert {p.name: p.read_bytes() for p in out.iterdir()} == files  # no scratch folder left, the .bin back
    main_file = out / f"dolphin.md2.{to}"
    main_file.write_bytes(main_file.read_bytes() + b" ")  # now someone else's file at that path
    other = main_file.read_bytes()
    third = run_job(job)
    assert third["status"] == "failed" and third["reason"] == "OutputExistsError", third
    assert f"{main_file} exists" in third["error"] and main_file.read_bytes() == other
    assert sorted(p.name for p in out.iterdir()) == sorted(files)
