"""How ``animkit`` speaks on stderr: one line per warning and per error, exit statuses."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any


def one_line(text: object, limit: int = 300) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def show_warning(command: str) -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints ``animkit COMMAND: warning: message`` as one line on stderr."""

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None,
             line: str | None = None) -> None:
        print(f"animkit {command}: warning: {one_line(message, 2000)}", file=file or sys.stderr)

    return show


def unexpected(args: argparse.Namespace, exc: Exception) -> str:
    """One line for an exception no command expected: the model, the exception, where in animkit it was raised."""
    import traceback

    import animkit

    subject = getattr(args, "file", None) or getattr(args, "input", None)
    if not subject:
        subject = "the demo character" if getattr(args, "demo", False) or args.command == "demo" else "no model"
    kind = type(exc).__qualname__ if type(exc).__module__ == "builtins" else f"{type(exc).__module__}.{type(exc).__qualname__}"
    what = f"{kind}: {one_line(exc)}" if str(exc).strip() else kind
    package = Path(animkit.__file__).resolve().parent
    ours = [f for f in traceback.extract_tb(exc.__traceback__) if Path(f.filename).resolve().is_relative_to(package)]
    f = ours[-1]  # never empty: main() itself is in the package
    where = f"{Path(f.filename).resolve().relative_to(package.parent).as_posix()}:{f.lineno} in {f.name}"
    return f"animkit {args.command}: unexpected error on {subject}: {what} (at {where}; --debug shows the traceback)"
