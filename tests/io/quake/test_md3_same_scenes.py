"""The .md3 reader's fixed-cost work (issue 10) changed no Scene: every corpus .md3 loads to the fields the
reader before it (main 7b6e25c) gave.

``corpus_scenes_7b6e25c.json`` holds that version's fingerprints of each file (``tests/scene_fingerprint``),
written by ``benchmarks/compare_loads.py --old <7b6e25c's src> --ext .md3 --write-fingerprints``; the same
script with ``--atol 0`` compared the two trees element by element (every file the same).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from helpers import corpus_dir
from scene_fingerprint import assert_loads_as_printed

PRINTS = json.loads(Path(__file__).with_name("corpus_scenes_7b6e25c.json").read_text())


@pytest.mark.parametrize("name", sorted(PRINTS))
def test_corpus_file_loads_the_scene_it_loaded_before(name: str) -> None:
    assert_loads_as_printed(PRINTS, name, corpus_dir(), atol=0.0)
