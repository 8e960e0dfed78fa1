"""Runs of plain decimal numbers in text, read by the compiled ``_numtext`` when it is built.

``decimals(text, dtype, comma)`` is the fast path of the text readers (COLLADA arrays, ASCII FBX
number runs, MD5 records): the numbers as a writable float64 / int64 array when every one is a plain
decimal (``[+-]?(D+(.D*)?|.D+)([eE][+-]?D+)?``; an integer ``[+-]?D+`` of at most 18 digits) separated
by whitespace (or by commas, with ``comma``), else None, and the reader's own NumPy path, which names
what is wrong, reads the text.  Values are the correctly rounded ones, as float() gives them.
"""

from __future__ import annotations

import math
import re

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


def base64_strict(text: str | bytes) -> bytes | None:
    """The bytes of standard base64 ``text`` in its strict form (length a multiple of 4, the 64 characters, ``=``
    padding at the end only) decoded by the compiled ``_numtext.base64``; None when not built or the text is
    anything else, and the caller's ``base64.b64decode`` (the reference, the same bytes) reads it."""
    return _numtext.base64(text) if COMPILED else None


_CANDIDATE = re.compile(rb"(?<![\w.#])[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+|#\w+)|\d{39,}(?:\.\d*)?"
                        rb"|(?i:nan|inf(?:inity)?))(?![\w.#])")
"""The words that can be a number past float32's range: an exponent, 39 or more digits, NaN / infinity,
MSVC's ``1.#INF`` / ``-1.#IND``."""


def line_at(text: str | bytes | bytearray, offset: int) -> int:
    """The 1-based line of ``offset`` in ``text`` (error paths only: it counts newlines from the start)."""
    at = max(0, offset)
    return (text.count("\n", 0, at) if isinstance(text, str) else text.count(b"\n", 0, at)) + 1


NOT_FINITE = "the first number that is not finite is here"
PAST_FLOAT32 = "the file has no number that is not finite; the first past float32's range is here"


def nonfinite_at(text: bytes | bytearray) -> tuple[int, str] | None:
    """(offset, what) of the first number in ``text`` that is not finite (``nan``, ``inf``, ``1e999``,
    ``1.#INF``): ``NOT_FINITE``; else of the first past float32's range (a conversion makes it infinite):
    ``PAST_FLOAT32``; else None.

    The error path of the text loaders' finiteness checks (a FormatError then names its line): only a
    broken file pays for the scan, one regular-expression pass over the candidates."""
    beyond = None
    top = float(np.finfo(np.float32).max)
    for m in _CANDIDATE.finditer(text):
        word = m.group()
        if b"#" in word or not math.isfinite(value := float(word)):
            return m.start(), NOT_FINITE
        if beyond is None and abs(value) > top:
            beyond = m.start()
    return None if beyond is None else (beyond, PAST_FLOAT32)
