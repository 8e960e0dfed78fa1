"""Resolving texture and companion-file names inside a model's own folder.

Old formats store names as the author's disk had them: absolute Windows paths,
backslashes, 8.3 upper-case names.  ``resolve_inside`` finds the file inside
``root`` (case-insensitive, backslashes allowed, a list of fallback extensions)
and never returns a path outside ``root`` — ``..`` and absolute paths are
reduced to their file name, then matched inside the folder.
"""

from __future__ import annotations

import os
from pathlib import Path


def _index(folder: Path) -> dict[str, str]:
    try:
        return {e.name.lower(): e.name for e in os.scandir(folder)}
    except OSError:
        return {}


def _walk(root: Path, parts: list[str], listings: dict[Path, dict[str, str]]) -> Path | None:
    """``root / parts`` matched case-insensitively, folder listings read once per call of resolve_inside."""
    here = root
    for part in parts:
        if here not in listings:
            listings[here] = _index(here)
        real = listings[here].get(part.lower())
        if real is None:
            return None
        here = here / real
    return here if here.is_file() else None


def resolve_inside(
    root: str | os.PathLike[str],
    name: str,
    extensions: tuple[str, ...] = (),
    search: tuple[str | os.PathLike[str], ...] = (),
) -> Path | None:
    """The file ``name`` refers to, inside ``root``, or None.

    Tries the relative path as given (if it stays inside ``root``), then the
    bare file name in ``root`` and each folder of ``search`` (relative to root);
    for each, the name itself and then the name with each of ``extensions``
    in place of its own.
    """
    root = Path(root).resolve()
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
    listings: dict[Path, dict[str, str]] = {}
    for parts in candidates:
        stem, _, _ = parts[-1].rpartition(".")
        variants = [parts[-1]] + [(stem or parts[-1]) + ext for ext in extensions]
        for leaf in variants:
            found = _walk(root, parts[:-1] + [leaf], listings)
            if found is not None:
                resolved = found.resolve()
                if resolved == root or root in resolved.parents:
                    return resolved
    return None
