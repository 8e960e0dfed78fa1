"""Types of the compiled ``animkit.io.x._xtext`` (src/animkit/io/x/_xtext.c; used by ``animkit.io.x.tokens``)."""

from typing import Any

def tokenize(data: bytes | bytearray, /) -> tuple[Any, ...]:
    """``(kinds, values, offsets, numbers, ranges)`` of a text .x body, or ``(None, offset, code, length)``."""

def objects(kinds: list[int], values: list[Any], offsets: list[int], cls: type, max_depth: int, /) -> Any:
    """``(objects, templates)`` as ``parser.parse_objects`` builds them, or None where that function must decide."""

def influences(v: Any, j: Any, w: Any, joints: Any, weights: Any, /) -> int:
    """1 after placing the (vertex, joint, weight) triples in the zeroed (nv, k) rows heaviest first, else 0."""
