"""A small FBX writer for tests: node trees as binary (6100 / 7400 / 7500, raw or zlib arrays) or ASCII.

A node is ``(name, props, children)``; props are int (``I``, or ``L`` when wrapped as ``L(v)``),
float (``D``), str (``S``), bytes (``R``), bool (``C``) or NumPy arrays (``f d i l b``).
``scene(...)`` builds the sections of a small document from objects and connections.
"""

from __future__ import annotations

import struct
import zlib
from typing import Any

import numpy as np

FOOTER = b"\xfa\xbc\xab\x09\xd0\xc8\xd4\x66\xb1\x76\xfb\x83\x1c\xf7\x26\x7e"


class L(int):
    """An int written as FBX ``L`` (int64)."""


class Char(str):
    """One letter written as FBX ``C`` (binary) or a bare word (ASCII): the mode letters of 6.x ``Key`` lists."""


ARRAY_CODES = {"f8": "d", "f4": "f", "i4": "i", "i8": "l", "b1": "b"}


def _prop(v: Any, compress: bool) -> bytes:
    if isinstance(v, np.ndarray):
        code = ARRAY_CODES[v.dtype.str[1:]]
        raw = np.ascontiguousarray(v).astype(v.dtype.newbyteorder("<")).tobytes()
        body = zlib.compress(raw) if compress else raw
        return code.encode() + struct.pack("<III", v.shape[0], int(compress), len(body)) + body
    if isinstance(v, Char):
        return b"C" + v.encode()
    if isinstance(v, bool):
        return b"C" + bytes([int(v)])
    if isinstance(v, L):
        return b"L" + struct.pack("<q", v)
    if isinstance(v, int):
        return b"I" + struct.pack("<i", v)
    if isinstance(v, float):
        return b"D" + struct.pack("<d", v)
    if isinstance(v, str):
        b = v.encode()
        return b"S" + struct.pack("<I", len(b)) + b
    if isinstance(v, bytes):
        return b"R" + struct.pack("<I", len(v)) + v
    raise TypeError(type(v))


def _record(node: tuple, offset: int, wide: bool, compress: bool) -> bytes:
    name, props, children = node
    head = struct.Struct("<QQQB" if wide else "<IIIB")
    plist = b"".join(_prop(p, compress) for p in props)
    start = offset + head.size + len(name) + len(plist)
    body = b""
    for c in children:
        body += _record(c, start + len(body), wide, compress)
    if children:
        body += b"\0" * head.size
    end = start + len(body)
    return head.pack(end, len(props), len(plist), len(name)) + name.encode() + plist + body


def binary(nodes: list[tuple], version: int = 7400, compress: bool = False) -> bytes:
    wide = version >= 7500
    out = b"Kaydara FBX Binary  \x00\x1a\x00" + struct.pack("<I", version)
    for n in nodes:
        out += _record(n, len(out), wide, compress)
    out += b"\0" * (25 if wide else 13)
    return out + FOOTER + b"\0" * 4 + b"\0" * (16 - len(out) % 16) + struct.pack("<I", version) + b"\0" * 120


def _ascii_value(v: Any) -> str:
    if isinstance(v, Char):
        return str(v)
    if isinstance(v, str):
        name, sep, cls = v.partition("\x00\x01")
        return f'"{cls}::{name}"' if sep else f'"{v}"'
    if isinstance(v, bool):
        return "T" if v else "F"
    if isinstance(v, float):
        return repr(v)
    return str(int(v))


def _ascii(node: tuple, depth: int, out: list[str]) -> None:
    name, props, children = node
    pad = "\t" * depth
    arrays = [p for p in props if isinstance(p, np.ndarray)]
    if arrays:
        (a,) = arrays
        vals = ",".join(repr(float(x)) if a.dtype.kind == "f" else str(int(x)) for x in a)
        out.append(f"{pad}{name}: *{a.shape[0]} {{\n{pad}\ta: {vals}\n{pad}}}")
        return
    text = ", ".join(_ascii_value(p) for p in props)
    if children:
        out.append(f"{pad}{name}: {text} {{")
        for c in children:
            _ascii(c, depth + 1, out)
        out.append(f"{pad}}}")
    else:
        out.append(f"{pad}{name}: {text}")


def ascii(nodes: list[tuple], version: int = 7400) -> bytes:
    out = [f"; FBX {version // 1000}.{version // 100 % 10}.0 project file", ""]
    for n in nodes:
        _ascii(n, 0, out)
    return ("\n".join(out) + "\n").encode()


def P(name: str, kind: str, *values: Any) -> tuple:
    return ("P", [name, kind, "", "A", *values], [])


def props70(*ps: tuple) -> tuple:
    return ("Properties70", [], list(ps))


def obj(cls: str, oid: int, name: str, kind: str, *children: tuple) -> tuple:
    return (cls, [L(oid), f"{name}\x00\x01{cls}", kind], list(children))


def arr(name: str, values: Any, dtype: str = "f8") -> tuple:
    return (name, [np.asarray(values, dtype=dtype).reshape(-1)], [])


def field(name: str, *values: Any) -> tuple:
    return (name, list(values), [])


def scene(objects: list[tuple], connections: list[tuple], settings: list[tuple] = (), version: int = 7400) -> list[tuple]:
    """Header, GlobalSettings, Objects and Connections (``(child, parent)`` or ``(child, parent, property)``)."""
    conns = [("C", ["OO", L(c[0]), L(c[1])] if len(c) == 2 else ["OP", L(c[0]), L(c[1]), c[2]], []) for c in connections]
    return [("FBXHeaderExtension", [], [field("FBXHeaderVersion", 1003), field("FBXVersion", version)]),
            ("GlobalSettings", [], [field("Version", 1000), props70(*settings)]),
            ("Objects", [], objects), ("Connections", [], conns)]


def cube_geometry(oid: int, *layers: tuple) -> tuple:
    """A unit cube of 8 control points and 6 quads."""
    v = [-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1, -1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1]
    quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    pvi = [i if k < 3 else ~i for q in quads for k, i in enumerate(q)]
    return obj("Geometry", oid, "Cube", "Mesh", arr("Vertices", np.array(v, float) * 0.5),
               arr("PolygonVertexIndex", pvi, "i4"), *layers)
