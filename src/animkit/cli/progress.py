"""Progress of long work, on stderr: a rich bar on a terminal, plain lines in a pipe.

    with steps("demo", total=5) as step:
        step("baking frames")        # a terminal: the bar advances; a pipe: "demo: baking frames (2/5)"

``frames(...)`` is the same for a count of items (frames rendered, files converted): in a
pipe it prints a line every tenth of the way, so a log shows the run moving without a
line per frame.  ``enabled=False`` (``--quiet``, ``--json``) prints nothing.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TextIO


def _terminal(stream: TextIO) -> bool:
    return bool(getattr(stream, "isatty", lambda: False)())


@contextmanager
def steps(what: str, total: int, enabled: bool = True, stream: TextIO | None = None) -> Iterator[Callable[[str], None]]:
    """Yields ``step(description)``: one call per stage of ``total`` stages of ``what``."""
    out = stream or sys.stderr
    if not enabled:
        yield lambda _description: None
        return
    if _terminal(out):
        with _bar(what, total, out) as (bar, task):
            yield lambda description: bar.update(task, advance=1, description=f"{what}: {description}")
        return
    count = [0]
    started = time.perf_counter()

    def line(description: str) -> None:
        count[0] += 1
        print(f"{what}: {description} ({count[0]}/{total}, {time.perf_counter() - started:.1f} s)", file=out, flush=True)

    yield line


@contextmanager
def frames(what: str, total: int, enabled: bool = True, stream: TextIO | None = None) -> Iterator[Callable[[], None]]:
    """Yields ``advance()``: one call per item of ``total``; a pipe gets a line at every 10 %."""
    out = stream or sys.stderr
    if not enabled or total <= 1:
        yield lambda: None
        return
    if _terminal(out):
        with _bar(what, total, out) as (bar, task):
            yield lambda: bar.advance(task)
        return
    done = [0]
    started = time.perf_counter()
    marks = {max(1, (total * k) // 10) for k in range(1, 11)}

    def advance() -> None:
        done[0] += 1
        if done[0] in marks:
            rate = done[0] / max(time.perf_counter() - started, 1e-9)
            print(f"{what}: {done[0]}/{total} ({rate:.1f}/s)", file=out, flush=True)

    yield advance


@contextmanager
def _bar(what: str, total: int, out: TextIO) -> Iterator[tuple[Any, Any]]:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   console=Console(file=out), transient=True)
    with bar:
        yield bar, bar.add_task(what, total=total)
