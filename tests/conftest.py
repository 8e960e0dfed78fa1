import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
# test this checkout's sources even when another checkout is installed
sys.path.insert(0, str(HERE.parent / "src"))


@pytest.fixture(scope="module")
def gl() -> None:
    """Skip (with the reason) unless an OpenGL context can be made for offscreen rendering."""
    pytest.importorskip("moderngl", reason="moderngl not installed: pip install 'animkit[render]'")
    from animkit.render.context import unavailable_reason

    reason = unavailable_reason()
    if reason:
        pytest.skip(reason)
