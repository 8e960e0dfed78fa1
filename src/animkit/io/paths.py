"""Resolving texture and companion-file names inside a model's own folder.

Old formats store names as the author's disk had them: absolute Windows paths,
backslashes, 8.3 upper-case names.  ``resolve_inside`` finds the file inside
``root`` (case-insensitive, backslashes allowed, a list of fallback extensions)
and never returns a path outside ``root`` — ``..`` and absolute paths are
reduced to their file name, then matched inside the folder.
"""

from __future__ import annotations

import os
import time
from functools import lru_cache
from pathlib import Path

from animkit._env import native_disabled

try:
    from animkit import _native
except ImportError:  # not built: os.path.realpath runs
    _native = None

_C_REALPATH = _native.realpath if _native is not None and not native_disabled() else None


def real_path(path: str | os.PathLike[str]) -> str:
    """``os.path.realpath(path)`` of an existing path, through libc's realpath(3) when compiled (one C call;
    Python's own walks the path with an lstat per component); ``os.path.realpath`` wherever libc gives nothing
    (a path that does not exist, a loop) or when not compiled (ANIMKIT_NO_NATIVE)."""
    if _C_REALPATH is not None:
        got = _C_REALPATH(os.fsencode(path))
        if got is not None:
            return os.fsdecode(got)
    return os.path.realpath(path)


@lru_cache(maxsize=1024)
def path_of(text: str) -> Path:
    """``Path(text)``, one object per text for the loads after (a Path is immutable; parsing one is a per-load cost
    of every resolved root and texture)."""
    return Path(text)


def as_path(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path: itself when it is one (``Path(p)`` parses it again, a per-load cost)."""
    return path if isinstance(path, Path) else Path(path)


class Listings:
    """Folder listings (and resolved roots) read once for many ``resolve_inside`` calls, e.g. every texture
    of one load.  Holds what the disk said when first asked: make a new one for each load."""

    def __init__(self) -> None:
        self.roots: dict[str, Path] = {}
        self.folders: dict[str, dict[str, tuple[str, bool]]] = {}

    def root(self, root: str | os.PathLike[str]) -> Path:
        """``Path(root).resolve()`` (by ``real_path``: one libc call where compiled), once per root."""
        key = os.fspath(root)
        if key not in self.roots:
            self.roots[key] = path_of(real_path(root))
        return self.roots[key]

    def folder(self, folder: str) -> dict[str, tuple[str, bool]]:
        """{lower-case name: (name, is a symbolic link)} of the entries of ``folder`` ({} when unreadable); read-only
        (it may be the one ``settled_listing`` keeps for the next loads)."""
        listing = self.folders.get(folder)
        if listing is None:
            listing = settled_listing(folder)
            self.folders[folder] = listing
        return listing


SETTLED_NS = 2_000_000_000
"""A folder whose times are at least this old (ns) when it is listed has its listing kept for the loads after."""
LISTINGS_KEPT = 256
_KEPT: dict[str, tuple[tuple[int, int, int, int], dict[str, tuple[str, bool]]]] = {}


def settled_listing(folder: str) -> dict[str, tuple[str, bool]]:
    """``Listings.folder``'s listing of ``folder``, read again only when the folder changed since the last load
    listed it: kept with the folder's (inode, device, mtime, ctime), which an entry added, removed or renamed moves
    (and no ``utime`` call can set back: the ctime), and kept only once those times are ``SETTLED_NS`` old (a change
    within the same clock tick as the listing would not move them).  One ``stat`` where it is kept, not a scan."""
    try:
        st = os.stat(folder)
    except OSError:
        return {}
    key = (st.st_ino, st.st_dev, st.st_mtime_ns, st.st_ctime_ns)
    kept = _KEPT.get(folder)
    if kept is not None and kept[0] == key:
        return kept[1]
    try:
        with os.scandir(folder) as entries:
            listing = {e.name.lower(): (e.name, e.is_symlink()) for e in entries}
    except OSError:
        return {}
    if time.time_ns() - max(st.st_mtime_ns, st.st_ctime_ns) >= SETTLED_NS:
        if len(_KEPT) >= LISTINGS_KEPT:
            _KEPT.clear()
        _KEPT[folder] = (key, listing)
    return listing


def _folder(root: str, parts: list[str], listings: Listings) -> tuple[str, bool] | None:
    """The folder ``root / parts`` matched case-insensitively (and whether a link was passed), or None."""
    here, linked = root, False
    for part in parts:
        entry = listings.folder(here).get(part.lower())
        if entry is None:
            return None
        here, linked = os.path.join(here, entry[0]), linked or entry[1]
    return here, linked


def _inside(found: Path, root: Path) -> bool:
    text, top = str(found), str(root)
    return text == top or text.startswith(top.rstrip(os.sep) + os.sep)


def resolve_inside(
    root: str | os.PathLike[str],
    name: str,
    extensions: tuple[str, ...] = (),
    search: tuple[str | os.PathLike[str], ...] = (),
    listings: Listings | None = None,
) -> Path | None:
    """The file ``name`` refers to, inside ``root``, or None.

    Tries the relative path as given (if it stays inside ``root``), then the
    bare file name in ``root`` and each folder of ``search`` (relative to root);
    for each, the name itself and then the name with each of ``extensions``
    in place of its own.  ``listings``: folder listings shared by the calls of
    one load (each folder read once); by default each call reads its own.
    A path reached through a symbolic link is resolved and kept only when it
    still lies inside ``root``; one reached without links is already resolved.
    """
    listings = Listings() if listings is None else listings
    real_root = listings.root(root)
    text = name.replace("\\", "/").strip().strip("\0")
    if not text:
        return None
    is_abs = text.startswith("/") or (len(text) > 1 and text[1] == ":")
    raw_parts = [p for p in text.split("/") if p not in ("", ".")]
    if is_abs and raw_parts and raw_parts[0].endswith(":"):
        raw_parts = raw_parts[1:]
    candidates: list[list[str]] = []
    if not is_abs and ".." not in raw_parts and raw_parts:
        candidates.append(raw_parts)
    if raw_parts:
        base = raw_parts[-1]
        candidates.append([base])
        for folder in search:
            sub = [p for p in str(folder).replace("\\", "/").split("/") if p not in ("", ".")]
            if ".." not in sub:
                candidates.append(sub + [base])
    top = str(real_root)
    for parts in candidates:
        stem, _, _ = parts[-1].rpartition(".")
        variants = [parts[-1]] + [(stem or parts[-1]) + ext for ext in extensions]
        place = _folder(top, parts[:-1], listings)
        if place is None:
            continue
        listing = listings.folder(place[0])
        for leaf in variants:
            entry = listing.get(leaf.lower())
            if entry is None:
                continue
            found = os.path.join(place[0], entry[0])
            if not os.path.isfile(found):
                continue
            if not (place[1] or entry[1]):  # below a resolved root, through real names only: resolved already
                return path_of(found)
            resolved = Path(real_path(found))
            if _inside(resolved, real_root):
                return resolved
    return None
