"""Blender's FBX importer as a second reference: every binary corpus FBX (Blender reads no ASCII FBX)
imported by bpy in a subprocess (tests/io/fbx/blender_fbx_dump.py), its mesh objects' world-space rest vertices
against animkit's meshes placed by their nodes' rest world matrices, as point sets relative to the bounding-box diagonal.

Runs when ``ANIMKIT_BPY_PYTHON`` names a Python with ``bpy`` installed (``python -m venv bpyenv &&
bpyenv/bin/pip install bpy``); skips otherwise.  Blender's scene is Z-up in metres: animkit's +Y-up
metres map to it by ``(x, y, z) -> (x, -z, y)``.  Measured with bpy 5.0.1: at most 1.6e-7 of the diagonal.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import animkit
from helpers import bbox_diagonal, corpus_dir, point_set_distance

FILES = ["animation_with_skeleton.fbx", "box.fbx", "boxWithCompressedCTypeArray.FBX", "boxWithUncompressedCTypeArray.FBX",
         "global_settings.fbx", "phong_cube.fbx"] + [f"nonbsd/2013_BINARY/{n}" for n in (
             "COLLADA.fbx", "Cinema4D.fbx", "ConcavePolygon.fbx", "cube_with_2UVs.fbx", "duck.fbx", "jeep1.fbx",
             "multiple_animations_test.fbx")]


@pytest.fixture(scope="module")
def blender() -> dict:
    python = os.environ.get("ANIMKIT_BPY_PYTHON")
    if not python:
        pytest.skip("set ANIMKIT_BPY_PYTHON to a Python with bpy installed to compare with Blender's importer")
    paths = [str(corpus_dir() / "assimp" / "FBX" / f) for f in FILES]
    script = Path(__file__).with_name("blender_fbx_dump.py")
    run = subprocess.run([python, str(script), *paths], capture_output=True, text=True, timeout=600, check=False)
    line = next((x for x in run.stdout.splitlines() if x.startswith("JSON")), None)
    assert line is not None, run.stderr[-2000:]
    return {Path(p).relative_to(corpus_dir() / "assimp" / "FBX").as_posix(): v for p, v in json.loads(line[4:]).items()}


@pytest.mark.parametrize("name", FILES)
def test_rest_vertices_match_blender(blender: dict, name: str) -> None:
    objects = blender[name]
    assert "error" not in objects, objects.get("error")
    theirs = np.concatenate([np.asarray(v, np.float64) for v in objects.values()])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = animkit.load(corpus_dir() / "assimp" / "FBX" / name)
    world = animkit.evaluate(scene, animkit.Animation("rest"), 0.0).node_world
    # the mesh as bound (not skinned by the rest pose, which in animation_with_skeleton is not the bind pose)
    parts = [scene.meshes[n.mesh].positions.astype(np.float64) @ world[i][:3, :3].T + world[i][:3, 3]
             for i, n in enumerate(scene.nodes) if n.mesh is not None]
    ours = np.concatenate(parts)
    ours = np.stack([ours[:, 0], -ours[:, 2], ours[:, 1]], axis=1)
    assert point_set_distance(theirs, ours) / bbox_diagonal(theirs) < 1e-6


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
