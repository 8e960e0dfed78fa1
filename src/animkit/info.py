"""A stable, JSON-ready description of a Scene (``animkit info``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from animkit.scene.model import Scene


def describe(scene: Scene) -> dict[str, Any]:
    """The ``animkit info --json`` object.

    Keys (stable): format, meshes [{name, num_vertices, num_triangles,
    has_normals, has_uvs, skinned, num_morph_targets}], num_nodes,
    skins [{num_joints}], animations [{name, duration_s, num_channels,
    num_keys}], materials [{name, textures}], memory_bytes.  The loader's
    report (``scene.source``, an ``animkit.io.report`` record) appears as
    ``details``: its sections and, when anything was dropped or converted,
    ``changes`` [{what, count, action, reason}].
    """
    out: dict[str, Any] = {
        "format": scene.source_format,
        "meshes": [
            {
                "name": m.name,
                "num_vertices": m.num_vertices,
                "num_triangles": m.num_triangles,
                "has_normals": m.normals is not None,
                "has_uvs": m.uvs is not None,
                "skinned": m.skinned,
                "num_morph_targets": m.num_morph_targets,
            }
            for m in scene.meshes
        ],
        "num_nodes": len(scene.nodes),
        "skins": [{"num_joints": s.num_joints} for s in scene.skins],
        "animations": [
            {
                "name": a.name,
                "duration_s": round(a.duration, 6),
                "num_channels": len(a.channels),
                "num_keys": a.num_keys,
            }
            for a in scene.animations
        ],
        "materials": [{"name": m.name, "textures": dict(m.textures)} for m in scene.materials],
        "memory_bytes": scene.memory_bytes(),
    }
    details = scene.source.to_json() if scene.source is not None else None
    if details:
        out["details"] = details
    return out


def json_text(obj: Any) -> str:
    """``obj`` as indented JSON (NumPy scalars and arrays, paths as plain values): ``animkit info --json``'s text."""
    import json

    return json.dumps(obj, indent=2, default=json_default)


def json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
