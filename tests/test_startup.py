"""Start-up: ``import animkit`` and ``animkit --help`` load no optional extra, nor NumPy or rich.

Heavy parts are imported where they are used (``python -X importtime -m animkit --help`` shows
what is left), so the command line answers at once.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from helpers import REPO

HEAVY = ["moderngl", "pyglet", "pygltflib", "imageio", "PIL", "numba", "scipy", "llvmlite", "glcontext"]


def imported_after(code: str) -> set[str]:
    """Top-level package names, and animkit's own modules, in sys.modules after ``code`` in a fresh interpreter."""
    script = (f"{code}\nimport json, sys\n"
              "print(json.dumps(sorted({m if m.startswith('animkit') else m.split('.')[0] for m in sys.modules})))")
    proc = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(REPO / "src"), "PATH": ""})
    assert proc.returncode == 0, proc.stderr
    return set(json.loads(proc.stdout.splitlines()[-1]))


@pytest.mark.parametrize("code", ["import animkit", "import animkit.cli", "from animkit.cli import build_parser; "
                                  "build_parser().format_help()"])
def test_import_and_help_load_no_optional_extra_nor_numpy(code):
    loaded = imported_after(code)
    assert not loaded & set(HEAVY), loaded & set(HEAVY)
    assert "numpy" not in loaded and "rich" not in loaded


def test_the_public_names_load_on_first_use():
    loaded = imported_after("import animkit; animkit.Scene; animkit.load")
    assert "numpy" in loaded and not loaded & set(HEAVY)
    loaded = imported_after("from animkit import *; assert callable(evaluate) and Frame.__name__ == 'Frame'")
    assert "numpy" in loaded and not loaded & set(HEAVY)


def test_help_runs():
    proc = subprocess.run([sys.executable, "-m", "animkit", "--help"], capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(REPO / "src"), "PATH": ""})
    assert proc.returncode == 0 and "formats" in proc.stdout and "convert" in proc.stdout


def test_info_on_a_file_loads_no_runtime(tmp_path):
    # every format module is imported to sniff the file; none may pull in animkit.anim or animkit.ops
    from test_cli import FRAMES_X

    path = tmp_path / "frames.x"
    path.write_text(FRAMES_X)
    loaded = imported_after("import animkit, animkit.info, animkit.io.registry as r; r.formats(); "
                            f"animkit.info.describe(animkit.load({str(path)!r}, ticks_per_second=30))")
    assert not {m for m in loaded if m.startswith(("animkit.anim", "animkit.ops"))}, sorted(loaded)
    assert not loaded & set(HEAVY)
