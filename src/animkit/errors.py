"""Exceptions and warnings raised by animkit.

The tree::

    AnimkitError(Exception)            everything animkit raises on purpose
    +-- FormatError(AnimkitError, ValueError)
    |       a file is malformed; carries ``path`` and ``offset`` (byte offset,
    |       or ``line`` for text formats) and a one-line reason
    +-- UnsupportedFeatureError(AnimkitError)
    |       a valid file uses something animkit does not read (yet)
    +-- ValidationError(AnimkitError, ValueError)
    |       a Scene breaks an invariant (see ``animkit.scene.validate``)
    +-- MissingDependencyError(AnimkitError, ImportError)
    |       an optional extra is not installed; the message names the pip command
    +-- FormatLimitError(AnimkitError, ValueError)
    |       a Scene does not fit a format it is written to (MD2's 2048 vertices ...)
    +-- OutputExistsError(AnimkitError, FileExistsError)
            an output file is there already and overwriting was not asked for

    LossyConversionWarning(UserWarning)  a conversion dropped or approximated data
    SlowPathWarning(RuntimeWarning)      the compiled kernels are not built: NumPy runs instead
"""

from __future__ import annotations

import os
import zipfile
import zlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from types import ModuleType

SourcePath = str | os.PathLike[str] | None
"""The file an error is about, as loaders pass it along (None: not known here; the registry adds it)."""


class AnimkitError(Exception):
    """Base of every error animkit raises on purpose."""


class FormatError(AnimkitError, ValueError):
    """A malformed file.

    ``path`` names the file, ``offset`` the byte offset (binary formats) and
    ``line`` the 1-based line (text formats) where the problem was found.
    """

    def __init__(
        self,
        reason: str,
        path: SourcePath = None,
        offset: int | None = None,
        line: int | None = None,
    ) -> None:
        self.reason = reason
        self.path = None if path is None else os.fspath(path)
        self.offset = offset
        self.line = line
        super().__init__(str(self))

    def __str__(self) -> str:
        where = []
        if self.path is not None:
            where.append(self.path)
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.offset is not None:
            where.append(f"byte {self.offset}")
        prefix = ": ".join([", ".join(where)]) if where else ""
        return f"{prefix}: {self.reason}" if prefix else self.reason

    def with_path(self, path: str | os.PathLike[str]) -> FormatError:
        """Return a copy naming ``path`` (for readers that parse bytes first)."""
        return FormatError(self.reason, path, self.offset, self.line)


class UnsupportedFeatureError(AnimkitError):
    """A valid file uses a feature animkit does not support."""


class ValidationError(AnimkitError, ValueError):
    """A Scene breaks one of its invariants; ``findings`` lists them all."""

    def __init__(self, findings: list[str]) -> None:
        self.findings = list(findings)
        super().__init__("; ".join(self.findings))


class MissingDependencyError(AnimkitError, ImportError):
    """An optional dependency is missing; the message gives the install hint."""

    def __init__(self, feature: str, extra: str, module: str) -> None:
        self.feature = feature
        self.extra = extra
        self.module = module
        super().__init__(
            f"{feature} needs the optional package {module!r}: "
            f"pip install 'animkit[{extra}]'"
        )


class LossyConversionWarning(UserWarning):
    """A conversion approximated or dropped data; the message says what."""


class SlowPathWarning(RuntimeWarning):
    """animkit's compiled kernels are not available here, so the (slower) NumPy code runs; said once."""


def require(module: str, feature: str, extra: str) -> ModuleType:
    """Import an optional dependency or raise MissingDependencyError."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(feature, extra, module.split(".")[0]) from exc


class FormatLimitError(AnimkitError, ValueError):
    """A Scene does not fit the limits of the format it is written to; the message names the limit."""


class OutputExistsError(AnimkitError, FileExistsError):
    """An output file exists and overwriting was not asked for (``--force``)."""


ZIP_ERRORS: tuple[type[BaseException], ...] = (
    zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError, OSError, ValueError, OverflowError,
    zlib.error, RuntimeError)
"""What ``zipfile`` raises on a damaged or unusable archive: zlib.error for a corrupt deflate stream,
NotImplementedError for an unknown compression, RuntimeError for an encrypted member (password required)."""
