"""One coverage-guided atheris harness: ``python -m fuzz.harness TARGET --work DIR [libFuzzer flags] [corpus dirs]``.

Every input goes through ``fuzz.targets.check``.  A finding (see ``fuzz.targets``) is written
under ``DIR/findings/TARGET/<signature>/`` (the first input, its traceback, a count) and the
campaign goes on; libFuzzer itself stops on a hang (``-timeout``, wall clock) or on the
process passing ``-rss_limit_mb``, writing ``timeout-*`` / ``oom-*`` beside them.  The
harness adds two per-input checks that do not depend on the machine's load: more than
``CPU_LIMIT_S`` of CPU time, or a resident-memory peak more than ``MEMORY_BOUND`` above the
memory before the load.  Counts go to ``DIR/stats/TARGET.json`` about once a second.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import resource
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy  # noqa: F401 - imported before instrumentation so that only animkit is instrumented

CPU_LIMIT_S = 2.0
MEMORY_SLACK = 64 << 20
MEMORY_PER_BYTE = 20
PAGE = os.sysconf("SC_PAGE_SIZE")


class CpuLimit(BaseException):
    """Raised by the SIGPROF timer inside a load past ``CPU_LIMIT_S`` (a BaseException: no loader catches it)."""


def _cpu_limit(signum: int, frame: object) -> None:
    raise CpuLimit(f"more than {CPU_LIMIT_S} s of CPU time")


def _rss() -> int:
    with open("/proc/self/statm", "rb") as fh:
        return int(fh.read().split()[1]) * PAGE


def _peak() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def scratch_root() -> str | None:
    """A RAM-backed folder for the per-input files when there is one (rewriting a file on ext4 costs ms)."""
    shm = Path("/dev/shm")
    return str(shm) if shm.is_dir() and os.access(shm, os.W_OK) else None


def scratch_prefix(target_name: str, pid: int) -> str:
    """The name start of a harness process's scratch folder (``fuzz.run`` removes it when the process ends:
    libFuzzer leaves through C's exit(), past Python's clean-up)."""
    return f"animkit-fuzz-{target_name}-{pid}-"


def signature(exc: BaseException) -> str:
    """Where a finding comes from: the root exception's type and its innermost animkit frame."""
    root = exc.__cause__ or exc
    frames = [f for f in traceback.extract_tb(root.__traceback__) if "animkit" in f.filename]
    where = f"{Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else re.sub(r"\d+", "N", str(exc))[:80]
    return f"{type(root).__name__}@{where}"


class Campaign:
    """Counts and finding files for one target in one process."""

    def __init__(self, target_name: str, work: Path) -> None:
        from fuzz.targets import TARGETS

        self.target = TARGETS[target_name]
        self.findings = work / "findings" / target_name
        self.stats_path = work / "stats" / f"{target_name}.json"
        self.findings.mkdir(parents=True, exist_ok=True)
        self.stats_path.parent.mkdir(parents=True, exist_ok=True)
        self.scratch = Path(tempfile.mkdtemp(prefix=scratch_prefix(target_name, os.getpid()), dir=scratch_root()))
        self.counts: dict[str, int] = {"execs": 0, "loaded": 0, "error": 0, "unsupported": 0, "findings": 0}
        self.signatures: dict[str, int] = {}
        self.started = self.flushed = time.monotonic()
        self.rss, self.peak = _rss(), _peak()

    def record(self, data: bytes, sig: str, detail: str) -> None:
        """Count a finding; the first input of each signature is kept with ``detail`` (a traceback or a measure)."""
        self.counts["findings"] += 1
        self.signatures[sig] = self.signatures.get(sig, 0) + 1
        folder = self.findings / hashlib.sha1(sig.encode()).hexdigest()[:12]
        if not folder.exists():
            folder.mkdir()
            (folder / "input").write_bytes(data)
            (folder / "finding.txt").write_text(f"{sig}\n\n{detail}\n")
            print(f"FINDING {self.target.name} {sig} -> {folder}", file=sys.stderr, flush=True)
        (folder / "count").write_text(str(self.signatures[sig]))

    def one(self, data: bytes) -> None:
        from fuzz.targets import Finding, check  # imported (and instrumented) by main before the first input

        rss, peak = self.rss, self.peak  # measured after the previous input: syscalls cost 0.1-0.3 ms here
        signal.setitimer(signal.ITIMER_PROF, CPU_LIMIT_S)
        try:
            outcome = check(self.target, data, self.scratch)
        except Finding as exc:
            outcome = "finding"
            self.record(data, signature(exc), "".join(traceback.format_exception(exc)))
        except CpuLimit as exc:
            outcome = "finding"
            self.record(data, "slow", f"{len(data)} bytes: " + "".join(traceback.format_exception(exc)))
        finally:
            signal.setitimer(signal.ITIMER_PROF, 0)
        self.rss, self.peak = _rss(), _peak()
        if self.peak > peak and self.peak - rss > MEMORY_SLACK + MEMORY_PER_BYTE * len(data):
            self.record(data, "memory", f"{len(data)} bytes: peak {(self.peak - rss) >> 20} MiB over the start")
        self.counts["execs"] += 1
        if outcome != "finding":
            self.counts[outcome] += 1
        if time.monotonic() - self.flushed > 1.0:
            self.flush()

    def flush(self) -> None:
        from fuzz.targets import UNPLACED

        self.flushed = time.monotonic()
        state = {"target": self.target.name, **self.counts, "seconds": round(self.flushed - self.started, 1),
                 "signatures": self.signatures, "peak_rss_mb": self.peak >> 20,
                 "unplaced_errors": dict(UNPLACED.most_common(20))}
        tmp = self.stats_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(state, indent=1))
        os.replace(tmp, self.stats_path)


def animkit_modules() -> list[str]:
    """Every module name of the animkit package, from its files (nothing is imported)."""
    import importlib.util

    root = Path(importlib.util.find_spec("animkit").origin).parent
    names = []
    for f in sorted(root.rglob("*.py")):
        parts = f.relative_to(root.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def main(argv: list[str]) -> None:
    import atheris

    name, work = argv[1], Path(argv[3] if argv[2] == "--work" else "fuzz/runs")
    rest = argv[4:] if argv[2] == "--work" else argv[2:]
    from fuzz.targets import TARGETS, uninstrumented

    with atheris.instrument_imports(include=["animkit"], exclude=uninstrumented(TARGETS[name], animkit_modules())):
        import animkit
        import animkit.io.gltf.reader
        import animkit.io.quake.player
        import animkit.scene.validate

        animkit.formats()
    campaign = Campaign(name, work)
    signal.signal(signal.SIGPROF, _cpu_limit)
    atheris.Setup([argv[0], *rest], campaign.one)
    atheris.Fuzz()


if __name__ == "__main__":
    main(sys.argv)
