"""The run's memory: ``OUT/animkit-batch.jsonl``, one JSON object a line, appended as results arrive.

A row is written when a model is handed to a worker (status "started": its source, size,
modification time, the operation's key and its outputs) and when its result comes back
("done" or "failed", with the sha256, timings, the error and its reason).  Only the
coordinating process writes, one line at a time, flushed at once (and synced to disk every
second and at the end); a line cut short by a crash is ignored when read.  The latest row
of a source is its state:

- "done" with the same key, size and modification time (or, when only the time changed,
  the same sha256) and its outputs present: skipped on the next run;
- "started": the run stopped (Ctrl-C, a dead worker or machine) while it was in flight.  Its
  outputs did not exist when it was handed out (that is checked before), so any there now
  are that run's own work and may be replaced;
- anything else is done again, and an output that exists is refused without --force.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

MANIFEST = "animkit-batch.jsonl"


class Manifest:
    """The run's JSON-lines manifest in OUT: a row per model handed out and per result, appended as they come."""

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.path = Path(out) / MANIFEST
        self._fh: Any = None
        self._synced = 0.0

    def latest(self) -> dict[str, dict[str, Any]]:
        """The last row of every source (rows that do not parse, a cut-off last line, are skipped)."""
        state: dict[str, dict[str, Any]] = {}
        for row in self.rows():
            state[row["source"]] = row
        return state

    def rows(self) -> list[dict[str, Any]]:
        if not self.path.exists():
            return []
        rows = []
        with open(self.path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    row = json.loads(line)
                except ValueError:
                    continue
                if isinstance(row, dict) and isinstance(row.get("source"), str):
                    rows.append(row)
        return rows

    def append(self, row: dict[str, Any]) -> None:
        if self._fh is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = open(self.path, "a", encoding="utf-8")
        self._fh.write(json.dumps(row, default=str, separators=(",", ":")) + "\n")
        self._fh.flush()
        if time.monotonic() - self._synced > 1.0:
            os.fsync(self._fh.fileno())
            self._synced = time.monotonic()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None

    def __enter__(self) -> Manifest:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
