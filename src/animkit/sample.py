"""One pose of a clip as arrays, written as .npz: the work of ``animkit sample``, shared with ``animkit batch sample``.

``pose_arrays(scene, animation, t)`` evaluates the clip at ``t`` (or, with ``terrain``, walks it
over the demo's hills) and names the arrays; ``write_npz`` writes them atomically and
reproducibly: every member of the archive carries one fixed date (1980-01-01), so the same
pose gives the same bytes whenever and wherever it is written (``np.savez`` stamps the
current time into each member).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from animkit.scene.model import Animation, Scene

ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def pose_arrays(scene: Scene, animation: Animation | None, time: float, terrain: bool = False) -> dict[str, np.ndarray]:
    """node_world, node_names, time (+ terrain_heights / _extent) and mesh_<i>_name / _positions / _triangles / _normals."""
    from animkit.anim.evaluate import evaluate
    from animkit.anim.frame import Frame

    if terrain:  # the walk loops on across the hills: any time is inside it
        from animkit.demo.terrain import sample_terrain

        planted, meshes, ground = sample_terrain(scene, animation, time)
        frame = Frame(time, planted.world[0], meshes)
    else:
        frame = evaluate(scene, animation, time)
    arrays: dict[str, Any] = {"node_world": frame.node_world, "node_names": np.array([n.name for n in scene.nodes], dtype=str),
              "time": np.float64(time)}
    if terrain:
        arrays.update(terrain_heights=ground.heights, terrain_extent=np.array(ground.extent))
    for i, mf in enumerate(frame.meshes):
        arrays[f"mesh_{i}_name"] = np.array(scene.meshes[mf.mesh].name)
        arrays[f"mesh_{i}_positions"] = mf.positions
        arrays[f"mesh_{i}_triangles"] = scene.meshes[mf.mesh].indices
        if mf.normals is not None:
            arrays[f"mesh_{i}_normals"] = mf.normals
    return arrays


def count_meshes(arrays: dict[str, np.ndarray]) -> int:
    return sum(1 for k in arrays if k.endswith("_positions"))


def write_npz(out: str | os.PathLike[str], arrays: dict[str, np.ndarray], force: bool = False) -> Path:
    """``arrays`` as an uncompressed .npz at ``out`` (any name: no .npz is added), atomically, reproducibly."""
    import zipfile

    from animkit.io.atomic import atomic_file

    path = Path(out)
    with atomic_file(path, overwrite=force) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=ZIP_DATE)
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)
    return path
