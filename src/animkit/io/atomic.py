"""Outputs written atomically, as one unit with their sidecars.

``Outputs`` reserves every file a command will write (a .gltf with its .bin and
textures, a run of numbered PNGs, a demo folder's files): each is written under a
unique temporary name in its own target folder (``.STEM.XXXXXX.part.EXT``, made with
``tempfile.mkstemp``, so two runs to one output never share one), and ``commit()``
moves them into place with ``os.replace`` (atomic on POSIX), sidecars first and the
first-reserved, main file last, so a reader never finds a main file whose sidecars
are missing.  Leaving the ``with`` block by an exception or Ctrl-C
(``KeyboardInterrupt``) removes every temporary; nothing that existed is touched.
A target that exists is refused (``FileExistsError`` naming it) before anything is
written, unless ``overwrite``.  Missing target folders are made.

    with Outputs(overwrite=args.force) as out:
        tmp = out.reserve(path)        # write the bytes to tmp
        out.commit()                   # or let the block end: commit happens on a clean exit
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType

from animkit.errors import OutputExistsError


def _file_mode() -> int:
    """0o666 less the process's umask: the mode ``open(path, "w")`` gives a new file."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


FILE_MODE = _file_mode()


class Outputs:
    """Files written together: reserved, written to temporaries, then renamed into place."""

    def __init__(self, overwrite: bool = False) -> None:
        self.overwrite = overwrite
        self._pending: list[tuple[Path, Path]] = []  # (temporary, target)
        self.written: list[Path] = []

    def check(self, target: str | os.PathLike[str]) -> Path:
        """``target`` as a Path, refused when it exists and ``overwrite`` is off."""
        path = Path(target)
        if not self.overwrite and (path.exists() or path.is_symlink()):
            raise OutputExistsError(f"{path} exists; pass --force to overwrite it")
        if any(t == path for _, t in self._pending):
            raise ValueError(f"{path} is written twice by one command")
        return path

    def reserve(self, target: str | os.PathLike[str]) -> Path:
        """A unique temporary file beside ``target`` (created, empty) to write ``target``'s bytes to."""
        path = self.check(target)
        path.parent.mkdir(parents=True, exist_ok=True)
        # the target's extension kept last: writers that pick the format by name (ffmpeg, Pillow) still can
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}", dir=path.parent)
        os.fchmod(fd, FILE_MODE)  # mkstemp makes 0600: the output gets the permissions open() would give it
        os.close(fd)
        self._pending.append((Path(tmp), path))
        return Path(tmp)

    def commit(self) -> list[Path]:
        """Move every temporary into place (the first reserved last); returns the targets."""
        pending, self._pending = self._pending, []
        try:
            for tmp, target in [*pending[1:], *pending[:1]]:
                os.replace(tmp, target)
                self.written.append(target)
        except BaseException:
            self._pending = [(tmp, t) for tmp, t in pending if tmp.exists()]
            self.discard()
            raise
        return list(self.written)

    def discard(self) -> None:
        """Remove every temporary not yet committed."""
        pending, self._pending = self._pending, []
        for tmp, _ in pending:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if kind is None:
            self.commit()
        else:  # any exception, KeyboardInterrupt included: nothing half-written stays
            self.discard()


@contextlib.contextmanager
def atomic_file(target: str | os.PathLike[str], overwrite: bool = False) -> Iterator[Path]:
    """One file written atomically: yields the temporary path to write; renamed into place on success."""
    with Outputs(overwrite) as out:
        yield out.reserve(target)


def check_target(path: Path, force: bool) -> None:
    """Refuse an existing ``path`` (OutputExistsError) unless ``force``, and a missing folder."""
    if path.exists() and not force:
        raise OutputExistsError(f"{path} exists; pass --force to overwrite it")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path.parent}: no such folder for the output")


def atomic_bytes(path: str | os.PathLike[str], data: bytes, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (``Outputs``); returns the path."""
    path = Path(path)
    with atomic_file(path, overwrite=force) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return path


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike[str], force: bool = False) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``: write ``folder / path.name`` (and any sibling files) there.

    On success every file is moved next to ``path`` (existing ones only with ``force``), ``path``
    itself last; on error, KeyboardInterrupt included, the folder and all in it are removed.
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
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(p, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
