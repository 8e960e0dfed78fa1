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


@pytest.fixture(params=["compiled", "regex"])
def tokenizer(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run a test with the compiled text .x tokenizer and with the regex reference (skipped when not built)."""
    from animkit.io.x import tokens

    if request.param == "compiled" and tokens._xtext is None:
        pytest.skip("the compiled tokenizer is not built")
    monkeypatch.setattr(tokens, "COMPILED", request.param == "compiled")
    return request.param
