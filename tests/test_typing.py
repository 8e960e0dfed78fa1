"""mypy --strict is clean on the whole package (``[tool.mypy]`` in pyproject.toml), and so are mypy's default
(non-strict) checks run without the project's config.

``STRICT`` is the whole package: the data model, the runtime, every loader and writer, the offline operations,
the batch engine, the CLI, the renderer and the demos.  The compiled ``_native`` is typed ``Any`` (a C extension),
its jobs ``kernels.Job``; ``_numtext``, ``_xtext`` and ``_fbxbin`` have ``.pyi`` stubs beside their C sources;
calls into Dask's ``distributed`` (no annotations) are exempt (``untyped_calls_exclude``).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from helpers import REPO

STRICT = ["src/animkit"]


def test_mypy_strict_is_clean() -> None:
    import mypy  # noqa: F401 - a test dependency (the [test] extra): missing, this fails rather than skips
    proc = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--follow-imports=silent", *STRICT],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


def test_mypy_default_is_clean_on_the_package(tmp_path: Path) -> None:
    """mypy without --strict (its default checks: wrong argument and return types, None where a value is needed,
    bad indexing ...) on all of ``src/animkit``."""
    import mypy  # noqa: F401 - a test dependency
    config = tmp_path / "mypy.ini"
    config.write_text("[mypy]\npython_version = 3.11\nignore_missing_imports = True\n")
    proc = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(config),
                           "--cache-dir", str(REPO / ".mypy_cache" / "default"), "src/animkit"],
                          cwd=REPO, capture_output=True, text=True, timeout=900)
    errors = [line for line in proc.stdout.splitlines() if re.match(r"src/\S+:\d+: error:", line)]
    assert errors or proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]  # no crash, no usage error
    assert not errors, "\n".join(errors[:60])
