"""Types of the compiled ``animkit.io.fbx._fbxbin`` (src/animkit/io/fbx/_fbxbin.c; used by ``animkit.io.fbx.binary``)."""

from collections.abc import Callable
from typing import Any

def tree(data: bytes, wide: bool, node_type: type, root: Any, array: Callable[..., Any], /) -> bool:
    """Walks the binary records into ``root``'s children; False where the Python walk must read the file again."""
