"""mypy --strict is clean on the data model and the runtime (``[tool.mypy]`` in pyproject.toml).

``STRICT`` is the data model, the whole runtime and the loaders' typed reports (``io/report.py``);
the compiled module is typed ``Any`` (a C extension), its jobs ``kernels.Job``.
"""

from __future__ import annotations

import subprocess
import sys

from helpers import REPO

STRICT = ["src/animkit/scene", "src/animkit/anim", "src/animkit/io/report.py"]


def test_mypy_strict_is_clean() -> None:
    import mypy  # noqa: F401 - a test dependency (the [test] extra): missing, this fails rather than skips
    proc = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--follow-imports=silent", *STRICT],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
