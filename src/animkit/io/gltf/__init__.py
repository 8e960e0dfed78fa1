"""glTF 2.0 import and export (.gltf + .bin / data URIs, .glb), through pygltflib.

``animkit.load("model.glb")`` and ``animkit.save(scene, "out.glb" | "out.gltf")``
come here.  See ``reader`` (what is read, the safety rules) and ``writer``
(what is written, what cannot be carried over).  pygltflib is the optional
extra ``animkit[gltf]``, imported only when a glTF file is written (reading needs
only NumPy).
"""

from __future__ import annotations

import os
from typing import Any

from animkit.errors import require
from animkit.io.registry import Format
from animkit.scene.model import Scene


def sniff(head: bytes) -> bool:
    """A GLB file starts with the magic ``glTF``; a .gltf is JSON and goes by its extension."""
    return head[:4] == b"glTF"


#: (module, extra) the writer needs
SAVE_NEEDS = ("pygltflib", "gltf")


def load(path: str | os.PathLike[str], **options: Any) -> Scene:
    """Read a .gltf or .glb file (see ``animkit.io.gltf.reader``; needs only NumPy)."""
    from animkit.io.gltf.reader import load as _load

    return _load(path, **options)


def save(scene: Scene, path: str | os.PathLike[str], **options: Any) -> None:
    """Write .glb or .gltf; options: max_influences (None or 4), resample_rate (keys/s)."""
    module, extra = SAVE_NEEDS
    require(module, "writing glTF", extra)
    from animkit.io.gltf.writer import save as _save

    _save(scene, path, **options)


FORMAT = Format(
    "gltf",
    (".gltf", ".glb"),
    sniff,
    load,
    save,
    description="Khronos glTF 2.0 (.gltf with .bin or data URIs, .glb)",
    options={"max_influences": "None keeps all joint influences (extra JOINTS_n sets); 4 keeps the strongest four",
             "resample_rate": "keys per second for interpolations glTF lacks (TCB), default 60"},
    save_needs=SAVE_NEEDS,
    checks_finite=True,  # the reader runs validate, non-finite numbers first
)

__all__ = ["FORMAT", "load", "save", "sniff"]
