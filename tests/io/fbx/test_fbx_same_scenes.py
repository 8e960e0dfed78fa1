"""The FBX reader's speed work (issue 17) changed no Scene: every corpus .fbx loads to the fingerprints the
reader before it (commit 7d6eb83) gave (``corpus_scenes_7d6eb83.json``, written by ``benchmarks/compare_loads.py
--old <7d6eb83's src> --ext .fbx .FBX --write-fingerprints``; that script with ``--atol 0`` found every field of
every file equal, bit for bit).  Fingerprints (``tests/scene_fingerprint``) are shapes, sums and position-weighted
sums of every node, mesh array, skin, material, sampler, channel, extra and the source report."""

from __future__ import annotations

from pathlib import Path

from scene_fingerprint import same_scenes_test

test_corpus_file_loads_the_scene_it_loaded_before = same_scenes_test(
    Path(__file__).with_name("corpus_scenes_7d6eb83.json"), atol=1e-9)
