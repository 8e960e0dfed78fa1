"""The format registry: detection by content, then by extension; lazy loading.

A format module defines ``FORMAT = Format(...)`` (or ``FORMATS``, a tuple of them).  Built-in modules are listed
in ``BUILTIN_MODULES`` and imported on first use, so a format whose module (or
optional dependency) is missing costs nothing until it is asked for.
"""

from __future__ import annotations

import gc
import importlib
import os
import stat
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from animkit.errors import AnimkitError, FormatError, UnsupportedFeatureError
from animkit.io.binary import read_file
from animkit.io.paths import as_path
from animkit.scene.model import Animation, Scene

SNIFF_BYTES = 64

BUILTIN_MODULES = (
    "animkit.io.x",
    "animkit.io.tds",
    "animkit.io.quake.formats",
    "animkit.io.bvh",
    "animkit.io.md5",
    "animkit.io.collada",
    "animkit.io.fbx",
    "animkit.io.gltf",
)


@dataclass
class Format:
    """One file format.

    sniff(head: bytes) -> bool looks at the first ``SNIFF_BYTES`` bytes;
    load(path, **options) -> Scene; save(scene, path, **options) -> None.
    ``accepts_dir`` marks formats that load a folder (Quake 3 players).
    ``load_needs`` / ``save_needs``: (module, extra) of an optional dependency
    that reading / writing imports, empty when NumPy is enough.
    ``folder_members``: the formats of the files a folder of this format is
    made of (they are parts there, not models of their own; default: its own).
    ``part_clips``: a format whose scenes play a clip per body part (Quake 3
    players: legs and torso) names the parts and their default clips, and
    ``combine_clips(scene, **{part: clip name})`` builds the Animation playing them.
    ``checks_finite``: ``load`` itself rejects non-finite numbers (e.g. it runs ``validate``, whose
    first check is ``nonfinite``), so ``animkit.load`` does not look at every array a second time.
    """

    name: str
    extensions: tuple[str, ...]
    sniff: Callable[[bytes], bool] | None = None
    load: Callable[..., Scene] | None = None
    save: Callable[..., None] | None = None
    accepts_dir: Callable[[Path], bool] | None = None
    description: str = ""
    options: dict[str, str] = field(default_factory=dict)
    load_needs: tuple[str, str] | tuple[()] = ()
    save_needs: tuple[str, str] | tuple[()] = ()
    folder_members: tuple[str, ...] = ()
    part_clips: dict[str, str] = field(default_factory=dict)
    combine_clips: Callable[..., Animation] | None = None
    checks_finite: bool = False


_FORMATS: dict[str, Format] = {}
_loaded_builtins = False


class gc_paused:  # used as a function: ``with gc_paused():``
    """No cyclic garbage collection inside (restored after, also on errors).

    A load builds tens of thousands of small objects (tokens, records, arrays)
    and keeps them; the collector would walk them again and again (in a text
    .x of many small objects, that was half the parse time, and it grew faster
    than the file).  Loaders make no reference cycles to wait for.  A class rather than a generator
    context manager: entering and leaving it is a per-load cost.
    """

    __slots__ = ("_was_enabled",)

    def __enter__(self) -> None:
        self._was_enabled = gc.isenabled()
        gc.disable()

    def __exit__(self, *exc: object) -> None:
        if self._was_enabled:
            gc.enable()


def register(fmt: Format) -> Format:
    """Add (or replace) a format; returns it."""
    _FORMATS[fmt.name] = fmt
    return fmt


def _ensure_builtins() -> None:
    global _loaded_builtins
    if _loaded_builtins:
        return
    _loaded_builtins = True
    for name in BUILTIN_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue  # this format is not part of the installed package
            raise
        for fmt in getattr(module, "FORMATS", (getattr(module, "FORMAT", None),)):
            if isinstance(fmt, Format):
                register(fmt)


def formats() -> dict[str, Format]:
    """All registered formats by name."""
    _ensure_builtins()
    return dict(_FORMATS)


def describe_formats() -> list[dict[str, Any]]:
    """What reads and writes what (``animkit formats``): one JSON-ready row per registered format.

    Keys: name, extensions, description, reads, writes, reads_folders, options (loader option
    names), and for reading / writing the optional extra it needs (None for NumPy only) and
    whether that extra's module is installed.
    """
    from importlib.util import find_spec

    def need(fmt_needs: tuple[str, str] | tuple[()]) -> dict[str, Any] | None:
        if not fmt_needs:
            return None
        module, extra = fmt_needs
        return {"extra": extra, "module": module, "installed": find_spec(module) is not None}

    return [{"name": f.name, "extensions": list(f.extensions), "description": f.description,
             "reads": f.load is not None, "writes": f.save is not None, "reads_folders": f.accepts_dir is not None,
             "read_needs": need(f.load_needs), "write_needs": need(f.save_needs), "options": sorted(f.options)}
            for f in formats().values()]


def format_of(scene: Scene) -> Format | None:
    """The registered format ``scene`` was loaded from (``scene.source_format``), or None."""
    _ensure_builtins()
    return _FORMATS.get(scene.source_format or "")


def detect(path: str | os.PathLike[str], head: bytes | None = None) -> Format:
    """The format of ``path``: by content first, then by extension."""
    _ensure_builtins()
    p = as_path(path)
    return _detect(p, os.path.isdir(p), head)


def _detect(p: Path, is_dir: bool, head: bytes | None = None) -> Format:
    """``detect`` of ``p``, told whether it is a folder (``load`` has its mode already)."""
    if is_dir:
        for fmt in _FORMATS.values():
            if fmt.accepts_dir is not None and fmt.accepts_dir(p):
                return fmt
        raise UnsupportedFeatureError(f"{p}: no format loads a folder like this one")
    if head is None:
        head = read_file(p, SNIFF_BYTES)
    for fmt in _FORMATS.values():
        if fmt.sniff is not None and fmt.sniff(head):
            return fmt
    suffix = p.suffix.lower()
    for fmt in _FORMATS.values():
        if suffix in fmt.extensions:
            return fmt
    if not head:
        raise FormatError("the file is empty", p, offset=0)
    known = ", ".join(sorted(e for f in _FORMATS.values() for e in f.extensions))
    raise UnsupportedFeatureError(f"{p}: not a format animkit reads (known: {known})")


def load(path: str | os.PathLike[str], format: str | None = None, **options: Any) -> Scene:
    """Load a model file (or a Quake 3 player folder) into a Scene."""
    _ensure_builtins()
    p = as_path(path)
    try:  # one stat for os.path.exists here and os.path.isdir in detect
        mode: int | None = os.stat(p).st_mode
    except (OSError, ValueError):
        mode = None
    if mode is None:
        raise FileNotFoundError(f"{p}: no such file or folder")
    if format is not None:
        try:
            fmt = _FORMATS[format]
        except KeyError:
            raise UnsupportedFeatureError(f"unknown format {format!r}; known: {', '.join(_FORMATS)}") from None
    else:
        fmt = _detect(p, stat.S_ISDIR(mode))
    if fmt.load is None:
        raise UnsupportedFeatureError(f"{p}: animkit cannot read {fmt.name} files")
    import numpy as np  # here, not at the top: ``animkit --help`` does not import NumPy

    try:
        # a number past float32's range cast to float32 overflows: the finiteness check below names it (a
        # RuntimeWarning made an error by ``-W error`` would otherwise surface as an "unexpected" FormatError)
        with gc_paused(), np.errstate(over="ignore"):
            scene = fmt.load(p, **options)
    except AnimkitError:
        raise
    except (OSError, TypeError):
        raise
    except Warning:  # a warning the caller's filters made an error (``-W error``) stays what it is
        raise
    except Exception as exc:  # a loader bug must still name the file
        raise FormatError(f"unexpected {type(exc).__name__}: {exc}", p) from exc
    if fmt.checks_finite:
        return scene
    from animkit.scene.validate import nonfinite

    bad = next(nonfinite(scene), None)  # one pass over the arrays; NaN or infinity is a broken file
    if bad is not None:
        raise nonfinite_error(f"non-finite numbers: {bad}", p)
    return scene


TEXT_SCAN_LIMIT = 256 << 20
"""Files up to this size are searched for the line of a non-finite number on the error path."""


def nonfinite_error(reason: str, path: Path) -> FormatError:
    """The FormatError for a Scene array holding NaN / infinity, with the line of the file's first number that is
    not finite (else of the first past float32's range) when the file is text (no NUL in its first 4 KiB): found
    again on the error path only, the check having run on the Scene."""
    from animkit.io.numtext import line_at, nonfinite_at

    try:
        data = path.read_bytes() if path.is_file() and path.stat().st_size <= TEXT_SCAN_LIMIT else b""
    except OSError:
        data = b""
    at = nonfinite_at(data) if data and b"\0" not in data[:4096] else None
    if at is None:
        return FormatError(reason, path)
    return FormatError(f"{reason}; {at[1]}", path, line=line_at(data, at[0]))


def save(scene: Scene, path: str | os.PathLike[str], format: str | None = None, **options: Any) -> None:
    """Write ``scene`` to ``path``; the format comes from the extension unless given."""
    _ensure_builtins()
    p = Path(path)
    if format is None:
        suffix = p.suffix.lower()
        matches = [f for f in _FORMATS.values() if suffix in f.extensions and f.save is not None]
        if not matches:
            raise UnsupportedFeatureError(f"{p}: no writer for {suffix!r} files")
        fmt = matches[0]
    else:
        fmt = _FORMATS[format]
    if fmt.save is None:
        raise UnsupportedFeatureError(f"animkit cannot write {fmt.name} files")
    from animkit.scene.validate import require_finite

    require_finite(scene, f"{p}: not written")  # NaN / infinity never reach a writer
    fmt.save(scene, p, **options)
