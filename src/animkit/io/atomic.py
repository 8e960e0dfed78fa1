"""Atomic output files: write under a temporary name in the destination folder, then rename.

A reader never sees a half-written file, and a failed write leaves nothing behind: the
temporary file (and anything a writer made beside it under the temporary name, such as its own
``.part`` file) is removed when the block raises.  ``os.replace`` is atomic on one file system,
which is why the temporary file lives in the destination folder.
"""

from __future__ import annotations

import glob
import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def temporary_name(path: Path) -> Path:
    """A hidden name beside ``path`` that keeps its suffix (writers choose the format by it)."""
    return path.with_name(f".{path.stem}.{os.getpid()}-{secrets.token_hex(4)}.tmp{path.suffix}")


@contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on an error it is removed."""
    path = Path(path)
    tmp = temporary_name(path)
    done = False
    try:
        yield tmp
        os.replace(tmp, path)
        done = True
    finally:
        if not done:
            for leftover in path.parent.glob(glob.escape(tmp.name) + "*"):
                leftover.unlink(missing_ok=True)
