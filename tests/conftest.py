"""Shared fixtures and hooks: this checkout's sources first on the path, OpenGL and tokenizer fixtures,
and skips (with the install hint) for tests that need an optional extra."""

import os
import sys
from collections.abc import Generator
from pathlib import Path
from typing import Any

import pytest

HERE = Path(__file__).resolve().parent
# tests/ mirrors src/animkit/; every folder is on the path so a test imports another's builders by module name
for _root, _dirs, _files in os.walk(HERE):
    _dirs[:] = sorted(d for d in _dirs if d not in ("js", "__pycache__"))
    if Path(_root) != HERE:
        sys.path.insert(0, _root)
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


EXTRA_MODULES = {"gltf": ("pygltflib",), "render": ("moderngl", "PIL", "imageio"), "view": ("pyglet", "moderngl")}
"""The modules of each optional extra (pyproject.toml's [project.optional-dependencies])."""


def pytest_runtest_setup(item: pytest.Item) -> None:
    """``@pytest.mark.extra("gltf")``: skip, naming the install command, unless the extra's modules are there."""
    import importlib.util

    for mark in item.iter_markers("extra"):
        for name in mark.args:
            missing = [m for m in EXTRA_MODULES[name] if importlib.util.find_spec(m) is None]
            if missing:
                pytest.skip(f"needs animkit[{name}] ({', '.join(missing)} not installed): pip install 'animkit[{name}]'")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Generator[None, Any, None]:
    """A test that reaches an optional extra that is not installed is skipped with the library's own hint.

    animkit raises ``MissingDependencyError`` ("... needs the optional package 'pygltflib': pip install
    'animkit[gltf]'") where it imports an extra; with only the core dependencies installed
    (``tools/core-tests.sh``) every such test reports that line as its skip reason, not a failure.
    """
    outcome = yield
    report = outcome.get_result()
    from animkit.errors import MissingDependencyError

    if call.excinfo is not None and report.failed and call.excinfo.errisinstance(MissingDependencyError):
        report.outcome = "skipped"
        report.longrepr = (str(item.path), item.location[1] or 0, f"Skipped: {call.excinfo.value}")
