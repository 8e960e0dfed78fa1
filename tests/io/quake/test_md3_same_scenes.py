"""The .md3 reader's fixed-cost work (issue 10) changed no Scene: every corpus .md3 loads to the fields the
reader before it (main 7b6e25c) gave.

``corpus_scenes_7b6e25c.json`` holds that version's fingerprints of each file (``tests/scene_fingerprint``),
written by ``benchmarks/compare_loads.py --old <7b6e25c's src> --ext .md3 --write-fingerprints``; the same
script with ``--atol 0`` compared the two trees element by element (every file the same).
"""

from __future__ import annotations

from pathlib import Path

from scene_fingerprint import same_scenes_test

test_corpus_file_loads_the_scene_it_loaded_before = same_scenes_test(
    Path(__file__).with_name("corpus_scenes_7b6e25c.json"), atol=0.0)
