"""Text .x -> binary / compressed .x (for tests and benchmarks; not a general .x writer).

Every token of the text becomes its binary form (Microsoft's binary encoding, "Token Records"): names as
TOKEN_NAME, strings as TOKEN_STRING with a ``;`` terminator token, braces,
GUIDs, and each run of numbers as alternating TOKEN_INTEGER_LIST /
TOKEN_FLOAT_LIST records -- a number is a float when its text has a ``.``,
an exponent or a ``#`` (``1.#IND``), as every exporter writes them.
Template declarations are left out (binary readers do not need them).
"""

from __future__ import annotations

import re
import struct
import uuid

import numpy as np

from animkit.io.x import mszip, parse_header
from animkit.io.x import tokens as tk

_NUMBER = re.compile(rb"[^\s,;]+")


def _number_lists(text: bytes | bytearray, float_bits: int) -> bytes:
    out = bytearray()
    words = _NUMBER.findall(text)
    is_float = [any(c in w for c in b".eE#") for w in words]
    i = 0
    while i < len(words):
        j = i
        while j < len(words) and is_float[j] == is_float[i]:
            j += 1
        chunk = b" ".join(words[i:j])
        values = np.fromstring(tk.IND_VALUE.sub(b"0", chunk), dtype=np.float64, sep=" ")
        if is_float[i]:
            out += struct.pack("<HI", 7, j - i) + values.astype("<f4" if float_bits == 32 else "<f8").tobytes()
        else:
            out += struct.pack("<HI", 6, j - i) + values.astype("<u4").tobytes()
        i = j
    return bytes(out)


def _guid(text: str) -> bytes:
    try:
        return uuid.UUID(text.strip()).bytes_le
    except ValueError:
        return bytes(16)


def _skip_template(ts: tk.TokenStream, i: int) -> int:
    depth = 0
    while i < len(ts.kinds):
        if ts.kinds[i] == tk.OPEN:
            depth += 1
        elif ts.kinds[i] == tk.CLOSE:
            depth -= 1
            if depth == 0:
                return i + 1
        i += 1
    return i


def binary_body(ts: tk.TokenStream, float_bits: int = 32) -> bytes:
    """The binary token stream of a text token stream."""
    out = bytearray()
    i = 0
    while i < len(ts.kinds):
        k, v = ts.kinds[i], ts.values[i]
        if k == tk.TEMPLATE:
            i = _skip_template(ts, i)
            continue
        if k == tk.WORD:
            raw = v.encode("utf-8")
            out += struct.pack("<HI", 1, len(raw)) + raw
        elif k == tk.STRING:
            raw = v.encode("utf-8")
            out += struct.pack("<HI", 2, len(raw)) + raw + struct.pack("<H", 20)
        elif k == tk.OPEN or k == tk.CLOSE:
            out += struct.pack("<H", 10 if k == tk.OPEN else 11)
        elif k == tk.GUID:
            out += struct.pack("<H", 5) + _guid(v)
        elif k == tk.NUMS:
            out += _number_lists(ts.data[v[0]:v[1]], float_bits)
        i += 1
    return bytes(out)


def text_to_binary(data: bytes, float_bits: int = 32, compressed: bool = False) -> bytes:
    """A complete ``bin `` (or ``bzip`` when ``compressed``) file from a text .x file."""
    head = parse_header(data)
    if head["binary"] or head["compressed"]:
        raise ValueError("text_to_binary needs an uncompressed text .x file")
    body = binary_body(tk.tokenize_text(data[16:]), float_bits)
    magic = b"xof " + data[4:8] + (b"bzip" if compressed else b"bin ") + (b"0032" if float_bits == 32 else b"0064")
    return magic + (mszip.compress(body) if compressed else body)
