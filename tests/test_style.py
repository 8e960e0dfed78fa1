"""House rules checked on every run: ruff clean, no absolute paths of a developer's machine."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys

import pytest

from helpers import REPO


def ruff_command() -> list[str]:
    """The ruff beside this Python (.venv/bin/python -m pytest runs without .venv/bin on PATH), else PATH's.

    ruff is a test dependency (the ``test`` extra pins it), so a missing ruff fails the run instead of
    skipping the style check: a skip here would let an unchecked tree pass.
    """
    if importlib.util.find_spec("ruff") is not None:
        return [sys.executable, "-m", "ruff"]
    found = shutil.which("ruff")
    if found is None:
        pytest.fail("ruff is not installed, and it is a test dependency: pip install -e '.[test]' "
                    "(or bash tools/install-test-deps.sh)", pytrace=False)
    return [found]


def test_ruff_is_clean():
    proc = subprocess.run([*ruff_command(), "check", "src", "tests", "benchmarks", "fuzz"], cwd=REPO,
                          capture_output=True, text=True)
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


def test_a_missing_ruff_fails_the_style_check(monkeypatch):
    """No ruff module and none on PATH: the style test fails (it used to skip)."""
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *args: None)
    monkeypatch.setattr(shutil, "which", lambda name, *args, **kwargs: None)
    with pytest.raises(pytest.fail.Exception, match="test dependency"):
        ruff_command()


def test_python_version_is_supported():
    assert sys.version_info >= (3, 11)
