"""Types of the compiled ``animkit.io.fbx._fbxbin`` (src/animkit/io/fbx/_fbxbin.c; used by ``animkit.io.fbx.binary``
and ``animkit.io.fbx.text``)."""

from collections.abc import Callable
from typing import Any

def tree(data: bytes, wide: bool, node_type: type, root: Any, array: Callable[..., Any], frombuffer: Callable[..., Any],
         dtypes: tuple[Any, ...], inflate: Callable[[memoryview, int], Any] | None = None, /) -> bool:
    """Walks the binary records into ``root``'s children (zlib arrays by ``inflate`` first, where given); False where
    the Python walk must read the file again."""

def text(data: bytes, node_type: type, root: Any, run: Callable[[str], Any], numbers: Callable[[str], Any], /
         ) -> list[tuple[Any, int]] | None:
    """Tokenizes ASCII FBX into ``root``'s children: the (node, ``*N``) pairs to check, or None where the Python
    tokenizer must read the file again."""

def properties(node: Any, ndarray: type, flat: Callable[[Any], Any], /) -> dict[str, list[Any]]:
    """``tree.properties`` of a node: its Properties70 / Properties60 records as name -> values."""

def connections(records: Any, roots: tuple[Any, ...], children: dict[Any, Any], parents: dict[Any, Any], ndarray: type,
                flat: Callable[[Any], Any], /) -> None:
    """``document.python_connections`` of the ``Connections`` records, into ``children`` and ``parents``."""

def objects(records: Any, templates: dict[str, Any], obj_cls: type, roots: tuple[Any, ...], ndarray: type,
            flat: Callable[[Any], Any], objects: dict[Any, Any], order: list[Any], /) -> Any:
    """``document.python_objects`` of the ``Objects`` records: the last GlobalSettings record, or None."""

def unique_corners(columns: list[Any], first: Any, inverse: Any, in_order: bool = False, /) -> int:
    """``unique_rows`` of int64 columns (strided too) into ``first`` / ``inverse``: the number of distinct rows, -1 (spans
    past 2**62), or with ``in_order`` -2 (the keys strictly increasing: nothing written)."""

def curve_fields(nodes: Any, fields: dict[str, int], dtypes: tuple[tuple[Any, ...], ...], ndarray: type, /
                 ) -> list[list[Any]] | None:
    """``animation._raw_fields`` of each AnimationCurve node, or None where the reference must decide."""

def mesh_columns(pvi: Any, num_points: int, layers: list[tuple[int, Any, int]], material: tuple[int, Any], block: Any,
                 dedup: bool = False, /) -> tuple[int, ...] | None:
    """``geometry``'s corner split into ``block``: (polygons, triangles), with ``dedup`` (polygons, triangles, distinct
    corners or -1) and the corners' first and inverse after the columns; None where the NumPy path must decide."""


def curve_arrays(nodes: Any, fields: dict[str, int], dtypes: tuple[tuple[Any, ...], ...], ndarray: type, /
                 ) -> tuple[bytearray, ...] | None:
    """``animation._concatenated`` of the curves' ``_raw_curve_arrays`` as 9 bytearrays, or None where the reference
    must decide."""

def bezier(v0: Any, v1: Any, m0: Any, m1: Any, right: Any, left: Any, s: Any, out: Any, steps: int, /) -> None:
    """``animation.bezier`` of 1-D float64 arrays of one length into ``out``."""
