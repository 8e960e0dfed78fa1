"""One model file converted: the work of ``animkit convert``, shared with ``animkit batch convert``.

``convert_to_gltf`` writes .glb / .gltf and returns what could not be carried over;
``convert_to_quake`` bakes every clip into .md2 / .md3.  Both write atomically (``animkit.io.atomic``) and
refuse an existing output unless ``force``; the command line only checks its arguments
and prints, so one file converted alone and the same file in a batch give the same bytes.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from animkit.io.gltf.writer import ExportReport, Progress
    from animkit.scene.model import Scene

Loader = Callable[[str | os.PathLike[str]], 'Scene']

GLTF_SUFFIXES = (".glb", ".gltf")
QUAKE_SUFFIXES = (".md2", ".md3")


@dataclass
class GltfResult:
    """A glTF conversion: the writer's report, what was lost (lossy-conversion warnings and the writer's
    own notes, in order, each once), the scene written, and the seconds loading and writing took."""

    report: ExportReport
    lost: list[str] = field(default_factory=list)
    scene: Scene | None = None
    seconds: dict[str, float] = field(default_factory=dict)


@dataclass
class QuakeResult:
    """A bake to .md2 / .md3: the bake (``io.quake.bake.QuakeBake``), what was lost, the scene, the seconds."""

    bake: Any
    lost: list[str] = field(default_factory=list)
    scene: Scene | None = None
    seconds: dict[str, float] = field(default_factory=dict)


@contextmanager
def collect_losses() -> Iterator[list[str]]:
    """Yields a list that ends up holding each distinct ``LossyConversionWarning`` raised inside, in order;
    other warnings are warned again (as usual) once the block ends."""
    import warnings

    from animkit.errors import LossyConversionWarning

    lines: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LossyConversionWarning)
        yield lines
    for w in caught:
        if not issubclass(w.category, LossyConversionWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    lines += dict.fromkeys(str(w.message) for w in caught if issubclass(w.category, LossyConversionWarning))


def _seconds(start: float, loaded: float) -> dict[str, float]:
    done = time.perf_counter()
    return {"load": round(loaded - start, 4), "write": round(done - loaded, 4), "total": round(done - start, 4)}


def convert_to_gltf(source: str | os.PathLike[str], out: str | os.PathLike[str], *, load: Loader | None = None,
                    max_influences: int | None = None, force: bool = False, progress: Progress | None = None,
                    loaded: Callable[[Scene], None] | None = None) -> GltfResult:
    """Load ``source`` (with ``load``, default ``animkit.load``) and write it as glTF at ``out``.

    ``loaded(scene)`` is called between the two (a progress bar's first step).  What the load
    and the writer could not carry over (``LossyConversionWarning`` and the writer's notes)
    comes back in ``lost``, in order, each once.
    """
    from animkit.errors import UnsupportedFeatureError
    from animkit.io.gltf.writer import write_gltf

    start = time.perf_counter()
    with collect_losses() as lost:
        scene = (load or _load)(source)
        if scene is None:
            raise UnsupportedFeatureError(f"{source}: nothing to convert")
        load_end = time.perf_counter()
        if loaded is not None:
            loaded(scene)
        report = write_gltf(scene, out, max_influences=max_influences, source=source, progress=progress,
                            overwrite=force)
    lost += [line for line in report.lost if line not in lost]
    return GltfResult(report, lost, scene, _seconds(start, load_end))


def quake_fps(out: str | os.PathLike[str], fps: float | None) -> float:
    """The bake rate: ``fps``, else 15 for .md3 and 10 for .md2."""
    return fps if fps is not None else (15.0 if Path(out).suffix.lower() == ".md3" else 10.0)


def convert_to_quake(source: str | os.PathLike[str], out: str | os.PathLike[str], *, load: Loader | None = None,
                     fps: float | None = None, animations: list[str] | None = None, scale: float = 1.0,
                     tags: dict[str, str] | None = None, force: bool = False) -> QuakeResult:
    """Load ``source`` and bake every clip (or ``animations``) at ``fps`` into ``out`` (.md2 / .md3)."""
    path = Path(out)
    rate = quake_fps(path, fps)
    if not rate > 0 or not scale > 0:
        raise ValueError("--fps and --scale must be positive")
    md3 = path.suffix.lower() == ".md3"
    if tags and not md3:
        raise ValueError("--tag is for .md3 (MD2 has no tags)")
    start = time.perf_counter()
    with collect_losses() as lost:
        scene = (load or _load)(source)
        load_end = time.perf_counter()
        if md3:
            from animkit.io.quake.md3_write import save

            bake = save(scene, path, rate, animations, scale, tags or {}, force=force)
        else:
            from animkit.io.quake.md2_write import save as save_md2

            bake = save_md2(scene, path, rate, animations, scale, force=force)
    return QuakeResult(bake, lost, scene, _seconds(start, load_end))


def _load(source: str | os.PathLike[str]) -> Scene:
    import animkit

    return animkit.load(source)
