"""The fuzz targets: how one input becomes files on disk, and the rule every load must keep.

A target turns the fuzzer's bytes into a file (or a Quake 3 player folder) in a scratch
folder and loads it with ``animkit.load(path, format=...)``.  Fine outcomes: the load
succeeds and the Scene passes ``animkit.validate``, the loader raises ``FormatError``
naming the file, or ``UnsupportedFeatureError`` for a well-formed file that asks for what
animkit does not read (a glTF 1.0 version, a required extension).  Anything else is a
finding: another exception, a ``FormatError`` made by the registry's safety net from a
stray exception (``unexpected ...``) or by a loader's MemoryError / RecursionError net,
a FormatError without the file's name, or a loaded Scene that breaks an invariant.
Time (2 s) and memory (see ``MEMORY_BOUND``) are enforced by ``fuzz.harness``.

No atheris here: ``tests/test_fuzz_regressions.py`` replays findings through ``check``.
"""

from __future__ import annotations

import re
import shutil
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import animkit
from animkit.errors import FormatError, UnsupportedFeatureError

X_TEXT_HEAD = b"xof 0303txt 0032"
X_BINARY_HEAD = b"xof 0303bin 0032"
PART_SEPARATOR = b"\n--animkit-part--\n"
PLAYER_FILES = ("animation.cfg", "lower.md3", "upper.md3", "head.md3", "lower_default.skin")
SAFETY_NETS = ("unexpected ", "the file nests too deeply", "the file's counts need more memory")
MEMORY_BOUND = "64 MiB + 20 x the input size above the resident memory before the load"


#: FormatErrors that name the file but neither a line nor a byte offset, by reason (digits as N); not findings
#: (a glTF error names the JSON element instead), counted so that a campaign can report them.
UNPLACED: Counter[str] = Counter()


class Finding(Exception):
    """An outcome the loaders promise never to produce; ``__cause__`` holds the original exception."""


@dataclass(frozen=True)
class Target:
    """One fuzz target: ``write(data, folder) -> path`` to load; ``max_len`` caps inputs (bytes);
    ``code``: the animkit modules (prefixes) whose coverage guides it, besides ``COMMON_CODE``."""

    name: str
    format: str
    write: Callable[[bytes, Path], Path]
    max_len: int
    description: str
    code: tuple[str, ...]


def _file(name: str) -> Callable[[bytes, Path], Path]:
    def write(data: bytes, folder: Path) -> Path:
        path = folder / name
        path.write_bytes(data)
        return path
    return write


def _x_with_head(head: bytes) -> Callable[[bytes, Path], Path]:
    """The input is the body after ``head``; an input that starts with ``xof `` is a whole file."""
    def write(data: bytes, folder: Path) -> Path:
        return _file("model.x")(data if data.startswith(b"xof ") else head + data, folder)
    return write


def x_compressed_file(data: bytes) -> bytes:
    """Byte 0 picks the form: bit 0 set, the rest is a whole (mutated) file; clear, the rest is a body
    compressed here as ``tzip`` (bit 1 clear) or ``bzip`` (bit 1 set), blocks sharing history unless bit 2."""
    from animkit.io.x import mszip

    if not data:
        return data
    mode, rest = data[0], data[1:]
    if mode & 1:
        return rest
    kind = b"bzip" if mode & 2 else b"tzip"
    return b"xof 0303" + kind + b"0032" + mszip.compress(rest, shared_history=not mode & 4, level=1)


def _x_compressed(data: bytes, folder: Path) -> Path:
    return _file("model.x")(x_compressed_file(data), folder)


def split_parts(data: bytes, count: int) -> list[bytes]:
    """The input cut at ``PART_SEPARATOR`` into ``count`` pieces (missing ones empty, extra ones joined to the last)."""
    pieces = data.split(PART_SEPARATOR, count - 1)
    return pieces + [b""] * (count - len(pieces))


def _gltf(data: bytes, folder: Path) -> Path:
    """JSON, then ``PART_SEPARATOR``, then the ``model.bin`` its buffer may name (no separator: no .bin)."""
    doc, blob = split_parts(data, 2)
    (folder / "model.bin").unlink(missing_ok=True)
    if PART_SEPARATOR in data:
        (folder / "model.bin").write_bytes(blob)
    return _file("model.gltf")(doc, folder)


def _player(data: bytes, folder: Path) -> Path:
    """The pieces are animation.cfg, lower.md3, upper.md3, head.md3 and lower_default.skin (empty: no skin file)."""
    player = folder / "player"
    if player.exists():
        shutil.rmtree(player)
    player.mkdir()
    for name, piece in zip(PLAYER_FILES, split_parts(data, len(PLAYER_FILES)), strict=True):
        if piece or not name.endswith(".skin"):
            (player / name).write_bytes(piece)
    return player


def _md5(data: bytes, folder: Path) -> Path:
    """``model.md5mesh``, then ``PART_SEPARATOR``, then the ``model.md5anim`` beside it (no separator: no anim)."""
    mesh, anim = split_parts(data, 2)
    md5 = folder / "md5"
    md5.mkdir(exist_ok=True)
    (md5 / "model.md5anim").unlink(missing_ok=True)
    if PART_SEPARATOR in data:
        (md5 / "model.md5anim").write_bytes(anim)
    return _file("model.md5mesh")(mesh, md5)


ZAE_NAMES = ("model.dae", "manifest.xml", "skin.png")


def zae_file(data: bytes) -> bytes:
    """Byte 0 picks the form: bit 0 set, the rest is a whole (mutated) archive; clear, the rest is cut at
    ``PART_SEPARATOR`` into the members of ``ZAE_NAMES`` (an empty one left out), zipped here (stored if bit 1)."""
    import io
    import zipfile

    if not data:
        return data
    mode, rest = data[0], data[1:]
    if mode & 1:
        return rest
    buf = io.BytesIO()
    method = zipfile.ZIP_STORED if mode & 2 else zipfile.ZIP_DEFLATED
    with zipfile.ZipFile(buf, "w", method) as zf:
        for name, piece in zip(ZAE_NAMES, split_parts(rest, len(ZAE_NAMES)), strict=True):
            if piece or name == "model.dae":
                zf.writestr(name, piece)
    return buf.getvalue()


def _zae(data: bytes, folder: Path) -> Path:
    return _file("model.zae")(zae_file(data), folder)


# Instrumenting costs about 8 s of CPU for all of animkit, so each target instruments only its own code.
COMMON_CODE = ("animkit.io.registry", "animkit.io.binary", "animkit.io.paths", "animkit.scene.validate",
               "animkit.scene.normalize")
X_CODE = ("animkit.io.x",)
QUAKE_CODE = ("animkit.io.quake",)
TARGETS: dict[str, Target] = {t.name: t for t in (
    Target("x-text", "x", _x_with_head(X_TEXT_HEAD), 16384, "DirectX .x text body (after xof 0303txt 0032)", X_CODE),
    Target("x-binary", "x", _x_with_head(X_BINARY_HEAD), 16384, "DirectX .x binary token body (after xof 0303bin 0032)",
           X_CODE),
    Target("x-compressed", "x", _x_compressed, 16384, "DirectX .x tzip / bzip: a mutated file or a body compressed here",
           X_CODE),
    Target("3ds", "3ds", _file("model.3ds"), 16384, "3D Studio .3ds chunks", ("animkit.io.tds",)),
    Target("md2", "md2", _file("model.md2"), 16384, "Quake 2 .md2", QUAKE_CODE),
    Target("md3", "md3", _file("model.md3"), 16384, "Quake 3 .md3", QUAKE_CODE),
    Target("q3player", "q3player", _player, 32768, "Quake 3 player folder: animation.cfg + lower/upper/head.md3 (+ skin)",
           QUAKE_CODE),
    Target("bvh", "bvh", _file("model.bvh"), 16384, "Biovision .bvh text", ("animkit.io.bvh",)),
    Target("gltf", "gltf", _gltf, 16384, "glTF JSON (+ model.bin after the part separator)", ("animkit.io.gltf",)),
    Target("glb", "gltf", _file("model.glb"), 16384, "binary glTF (.glb)", ("animkit.io.gltf",)),
    Target("fbx-binary", "fbx", _file("model.fbx"), 16384, "binary FBX 7.x (32- and 64-bit records, zlib arrays)",
           ("animkit.io.fbx",)),
    Target("fbx-ascii", "fbx", _file("model.fbx"), 16384, "ASCII FBX 7.x", ("animkit.io.fbx",)),
    Target("md5mesh", "md5", _file("model.md5mesh"), 16384, "Doom 3 .md5mesh alone", ("animkit.io.md5",)),
    Target("md5", "md5", _md5, 32768, "Doom 3 .md5mesh + the .md5anim beside it (after the part separator)",
           ("animkit.io.md5",)),
    Target("dae", "collada", _file("model.dae"), 16384, "COLLADA .dae XML", ("animkit.io.collada",)),
    Target("zae", "collada", _zae, 16384, "COLLADA .zae: a mutated zip or model.dae + manifest.xml + skin.png zipped here",
           ("animkit.io.collada",)),
)}


def uninstrumented(target: Target, modules: list[str]) -> list[str]:
    """The names in ``modules`` outside ``target.code`` and ``COMMON_CODE`` (atheris' ``exclude`` list)."""
    keep = target.code + COMMON_CODE
    return [m for m in modules if m not in ("animkit", "animkit.io") and not any(
        m == k or m.startswith(k + ".") for k in keep)]


def _check_error(err: FormatError) -> None:
    if err.reason.startswith(SAFETY_NETS):
        raise Finding(f"a safety net caught it: {err}") from (err.__cause__ or err)
    if err.path is None:
        raise Finding(f"the FormatError does not name the file: {err}") from err
    if err.line is None and err.offset is None:
        UNPLACED[re.sub(r"\d+", "N", err.reason)[:100]] += 1


def check(target: Target, data: bytes, folder: Path) -> str:
    """Load ``data`` as ``target`` in ``folder``: ``loaded``, ``error`` or ``unsupported``; else raises ``Finding``."""
    path = target.write(data, folder)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            scene = animkit.load(path, format=target.format)
        except FormatError as err:
            _check_error(err)
            return "error"
        except UnsupportedFeatureError:
            return "unsupported"
        except Exception as exc:
            raise Finding(f"{type(exc).__name__}: {exc}") from exc
        try:
            problems = animkit.validate(scene, raise_errors=False)
        except Exception as exc:
            raise Finding(f"validate() failed on the loaded scene: {type(exc).__name__}: {exc}") from exc
    if problems:
        raise Finding(f"the loaded scene is invalid: {'; '.join(problems[:3])}")
    return "loaded"
