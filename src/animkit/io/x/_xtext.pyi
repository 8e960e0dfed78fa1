"""Types of the compiled ``animkit.io.x._xtext`` (src/animkit/io/x/_xtext.c; used by ``animkit.io.x.tokens``)."""

from typing import Any

def tokenize(data: bytes | bytearray, /) -> tuple[Any, ...]:
    """``(kinds, values, offsets, numbers, ranges)`` of a text .x body, or ``(None, offset, code, length)``."""
