"""mypy --strict is clean on the data model and the runtime (``[tool.mypy]`` in pyproject.toml).

``STRICT`` grows as modules are made clean: every module of ``scene/`` and ``anim/`` but
``anim/player.py`` (the Player's optional buffers and jobs still want their types spelt out).
"""

from __future__ import annotations

import subprocess
import sys

from helpers import REPO

STRICT = [
    "src/animkit/scene",
    "src/animkit/anim/frame.py",
    "src/animkit/anim/terrain.py",
    "src/animkit/anim/ik.py",
    "src/animkit/anim/legs.py",
    "src/animkit/anim/footplant.py",
    "src/animkit/anim/stance.py",
    "src/animkit/anim/tcb.py",
    "src/animkit/anim/grouped.py",
    "src/animkit/anim/mixer.py",
    "src/animkit/anim/hierarchy.py",
    "src/animkit/anim/playback.py",
    "src/animkit/anim/sampling.py",
    "src/animkit/anim/pose.py",
    "src/animkit/anim/morph.py",
    "src/animkit/anim/skinning.py",
    "src/animkit/anim/evaluate.py",
    "src/animkit/anim/kernels.py",
]


def test_mypy_strict_is_clean() -> None:
    import mypy  # noqa: F401 - a test dependency (the [test] extra): missing, this fails rather than skips
    proc = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--follow-imports=silent", *STRICT],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
