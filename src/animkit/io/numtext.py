"""Runs of plain decimal numbers in text, read by the compiled ``_numtext`` when it is built.

``decimals(text, dtype, comma)`` is the fast path of the text readers (COLLADA arrays, ASCII FBX
number runs, MD5 records): the numbers as a writable float64 / int64 array when every one is a plain
decimal (``[+-]?(D+(.D*)?|.D+)([eE][+-]?D+)?``; an integer ``[+-]?D+`` of at most 18 digits) separated
by whitespace (or by commas, with ``comma``), else None, and the reader's own NumPy path, which names
what is wrong, reads the text.  Values are the correctly rounded ones, as float() gives them.
"""

from __future__ import annotations

import numpy as np

from animkit._env import native_disabled

try:  # the compiled scanner, built with the package when a C compiler is there
    from animkit.io import _numtext
except ImportError:  # pragma: no cover - depends on the build
    _numtext = None  # type: ignore[assignment]  # not built: the Python path runs

COMPILED = _numtext is not None and not native_disabled()
"""Whether number runs are read by the compiled ``_numtext`` (built, and ANIMKIT_NO_NATIVE unset)."""


def decimals(text: str | bytes, dtype: type = np.float64, comma: bool = False) -> np.ndarray | None:
    """The plain decimal numbers of ``text`` as a 1-D ``dtype`` (float64 or int64) array, or None
    (not built, or the text holds anything else)."""
    if not COMPILED:
        return None
    out = _numtext.decimals(text, comma, np.dtype(dtype) == np.int64)
    return None if out is None else np.frombuffer(out, dtype)
