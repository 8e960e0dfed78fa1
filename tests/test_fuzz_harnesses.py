"""The fuzz harnesses (fuzz/): seeds that load, inputs cut into parts, and a short bounded run of every harness.

The short run is CI's slice of the standing campaign (``python -m fuzz run --seconds N`` runs the long
ones): each harness fuzzes for about two seconds and must find nothing -- no exception but FormatError
(or UnsupportedFeatureError for a well-formed file asking for what animkit does not read), no invalid
Scene, no input over 2 s or over the memory bound.
"""

from __future__ import annotations

import os
import shutil
import sys
import time

import pytest

from helpers import REPO, default_sigint

if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from fuzz.seeds import write_seeds
from fuzz.targets import PART_SEPARATOR, TARGETS, check, split_parts, x_compressed_file, zae_file


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    folder = tmp_path_factory.mktemp("seeds")
    counts = write_seeds(folder)
    return folder, counts


def test_every_target_has_seeds_and_every_seed_loads(seeds, tmp_path):
    folder, counts = seeds
    assert set(counts) == set(TARGETS)
    for name, target in TARGETS.items():
        files = sorted((folder / name).iterdir())
        assert files and all(len(f.read_bytes()) <= target.max_len for f in files), name
        assert [check(target, f.read_bytes(), tmp_path) for f in files] == ["loaded"] * len(files), name
        assert (folder / f"{name}.dict").read_text().count("\n") >= 1


def test_parts_and_compressed_forms():
    assert split_parts(b"a" + PART_SEPARATOR + b"b", 4) == [b"a", b"b", b"", b""]
    assert split_parts(PART_SEPARATOR.join([b"1", b"2", b"3"]), 2) == [b"1", b"2" + PART_SEPARATOR + b"3"]
    assert x_compressed_file(b"\x01xof 0303tzip0032") == b"xof 0303tzip0032"
    assert x_compressed_file(b"\x02Frame A { }")[:16] == b"xof 0303bzip0032"
    assert x_compressed_file(b"") == b""
    assert zae_file(b"\x01PK\x03\x04") == b"PK\x03\x04" and zae_file(b"") == b""


def test_md5_and_zae_parts_become_files(tmp_path):
    import io
    import zipfile

    md5 = TARGETS["md5"]
    path = md5.write(b"mesh" + PART_SEPARATOR + b"anim", tmp_path)
    assert path.read_bytes() == b"mesh" and (path.parent / "model.md5anim").read_bytes() == b"anim"
    md5.write(b"mesh only", tmp_path)
    assert not (path.parent / "model.md5anim").exists()  # no separator: the previous input's anim is gone
    archive = zipfile.ZipFile(io.BytesIO(zae_file(b"\x02<COLLADA/>" + PART_SEPARATOR + PART_SEPARATOR + b"png")))
    assert {i.filename: i.compress_type for i in archive.infolist()} == {"model.dae": 0, "skin.png": 0}
    assert archive.read("model.dae") == b"<COLLADA/>" and archive.read("skin.png") == b"png"


def test_findings_slow_inputs_and_counts_are_recorded(tmp_path, monkeypatch, request):
    """The harness's own checks, without atheris: an exception, a load past the CPU limit, the stats file."""
    import fuzz.harness as harness
    import fuzz.targets as targets

    campaign = harness.Campaign("bvh", tmp_path)
    request.addfinalizer(lambda: shutil.rmtree(campaign.scratch, ignore_errors=True))
    campaign.one(b"HIERARCHY\nROOT")
    assert campaign.counts == {"execs": 1, "loaded": 0, "error": 1, "unsupported": 0, "findings": 0}

    def broken(target, data, folder):
        raise targets.Finding("IndexError: boom") from IndexError("boom")

    def spin(target, data, folder):
        while True:
            time.sleep(0)

    old = harness.signal.signal(harness.signal.SIGPROF, harness._cpu_limit)
    monkeypatch.setattr(harness, "CPU_LIMIT_S", 0.2)
    try:
        for fake in (broken, broken, spin):
            monkeypatch.setattr(targets, "check", fake)
            campaign.one(b"data")
    finally:
        harness.signal.signal(harness.signal.SIGPROF, old)
    campaign.flush()
    folders = sorted(p for p in (tmp_path / "findings" / "bvh").iterdir())
    texts = sorted((p / "finding.txt").read_text().splitlines()[0] for p in folders)
    assert texts == ["IndexError@IndexError: boom", "slow"]
    assert all((p / "input").read_bytes() == b"data" for p in folders)
    stats = (tmp_path / "stats" / "bvh.json").read_text()
    assert '"findings": 3' in stats and '"execs": 4' in stats


def test_every_harness_runs_briefly_and_finds_nothing(tmp_path):
    pytest.importorskip("atheris", reason="atheris is not installed (pip install atheris; it is in the test extra)")
    from fuzz.run import run

    seconds = int(os.environ.get("ANIMKIT_FUZZ_SECONDS", 2))
    # libFuzzer's timeout is wall-clock time, which a busy CI machine overruns; the harness holds the 2 s of CPU
    results = run(list(TARGETS), seconds=seconds, jobs=2, work=tmp_path, timeout=30)
    for r in results:
        assert r.execs > 0, f"{r.target} did not run: {r.stops}"
        assert r.cov > 0 and r.ft > 0, r.target
        assert not r.stops, f"{r.target}: {r.stops}"
        assert not r.findings, f"{r.target}: {r.findings}"


def test_runs_stops_a_target_after_that_many_executions(tmp_path):
    pytest.importorskip("atheris", reason="atheris is not installed (pip install atheris; it is in the test extra)")
    from fuzz.run import run

    [result] = run(["bvh"], seconds=120, work=tmp_path, timeout=30, runs=300)
    assert not result.stops and not result.findings
    assert 300 <= result.execs < 400, result.execs  # libFuzzer's -runs counts the corpus' first pass too
    assert result.seconds < 100


def test_ctrl_c_stops_the_campaign_and_keeps_what_ran(tmp_path):
    """Ctrl-C reaches the whole process group: the harness stops, is not restarted, and its executions are
    counted in totals.json; targets not started yet are not run."""
    pytest.importorskip("atheris", reason="atheris is not installed (pip install atheris; it is in the test extra)")
    pytest.importorskip("pygltflib", reason="the campaign's seed corpora need the glTF writer (the gltf extra)")
    import json
    import signal
    import subprocess

    from fuzz.run import environment

    proc = subprocess.Popen([sys.executable, "-m", "fuzz", "run", "bvh", "md2", "--seconds", "300", "--timeout", "30",
                             "--work", str(tmp_path)], cwd=REPO, env=environment(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=default_sigint)
    stats = tmp_path / "stats" / "bvh.json"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (stats.exists() and json.loads(stats.read_text())["execs"] > 0):
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGINT)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, out.decode()[-2000:]
    totals = json.loads((tmp_path / "totals.json").read_text())
    assert totals["bvh"]["execs"] > 0 and "md2" not in totals, totals
    assert b"interrupted (Ctrl-C)" in out


def test_ctrl_c_while_a_harness_starts_still_stops_it(tmp_path, monkeypatch):
    """Ctrl-C between a target's check of the stop and its harness entering RUNNING (run()'s SIGINT to the running
    harnesses then misses it, and so does the terminal's, sent before it existed): the target sends the SIGINT
    itself, once, and starts no other harness."""
    import signal
    import threading

    import fuzz.run as fuzz_run

    monkeypatch.setattr(fuzz_run, "STOP", threading.Event())
    started = []

    class Harness:  # Ctrl-C lands while it starts; it runs until it gets a SIGINT
        pid = 0

        def __init__(self, command, **options):
            fuzz_run.STOP.set()
            self.signals: list[int] = []
            started.append(self)

        def send_signal(self, sig: int) -> None:
            self.signals.append(sig)

        def wait(self) -> int:
            return -signal.SIGINT if self.signals else 0

    monkeypatch.setattr(fuzz_run.subprocess, "Popen", Harness)
    result = fuzz_run.run_target("bvh", tmp_path, 300, 30, 2048)
    assert [h.signals for h in started] == [[signal.SIGINT]]
    assert result.stops == ["interrupted (Ctrl-C)"] and result.execs == 0


def test_campaigns_side_by_side_count_every_run_in_totals(tmp_path):
    """Four processes add 25 runs each to one totals.json at the same time (the lock file): all 100 are counted."""
    import json
    import subprocess

    from fuzz.run import environment

    script = ("import sys; from pathlib import Path; from fuzz.run import Result, add_totals\n"
              "for _ in range(25): add_totals(Path(sys.argv[1]), [Result('bvh', execs=3, seconds=0.5)])")
    procs = [subprocess.Popen([sys.executable, "-c", script, str(tmp_path)], cwd=REPO, env=environment())
             for _ in range(4)]
    assert [p.wait(timeout=120) for p in procs] == [0] * 4
    row = json.loads((tmp_path / "totals.json").read_text())["bvh"]
    assert (row["runs"], row["execs"], row["seconds"]) == (100, 300, 50.0)
