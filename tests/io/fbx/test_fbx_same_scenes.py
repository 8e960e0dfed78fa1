"""The FBX reader's speed work (issue 17) changed no Scene: every corpus .fbx loads to the fingerprints the
reader before it (commit 7d6eb83) gave (``corpus_scenes_7d6eb83.json``, written by ``benchmarks/compare_loads.py
--old <7d6eb83's src> --ext .fbx .FBX --write-fingerprints``; that script with ``--atol 0`` found every field of
every file equal, bit for bit).  Fingerprints (``tests/scene_fingerprint``) are shapes, sums and position-weighted
sums of every node, mesh array, skin, material, sampler, channel, extra and the source report."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

import animkit
from helpers import corpus_dir
from scene_fingerprint import fingerprint, fingerprint_differences, flatten

PRINTS = json.loads(Path(__file__).with_name("corpus_scenes_7d6eb83.json").read_text())


@pytest.mark.parametrize("name", sorted(PRINTS))
def test_corpus_fbx_loads_the_scene_7d6eb83_loaded(name: str) -> None:
    if not (corpus_dir() / name).is_file():
        pytest.skip(f"{name} is not in the corpus")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        found = fingerprint(flatten(animkit.load(corpus_dir() / name)))
    assert fingerprint_differences(PRINTS[name], found, atol=1e-9) == []
