"""All plain decimals of a text .x body in one vectorised pass (no loop per number or per object).

``parse_runs`` converts every number run of a file at once and tells which
numbers belong to which run, so that each data object later takes its
numbers as a slice.  Only plain decimals (``-12.5``, ``3``, ``.25``, at most
15 digits) are converted here; a run holding anything else (exponents, ``+``,
``1.#IND``, longer numbers, malformed text) is marked and left to the
per-object parser in ``tokens.numbers`` (which also reports its errors).

Method: the integer part (the digits before the dot) and the fraction part
(the digits after it) of every number are each read as the little-endian u64
word(s) that end at the part's last digit (one unaligned gather per 8
digits, the bytes before the part masked off) and converted with the SWAR
steps of Lemire's "fast parsing of 8-digit integers" (3 multiply / shift /
mask steps per word).  The mantissa ``int * 10**f + frac`` (an exact integer
below 10**15 < 2**53) is divided once by 10**f (f digits after the point):
one correctly rounded operation, the value strtod gives.
"""

from __future__ import annotations

import numpy as np

PAD = 16
"""Spaces the caller puts before the first number (room for the 16-byte reads)."""

BLOCK = 1 << 17
"""Bytes of number text converted per ``plain_values`` call (``tokens.index_numbers``): the temporaries
of one call are reused by the next, where fresh arrays for a whole file cost a page fault per 4 KiB."""

_POW10 = 10.0 ** np.arange(23)
_U = np.uint64
_M8, _M16, _M32 = _U(0x00FF00FF00FF00FF), _U(0x0000FFFF0000FFFF), _U(0x00000000FFFFFFFF)
_ZERO = _U(0x3030303030303030)
_TOP = np.array([0] + [(0xFFFFFFFFFFFFFFFF << (8 * (8 - k))) & 0xFFFFFFFFFFFFFFFF for k in range(1, 9)], np.uint64)
"""_TOP[k]: mask of the highest k bytes of a u64."""


def _swar8(word: np.ndarray) -> np.ndarray:
    """(N,) u64 words of 8 digit bytes (values 0..9, first digit in the lowest byte) -> their values, in place.

    In-place steps: a fresh temporary per step costs more (page faults) than the arithmetic.
    """
    tmp = word >> _U(8)
    word *= _U(10)
    word += tmp
    word &= _M8
    np.right_shift(word, _U(16), out=tmp)
    word *= _U(100)
    word += tmp
    word &= _M16
    np.right_shift(word, _U(32), out=tmp)
    word *= _U(10000)
    word += tmp
    word &= _M32
    return word


def _digits(words: np.ndarray, end: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Value (float64, exact) of the ``count`` (0..16) ASCII digits that end at byte ``end`` (exclusive)."""
    low = np.minimum(count, 8)
    mask = _TOP[low]
    value = _swar8((words[end - 8] & mask) - (_ZERO & mask)).astype(np.float64)
    if count.shape[0] and int(count.max()) > 8:
        high = np.clip(count - 8, 0, 8)
        mask = _TOP[high]
        value += _swar8((words[end - 16] & mask) - (_ZERO & mask)).astype(np.float64) * 1e8
    return value


_ABOVE = np.array([(0xFFFFFFFFFFFFFFFF << (8 * (k + 1))) & 0xFFFFFFFFFFFFFFFF for k in range(8)]
                  + [0xFFFFFFFFFFFFFFFF], np.uint64)
_BELOW = np.array([(1 << (8 * k)) - 1 for k in range(8)] + [0], np.uint64)
"""_ABOVE[k] / _BELOW[k]: masks of the bytes above / below byte k of a u64 (k = 8: no dot, the whole word / nothing)."""


def _short(words: np.ndarray, ends: np.ndarray, dot_at: np.ndarray, digits: np.ndarray) -> np.ndarray:
    """Mantissas of numbers whose digits and dot fit in the 8 bytes before ``ends``: the dot is cut out of the word."""
    word = words[ends - 8]
    k = dot_at - ends
    k += 8  # the dot's byte in the word (8: no dot)
    low = word & _BELOW[k]
    low <<= _U(8)
    word &= _ABOVE[k]
    word |= low
    mask = _TOP[digits]
    word &= mask
    mask &= _ZERO
    word -= mask
    return _swar8(word).astype(np.float64)


def _owners(starts: np.ndarray, positions: np.ndarray) -> np.ndarray:
    return np.searchsorted(starts, positions, side="right") - 1


def _dots(b: np.ndarray, starts: np.ndarray, ends: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """Offset of each number's dot (its end when it has none); numbers with two dots are marked bad."""
    dots = np.flatnonzero(b == 46)
    if dots.shape[0] == starts.shape[0] and bool(np.all((dots > starts) & (dots < ends))):
        return dots  # the usual case: one dot in every number
    owner = _owners(starts, dots)
    dot_at = ends.copy()
    dot_at[owner] = dots
    bad[owner[1:][owner[1:] == owner[:-1]]] = True
    return dot_at


def plain_values(chunk: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Values of the space-separated words of ``chunk`` (``PAD`` spaces first, a space last).

    Returns (starts (N,) byte offset of each word, values (N,) float64,
    bad (N,) bool: the word is not a plain decimal, its value is junk).
    Bytes other than digits, ``.``, ``-`` and spaces are the caller's to check (``odd_bytes``).
    """
    b = np.frombuffer(chunk, np.uint8)
    solid = b != 32
    edges = np.flatnonzero(solid[1:] != solid[:-1]) + 1
    starts, ends = edges[0::2], edges[1::2]
    neg = b[starts] == 45
    bad = np.zeros(starts.shape[0], bool)
    if np.count_nonzero(b == 45) != np.count_nonzero(neg):  # a '-' inside a number
        minus = np.flatnonzero(b == 45)
        bad[_owners(starts, minus[b[minus - 1] != 32])] = True
    dot_at = _dots(b, starts, ends, bad)
    body = ends - starts - neg  # digits and dot
    frac = ends - dot_at - 1
    frac[dot_at == ends] = 0
    digits = body - (dot_at < ends)
    bad |= (digits < 1) | (digits > 15)
    digits = np.clip(digits, 0, 15)
    words = np.ndarray((b.shape[0] - 7,), "<u8", buffer=chunk, strides=(1,))  # the u64 at every byte offset
    long = np.flatnonzero(body > 8)
    if long.shape[0] == 0:
        mantissa = _short(words, ends, dot_at, digits)
    else:
        mantissa = _short(words, ends, np.where(body > 8, ends, dot_at), np.minimum(digits, 8))
        whole = np.clip(dot_at[long] - starts[long] - neg[long], 0, 15)
        f = np.clip(frac[long], 0, 15)
        mantissa[long] = _digits(words, dot_at[long], whole) * _POW10[f] + _digits(words, ends[long], f)
    value = mantissa / _POW10[np.clip(frac, 0, 15)]
    np.negative(value, out=value, where=neg)
    return starts, value, bad


def odd_bytes(chunk: bytes) -> np.ndarray:
    """Offsets of the bytes of ``chunk`` that are none of digit, ``.``, ``-``, space (usually none: one count)."""
    b = np.frombuffer(chunk, np.uint8)
    digit = (b - np.uint8(48)) < 10
    plain = np.count_nonzero(digit) + np.count_nonzero(b == 32) + np.count_nonzero(b == 46) + np.count_nonzero(b == 45)
    if plain == b.shape[0]:
        return np.zeros(0, np.int64)
    return np.flatnonzero(~(digit | (b == 32) | (b == 46) | (b == 45)))
