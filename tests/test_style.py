"""House rules checked on every run: ruff clean, no absolute paths of a developer's machine."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys

import pytest

from helpers import REPO


def test_ruff_is_clean():
    # the ruff beside this Python (.venv/bin/python -m pytest runs without .venv/bin on PATH), else PATH's
    if importlib.util.find_spec("ruff") is not None:
        ruff = [sys.executable, "-m", "ruff"]
    elif shutil.which("ruff"):
        ruff = [shutil.which("ruff")]
    else:
        pytest.skip("ruff is not installed (bash tools/install-test-deps.sh)")
    proc = subprocess.run([*ruff, "check", "src", "tests", "benchmarks"], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-4000:]


def test_no_machine_paths_in_tracked_files():
    proc = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip("not a git checkout")
    bad = []
    for name in proc.stdout.split():
        path = REPO / name
        if path.suffix in {".png", ".jpg", ".glb", ".bin"} or not path.is_file():
            continue
        text = path.read_text(errors="ignore")
        for needle in ("/" + top + "/" for top in ("work", "root", "farm")):  # spelled so this file does not match
            if needle in text:
                bad.append(f"{name}: {needle}")
    assert not bad, bad


def test_python_version_is_supported():
    assert sys.version_info >= (3, 11)
