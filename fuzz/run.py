"""Run fuzz campaigns for a set time: ``python -m fuzz run [TARGET ...] --seconds N [--runs M] [--jobs 1]``.

Each target runs as its own ``fuzz.harness`` process for N seconds, or until M executions
when ``--runs`` is given (restarted if libFuzzer stops early on a hang or the memory limit),
over ``WORK/corpus/TARGET`` (grown by the fuzzer) and the generated seeds in ``WORK/seeds/TARGET``.
Printed per target: executions, coverage (libFuzzer's ``cov:`` edges and ``ft:`` features at the
end), outcomes and findings.  Findings and libFuzzer's ``timeout-*`` / ``oom-*`` inputs go under
``WORK/findings/TARGET``; the totals over every run so far are kept in ``WORK/totals.json``.  WORK defaults to ``fuzz/runs``
(git-ignored).  Ctrl-C stops every harness; what ran is counted and reported (exit status 130).
``python -m fuzz replay TARGET FILE ...`` runs saved inputs through the check.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from fuzz.targets import TARGETS

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DEFAULT_WORK = HERE / "runs"
_COV = re.compile(rb"cov: (\d+) ft: (\d+)")
_EXECS = re.compile(rb"stat::number_of_executed_units: (\d+)")
_DONE = re.compile(rb"Done (\d+) runs")


STOP = threading.Event()
"""Set on Ctrl-C: every target stops after its harness has, and what ran is counted."""
RUNNING: set[subprocess.Popen[bytes]] = set()


@dataclass
class Result:
    """What one target's runs did: ``execs`` summed over restarts, coverage from the last one."""

    target: str
    execs: int = 0
    cov: int = 0
    ft: int = 0
    seconds: float = 0.0
    outcomes: dict[str, int] = field(default_factory=dict)
    findings: list[str] = field(default_factory=list)
    stops: list[str] = field(default_factory=list)
    unplaced: dict[str, int] = field(default_factory=dict)


def parse_log(text: bytes) -> tuple[int | None, int, int]:
    """(executions or None, cov, ft) from a libFuzzer log."""
    cov = _COV.findall(text)
    execs = _EXECS.findall(text) or _DONE.findall(text)
    last = cov[-1] if cov else (b"0", b"0")
    return (int(execs[-1]) if execs else None), int(last[0]), int(last[1])


def environment() -> dict[str, str]:
    env = dict(os.environ)
    paths = [str(REPO / "src"), str(REPO)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
    env["PYTHONPATH"] = os.pathsep.join(paths)
    return env


def fuzzer_command(target: str, work: Path, seconds: int, timeout: int, rss_limit_mb: int,
                   runs: int | None = None) -> list[str]:
    seeds = work / "seeds"
    findings = work / "findings" / target
    corpus = work / "corpus" / target
    corpus.mkdir(parents=True, exist_ok=True)
    findings.mkdir(parents=True, exist_ok=True)
    return [sys.executable, "-m", "fuzz.harness", target, "--work", str(work),
            f"-max_total_time={seconds}", f"-timeout={timeout}", f"-rss_limit_mb={rss_limit_mb}",
            f"-max_len={TARGETS[target].max_len}", f"-dict={seeds / f'{target}.dict'}", "-print_final_stats=1",
            "-print_pcs=0", f"-artifact_prefix={findings}/", *([f"-runs={runs}"] if runs else []),
            str(corpus), str(seeds / target)]


def finding_files(work: Path, target: str, since: float = 0.0) -> list[str]:
    """The findings kept for ``target`` (signature folders and libFuzzer's crash / timeout / oom inputs) that were
    made or hit again after ``since`` (a time.time()); older ones stay on disk for ``replay``."""
    folder = work / "findings" / target
    if not folder.is_dir():
        return []
    out = []
    for entry in sorted(folder.iterdir()):
        stamp = entry / "count" if entry.is_dir() else entry
        if not stamp.exists() or stamp.stat().st_mtime < since:
            continue
        if entry.is_dir() and (entry / "finding.txt").exists():
            out.append(f"{entry}: {(entry / 'finding.txt').read_text().splitlines()[0]}")
        elif entry.name.startswith(("crash-", "timeout-", "oom-", "leak-", "slow-unit-")):
            out.append(str(entry))
    return out


def remove_scratch(target: str, pid: int) -> None:
    """Delete the scratch folder of the harness process ``pid``."""
    import shutil
    import tempfile

    from fuzz.harness import scratch_prefix, scratch_root

    for folder in Path(scratch_root() or tempfile.gettempdir()).glob(scratch_prefix(target, pid) + "*"):
        shutil.rmtree(folder, ignore_errors=True)


def run_target(target: str, work: Path, seconds: int, timeout: int, rss_limit_mb: int,
               runs: int | None = None) -> Result:
    """Fuzz ``target`` for ``seconds`` of wall time, or until ``runs`` executions when given, whichever comes
    first (restarting after a libFuzzer stop)."""
    result = Result(target)
    log_dir = work / "logs"
    log_dir.mkdir(parents=True, exist_ok=True)
    stats_path = work / "stats" / f"{target}.json"
    start, since = time.monotonic(), time.time()
    while ((left := seconds - int(time.monotonic() - start)) > 0 and (runs is None or result.execs < runs)
           and not STOP.is_set()):
        stats_path.unlink(missing_ok=True)
        log = log_dir / f"{target}-{time.strftime('%Y%m%d-%H%M%S')}.log"
        with open(log, "wb") as fh:
            command = fuzzer_command(target, work, max(left, 1), timeout, rss_limit_mb,
                                     None if runs is None else runs - result.execs)
            proc = subprocess.Popen(command, cwd=REPO,
                                    env=environment(), stdout=fh, stderr=subprocess.STDOUT)
            RUNNING.add(proc)
            if STOP.is_set():  # Ctrl-C came while it started: run()'s SIGINT to the harnesses running missed it
                proc.send_signal(signal.SIGINT)
            rc = proc.wait()
            RUNNING.discard(proc)
        remove_scratch(target, proc.pid)
        text = log.read_bytes()
        execs, cov, ft = parse_log(text)
        stats = json.loads(stats_path.read_text()) if stats_path.exists() else {}
        result.execs += execs if execs is not None else stats.get("execs", 0)
        result.cov, result.ft = max(result.cov, cov), max(result.ft, ft)
        for key in ("loaded", "error", "unsupported", "findings"):
            result.outcomes[key] = result.outcomes.get(key, 0) + stats.get(key, 0)
        for reason, n in stats.get("unplaced_errors", {}).items():
            result.unplaced[reason] = result.unplaced.get(reason, 0) + n
        if STOP.is_set():
            result.stops.append("interrupted (Ctrl-C)")
            break
        if rc != 0:
            tail = [line for line in text.decode(errors="replace").splitlines() if "ERROR" in line or "Error" in line]
            result.stops.append(f"rc {rc}: {tail[-1] if tail else 'see ' + str(log)}")
            if not tail and b"INITED" not in text:
                break  # it did not even start: do not spin
    result.seconds = round(time.monotonic() - start, 1)
    result.findings = finding_files(work, target, since)
    return result


def add_totals(work: Path, results: list[Result]) -> dict[str, dict[str, float]]:
    """Add these runs to ``WORK/totals.json`` (executions and seconds per target, best coverage) and return it.
    Campaigns running side by side on one WORK take turns (a lock file), and the file is replaced whole."""
    import fcntl

    path = work / "totals.json"
    with open(work / "totals.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        totals = json.loads(path.read_text()) if path.exists() else {}
        for r in results:
            row = totals.setdefault(r.target, {"execs": 0, "seconds": 0.0, "cov": 0, "ft": 0, "runs": 0})
            row["execs"] += r.execs
            row["seconds"] = round(row["seconds"] + r.seconds, 1)
            row["cov"], row["ft"] = max(row["cov"], r.cov), max(row["ft"], r.ft)
            row["runs"] += 1
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(totals, indent=1, sort_keys=True))
        os.replace(tmp, path)
    return totals


def report(results: list[Result], totals: dict[str, dict[str, float]]) -> str:
    lines = [f"{'target':<13} {'execs':>9} {'exec/s':>7} {'cov':>6} {'ft':>7} {'loaded':>7} {'error':>8} "
             f"{'unsup':>6} {'findings':>8} {'total execs':>12}"]
    for r in results:
        o = r.outcomes
        rate = r.execs / r.seconds if r.seconds else 0.0
        lines.append(f"{r.target:<13} {r.execs:>9} {rate:>7.0f} {r.cov:>6} {r.ft:>7} {o.get('loaded', 0):>7} "
                     f"{o.get('error', 0):>8} {o.get('unsupported', 0):>6} {len(r.findings):>8} "
                     f"{int(totals[r.target]['execs']):>12}")
    for r in results:
        if r.unplaced:
            top = sorted(r.unplaced.items(), key=lambda kv: -kv[1])[:3]
            lines.append(f"{r.target}: {sum(r.unplaced.values())} FormatErrors without a line or offset, most often "
                         + "; ".join(f"{n} x {reason!r}" for reason, n in top))
        lines += [f"{r.target}: stopped early, {stop}" for stop in r.stops]
        lines += [f"{r.target}: FINDING {f}" for f in r.findings]
    return "\n".join(lines)


def run(targets: list[str], seconds: int, jobs: int = 1, work: Path = DEFAULT_WORK, timeout: int = 2,
        rss_limit_mb: int = 2048, runs: int | None = None) -> list[Result]:
    """Fuzz each target for ``seconds`` (or ``runs`` executions, the first reached; ``jobs`` targets at a time);
    seeds are regenerated first."""
    from fuzz.seeds import write_seeds

    STOP.clear()  # a Ctrl-C of an earlier campaign in this process stopped that one only
    write_seeds(work / "seeds")
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = [pool.submit(run_target, t, work, seconds, timeout, rss_limit_mb, runs) for t in targets]
        try:
            return [f.result() for f in futures]
        except KeyboardInterrupt:  # stop the harnesses (libFuzzer prints its final stats) and keep what ran
            STOP.set()
            for f in futures:
                f.cancel()
            for proc in list(RUNNING):
                proc.send_signal(signal.SIGINT)
            return [f.result() for f in futures if not f.cancelled()]


def replay(target: str, files: list[Path]) -> int:
    """Run saved inputs through ``fuzz.targets.check``; prints each outcome, returns how many were findings."""
    import tempfile
    import traceback

    from fuzz.targets import Finding, check

    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for f in files:
            started = time.process_time()
            try:
                outcome = check(TARGETS[target], f.read_bytes(), Path(tmp))
            except Finding as exc:
                bad += 1
                outcome = "FINDING\n" + "".join(traceback.format_exception(exc))
            print(f"{f}: {outcome} ({time.process_time() - started:.2f} s CPU)")
    return bad


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fuzz", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    go = sub.add_parser("run", help="fuzz targets for a set time")
    go.add_argument("targets", nargs="*", metavar="TARGET", help=f"default: all ({', '.join(TARGETS)})")
    go.add_argument("--seconds", type=int, default=60, help="wall-clock seconds per target (default 60)")
    go.add_argument("--runs", type=int, default=None,
                    help="stop a target after this many executions (or --seconds, the first reached)")
    go.add_argument("--jobs", type=int, default=1, help="targets fuzzed at the same time (default 1)")
    go.add_argument("--work", type=Path, default=DEFAULT_WORK, help="corpora, findings, logs (default fuzz/runs)")
    go.add_argument("--timeout", type=int, default=2, help="libFuzzer -timeout, seconds per input (default 2)")
    go.add_argument("--rss-limit-mb", type=int, default=2048, help="libFuzzer -rss_limit_mb (default 2048)")
    again = sub.add_parser("replay", help="run saved inputs through the check")
    again.add_argument("target", choices=sorted(TARGETS))
    again.add_argument("files", nargs="+", type=Path)
    args = parser.parse_args(argv)
    if args.command == "replay":
        return 1 if replay(args.target, args.files) else 0
    unknown = [t for t in args.targets if t not in TARGETS]
    if unknown:
        parser.error(f"unknown target(s) {', '.join(unknown)}; known: {', '.join(TARGETS)}")
    results = run(args.targets or list(TARGETS), args.seconds, args.jobs, args.work, args.timeout, args.rss_limit_mb,
                  args.runs)
    print(report(results, add_totals(args.work, results)))
    if STOP.is_set():
        return 130
    return 1 if any(r.findings for r in results) else 0
