"""The ``animkit`` command line: ``main(argv) -> exit code``.

Errors are one clear line on stderr with exit status 2.  Every command that
reports something prints a readable table, or one JSON object with ``--json``.

One module per command (``info``, ``sample``, ``demo``, ``convert``, ``render``
for render and view, ``compare``, ``formats``, ``retarget``, ``reduce``) registers
itself in ``common.COMMANDS``; ``tables``, ``messages`` and ``progress`` are how
every command prints.  The library below (``render/``, ``demo/``, ``io/``...)
prints nothing: it returns reports, and takes progress callbacks.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from animkit.cli import compare, convert, demo, formats, info, reduce, render, retarget, sample  # noqa: F401 - register
from animkit.cli.common import COMMANDS, OneLineParser
from animkit.cli.messages import show_warning, unexpected
from animkit.errors import AnimkitError

__all__ = ["COMMANDS", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    from animkit import __version__

    parser = OneLineParser(prog="animkit", description="game-character animation toolkit")
    parser.add_argument("--version", action="version", version=f"animkit {__version__}")
    parser.add_argument("--debug", action="store_true", help="on an error, show its traceback too")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (builder, fn) in COMMANDS.items():
        p = sub.add_parser(name, help=fn._help, description=fn._help)  # type: ignore[attr-defined]
        builder(p)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="on an error, show its traceback too")
        p.set_defaults(func=fn)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 unexpected failure, 2 error).

    Every failure is one line on stderr (``--debug`` prints the traceback before it);
    warnings are one ``animkit COMMAND: warning: ...`` line each.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its one line
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    import traceback
    import warnings

    debug = getattr(args, "debug", False)
    with warnings.catch_warnings():  # restores showwarning afterwards
        warnings.showwarning = show_warning(args.command)
        try:
            return int(args.func(args))
        except (AnimkitError, OSError, KeyError, ValueError) as exc:
            if debug:
                traceback.print_exc()
            message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
            print(f"animkit {args.command}: error: {message}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("animkit: interrupted", file=sys.stderr)
            return 130
        except Exception as exc:
            if debug:
                traceback.print_exc()
            print(unexpected(args, exc), file=sys.stderr)
            return 1
