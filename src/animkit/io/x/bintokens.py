"""Binary .x tokenizer (Microsoft's "Binary Encoding": tokens, token records) and its number lists converted in one step.

Tokens are 2 bytes; names and strings carry a u32 length; integer lists are
u32, float lists f32 or f64 (header ``0032`` / ``0064``).  A run of list
records is ONE ``NUMS`` token whose value lists its parts: ``(is_float,
payload offset, count)`` per record, or ``(None, offset, repeats, width)``
for a block of timed keys -- ``repeats`` times an integer list (time,
nValues) and a float list of ``width`` values, the layout every exporter
writes AnimationKeys in, found with one regular-expression match instead of
a Python step per record.  ``index_lists`` then reads every number of the
file with two gathers (``ts.every``) and gives each token its slice
(``ts.ranges``, keyed by the offset of its first part).
"""

from __future__ import annotations

import re
import struct
from typing import Any

import numpy as np

from animkit.errors import SourcePath
from animkit.io.numtext import NOT_FINITE, PAST_FLOAT32
from animkit.io.x.tokens import CLOSE, GUID, MAX_NAME_BYTES, NUMS, OPEN, PUNCT, STRING, TEMPLATE, WORD, TokenStream, error

_BIN_PUNCT = {12, 13, 14, 15, 16, 17, 18, 19, 20}
_BIN_KEYWORDS = {40: "WORD", 41: "DWORD", 42: "FLOAT", 43: "DOUBLE", 44: "CHAR", 45: "UCHAR", 46: "SWORD",
                 47: "SDWORD", 48: "VOID", 49: "STRING", 50: "UNICODE", 51: "CSTRING", 52: "ARRAY"}
_KEY_BLOCKS: dict[tuple[int, int], re.Pattern[bytes]] = {}
MAX_KEY_WIDTH = 64
"""Widest key (values per key) the block fast path handles; wider ones take the record-by-record path."""


def _decode(raw: bytes | bytearray) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def _u32(data: bytes | bytearray, p: int, ts: TokenStream, what: str) -> int:
    if p + 4 > len(data):
        raise error(ts, p, f"the file ends inside {what}")
    value: int = struct.unpack_from("<I", data, p)[0]
    return value


def _key_block(data: bytes | bytearray, r: int, fsize: int) -> tuple[int, int] | None:
    """At ``r`` (an integer-list token of count 2): (repeats, width) of [time, nValues][width floats] records."""
    if data[r + 14:r + 16] != b"\x07\x00" or r + 20 > len(data):
        return None
    width = data[r + 16] | (data[r + 17] << 8) | (data[r + 18] << 16) | (data[r + 19] << 24)
    if not 1 <= width <= MAX_KEY_WIDTH:
        return None
    pattern = _KEY_BLOCKS.get((width, fsize))
    if pattern is None:
        record = b"\x06\x00\x02\x00\x00\x00.{8}\x07\x00" + re.escape(struct.pack("<I", width)) + b".{%d}" % (width * fsize)
        pattern = _KEY_BLOCKS[(width, fsize)] = re.compile(b"(?:" + record + b")+", re.DOTALL)
    m = pattern.match(data, r)
    return None if m is None else ((m.end() - r) // (20 + width * fsize), width)


def _bin_numbers(data: bytes | bytearray, p: int, tok: int, ts: TokenStream, fsize: int) -> tuple[list[tuple[Any, ...]], int]:
    """Consecutive integer / integer-list / float-list records from ``p`` (just past token ``tok``).

    Returns their parts (bounds checked, converted later by ``index_lists``)
    and the offset past the last one.
    """
    parts: list[tuple[Any, ...]] = []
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
            block = _key_block(data, p - 2, fsize) if tok == 6 and count == 2 else None
            if block is not None:
                parts.append((None, p - 2, block[0], block[1]))
                p += block[0] * (20 + block[1] * fsize) - 2
            else:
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


def _bin_text(data: bytes | bytearray, p: int, ts: TokenStream, what: str) -> tuple[str, int]:
    count = _u32(data, p, ts, what)
    p += 4
    if count > MAX_NAME_BYTES:
        raise error(ts, p - 4, f"{what} of {count} bytes (more than {MAX_NAME_BYTES})")
    if p + count > len(data):
        raise error(ts, p - 4, f"{what} of {count} bytes runs past the end of the file")
    return _decode(data[p:p + count]), p + count
def tokenize_binary(data: bytes | bytearray, float_size: int, path: SourcePath = None, compressed: bool = False) -> TokenStream:
    """Tokens of a binary .x body: 2-byte tokens, records as Microsoft's binary encoding gives them."""
    ts = TokenStream(data, True, compressed=compressed, path=path, float_bits=float_size)
    kind, value, offset = ts.kinds.append, ts.values.append, ts.offsets.append
    fsize = 4 if float_size == 32 else 8
    p, n = 0, len(data)
    while p < n:
        if p + 2 > n:
            raise error(ts, p, "the file ends inside a token")
        start = p
        tok = data[p] | (data[p + 1] << 8)
        p += 2
        if tok == 10 or tok == 11:  # the most frequent tokens first
            kind(OPEN if tok == 10 else CLOSE)
            value(None)
        elif tok == 1:  # a name (as _bin_text, inlined)
            if p + 4 > n:
                raise error(ts, p, "the file ends inside a name")
            count = data[p] | (data[p + 1] << 8) | (data[p + 2] << 16) | (data[p + 3] << 24)
            if count > MAX_NAME_BYTES:
                raise error(ts, p, f"a name of {count} bytes (more than {MAX_NAME_BYTES})")
            if p + 4 + count > n:
                raise error(ts, p, f"a name of {count} bytes runs past the end of the file")
            text = _decode(data[p + 4:p + 4 + count])
            p += 4 + count
            kind(TEMPLATE if text.lower() == "template" else WORD)
            value(text)
        elif tok == 3 or tok == 6 or tok == 7:
            parts, p = _bin_numbers(data, p, tok, ts, fsize)
            kind(NUMS)
            value(parts)
        elif tok == 2:
            text, p = _bin_text(data, p, ts, "a string")
            if p + 2 > n or data[p + 1] != 0 or data[p] not in (19, 20):
                raise error(ts, p, "a string is not followed by a ';' or ',' token")
            p += 2
            kind(STRING)
            value(text)
        elif tok == 5:
            if p + 16 > n:
                raise error(ts, p, "the file ends inside a GUID")
            kind(GUID)
            value(data[p:p + 16].hex())
            p += 16
        elif tok == 31:
            kind(TEMPLATE)
            value("template")
        elif tok in _BIN_PUNCT:
            kind(PUNCT)
            value(chr(tok))
        elif tok in _BIN_KEYWORDS:
            kind(WORD)
            value(_BIN_KEYWORDS[tok])
        else:
            raise error(ts, start, f"unknown binary token {tok}")
        offset(start)
    index_lists(ts, fsize)
    return ts


def _rows(parts: list[tuple[Any, ...]], fsize: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per row of numbers: (first byte, count, kind 0 int / 1 float / 2 timed key, step); a key block is a row per key."""
    head = np.array([(2 if p[0] is None else int(p[0]), p[1], p[2], p[3] if p[0] is None else 0) for p in parts],
                    np.int64).reshape(-1, 4)
    kind, start, count, width = head.T
    block = kind == 2
    repeats = np.where(block, count, 1)
    row_part = np.repeat(np.arange(kind.shape[0]), repeats)
    j = np.arange(row_part.shape[0]) - (np.cumsum(repeats) - repeats)[row_part]
    base = (start + np.where(block, 6, 0))[row_part] + j * (20 + width * fsize)[row_part]
    rkind = kind[row_part]
    length = np.where(block, width + 2, count)[row_part]
    step = np.where(rkind == 1, fsize, 4)
    return base, length, rkind, step


def _offsets(parts: list[tuple[Any, ...]], fsize: int) -> tuple[np.ndarray, np.ndarray]:
    """(byte offset in the body, is a float) of every number of ``parts`` (lists and key blocks), in order."""
    base, length, kind, step = _rows(parts, fsize)
    row = np.repeat(np.arange(base.shape[0]), length)
    col = np.arange(row.shape[0]) - (np.cumsum(length) - length)[row]
    offset = base[row] + step[row] * col
    keyed = kind[row] == 2
    is_float = np.where(keyed, col >= 2, kind[row] == 1)
    if keyed.any():  # timed keys: ints at +6, +10 (set by base and step 4); floats from +20 at fsize each
        late = np.flatnonzero(keyed & (col >= 2))
        offset[late] += 14 - 2 * fsize + (fsize - 4) * col[late]
    return offset, is_float


def nonfinite_offset(ts: TokenStream) -> tuple[int, str] | None:
    """(body offset, what) of the first float of the file that is not finite, else of the first past float32's
    range (a conversion makes it infinite), else None: the error path of the finiteness check (``what``:
    ``numtext.NOT_FINITE`` / ``PAST_FLOAT32``)."""
    if ts.every is None:
        return None
    fsize = 4 if ts.float_bits == 32 else 8
    offset, is_float = _offsets([p for k, v in zip(ts.kinds, ts.values, strict=True) if k == NUMS for p in v], fsize)
    for bad, what in ((~np.isfinite(ts.every), NOT_FINITE), (np.abs(ts.every) > np.finfo(np.float32).max, PAST_FLOAT32)):
        at = np.flatnonzero(bad & is_float)
        if at.shape[0]:
            return int(offset[at[0]]), what
    return None


def _gather(data: bytes | bytearray, parts: list[tuple[Any, ...]], fsize: int) -> np.ndarray:
    """The numbers of ``parts`` (short lists and key blocks) in order, gathered in one vectorised step."""
    offset, is_float = _offsets(parts, fsize)
    out = np.empty(offset.shape[0])
    at = np.flatnonzero(~is_float)
    out[at] = np.ndarray((len(data) - 3,), "<u4", buffer=data, strides=(1,))[offset[at]]
    at = np.flatnonzero(is_float)
    if at.shape[0]:
        floats = np.ndarray((len(data) - fsize + 1,), "<f4" if fsize == 4 else "<f8", buffer=data, strides=(1,))
        out[at] = floats[offset[at]]
    return out


LONG_LIST = 64
"""Lists at least this long are converted by ``np.frombuffer`` each; shorter ones and key blocks together."""


def index_lists(ts: TokenStream, fsize: int) -> None:
    """Every number of every NUMS token as one float64 array (``ts.every``), each token's slice in ``ts.ranges``.

    Integers are u32, floats f32 / f64 (the values ``np.frombuffer`` gives on
    each list): long lists one ``frombuffer`` each, the many short lists and
    key blocks with two gathers from unaligned views of the body.
    """
    tokens = [v for k, v in zip(ts.kinds, ts.values, strict=True) if k == NUMS]
    if not tokens:
        return
    data = ts.data
    parts = [p for t in tokens for p in t]
    sizes = [p[2] * (p[3] + 2) if p[0] is None else p[2] for p in parts]
    ends = np.cumsum(sizes).tolist()
    every = np.empty(ends[-1])
    short = []
    for p, n, e in zip(parts, sizes, ends, strict=True):
        if p[0] is None or n < LONG_LIST:
            short.append(p)
        else:
            dtype = ("<f4" if fsize == 4 else "<f8") if p[0] else "<u4"
            every[e - n:e] = np.frombuffer(data, dtype, n, p[1])
    if short:
        where = [i for i, (p, n) in enumerate(zip(parts, sizes, strict=True)) if p[0] is None or n < LONG_LIST]
        n_short = np.array([sizes[i] for i in where], np.int64)
        firsts = np.array([ends[i] - sizes[i] for i in where], np.int64)
        every[np.repeat(firsts - (np.cumsum(n_short) - n_short), n_short) + np.arange(int(n_short.sum()))] = \
            _gather(data, short, fsize)
    last = np.cumsum([len(t) for t in tokens]) - 1
    stops = [ends[i] for i in last.tolist()]
    every.setflags(write=False)
    ts.every = every
    ts.ranges = {t[0][1]: (a, b) for t, a, b in zip(tokens, [0] + stops[:-1], stops, strict=True)}
