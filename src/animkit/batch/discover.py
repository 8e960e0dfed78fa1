"""Finding the models under a folder: files by the registry's sniffing, Quake 3 player folders, pk3 / zip members.

Every file is shown to ``animkit.io.registry.detect`` (content first, then extension), so a
model with a wrong or missing extension is found and a texture or a readme is not.  A folder
that a format's ``accepts_dir`` takes (a Quake 3 player: lower/upper/head.md3) is one model,
and the files of that format inside it are its parts, not models of their own.  A .pk3 or
.zip archive is read in place: its members are sniffed from the archive (their first bytes),
its folders checked by their member names, and a task extracts only what it needs
(``extract``: the model and the files beside it, under caps, never outside its folder).

``Item.rel`` is the model's path under SRC in POSIX form (an archive member's is the archive's
path, then the member's: ``paks/pak0.pk3/models/box.md3``); outputs mirror it under OUT.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from animkit.errors import ZIP_ERRORS, AnimkitError, FormatError

ARCHIVE_SUFFIXES = (".pk3", ".zip")
MAX_MEMBER_BYTES = 256 << 20  # one archive member, uncompressed
MAX_TASK_BYTES = 1 << 30  # all members one task extracts
CHUNK = 1 << 20


@dataclass(frozen=True)
class Item:
    """One model to work on.

    kind: "file", "folder" (a folder a format loads whole), "member" (a file inside an archive)
    or "member-folder".  path: the file, folder or archive on disk.  member: inside the
    archive, the member's name (a folder's, without the trailing slash).  files: for the two
    member kinds, the archive members the task extracts (the model or folder and its siblings).
    """

    rel: str
    kind: str
    path: str
    format: str
    size: int
    mtime_ns: int
    member: str = ""
    files: tuple[str, ...] = field(default=())


def discover(src: str | os.PathLike[str], exclude: str | os.PathLike[str] | None = None) -> tuple[list[Item], list[str]]:
    """Every model under ``src`` (a folder, a single file or an archive), sorted by rel; and the notes on what was passed over
    (unreadable files and archives, unsafe member names), one line each.  ``exclude``: a folder not to enter (OUT inside SRC)."""
    root = Path(src)
    skip = Path(exclude).resolve() if exclude is not None else None
    notes: list[str] = []
    if root.is_file():
        if _is_archive(root):
            return _archive_items(root, root.name, notes), notes
        item = _file_item(root, root.name, notes)
        return ([item] if item else []), notes
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such file or folder")
    items: list[Item] = []
    for here, dirs, names in os.walk(root):
        dirs[:] = sorted(d for d in dirs if skip is None or Path(here, d).resolve() != skip)
        folder = Path(here)
        rel_folder = folder.relative_to(root).as_posix()
        fmt = _folder_format(folder) if folder != root else None
        if fmt is not None:
            items.append(Item(rel_folder, "folder", str(folder), fmt, *_folder_stat(folder)))
        consumed = _members(fmt)
        for name in sorted(names):
            path = folder / name
            rel = name if rel_folder == "." else f"{rel_folder}/{name}"
            if _is_archive(path):
                items.extend(_archive_items(path, rel, notes))
                continue
            item = _file_item(path, rel, notes)
            if item is not None and item.format not in consumed:
                items.append(item)
    return sorted(items, key=lambda i: i.rel), notes


def _is_archive(path: Path) -> bool:
    return path.suffix.lower() in ARCHIVE_SUFFIXES and path.is_file() and zipfile.is_zipfile(path)


def _format_of(path: str | os.PathLike[str], head: bytes | None = None) -> str | None:
    from animkit.io.registry import detect

    try:
        fmt = detect(path, head=head)
    except FormatError:  # an empty file with no known extension: nothing says it is a model
        return None
    except AnimkitError:  # not a format animkit reads (textures, readmes, ...)
        return None
    return fmt.name if fmt.load is not None else None


def _file_item(path: Path, rel: str, notes: list[str]) -> Item | None:
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            return None
        with open(path, "rb") as fh:
            head = fh.read(64)
    except OSError as exc:
        notes.append(f"{rel}: not readable ({exc.strerror or exc})")
        return None
    fmt = _format_of(path, head)
    return Item(rel, "file", str(path), fmt, st.st_size, st.st_mtime_ns) if fmt else None


def _folder_format(folder: Path) -> str | None:
    from animkit.io.registry import formats

    for fmt in formats().values():
        if fmt.accepts_dir is not None and fmt.load is not None and fmt.accepts_dir(folder):
            return fmt.name
    return None


def _members(folder_format: str | None) -> tuple[str, ...]:
    """The formats of the files a model folder is made of (``Format.folder_members``; default its own)."""
    from animkit.io.registry import formats

    if folder_format is None:
        return ()
    return formats()[folder_format].folder_members or (folder_format,)


def _folder_stat(folder: Path) -> tuple[int, int]:
    """Bytes of the folder's files and their latest modification time (what a resumed run compares)."""
    size, mtime = 0, 0
    for e in os.scandir(folder):
        if e.is_file():
            st = e.stat()
            size, mtime = size + st.st_size, max(mtime, st.st_mtime_ns)
    return size, mtime


# -- archives -------------------------------------------------------------------------------------


def safe_member_name(name: str) -> PurePosixPath | None:
    """The member's path if it stays inside the archive's folder: relative, no ``..``, no drive, no backslash tricks."""
    if not name or "\0" in name or "\\" in name or name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        return None
    parts = [p for p in name.split("/") if p not in ("", ".")]
    if not parts or ".." in parts:
        return None
    return PurePosixPath(*parts)


def _archive_items(path: Path, rel: str, notes: list[str]) -> list[Item]:
    try:
        st = path.stat()
        with zipfile.ZipFile(path) as zf:
            infos = [i for i in zf.infolist() if not i.is_dir()]
            safe = {}
            for info in infos:
                name = safe_member_name(info.filename)
                if name is None:
                    notes.append(f"{rel}: member {info.filename!r} passed over (its path leaves the archive's folder)")
                elif _is_link(info):
                    notes.append(f"{rel}: member {info.filename!r} passed over (a symbolic link)")
                elif info.flag_bits & 0x1:
                    notes.append(f"{rel}: member {info.filename!r} passed over (encrypted: no password-protected archives)")
                else:
                    safe[name] = info
            return _archive_models(zf, path, rel, st.st_mtime_ns, safe)
    except ZIP_ERRORS as exc:  # damaged, or a member encrypted or compressed in a way zipfile cannot read
        notes.append(f"{rel}: archive not readable ({type(exc).__name__}: {str(exc)[:100]})")
        return []


def _is_link(info: zipfile.ZipInfo) -> bool:
    return stat.S_ISLNK(info.external_attr >> 16)


def _archive_models(zf: zipfile.ZipFile, path: Path, rel: str, mtime_ns: int,
                    safe: dict[PurePosixPath, zipfile.ZipInfo]) -> list[Item]:
    by_folder: dict[PurePosixPath, list[PurePosixPath]] = {}
    for name in safe:
        by_folder.setdefault(name.parent, []).append(name)
    items: list[Item] = []
    for folder, names in sorted(by_folder.items()):
        names.sort()
        siblings = tuple(str(n) for n in names)
        model = None
        if folder != PurePosixPath("."):
            model = _member_folder_format([n.name for n in names])
            if model is not None:
                size = sum(safe[n].file_size for n in names)
                items.append(Item(f"{rel}/{folder}", "member-folder", str(path), model, size, mtime_ns, str(folder),
                                  siblings))
        consumed = _members(model)
        for name in names:
            info = safe[name]
            with zf.open(info) as fh:
                head = fh.read(64)
            fmt = _format_of(PurePosixPath(name.name), head) if head else _format_of_empty(name)
            if fmt is not None and fmt not in consumed:
                items.append(Item(f"{rel}/{name}", "member", str(path), fmt, info.file_size, mtime_ns, str(name), siblings))
    return items


def _format_of_empty(name: PurePosixPath) -> str | None:
    """An empty member: a model only if its extension says so (it then fails to load, as an empty file would)."""
    from animkit.io.registry import formats

    suffix = name.suffix.lower()
    return next((f.name for f in formats().values() if suffix in f.extensions and f.load is not None), None)


def _member_folder_format(names: list[str]) -> str | None:
    """``accepts_dir`` asked of a stand-in folder holding empty files of the members' names (it reads names only)."""
    if not names:
        return None
    with tempfile.TemporaryDirectory(prefix="animkit-names.") as tmp:
        for n in names:
            Path(tmp, n).touch()
        return _folder_format(Path(tmp))


def extract(item: Item, dest: str | os.PathLike[str]) -> Path:
    """Write the archive members ``item`` needs under ``dest`` (their archive paths kept); returns the model's path there.

    Each member is checked again (no path outside ``dest``, no links), and the bytes actually
    read are capped (``MAX_MEMBER_BYTES`` a member, ``MAX_TASK_BYTES`` in all): a member whose
    header lies about its size cannot fill the disk.
    """
    root = Path(dest).resolve()
    total = 0
    with zipfile.ZipFile(item.path) as zf:
        for name in item.files:
            safe = safe_member_name(name)
            target = (root / safe).resolve() if safe is not None else None
            if target is None or root not in target.parents:
                raise FormatError(f"member {name!r} would be written outside the extraction folder", item.path)
            info = zf.getinfo(name)
            if _is_link(info):
                raise FormatError(f"member {name!r} is a symbolic link", item.path)
            target.parent.mkdir(parents=True, exist_ok=True)
            written = 0
            with zf.open(info) as src, open(target, "wb") as out:
                while chunk := src.read(CHUNK):
                    written += len(chunk)
                    total += len(chunk)
                    if written > MAX_MEMBER_BYTES or total > MAX_TASK_BYTES:
                        cap = MAX_MEMBER_BYTES if written > MAX_MEMBER_BYTES else MAX_TASK_BYTES
                        raise FormatError(f"member {name!r}: more than {cap:,} bytes once uncompressed", item.path)
                    out.write(chunk)
    return root / item.member


def source_hash(item: Item) -> str:
    """sha256 of the model's bytes: the file, the member, or a folder's files (names and bytes, in name order)."""
    digest = hashlib.sha256()
    if item.kind == "file":
        _hash_file(digest, Path(item.path))
    elif item.kind == "folder":
        for e in sorted(os.scandir(item.path), key=lambda e: e.name):
            if e.is_file():
                digest.update(e.name.encode() + b"\0")
                _hash_file(digest, Path(e.path))
    else:
        names = [item.member] if item.kind == "member" else list(item.files)
        with zipfile.ZipFile(item.path) as zf:
            for name in names:
                if item.kind != "member":
                    digest.update(PurePosixPath(name).name.encode() + b"\0")
                with zf.open(name) as fh:
                    while chunk := fh.read(CHUNK):
                        digest.update(chunk)
    return digest.hexdigest()


def _hash_file(digest: hashlib._Hash, path: Path) -> None:
    with open(path, "rb") as fh:
        while chunk := fh.read(CHUNK):
            digest.update(chunk)
