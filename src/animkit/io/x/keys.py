"""Every AnimationKey of an AnimationSet read in one vectorised step (no numpy calls per key).

An AnimationKey is ``keyType; nKeys; nKeys x (time; nValues; values)``.  In
the usual layout every key holds ``nValues`` = the width of its key type (4
rotation, 3 scale / position, 16 matrix), so each key list is a fixed-stride
block.  ``batch_keys`` checks that layout for all key lists at once (key
type, count, length, every ``nValues`` and every time finite) and cuts the
blocks of each width out with one gather.  Key lists that do not pass are
left to ``templates.read_keys``, which reads any layout and reports the
errors (so errors and their order stay those of the per-object reader).
"""

from __future__ import annotations

import numpy as np

from animkit.io.x.parser import XKeys

_WIDTHS = np.array([4, 3, 3, 16, 16], np.int64)


def _layout(flat: np.ndarray, off: np.ndarray, lens: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(flat numbers, key type (-1 if not 0..4), nKeys, ok) of the usual layout's header of the key lists at ``off``."""
    if flat.shape[0] < 2:
        flat = np.concatenate([flat, np.zeros(2)])
    head = np.minimum(off, flat.shape[0] - 2)  # a list shorter than 2 (never ok) reads some other numbers
    key_type, count = flat[head], flat[head + 1]
    kind = np.where((key_type >= 0) & (key_type <= 4) & (key_type == np.floor(key_type)), key_type, -1).astype(np.int64)
    width = _WIDTHS[np.maximum(kind, 0)]
    ok = (kind >= 0) & (count >= 1) & (count == np.floor(count))
    ok &= lens == 2 + np.where(ok, count, 0) * (width + 2)
    return flat, kind, np.where(ok, count, 0).astype(np.int64), ok


def cut(a: np.ndarray, sizes: list[int]) -> list[np.ndarray]:
    """``a`` cut into consecutive pieces of ``sizes`` rows (views; np.split costs several calls per piece)."""
    ends = np.cumsum(sizes).tolist()
    return [a[i:j] for i, j in zip([0] + ends[:-1], ends, strict=True)]


def batch_keys(arrays: list[np.ndarray]) -> list[XKeys | None]:
    """XKeys of each key list (its numbers, (L,) float64) in the usual layout; None for any other.

    times (K,) and values (K, C) are the same numbers ``templates.read_keys`` gives.
    """
    lens = np.fromiter((a.shape[0] for a in arrays), np.int64, len(arrays))
    return batch_keys_flat(np.concatenate(arrays + [np.zeros(0)]), lens)


def batch_keys_flat(numbers: np.ndarray, lens: np.ndarray, first: np.ndarray | None = None) -> list[XKeys | None]:
    """``batch_keys`` of key lists in one array: list i is ``numbers[first[i]:first[i] + lens[i]]`` (``first``
    None: the lists back to back)."""
    out: list[XKeys | None] = [None] * lens.shape[0]
    if not lens.shape[0]:
        return out
    off = np.cumsum(lens) - lens if first is None else first
    flat, kind, count, ok = _layout(numbers, off, lens)
    keys = np.flatnonzero(ok)
    if not keys.shape[0]:
        return out
    c, width = count[keys], _WIDTHS[kind[keys]]
    first = np.cumsum(c) - c
    owner = np.repeat(np.arange(keys.shape[0]), c)  # key list of each key
    stride = (width + 2)[owner]
    row = (off[keys] + 2)[owner] + (np.arange(owner.shape[0]) - first[owner]) * stride
    good = (flat[row + 1] == stride - 2) & np.isfinite(flat[row])
    passed = np.logical_and.reduceat(good, first)
    for w in (3, 4, 16):
        chosen = passed & (width == w)
        if not chosen.any():
            continue
        rows = row[chosen[owner]]
        times = flat.take(rows)  # take: the same gather as flat[...], in a tighter loop
        values = flat.take((rows + 2)[:, None] + np.arange(w))
        ends = np.cumsum(c[chosen]).tolist()
        a = 0
        for k, b, kt in zip(keys[chosen].tolist(), ends, kind[keys[chosen]].tolist(), strict=True):
            out[k] = XKeys(kt, times[a:b], values[a:b])  # views, as ``cut`` makes them
            a = b
    return out
