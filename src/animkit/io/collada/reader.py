"""Element-level reading for COLLADA: numbers, ints, attributes, local references, sources.

``Reader`` knows the file (for errors) and the document's id index; arrays are read in one pass
each (``animkit.io.numtext``, else NumPy's parser); an accessor's count, stride and offset are
checked against its array before slicing.  Problems raise ``FormatError`` naming the file
and the element (``<source id='...'>``).
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from xml.etree.ElementTree import Element
from xml.parsers import expat

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.collada.xmlsafe import Cut, as_text, describe
from animkit.io.numtext import decimals

_SUM = np.add.reduce
ARRAYS = ("float_array", "Name_array", "IDREF_array", "SIDREF_array", "int_array", "bool_array")


@dataclass
class Source:
    """An accessor's view of an array: ``values`` (count, k) float64 for numbers, ``names`` for
    Name / IDREF / SIDREF arrays (count * k strings, row-major); ``params`` the accessor's names."""

    id: str
    values: np.ndarray | None
    names: list[str] | None
    stride: int
    params: list[str]
    kind: str


@dataclass
class Input:
    """One ``<input>``: semantic, source id, offset in the index tuple and set number."""

    semantic: str
    source: str
    offset: int = 0
    set: int = 0


class Reader:
    """Element-level helpers that know the file (for errors: its bytes give an element's line) and the id index."""

    def __init__(self, root: Element, path: SourcePath, data: bytes | None = None, cut: Cut | None = None) -> None:
        self.root = root
        self.path = path
        self.data = data
        self.text = cut.text if cut is not None else _text
        """An element's text: a str, or the bytes of a number run ``parse_document`` cut out."""
        self.numbers = cut.numbers if cut is not None else _numbers
        """``numtext.decimals`` of an element's text: (element, integer) -> int64 / float64 array, or None."""
        self.ids = {key: el for el in root.iter() if (key := el.get("id"))}

    def error(self, el: Element | None, reason: str) -> FormatError:
        if el is None:
            return FormatError(reason, self.path)
        return FormatError(f"{describe(el)}: {reason}", self.path, line=element_line(self.root, el, self.data))

    def integer(self, el: Element, attr: str, default: int | None = None, low: int = 0) -> int:
        text = el.get(attr)
        if text is not None and len(text) < 13 and text.isascii() and text.isdigit() and int(text) >= low:
            return int(text)  # (plain digits, fewer than 13: below 2**40; else the checks below, their errors)
        if text is None:
            if default is None:
                raise self.error(el, f"has no {attr!r} attribute")
            return default
        try:
            value = int(text.strip())
        except ValueError:
            raise self.error(el, f"{attr}={text[:40]!r} is not an integer") from None
        if not low <= value <= 2**40:
            raise self.error(el, f"{attr}={value} is out of range")
        return value

    def floats(self, el: Element, expect: int | None = None, hint: int = -1) -> np.ndarray:
        """The element's text as float64 numbers (finite), ``expect`` of them when given; ``hint``: the count the
        file gives (-1: none), a guess at the size to read into, not checked here."""
        values = self.numbers(el, False, hint if expect is None else expect)
        if values is None:  # (the compiled scan has just said no)
            values = self._floats_past_scan(el, as_text(self.text(el)))
        if not math.isfinite(_SUM(values)) and not np.isfinite(values).all():  # (a finite sum: every number finite)
            raise self.error(el, "holds a non-finite number")
        if expect is not None and values.shape[0] != expect:
            raise self.error(el, f"holds {values.shape[0]} numbers, {expect} expected")
        return values

    def floats_of(self, els: list[Element], sizes: list[int | None]) -> list[np.ndarray]:
        """``[self.floats(el, size) for el, size in zip(els, sizes)]`` (views of one array; a size None: any count),
        read as one text where every element holds plain numbers, ``size`` of them, all finite; else element by
        element (the same values, and the same error on the first element that has one)."""
        texts = [as_text(self.text(el)) for el in els]
        values = decimals(" ".join(texts)) if texts else None  # ("1 2" + " " + "3": the words of each, in turn)
        counts = [len(text.split()) for text in texts] if values is not None else []
        if values is not None and values.shape[0] == sum(counts) and np.isfinite(values).all() and all(
                size is None or count == size for count, size in zip(counts, sizes, strict=True)):
            out, at = [], 0
            for count in counts:
                out.append(values[at:at + count])
                at += count
            return out
        return [self.floats(el, size) for el, size in zip(els, sizes, strict=True)]

    def _floats_past_scan(self, el: Element, text: str) -> np.ndarray:
        """NumPy's parser on a text the compiled scan does not read; the error names the first bad word."""
        values = _fromstring(text, np.float64)
        if values is not None:
            return values
        words = text.split()
        bad = next((w for w in words if not _is_float(w)), None)
        if bad is None:  # Python's float reads every word, NumPy's parser not: '1_0', non-ASCII digits ...
            bad = next((w for w in words if _fromstring(w, np.float64) is None), None)
        if bad is None:  # ... or str.split's Unicode white space between them
            raise self.error(el, "separates its numbers by characters other than spaces, tabs and newlines")
        raise self.error(el, f"{bad[:40]!r} is not a number")

    def ints(self, el: Element, hint: int = -1) -> np.ndarray:
        """The element's text as int64 indices (below 2**62); ``hint`` as ``floats``'."""
        fast = self.numbers(el, True, hint)
        if fast is not None:  # plain integers of at most 18 digits: all below 2**62
            return fast
        text = as_text(self.text(el))
        values = _fromstring(text, np.int64)  # (the compiled scan has just said no)
        if values is None or (values.size and np.abs(values).max() >= 2**62):
            bad = next((w for w in text.split() if not w.lstrip("-").isdigit() or abs(int(w)) >= 2**62),
                       text.strip()[:40])
            raise self.error(el, f"{bad[:40]!r} is not an integer index")
        return values

    def ref(self, url: str | None, el: Element | None = None) -> str:
        """A local ``#id`` reference's id (the '#' stripped; an id without it is accepted too); ``el`` holds it."""
        url = (url or "").strip()
        if url.startswith("#"):
            return url[1:]
        if ":" in url or "/" in url:
            raise self.error(el, f"the reference {url[:80]!r} is not a local '#id' (external files are not read)")
        return url


class _Found(Exception):
    pass


_NAMED = re.compile(r"""<(\w+) (\w+)=(['"])(.*?)\3>""")


def named_element(root: Element, reason: str) -> Element | None:
    """The element a message starts with, as ``describe`` writes it (``<geometry id='g'>``,
    ``<instance_node url='#n'>``): the first of that tag whose attribute has that value."""
    m = _NAMED.match(reason)
    if m is None:
        return None
    tag, key, value = m.group(1), m.group(2), m.group(4)
    return next((el for el in root.iter(tag) if el.get(key) == value), None)


def element_line(root: Element, el: Element, data: bytes | None, breaks: bytes = b"") -> int | None:
    """The 1-based line of ``el``'s start tag in ``data`` (the document ``root`` was parsed from), found again by
    counting start tags with expat (ElementTree keeps no positions): only errors pay for it.  ``data`` may be the
    document with number runs cut out (``Cut.stripped``), ``breaks`` its ``Cut.breaks``: the line ends cut out before
    the tag are added, so the line is the original document's."""
    if data is None:
        return None
    index = next((k for k, e in enumerate(root.iter()) if e is el), None)
    if index is None:
        return None
    parser = expat.ParserCreate()
    seen = [-1]

    def start(name: str, attrs: dict[str, str]) -> None:
        seen[0] += 1
        if seen[0] == index:
            raise _Found

    parser.StartElementHandler = start
    try:
        parser.Parse(data, True)
    except _Found:
        at = parser.CurrentByteIndex
        pairs = memoryview(breaks).cast("q")
        return parser.CurrentLineNumber + sum(pairs[k + 1] for k in range(0, len(pairs), 2) if pairs[k] < at)
    except (expat.ExpatError, LookupError, ValueError):
        pass
    return None


def _text(el: Element) -> str:
    return el.text or ""


def _numbers(el: Element, integer: bool, hint: int = -1) -> np.ndarray | None:
    return decimals(el.text or "", np.int64 if integer else np.float64)


def count_hint(el: Element, times: int = 1) -> int:
    """``times`` x the element's ``count`` attribute (at most 2**62) where it is plain digits (at most 12 of them),
    else -1: a guess at how many numbers a run holds, for ``Reader.numbers`` to size its result by (never trusted)."""
    text = el.get("count")
    if text is None or not 0 < len(text) <= 12 or not text.isascii() or not text.isdigit():
        return -1
    return min(int(text) * times, 1 << 62)


def _fromstring(text: str, dtype: type) -> np.ndarray | None:
    """Numbers past the compiled scan: NumPy's C parser, None when any word is not a number; none of a text of
    blanks (NumPy's parser reads one as a -1.0 or a 0)."""
    if not text.split():
        return np.zeros(0, dtype)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            return np.fromstring(text, dtype=dtype, sep=" ")
        except (DeprecationWarning, ValueError):
            return None


def _is_float(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def children(el: Element, tag: str) -> list[Element]:
    return [c for c in el if c.tag == tag]


def child(el: Element, tag: str) -> Element | None:
    for c in el:
        if c.tag == tag:
            return c
    return None


# -- sources ----------------------------------------------------------------------------------


def read_source(r: Reader, el: Element) -> Source:
    """A ``<source>``: its array read through the accessor (count, stride, offset, named params)."""
    sid = el.get("id", "")
    accessor: Element | None = None  # the first accessor of a technique_common
    array: Element | None = None  # the first array
    for c in el:
        if c.tag in ARRAYS:
            array = c if array is None else array
        elif accessor is None and c.tag == "technique_common":
            accessor = child(c, "accessor")
    if accessor is not None and accessor.get("source"):
        target = r.ids.get(r.ref(accessor.get("source"), accessor))
        array = target if target is not None and target.tag in ARRAYS else array
    if array is None:
        raise r.error(el, "has no data array")
    numeric = array.tag in ("float_array", "int_array", "bool_array")
    flat: np.ndarray | list[str]  # numbers, or the words of a Name / IDREF / SIDREF array
    if array.tag == "bool_array":
        flat = np.array([w.lower() in ("true", "1") for w in (array.text or "").split()], np.float64)
    elif numeric:
        flat = r.floats(array, hint=count_hint(array))
    else:
        flat = (array.text or "").split()
    declared = r.integer(array, "count", len(flat))
    if declared > len(flat):
        raise r.error(array, f"count={declared} but it holds {len(flat)} values")
    param_els: list[Element] = []
    if accessor is None:
        stride, count, offset, params = 1, len(flat), 0, []
    else:
        stride = r.integer(accessor, "stride", 1, low=1)
        count = r.integer(accessor, "count")
        offset = r.integer(accessor, "offset", 0)
        param_els = children(accessor, "param")
        params = [p.get("name", "") for p in param_els if p.get("name")]
        if offset + count * stride > len(flat):
            raise r.error(el, f"the accessor reads {count} x {stride} values from {offset}, the array has {len(flat)}")
    keep = _columns(param_els, stride) if accessor is not None else [0]
    if numeric:
        block = np.asarray(flat[offset:offset + count * stride]).reshape(count, stride)
        if len(keep) != stride or keep != list(range(stride)):  # else every column, as it is
            block = block[:, keep]
        return Source(sid, block, None, len(keep), params, "float")
    names = list(flat[offset:offset + count * stride])
    kind = "idref" if array.tag == "IDREF_array" else "name"
    return Source(sid, None, names, stride, params, kind)


PARAM_SIZES = {"float2": 2, "float3": 3, "float4": 4, "float2x2": 4, "float3x3": 9, "float4x4": 16,
               "int2": 2, "int3": 3, "int4": 4}


def _columns(params: list[Element], stride: int) -> list[int]:
    """The columns of a stride the accessor's named ``params`` read (a param's type may span several,
    ``float4x4`` 16); without params, every column."""
    if not params:
        return list(range(stride))
    out, col = [], 0
    for p in params:
        size = PARAM_SIZES.get(p.get("type", "").strip(), 1)
        if p.get("name") is not None:
            out += [c for c in range(col, col + size) if c < stride]
        col += size
    return out or list(range(stride))


def read_inputs(r: Reader, el: Element) -> list[Input]:
    return [Input(i.get("semantic", ""), r.ref(i.get("source"), i), r.integer(i, "offset", 0), r.integer(i, "set", 0))
            for i in children(el, "input")]




def source_map(r: Reader, el: Element) -> dict[str, Source]:
    return {s.id: s for s in (read_source(r, x) for x in children(el, "source"))}
