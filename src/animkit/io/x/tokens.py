"""DirectX .x tokenizers: the text and the binary encodings give one token stream.

Spec: Microsoft "DirectX File Format" (text and binary encodings), read with
the pitfalls of ``docs/formats.md`` section 1: binary tokens are 2 bytes, the
string terminator is a 2-byte token, integer lists are u32, float lists are
f32 or f64 (header ``0032`` / ``0064``).

Both tokenizers return a ``TokenStream`` of parallel lists (``kinds``,
``values``, ``offsets``).  Numbers are never tokenized one by one: in text, a
maximal run of numbers and separators (``,`` ``;`` whitespace) is ONE token
whose value is its ``(start, end)`` byte span, converted later in a single
vectorised step (``numbers``); in binary a list record is one token holding a
float64 array.  Separators carry no meaning here (real exporters get them
wrong), so the parser reads numbers as a flat stream, as assimp does.
"""

from __future__ import annotations

import contextlib
import re
import struct
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit.errors import FormatError

# token kinds
WORD, STRING, OPEN, CLOSE, GUID, NUMS, TEMPLATE, PUNCT = range(8)
KIND_NAMES = ("name", "string", "'{'", "'}'", "GUID", "numbers", "template", "punctuation")

MAX_NAME_BYTES = 4096
"""Longest name or string accepted (bytes); longer ones are taken as corrupt data."""

_RUN = rb"[-+0-9.,;\s]"
_SPECIAL = rb"(?:[eE][-+]?\d|\#[A-Z]+)"  # exponents; MSVC's 1.#IND00, 1.#QNAN0, 1.#INF00, 1.#QNB, -1.#J
# a run of numbers: starts like a number, continues over digits / signs / dots / separators, may hold
# exponents and 1.#IND-style values, and must not end glued to a name (backtracking shortens it)
_NUMBER_RUN = rb"[-+]?\.?\d" + _RUN + rb"*(?:" + _SPECIAL + _RUN + rb"*)*(?![\w#\"])"
_TEXT = re.compile(
    rb"[\s,;]*(?:"
    rb"(?P<num>" + _NUMBER_RUN + rb")"
    rb"|(?P<cmt>(?://|\#)[^\n]*)"
    rb"|(?P<str>\"[^\"]*\"?)"
    rb"|(?P<open>\{)|(?P<close>\})"
    rb"|(?P<guid><[^>\n]*>?)"
    rb"|(?P<punct>[\[\]()<>])"
    rb"|(?P<word>[^\s{}\",;<>\[\]()]+))",
    re.DOTALL,
)
_SEPARATORS = bytes.maketrans(b",;\t\r\n", b"     ")
_IND = re.compile(rb"[-+]?\d+\.?\d*\#[A-Z]+\d*")

_BIN_PUNCT = {12, 13, 14, 15, 16, 17, 18, 19, 20}
_BIN_KEYWORDS = {40: "WORD", 41: "DWORD", 42: "FLOAT", 43: "DOUBLE", 44: "CHAR", 45: "UCHAR", 46: "SWORD",
                 47: "SDWORD", 48: "VOID", 49: "STRING", 50: "UNICODE", 51: "CSTRING", 52: "ARRAY"}


@dataclass
class TokenStream:
    """Tokens of one .x body.

    kinds[i] is one of WORD, STRING, OPEN, CLOSE, GUID, NUMS, TEMPLATE, PUNCT;
    values[i] is the text (WORD, STRING, GUID), a ``(start, end)`` span into
    ``data`` (text NUMS) or a list of ``(is_float, start, count)`` list
    records in a row (binary NUMS); offsets[i] is the
    byte offset of the token in ``data`` (the body: file offset - 16);
    ``compressed`` says the body was inflated from MSZIP blocks.
    """

    data: bytes
    binary: bool
    kinds: list[int] = field(default_factory=list)
    values: list[Any] = field(default_factory=list)
    offsets: list[int] = field(default_factory=list)
    compressed: bool = False
    path: Any = None
    float_bits: int = 32


def error(ts: TokenStream, offset: int, reason: str) -> FormatError:
    """A FormatError at ``offset`` of the body: a line for text, a byte offset for binary.

    For compressed files the line / byte is that of the decompressed file (the
    16-byte header followed by the inflated body), and the reason says so.
    """
    if ts.compressed:
        reason = f"{reason} (in the decompressed data)"
    if ts.binary:
        return FormatError(reason, ts.path, offset=offset + 16)
    line = ts.data.count(b"\n", 0, max(0, offset)) + 1
    return FormatError(reason, ts.path, line=line)


def _decode(raw: bytes) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def tokenize_text(data: bytes, path: Any = None, compressed: bool = False) -> TokenStream:
    """Tokens of a text .x body (the bytes after the 16-byte header)."""
    if b"\0" in data:  # NUL counts as whitespace (Wine); some writers pad with it
        data = data.replace(b"\0", b" ")
    ts = TokenStream(data, False, compressed=compressed, path=path)
    kinds, values, offsets = ts.kinds, ts.values, ts.offsets
    for m in _TEXT.finditer(data):
        group = m.lastgroup
        start = m.start(group)
        if group == "num":
            kinds.append(NUMS)
            values.append((start, m.end(group)))
        elif group == "word":
            text = m.group(group)
            if len(text) > MAX_NAME_BYTES:
                raise error(ts, start, f"a name of {len(text)} bytes (more than {MAX_NAME_BYTES})")
            kinds.append(TEMPLATE if text.lower() == b"template" else WORD)
            values.append(_decode(text))
        elif group == "open" or group == "close":
            kinds.append(OPEN if group == "open" else CLOSE)
            values.append(None)
        elif group == "str":
            text = m.group(group)
            if len(text) < 2 or not text.endswith(b'"'):
                raise error(ts, start, "a string without its closing quote")
            if len(text) - 2 > MAX_NAME_BYTES:
                raise error(ts, start, f"a string of {len(text) - 2} bytes (more than {MAX_NAME_BYTES})")
            kinds.append(STRING)
            values.append(_decode(text[1:-1]))
        elif group == "guid":
            text = m.group(group)
            if not text.endswith(b">"):
                raise error(ts, start, "a GUID without its closing '>'")
            kinds.append(GUID)
            values.append(_decode(text[1:-1]))
        elif group == "punct":
            kinds.append(PUNCT)
            values.append(m.group(group).decode("ascii"))
        else:
            continue  # comment
        offsets.append(start)
    return ts


def _u32(data: bytes, p: int, ts: TokenStream, what: str) -> int:
    if p + 4 > len(data):
        raise error(ts, p, f"the file ends inside {what}")
    return struct.unpack_from("<I", data, p)[0]


def _bin_numbers(data: bytes, p: int, tok: int, ts: TokenStream, fsize: int) -> tuple[list[tuple[bool, int, int]], int]:
    """Consecutive integer / integer-list / float-list records from ``p`` (just past token ``tok``).

    Returns their parts ``(is_float, offset, count)`` (bounds checked, converted later by
    ``numbers``) and the offset past the last one.  One NUMS token for a whole run of lists
    keeps the per-record cost to a few integer operations.
    """
    parts = []
    n = len(data)
    while True:
        if tok == 3:
            if p + 4 > n:
                raise error(ts, p, "the file ends inside an integer")
            parts.append((False, p, 1))
            p += 4
        else:
            if p + 4 > n:
                raise error(ts, p, "the file ends inside a list")
            count = data[p] | (data[p + 1] << 8) | (data[p + 2] << 16) | (data[p + 3] << 24)
            size = fsize if tok == 7 else 4
            if count * size > n - p - 4:
                what = "a float list" if tok == 7 else "an integer list"
                raise error(ts, p, f"{what} of {count} values needs {count * size} bytes, only {n - p - 4} are left")
            parts.append((tok == 7, p + 4, count))
            p += 4 + count * size
        if p + 2 > n or data[p + 1] != 0 or data[p] not in (3, 6, 7):
            return parts, p
        tok = data[p]
        p += 2


def _bin_text(data: bytes, p: int, ts: TokenStream, what: str) -> tuple[str, int]:
    count = _u32(data, p, ts, what)
    p += 4
    if count > MAX_NAME_BYTES:
        raise error(ts, p - 4, f"{what} of {count} bytes (more than {MAX_NAME_BYTES})")
    if p + count > len(data):
        raise error(ts, p - 4, f"{what} of {count} bytes runs past the end of the file")
    return _decode(data[p:p + count]), p + count


def tokenize_binary(data: bytes, float_size: int, path: Any = None, compressed: bool = False) -> TokenStream:
    """Tokens of a binary .x body: 2-byte tokens, records as in formats.md 1.3."""
    ts = TokenStream(data, True, compressed=compressed, path=path, float_bits=float_size)
    kinds, values, offsets = ts.kinds, ts.values, ts.offsets
    fsize = 4 if float_size == 32 else 8
    p, n = 0, len(data)
    while p < n:
        if p + 2 > n:
            raise error(ts, p, "the file ends inside a token")
        start = p
        tok = data[p] | (data[p + 1] << 8)
        p += 2
        if tok == 1:
            value, p = _bin_text(data, p, ts, "a name")
            kinds.append(TEMPLATE if value.lower() == "template" else WORD)
        elif tok == 2:
            value, p = _bin_text(data, p, ts, "a string")
            if p + 2 > n or data[p + 1] != 0 or data[p] not in (19, 20):
                raise error(ts, p, "a string is not followed by a ';' or ',' token")
            p += 2
            kinds.append(STRING)
        elif tok == 3 or tok == 6 or tok == 7:
            value, p = _bin_numbers(data, p, tok, ts, fsize)
            kinds.append(NUMS)
        elif tok == 5:
            if p + 16 > n:
                raise error(ts, p, "the file ends inside a GUID")
            value = data[p:p + 16].hex()
            p += 16
            kinds.append(GUID)
        elif tok == 10 or tok == 11:
            value = None
            kinds.append(OPEN if tok == 10 else CLOSE)
        elif tok == 31:
            value = "template"
            kinds.append(TEMPLATE)
        elif tok in _BIN_PUNCT:
            value = chr(tok)
            kinds.append(PUNCT)
        elif tok in _BIN_KEYWORDS:
            value = _BIN_KEYWORDS[tok]
            kinds.append(WORD)
        else:
            raise error(ts, start, f"unknown binary token {tok}")
        values.append(value)
        offsets.append(start)
    return ts


_POW10 = 10.0 ** np.arange(23)


def plain_decimals(chunk: bytes, starts_out: list[np.ndarray] | None = None) -> np.ndarray | None:
    """Space-separated plain decimals (``-12.5``, ``3``, ``.25``) -> float64, or None for anything else.

    Vectorised over the bytes: digits are weighted by their power of ten
    inside each number and summed (exact: at most 15 digits, so every
    partial sum is an integer below 2**53), then divided once by 10**(digits
    after the point) -- one correctly rounded operation, the same value
    strtod gives.  Exponents, ``+`` signs, ``1.#IND``, longer numbers or
    malformed text return None (the caller falls back to NumPy's parser).
    ``starts_out`` (a list) receives the byte offset where each number starts.
    """
    b = np.frombuffer(chunk, np.uint8)
    solid = b != 32
    digit = (b - 48) < 10  # uint8 arithmetic wraps: true for '0'..'9' only
    dot = b == 46
    minus = b == 45
    start = solid.copy()
    start[1:] &= ~solid[:-1]
    if np.any(solid & ~digit & ~dot & ~minus) or np.any(minus & ~start):
        return None
    tok = np.cumsum(start, dtype=np.int64) - 1
    starts = np.flatnonzero(start)
    dpos = np.flatnonzero(digit)
    cnt = np.bincount(tok[dpos], minlength=starts.size)
    if starts.size == 0 or cnt.min() < 1 or cnt.max() > 15:
        return None if starts.size else np.zeros(0)
    first = np.cumsum(cnt) - cnt
    power = np.repeat(first + cnt - 1, cnt) - np.arange(dpos.size)
    mantissa = np.add.reduceat((b[dpos] - 48) * _POW10[power], first)
    frac = np.zeros(starts.size, np.int64)
    dotpos = np.flatnonzero(dot)
    if dotpos.size:
        dtok = tok[dotpos]
        if np.any(dtok[1:] == dtok[:-1]):
            return None  # two dots in one number
        frac[dtok] = first[dtok] + cnt[dtok] - np.searchsorted(dpos, dotpos)
    value = mantissa / _POW10[frac]
    value[minus[starts]] *= -1.0
    if starts_out is not None:
        starts_out.append(starts)
    return value


def _binary_numbers(ts: TokenStream, groups: list[list[tuple[bool, int, int]]]) -> np.ndarray:
    """Binary list records -> one float64 array: with 4-byte floats, one join and two views for all parts."""
    data = ts.data
    parts = groups[0] if len(groups) == 1 else [p for g in groups for p in g]
    if ts.float_bits == 32 or not any(f for f, _, _ in parts):
        raw = b"".join(data[s:s + 4 * c] for _, s, c in parts)
        as_int = np.frombuffer(raw, "<u4").astype(np.float64)
        if not any(f for f, _, _ in parts):
            return as_int
        is_float = np.repeat([f for f, _, _ in parts], [c for _, _, c in parts])
        return np.where(is_float, np.frombuffer(raw, "<f4"), as_int)
    arrays = [np.frombuffer(data, "<f8" if f else "<u4", count=c, offset=s) for f, s, c in parts]
    return np.concatenate(arrays).astype(np.float64)


def numbers(ts: TokenStream, parts: list[Any]) -> np.ndarray:
    """All numbers of ``parts`` (NUMS token values of one object) as one float64 array.

    Text: the spans are joined, separators become spaces, and the whole run
    is parsed at once (``plain_decimals``, else NumPy's text parser).  ``1.#IND00``-style values (old exporters' NaN and
    infinity) read as 0.0, as assimp reads them.  Binary: see ``_binary_numbers``.
    """
    if not parts:
        return np.zeros(0)
    if ts.binary:
        return _binary_numbers(ts, parts)
    chunk = b" ".join(ts.data[s:e] for s, e in parts).translate(_SEPARATORS)
    if b"#" in chunk:
        chunk = _IND.sub(b"0", chunk)
    fast = plain_decimals(chunk) if len(chunk) > 256 else None
    if fast is not None:
        return fast
    try:  # strict_numbers() turns NumPy's "could not be read to its end" warning into this error
        return np.fromstring(chunk, dtype=np.float64, sep=" ")
    except (DeprecationWarning, ValueError) as exc:
        raise error(ts, parts[0][0], f"unreadable numbers ({exc})") from None


@contextlib.contextmanager
def strict_numbers() -> Iterator[None]:
    """Context in which ``numbers`` raises on malformed text numbers (entered once per file, not per object)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message="string or file could not be read", category=DeprecationWarning)
        yield


def numbers_many(ts: TokenStream, objects_parts: list[list[Any]]) -> list[np.ndarray]:
    """``numbers`` of many objects in one vectorised step (e.g. every AnimationKey of a set).

    Binary: all list records in one conversion, split by their known counts.
    Text: all runs joined and parsed by one ``plain_decimals`` call, split where
    each object's bytes begin; anything unusual falls back to one call per object.
    """
    if len(objects_parts) < 2:
        return [numbers(ts, parts) for parts in objects_parts]
    if ts.binary:
        flat = [p for parts in objects_parts for group in parts for p in group]
        counts = [sum(c for group in parts for _, _, c in group) for parts in objects_parts]
        every = _binary_numbers(ts, [flat]) if flat else np.zeros(0)
        return np.split(every, np.cumsum(counts)[:-1])
    chunks = [b" ".join(ts.data[s:e] for s, e in parts).translate(_SEPARATORS) for parts in objects_parts]
    offsets = np.cumsum([0] + [len(c) + 1 for c in chunks[:-1]])
    starts: list[np.ndarray] = []
    every = plain_decimals(b" ".join(chunks), starts)
    if every is None:
        return [numbers(ts, parts) for parts in objects_parts]
    return np.split(every, np.searchsorted(starts[0], offsets[1:]))
