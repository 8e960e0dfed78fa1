"""The COLLADA reader's speed work (issue 17) changed no Scene: every corpus .dae / .zae loads to the fields
the reader before it (commit e6b937c) gave, floats within 1e-6.

``corpus_scenes_e6b937c.json`` holds that version's fingerprints of each file (``tests/scene_fingerprint``:
every node's name, parent and T R S, every mesh array, skin, material, animation sampler and channel, extras
and the source report, as shapes, sums and position-weighted sums), written by
``benchmarks/compare_loads.py --old <e6b937c's src> --write-fingerprints``; that script also compares two
source trees field by field, element by element.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

import animkit
from helpers import corpus_dir
from scene_fingerprint import fingerprint, fingerprint_differences, flatten, same_scenes_test

test_corpus_file_loads_the_scene_it_loaded_before = same_scenes_test(
    Path(__file__).with_name("corpus_scenes_e6b937c.json"), atol=1e-6)


def test_fingerprints_tell_changed_scenes_apart() -> None:
    """A node turned by 1e-5, two vertices swapped, one key time moved by 1e-3: each is a difference (a sum is
    compared within 1e-6 times its count)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = animkit.load(corpus_dir() / "assimp/Collada/box_nested_animation.dae")
    before = fingerprint(flatten(scene))
    scene.nodes[1].rotation = scene.nodes[1].rotation + np.array([1e-5, 0, 0, 0])
    positions = scene.meshes[0].positions.copy()
    far = int(np.argmax(np.abs(positions - positions[0]).sum(axis=1)))
    positions[[0, far]] = positions[[far, 0]]
    scene.meshes[0].positions = positions
    scene.animations[0].samplers[0].times[1] += 1e-3
    found = fingerprint_differences(before, fingerprint(flatten(scene)))
    keys = {f.split(":")[0] for f in found}
    moved = {"scene.animations[0].samplers[0].times", "scene.meshes[0].positions", "scene.nodes[1].rotation"}
    assert moved <= keys  # (and the times of the samplers sharing that array)
    assert all(k in moved or k.endswith(".times") for k in keys)
