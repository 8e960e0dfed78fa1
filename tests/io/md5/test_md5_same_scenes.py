"""The MD5 reader's speed work (issue 17) changed no Scene: every corpus .md5mesh / .md5anim loads to the fields the
reader before it (commit 7d6eb83) gave.

``corpus_scenes_7d6eb83.json`` holds that version's fingerprints of each file (``tests/scene_fingerprint``),
written by ``benchmarks/compare_loads.py --old <7d6eb83's src> --ext .md5mesh .md5anim --write-fingerprints``; the same
script with ``--atol 0`` compared the two trees element by element (every file the same).
"""

from __future__ import annotations

from pathlib import Path

from scene_fingerprint import same_scenes_test

test_corpus_file_loads_the_scene_it_loaded_before = same_scenes_test(
    Path(__file__).with_name("corpus_scenes_7d6eb83.json"), atol=1e-9)
