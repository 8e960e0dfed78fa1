"""DirectX .x token stream; the text tokenizer (the binary one is ``bintokens``).

Spec: Microsoft "DirectX File Format" (text and binary encodings), read as
``docs/formats/x.md`` describes (real exporters' separators, padding, comments).

Both tokenizers return a ``TokenStream`` of parallel lists (``kinds``,
``values``, ``offsets``).  Numbers are never tokenized one by one: in text, a
maximal run of numbers and separators (``,`` ``;`` whitespace) is ONE token
whose value is its ``(start, end)`` byte span; in binary a run of list
records is one token.  All numbers of a file are converted in one vectorised
pass when it is tokenized (``index_numbers`` with ``decimals.plain_values``;
``bintokens.index_lists``), and ``numbers`` hands each object its slice of
that array.  Separators carry no meaning here (real exporters get them
wrong), so the parser reads numbers as a flat stream, as assimp does.

Text is tokenized by the compiled ``_xtext`` when it is built (one pass for
tokens and numbers, about 6x faster), else by the regular expression
``_TEXT`` and ``index_numbers``, which stay the reference: both give the
same tokens, numbers and errors.  Both take time linear in the body.
"""

from __future__ import annotations

import contextlib
import itertools
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath
from animkit.io.numtext import line_at
from animkit.io.x import decimals

try:  # the compiled tokenizer, built with the package when a C compiler is there
    from animkit.io.x import _xtext
except ImportError:  # pragma: no cover - depends on the build
    _xtext = None  # type: ignore[assignment]  # not built: the Python path runs

COMPILED = _xtext is not None and not native_disabled()
"""Whether text .x files are tokenized by the compiled ``_xtext`` (built, and ANIMKIT_NO_NATIVE unset)."""

# token kinds
WORD, STRING, OPEN, CLOSE, GUID, NUMS, TEMPLATE, PUNCT = range(8)
KIND_NAMES = ("name", "string", "'{'", "'}'", "GUID", "numbers", "template", "punctuation")

MAX_NAME_BYTES = 4096
"""Longest name or string accepted (bytes); longer ones are taken as corrupt data."""

_WS = rb" \t\n\r\f\v"  # what \s matches in bytes patterns; spelled out, the regex engine scans a run faster
_RUN = rb"[-+0-9.,;" + _WS + rb"]"
# exponents; MSVC's 1.#IND00, 1.#QNAN0, 1.#INF00, 1.#QNB, -1.#J.  The letters are possessive: "#AE1" could
# otherwise split as "#AE" + "1" or "#A" + "E1", and a run of those that fails the look-ahead is retried
# in every split (exponential time).  Giving letters back never helps: a letter fails the look-ahead.
_SPECIAL = rb"(?:[eE][-+]?[0-9]|\#[A-Z]++)"
# a run of numbers: starts like a number, continues over digits / signs / dots / separators, may hold
# exponents and 1.#IND-style values, and must not end glued to a name (backtracking shortens it)
_NUMBER_RUN = rb"[-+]?\.?[0-9]" + _RUN + rb"*(?:" + _SPECIAL + _RUN + rb"*)*(?![a-zA-Z0-9_#\"])"
_TEXT = re.compile(
    rb"[" + _WS + rb",;]*(?:"
    rb"(?P<num>" + _NUMBER_RUN + rb")"
    rb"|(?P<cmt>(?://|\#)[^\n]*)"
    rb"|(?P<str>\"[^\"]*\"?)"
    rb"|(?P<open>\{)|(?P<close>\})"
    rb"|(?P<guid><[^>\n]*>?)"
    rb"|(?P<punct>[\[\]()<>])"
    rb"|(?P<word>[^" + _WS + rb"{}\",;<>\[\]()]+))",
    re.DOTALL,
)
_SEPARATORS = bytes.maketrans(b",;\t\r\n", b"     ")
# MSVC's 1.#IND00-style values.  Possessive, and a match starts at a sign or at the first digit of a run: as
# ``[-+]?\d+\.?\d*\#[A-Z]+\d*`` it matched the same text but retried every split of every digit run (cubic time).
IND_VALUE = re.compile(rb"(?:[-+]|(?<![0-9]))\d++\.?+\d*+\#[A-Z]++\d*+")


@dataclass
class TokenStream:
    """Tokens of one .x body.

    kinds[i] is one of WORD, STRING, OPEN, CLOSE, GUID, NUMS, TEMPLATE, PUNCT;
    values[i] is the text (WORD, STRING, GUID), a ``(start, end)`` span into
    ``data`` (text NUMS) or a list of ``(is_float, start, count)`` list
    records in a row (binary NUMS); offsets[i] is the
    byte offset of the token in ``data`` (the body: file offset - 16);
    ``compressed`` says the body was inflated from MSZIP blocks.  Text:
    ``every`` holds the plain decimals of all NUMS tokens (read-only) and
    ``ranges`` maps a NUMS span's start to its slice of ``every`` (tokens
    holding anything else are absent: ``numbers`` parses them itself).
    """

    data: bytes | bytearray  # a bytearray: the inflated body of a compressed file
    binary: bool
    kinds: list[int] = field(default_factory=list)
    values: list[Any] = field(default_factory=list)
    offsets: list[int] = field(default_factory=list)
    compressed: bool = False
    path: SourcePath = None
    float_bits: int = 32
    every: np.ndarray | None = None
    ranges: dict[int, tuple[int, int]] = field(default_factory=dict)


def error(ts: TokenStream, offset: int, reason: str) -> FormatError:
    """A FormatError at ``offset`` of the body: a line for text, a byte offset for binary.

    For compressed files the line / byte is that of the decompressed file (the
    16-byte header followed by the inflated body), and the reason says so.
    """
    if ts.compressed:
        reason = f"{reason} (in the decompressed data)"
    if ts.binary:
        return FormatError(reason, ts.path, offset=offset + 16)
    return FormatError(reason, ts.path, line=line_at(ts.data, offset))


def _decode(raw: bytes | bytearray) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


_NUL_TO_SPACE = bytes.maketrans(b"\0", b" ")
_SEPARATORS_TO_SPACE = bytes.maketrans(b",;", b"  ")  # then bytes.rstrip() (all of _WS, and fast) finds the end


def _nul_to_space(data: bytes | bytearray) -> bytes | bytearray:
    """NUL bytes as spaces: a copy of ``bytes``; a ``bytearray`` (an inflated body) in place, 1 MiB at a time."""
    if b"\0" not in data:
        return data
    if not isinstance(data, bytearray):
        return data.translate(_NUL_TO_SPACE)
    step = 1 << 20
    for i in range(0, len(data), step):
        data[i:i + step] = data[i:i + step].translate(_NUL_TO_SPACE)
    return data


def content_end(data: bytes | bytearray) -> int:
    """Offset just past the last byte that is not whitespace, ',' or ';' (0 when there is none).

    Reads the tail in growing steps (no copy of the whole body, as ``rstrip`` would make).
    """
    end, step = len(data), 4096
    while end > 0:
        start = max(0, end - step)
        kept = len(data[start:end].translate(_SEPARATORS_TO_SPACE).rstrip())
        if kept:
            return start + kept
        end, step = start, min(2 * step, 1 << 20)
    return 0


def tokenize_text(data: bytes | bytearray, path: SourcePath = None, compressed: bool = False,
                  compiled: bool | None = None) -> TokenStream:
    """Tokens of a text .x body (the bytes after the 16-byte header; a bytearray is changed in place).

    ``compiled``: None uses the compiled tokenizer (``animkit.io.x._xtext``) when
    ``COMPILED``, True requires it, False runs the regular-expression reference;
    the two give the same tokens and numbers (tests/io/x/test_x_tokenizer.py).
    """
    data = _nul_to_space(data)  # NUL counts as whitespace (Wine); some writers pad with it
    ts = TokenStream(data, False, compressed=compressed, path=path)
    if compiled or (compiled is None and COMPILED):
        if _xtext is None:
            raise ImportError("animkit.io.x._xtext is not built (it is compiled when animkit is installed)")
        out = _xtext.tokenize(data)
        if out[0] is None:
            _, offset, code, length = out
            raise error(ts, offset, _TOKEN_ERRORS[code].format(length, MAX_NAME_BYTES))
        ts.kinds, ts.values, ts.offsets, every, ts.ranges = out
        if ts.kinds:
            ts.every = np.frombuffer(every, np.float64)
        return ts
    _tokenize_regex(ts)
    return ts


_TOKEN_ERRORS = {1: "a name of {} bytes (more than {})", 2: "a string without its closing quote",
                 3: "a string of {} bytes (more than {})", 4: "a GUID without its closing '>'"}
"""The tokenizers' errors by code (the compiled one returns a code, the regex one raises these)."""


def _tokenize_regex(ts: TokenStream) -> None:
    """The reference tokenizer: ``_TEXT.finditer`` and ``index_numbers`` (decimals.plain_values)."""
    data = ts.data
    kind, value, offset = ts.kinds.append, ts.values.append, ts.offsets.append
    spans: list[tuple[int, int]] = []
    span = spans.append
    # Every separator run is followed by a token except a trailing one, where _TEXT fails after scanning
    # the run -- and finditer would retry from each of its bytes (quadratic time); so stop before it.
    for m in _TEXT.finditer(data, 0, content_end(data)):
        g = m.lastindex  # the one group that matched: 1 num .. 8 word, in _TEXT's order
        assert g is not None  # every alternative of _TEXT is a group
        start, end = here = m.span(g)
        if g == 4 or g == 5:
            kind(OPEN if g == 4 else CLOSE)
            value(None)
        elif g == 8:
            text = data[start:end]
            if end - start > MAX_NAME_BYTES:
                raise error(ts, start, _TOKEN_ERRORS[1].format(len(text), MAX_NAME_BYTES))
            kind(TEMPLATE if text.lower() == b"template" else WORD)
            value(_decode(text))
        elif g == 1:
            kind(NUMS)
            value(here)
            span(here)
        elif g == 3:
            text = data[start:end]
            if len(text) < 2 or not text.endswith(b'"'):
                raise error(ts, start, _TOKEN_ERRORS[2])
            if len(text) - 2 > MAX_NAME_BYTES:
                raise error(ts, start, _TOKEN_ERRORS[3].format(len(text) - 2, MAX_NAME_BYTES))
            kind(STRING)
            value(_decode(text[1:-1]))
        elif g == 6:
            text = data[start:end]
            if not text.endswith(b">"):
                raise error(ts, start, _TOKEN_ERRORS[4])
            kind(GUID)
            value(_decode(text[1:-1]))
        elif g == 7:
            kind(PUNCT)
            value(data[start:end].decode("ascii"))
        else:
            continue  # comment
        offset(start)
    index_numbers(ts, spans)


_CUT = re.compile(rb"[" + _WS + rb",;]")


def _pieces(data: bytes | bytearray, spans: list[tuple[int, int]], block: int) -> list[list[tuple[int, int, int]]]:
    """``(start, end, token)`` sub-spans of ``spans`` in groups of about ``block`` bytes (long runs cut at a separator)."""
    pieces: list[list[tuple[int, int, int]]] = [[]]
    size = 0
    for t, (s, e) in enumerate(spans):
        while True:
            m = _CUT.search(data, s + block, e) if e - s > block else None
            cut = e if m is None else m.start()
            if size and size + cut - s > block:
                pieces.append([])
                size = 0
            pieces[-1].append((s, cut, t))
            size += cut - s + 1
            if m is None:
                break
            s = cut
    return pieces


def index_numbers(ts: TokenStream, spans: list[tuple[int, int]]) -> None:
    """Convert the plain decimals of every text NUMS token (``spans``, in order) at once (``decimals.plain_values``).

    Fills ``ts.every`` and ``ts.ranges``; a token with any other byte or an
    unusual number is left out of ``ranges`` (read later by ``numbers``, which
    reports its errors).  The runs are converted ``decimals.BLOCK`` bytes at a
    time: the temporaries of one block are reused by the next, where fresh
    arrays for a whole file cost a page fault per 4 KiB.
    """
    if not spans:
        return
    data = ts.data
    pad = b" " * decimals.PAD
    slow = np.zeros(len(spans), bool)
    values, lows, highs, owners = [], [], [], []
    base = 0
    for piece in _pieces(data, spans, decimals.BLOCK):
        chunk = pad + b" ".join([data[s:e] for s, e, _ in piece]).translate(_SEPARATORS) + b" "
        sizes = np.array([e - s for s, e, _ in piece], np.int64)
        begins = decimals.PAD + np.cumsum(sizes + 1) - (sizes + 1)  # each sub-span's offset in chunk
        owner = np.array([t for _, _, t in piece], np.int64)
        starts, found, bad = decimals.plain_values(chunk)
        odd = decimals.odd_bytes(chunk)
        if odd.shape[0]:
            slow[owner[np.searchsorted(begins, odd, side="right") - 1]] = True
        if bad.any():
            slow[owner[np.searchsorted(begins, starts[bad], side="right") - 1]] = True
        lows.append(np.searchsorted(starts, begins) + base)
        highs.append(np.searchsorted(starts, begins + sizes) + base)
        owners.append(owner)
        values.append(found)
        base += starts.shape[0]
    owner = np.concatenate(owners)
    tokens = np.arange(len(spans))
    lo = np.concatenate(lows)[np.searchsorted(owner, tokens)].tolist()
    hi = np.concatenate(highs)[np.searchsorted(owner, tokens, side="right") - 1].tolist()
    every = np.concatenate(values)
    every.setflags(write=False)
    ts.every = every
    ts.ranges = {s: (a, b) for (s, _), a, b, x in zip(spans, lo, hi, slow.tolist(), strict=True) if not x}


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
    value: np.ndarray = mantissa / _POW10[frac]
    value[minus[starts]] *= -1.0
    if starts_out is not None:
        starts_out.append(starts)
    return value


def numbers(ts: TokenStream, parts: list[Any]) -> np.ndarray:
    """All numbers of ``parts`` (NUMS token values of one object) as one float64 array.

    Binary, and text tokens of plain decimals: slices of ``ts.every`` (read
    for the whole file at once).  Other text: the spans are joined, separators
    become spaces, and the whole run is parsed at once (``plain_decimals``,
    else NumPy's text parser).  ``1.#IND00``-style values (old exporters' NaN
    and infinity) read as 0.0, as assimp reads them.
    """
    if not parts:
        return np.zeros(0)
    if ts.binary:  # every binary token is indexed (bintokens.index_lists)
        assert ts.every is not None  # set by index_lists when the file has NUMS tokens, as parts shows it has
        found = [ts.ranges[p[0][1]] for p in parts]
        if len(found) == 1:
            return ts.every[found[0][0]:found[0][1]]
        return np.concatenate([ts.every[a:b] for a, b in found])
    if ts.every is not None:
        spans = [ts.ranges.get(s) for s, _ in parts]
        if None not in spans:
            found = cast(list[tuple[int, int]], spans)
            if len(found) == 1:
                return ts.every[found[0][0]:found[0][1]]
            return np.concatenate([ts.every[a:b] for a, b in found])
    chunk = b" ".join(ts.data[s:e] for s, e in parts).translate(_SEPARATORS)
    if b"#" in chunk:
        chunk = IND_VALUE.sub(b"0", chunk)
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
    """``numbers`` of many objects (e.g. every AnimationKey of a set): slices of ``ts.every`` when indexed."""
    return [numbers(ts, parts) for parts in objects_parts]


def numbers_flat(ts: TokenStream, objects_parts: list[list[Any]]) -> tuple[np.ndarray, np.ndarray]:
    """``numbers`` of many objects back to back, and how many each has: (flat (L,) float64, lengths (N,) int64).

    When every NUMS token of them is indexed (``ts.ranges``), one gather from
    ``ts.every`` without a NumPy call per object; else ``numbers_many``, joined.
    """
    n = len(objects_parts)
    spans: list[tuple[int, int] | None] = []
    if ts.every is not None:
        get = ts.ranges.get
        if ts.binary:
            spans = [get(p[0][1]) for parts in objects_parts for p in parts]
        else:
            spans = [get(p[0]) for parts in objects_parts for p in parts]
    if ts.every is None or None in spans:
        arrays = numbers_many(ts, objects_parts)
        lens = np.fromiter((a.shape[0] for a in arrays), np.int64, n)
        return np.concatenate(arrays + [np.zeros(0)]), lens
    found = np.array(spans, np.int64).reshape(-1, 2)
    size = found[:, 1] - found[:, 0]
    owner = np.repeat(np.arange(n), [len(parts) for parts in objects_parts])
    lens = np.bincount(owner, weights=size, minlength=n).astype(np.int64)
    index = np.repeat(found[:, 0] - (np.cumsum(size) - size), size) + np.arange(int(size.sum()))
    return ts.every[index], lens


def numbers_spans(ts: TokenStream, objects_parts: list[list[Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``numbers`` of many objects as (array, first (N,) int64, lengths (N,) int64): object i's numbers are
    ``array[first[i]:first[i] + lengths[i]]``.

    Where each object's numbers are one indexed NUMS token (or none; the usual file), the array is
    ``ts.every`` itself, read-only: nothing is copied or gathered.  Else ``numbers_flat``'s, back to back.
    """
    if ts.every is not None:
        get = ts.ranges.get
        if ts.binary:
            spans = [get(parts[0][0][1]) if len(parts) == 1 else None if parts else (0, 0) for parts in objects_parts]
        else:
            spans = [get(parts[0][0]) if len(parts) == 1 else None if parts else (0, 0) for parts in objects_parts]
        if None not in spans:  # fromiter: np.array would first discover the shape of the list of pairs
            found = np.fromiter(itertools.chain.from_iterable(cast(list[tuple[int, int]], spans)), np.int64,
                                2 * len(spans)).reshape(-1, 2)
            return ts.every, found[:, 0], found[:, 1] - found[:, 0]
    flat, lens = numbers_flat(ts, objects_parts)
    return flat, np.cumsum(lens) - lens, lens
