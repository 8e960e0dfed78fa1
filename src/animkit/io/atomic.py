"""Atomic outputs: a file appears complete under its name, or not at all.

The pattern (docs/techniques.md 10; atomicwrites' README, the stdlib recipe):
write under a temporary name in the *target's own folder* (same filesystem),
flush and fsync, then ``os.replace`` it onto the final name; on any error,
KeyboardInterrupt included, the temporary file is removed and the target is left
as it was.  An existing target is an error unless ``force``.

``atomic_bytes(path, data)`` writes one file; ``atomic_folder(path)`` yields a
temporary folder beside ``path`` for writers that make several files (a .gltf
with its .bin and textures): each file written there is moved into place, the
one named like ``path`` last.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from animkit.errors import OutputExistsError


def check_target(path: Path, force: bool) -> None:
    if path.exists() and not force:
        raise OutputExistsError(f"{path} exists; pass --force to overwrite it")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path.parent}: no such folder for the output")


def _fsync(path: Path) -> None:
    with open(path, "rb") as fh:
        os.fsync(fh.fileno())


def atomic_bytes(path: str | os.PathLike[str], data: bytes, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (see the module docstring); returns the path."""
    path = Path(path)
    check_target(path, force)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:  # noqa: BLE001 - KeyboardInterrupt too: never leave the temporary file behind
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike[str], force: bool = False) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``: write ``folder / path.name`` (and any sibling files) there.

    On success every file is moved next to ``path`` (existing ones only with
    ``force``), ``path`` itself last; on error the folder and all in it are removed.
    """
    path = Path(path)
    check_target(path, force)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent))
    try:
        yield tmp
        made = sorted((p for p in tmp.rglob("*") if p.is_file()), key=lambda p: p.relative_to(tmp) == Path(path.name))
        targets = [path.parent / p.relative_to(tmp) for p in made]
        for target in targets:
            if target != path and target.exists() and not force:
                raise OutputExistsError(f"{target} exists; pass --force to overwrite it")
        for p, target in zip(made, targets, strict=True):
            _fsync(p)
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(p, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
