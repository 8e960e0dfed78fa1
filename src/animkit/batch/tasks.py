"""One model's work on a Dask worker: ``run_job(job) -> row``.

A job is a plain dict (the item, the operation, its options, the outputs and whether they
may be replaced); the row that comes back is what the manifest stores.  Every failure is a
row, never an exception: a ``FormatError`` keeps its message (an archive member's names the
member, not the temporary folder it was extracted to), and anything unexpected is a row too,
with the exception's type.  The work itself is the library functions the single-file
commands call (``animkit.io.convert``, ``animkit.sample``, ``animkit.info``), so a file gives
the same bytes alone and in a batch.

Dask runs a task again when its worker dies, and the first attempt may have written its outputs
before the worker went: an output that exists with exactly the bytes the job writes is not a
conflict (nothing is lost by keeping it), so ``run_job`` redoes the work in a scratch folder and
compares before it reports "exists".
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from animkit.batch.discover import Item, extract, source_hash
from animkit.errors import OutputExistsError

if TYPE_CHECKING:
    from animkit.scene.model import Scene

OPERATIONS = ("convert", "info", "sample")


def outputs_for(item: Item, op: str, options: dict[str, Any]) -> list[str]:
    """The files (relative to OUT) that ``op`` writes for ``item``: the source's path with the output's suffix added."""
    if op == "convert":
        return [f"{item.rel}.{options['to']}"]
    if op == "sample":
        return [f"{item.rel}@{t:g}s.npz" for t in options["times"]]
    return [f"{item.rel}.json"] if options.get("write") else []


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Do ``job`` (see the module's docstring); returns its manifest row (status "done" or "failed")."""
    import warnings

    item = Item(**{**job["item"], "files": tuple(job["item"]["files"])})
    started = time.time()
    clock = time.perf_counter()
    row: dict[str, Any] = {"source": item.rel, "status": "failed", "worker": f"{os.uname().nodename}:{os.getpid()}",
                           "started_at": started}
    scratch: list[str] = []
    try:
        row["sha256"] = source_hash(item)
        with materialise(item, scratch) as path, warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = _OPERATIONS[job["op"]](path, job, item)
            except OutputExistsError:
                result = _same_as_written(path, job, item)  # raises again unless the bytes are the job's own
        row.update(result)
        row["warnings"] = list(dict.fromkeys([*result.get("warnings", []), *(str(w.message) for w in caught)]))
        row["status"] = "done"
    except Exception as exc:
        row["error"], row["reason"] = describe_failure(exc, item, scratch)
    row["seconds"] = time.perf_counter() - clock
    return row


def _same_as_written(path: Path, job: dict[str, Any], item: Item) -> dict[str, Any]:
    """The job done again into a scratch folder inside OUT. When every file it writes that is already in OUT
    has the same bytes (an earlier attempt of this job, on a worker that died), the missing ones are moved
    into place and that is the result; otherwise the OutputExistsError stands: something else is there."""
    out = Path(job["out"])
    scratch = Path(tempfile.mkdtemp(prefix=".animkit-again.", dir=out))
    try:
        for rel in job["outputs"]:
            (scratch / rel).parent.mkdir(parents=True, exist_ok=True)
        result = _OPERATIONS[job["op"]](path, {**job, "out": str(scratch), "force": True}, item)
        missing = []
        for f in sorted(f for f in scratch.rglob("*") if f.is_file()):
            target = out / f.relative_to(scratch)
            if not target.exists():
                missing.append((f, target))
            elif not (target.is_file() and target.read_bytes() == f.read_bytes()):
                raise OutputExistsError(f"{target} exists; pass --force to overwrite it")
        for f, target in missing:
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(f, target)
        return result
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


@contextmanager
def materialise(item: Item, scratch: list[str] | None = None) -> Iterator[Path]:
    """The model's path on disk: the file or folder itself, or an archive's members extracted to a
    temporary folder (removed afterwards; its name is appended to ``scratch``, for messages)."""
    if item.kind not in ("member", "member-folder"):
        yield Path(item.path)
        return
    folder = tempfile.mkdtemp(prefix="animkit-batch.")
    if scratch is not None:
        scratch.append(folder)
    try:
        yield extract(item, folder)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def describe_failure(exc: BaseException, item: Item, scratch: list[str]) -> tuple[str, str]:
    """(message, reason) of a failed model: the exception's one-line message (an extracted member's
    temporary folder replaced by the archive's name) and its type ("unexpected TYPE" for a bug)."""
    from animkit.errors import AnimkitError

    expected = isinstance(exc, AnimkitError | OSError | ValueError | KeyError)
    message = str(exc.args[0] if isinstance(exc, KeyError) and exc.args else exc)
    for folder in scratch:
        message = message.replace(str(Path(folder).resolve()) + os.sep, Path(item.path).name + "/")
        message = message.replace(folder + os.sep, Path(item.path).name + "/")
    return " ".join(message.split()) or type(exc).__name__, type(exc).__name__ if expected else f"unexpected {type(exc).__name__}"


def _load(path: str | os.PathLike[str], options: dict[str, Any], item: Item) -> Scene:
    """``animkit.load`` in the format discovery found, with the loader options it takes (the others are for
    other formats): the file is not sniffed again."""
    import animkit
    from animkit.io.registry import formats

    fmt = formats()[item.format]
    return animkit.load(path, format=fmt.name, **{k: v for k, v in options.items() if k in fmt.options})


def _convert(path: Path, job: dict[str, Any], item: Item) -> dict[str, Any]:
    from animkit.io.convert import convert_to_gltf, convert_to_quake

    opts, force = job["options"], job["force"]
    out = Path(job["out"]) / job["outputs"][0]
    load_options = opts.get("load", {})
    if opts["to"] in ("glb", "gltf"):
        done = convert_to_gltf(path, out, load=lambda p: _load(p, load_options, item), max_influences=opts.get("max_influences"),
                               force=force)
        return {"bytes_out": done.report.bytes, "warnings": done.lost}
    baked = convert_to_quake(path, out, load=lambda p: _load(p, load_options, item), fps=opts.get("fps"),
                             animations=opts.get("animations"), scale=opts.get("scale", 1.0), force=force)
    return {"bytes_out": out.stat().st_size, "frames": baked.bake.num_frames, "warnings": baked.lost}


def _sample(path: Path, job: dict[str, Any], item: Item) -> dict[str, Any]:
    from animkit.sample import pose_arrays, write_npz

    opts = job["options"]
    scene = _load(path, opts.get("load", {}), item)
    wanted = opts.get("animation")
    if isinstance(wanted, int) and not 0 <= wanted < len(scene.animations):
        raise KeyError(f"--animation {wanted}: the scene has {len(scene.animations)} animations")
    animation = scene.animation(wanted)
    written = 0
    for t, rel in zip(opts["times"], job["outputs"], strict=True):
        out = write_npz(Path(job["out"]) / rel, pose_arrays(scene, animation, t), force=job["force"])
        written += out.stat().st_size
    return {"bytes_out": written, "animation": None if animation is None else animation.name}


def _info(path: Path, job: dict[str, Any], item: Item) -> dict[str, Any]:
    from animkit.info import describe, json_text

    info = describe(_load(path, job["options"].get("load", {}), item))
    summary = {"format": info["format"], "nodes": info["num_nodes"], "meshes": len(info["meshes"]),
               "vertices": sum(m["num_vertices"] for m in info["meshes"]),
               "triangles": sum(m["num_triangles"] for m in info["meshes"]),
               "joints": sum(s["num_joints"] for s in info["skins"]), "animations": len(info["animations"]),
               "duration_s": max((a["duration_s"] for a in info["animations"]), default=0.0)}
    if job["outputs"]:
        from animkit.io.atomic import atomic_bytes

        text = json_text(info) + "\n"  # what `animkit info FILE --json` prints
        atomic_bytes(Path(job["out"]) / job["outputs"][0], text.encode(), force=job["force"])
    return {"info": summary}


_OPERATIONS = {"convert": _convert, "sample": _sample, "info": _info}
