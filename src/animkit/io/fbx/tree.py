"""The FBX node tree both tokenizers produce, and the accessors the document layer uses.

A node is ``name`` + ``props`` (a list of values) + ``children``.  Values are ``int``,
``float``, ``bool``, ``str``, ``bytes`` (binary ``R`` raw data) or NumPy arrays (binary array
properties; in ASCII a comma-separated run of numbers, ``a: 1,2,3``, is one int64 or float64
array).  ``where`` is the byte offset (binary) or the 1-based line (ASCII) of the node, so
that an error found later still names its place in the file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath

FLOAT32_MAX = float(np.finfo(np.float32).max)

_COMPILED_PROPERTIES: Callable[..., dict[str, list[Any]]] | None
try:  # the compiled P-record reading, beside the binary record walk
    from animkit.io.fbx._fbxbin import properties as _compiled_properties
    _COMPILED_PROPERTIES = None if native_disabled() else _compiled_properties
except ImportError:  # pragma: no cover - depends on the build
    _COMPILED_PROPERTIES = None


@dataclass
class Where:
    """The file and place every error names: ``binary`` places are byte offsets, else lines."""

    path: SourcePath
    binary: bool

    def error(self, reason: str, place: int | None) -> FormatError:
        if self.binary:
            return FormatError(reason, self.path, offset=place)
        return FormatError(reason, self.path, line=place)


@dataclass(slots=True)
class FBXNode:
    """One record of the FBX node tree (binary or ASCII): name, properties, children and where it starts."""

    name: str
    props: list[Any] = field(default_factory=list)
    children: list[FBXNode] = field(default_factory=list)
    where: int = 0

    def child(self, name: str) -> FBXNode | None:
        for c in self.children:
            if c.name == name:
                return c
        return None

    def all(self, name: str) -> list[FBXNode]:
        return [c for c in self.children if c.name == name]

    def values(self) -> list[Any]:
        """The properties with ASCII number runs flattened into scalars (short lists only)."""
        return list(flat(self.props))

    def scalar(self, default: Any = None) -> Any:
        vals = flat(self.props)
        return vals[0] if vals else default


def flat(props: list[Any]) -> list[Any]:
    """``FBXNode.values`` of these props, read-only: the list itself when it holds no array (binary records)."""
    for p in props:
        if isinstance(p, np.ndarray):
            break
    else:
        return props
    out: list[Any] = []
    for p in props:
        if isinstance(p, np.ndarray) and p.ndim == 1 and p.shape[0] <= 64:
            out.extend(p.tolist())
        else:
            out.append(p)
    return out


def array_of(node: FBXNode | None, dtype: Any, where: Where, what: str) -> np.ndarray:
    """The numbers a data node holds (``Vertices``, ``KeyTime`` ...) as one 1-D array of ``dtype``.

    Binary: the array property; ASCII 7.x: the ``a:`` child; ASCII 6.x: the values themselves.
    """
    if node is None:
        return np.zeros(0, dtype)
    a = node.child("a") if node.children else None
    src = a if a is not None else node
    props = src.props
    if len(props) == 1 and isinstance(props[0], np.ndarray):  # a binary array, or one ASCII run
        parts = [props[0].reshape(-1)]
    else:
        parts = []
        for p in props:
            if isinstance(p, np.ndarray):
                parts.append(p.reshape(-1))
            elif isinstance(p, (int, float, bool)) and not isinstance(p, str):
                parts.append(np.array([p]))
            else:
                raise where.error(f"{node.name} holds {type(p).__name__} where numbers belong ({what})", src.where)
    if not parts:
        return np.zeros(0, dtype)
    out = parts[0] if len(parts) == 1 else np.concatenate(parts)
    try:
        out = out.astype(dtype, copy=False)
    except (TypeError, ValueError, OverflowError):
        raise where.error(f"{node.name}: values are not numbers ({what})", src.where) from None
    if out.dtype.kind == "f" and out.size and not _within_float32(out):
        bad = int(np.flatnonzero(~(np.abs(out) <= FLOAT32_MAX))[0])
        raise where.error(f"{node.name}[{bad}] = {out[bad]!r}: not a finite float32 ({what})", src.where)
    return out


def _within_float32(a: np.ndarray) -> bool:
    """Every value of the float array within +-FLOAT32_MAX (NaN is not): ``abs(a).max() <= FLOAT32_MAX``, for long
    arrays as its two bounds (no temporary the size of the data, which a load would map fresh each time)."""
    if a.size <= SHORT:
        return bool(np.abs(a).max() <= FLOAT32_MAX)
    return bool(a.max() <= FLOAT32_MAX and a.min() >= -FLOAT32_MAX)


SHORT = 4096
"""Up to this many values ``_within_float32`` takes ``abs`` (one reduction, its temporary small)."""


def properties(node: FBXNode | None) -> dict[str, list[Any]]:
    """``Properties70`` (``P: name, type, label, flags, values...``) or ``Properties60``
    (``Property: name, type, flags, values...``) as name -> values (``_fbxbin.properties`` when built)."""
    if node is None:
        return {}
    if _COMPILED_PROPERTIES is not None:
        found: dict[str, list[Any]] = _COMPILED_PROPERTIES(node, np.ndarray, flat)
        return found
    return python_properties(node)


def _fbxbin_properties(node: FBXNode) -> dict[str, list[Any]]:
    """The compiled ``properties`` (for tests; ImportError where it is not built)."""
    from animkit.io.fbx._fbxbin import properties as compiled

    out: dict[str, list[Any]] = compiled(node, np.ndarray, flat)
    return out


def python_properties(node: FBXNode) -> dict[str, list[Any]]:
    """``properties`` in Python: the reference of the compiled one."""
    out: dict[str, list[Any]] = {}
    blocks: dict[str, FBXNode] = {}
    for c in node.children:  # the first block of each name
        if (c.name == "Properties70" or c.name == "Properties60") and c.name not in blocks:
            blocks[c.name] = c
    for name, skip in (("Properties70", 4), ("Properties60", 3)):
        block = blocks.get(name)
        if block is None:
            continue
        for p in block.children:
            vals = flat(p.props)
            if vals and isinstance(vals[0], str):
                out[vals[0]] = vals[skip:]
    return out


def split_name(raw: Any) -> tuple[str, str]:
    """(class, name) of an object name: binary ``"Name\\x00\\x01Class"`` or ASCII ``"Class::Name"``."""
    text = raw if isinstance(raw, str) else str(raw)
    if "\x00\x01" in text:
        name, _, cls = text.partition("\x00\x01")
        return cls, name
    cls, sep, name = text.partition("::")
    return (cls, name) if sep else ("", text)
