"""XML and zip reading for COLLADA, safe against hostile input.

``parse_xml(data)``: Python's expat (through ``xml.etree``) with a tree builder that
refuses any ``<!DOCTYPE`` (so no entity can be declared: no entity expansion bombs, no
external entities; COLLADA documents never need one).  Namespaces are stripped from
the tags (COLLADA 1.4 and 1.5 read the same).  Encodings: whatever the XML declaration
or a byte-order mark says (UTF-8, UTF-16, Latin-1), as expat reads them.

Memory: an ElementTree element costs about 90 bytes, 340 with an attribute dict, so a document of
tiny elements (``<a b="1"/>``, 10 bytes) would take 34 times its size.  Before parsing, the
tree's size is estimated from the counts of start tags and attributes (``tree_estimate``: an
upper bound, measured per element shape in ``tests/io/collada``), and a document whose tree would
pass ``TREE_PER_BYTE`` x its size + ``TREE_SLACK`` is refused: that keeps the tree within the
loaders' bound (20 x the file + 64 MiB, ``tests/test_linear_time.py``) with room for the arrays
read from it.  Real documents are far below it (their bytes are mostly number arrays: a few
bytes of tree per byte).

``parse_document(data)``: the same tree, faster (what the loader uses): the compiled ``_numtext.dae_strip`` first
cuts the long number runs (``float_array``, ``int_array``, ``p``, ``v``, ``vcount`` texts of numbers and blanks,
``MIN_RUN`` bytes and more) out of the document and leaves out its default namespace declarations and the tails of
blanks only between tags (no code reads a tail: an element's ``tail`` is then None), so expat reads a few KB of
markup; ``Cut`` gives the elements' texts back from the file's bytes (``Cut.numbers``: read in place by
``_numtext.dae_numbers``, exactly as ``numtext.decimals`` reads them).  Where the cut document is not one expat
reads, the original is read as ``parse_xml`` reads it, so errors are expat's own on the file.

``read_zae(data)``: the ``.dae`` inside a ``.zae`` zip, named by ``manifest.xml``'s
``<dae_root>`` (URI-decoded) or else the first ``.dae`` in the archive; every member is
inflated with a cap (``MAX_INFLATED``, and at most ``MAX_RATIO`` times the archive size),
so a zip bomb stops with a ``FormatError`` instead of filling memory.
"""

from __future__ import annotations

import io
import os
import re
import zipfile
from collections.abc import Callable
from urllib.parse import unquote
from xml.etree import ElementTree as ET

import numpy as np

from animkit.errors import ZIP_ERRORS, FormatError, SourcePath
from animkit.io.numtext import COMPILED, decimals

try:
    from animkit.io import _numtext
except ImportError:  # pragma: no cover - depends on the build
    _numtext = None  # type: ignore[assignment]

_STRIP: Callable[[bytes, bytes, int], tuple[bytes, bytes, bytes] | None] | None = (
    getattr(_numtext, "dae_strip", None) if COMPILED else None)
"""The compiled number-run cutter (``_numtext.dae_strip``), when built and not disabled."""
_NUMBERS: Callable[[bytes, int, int, bool, int], bytearray | None] | None = (
    getattr(_numtext, "dae_numbers", None) if COMPILED else None)
_COUNTS: Callable[[bytes], tuple[int, int, int, int]] | None = getattr(_numtext, "xml_counts", None) if COMPILED else None

MAX_INFLATED = 1 << 30
MAX_RATIO = 200
MAX_MEMBERS = 10_000
TREE_PER_BYTE = 16
TREE_SLACK = 48 << 20


class _NoDoctype(ET.TreeBuilder):
    def doctype(self, name: str, pubid: str, system: str) -> None:
        raise _Refused(f"a <!DOCTYPE {name}> declaration (entities are not accepted in COLLADA files)")


class _Refused(Exception):
    pass


_DECLARATION = re.compile(rb"""<\?xml\s[^>]*?\bencoding\s*=\s*["']([A-Za-z0-9._-]*)["']""")
_PLAIN_ENCODINGS = {b"utf-8", b"utf8", b"us-ascii", b"ascii", b"iso-8859-1", b"latin-1", b"latin1"}
_SPACE = b" \t\r\n"


def no_doctype(data: bytes) -> bool:
    """Whether the document surely declares no ``<!DOCTYPE`` (so ElementTree's own parser, without the refusing
    tree builder's Python-level callbacks, may read it): in an ASCII-compatible encoding it expat reads natively
    (UTF-8, with or without a BOM, ASCII, Latin-1), the prolog -- the XML declaration, comments, processing
    instructions and white space -- reaches the root element's start tag (a DOCTYPE can stand nowhere else; expat
    refuses one after it).  False (the refusing builder then reads it): anything else, a DOCTYPE included."""
    at = 3 if data[:3] == b"\xef\xbb\xbf" else 0
    if data.startswith(b"<?xml", at):
        end = data.find(b"?>", at)
        m = _DECLARATION.match(data, at, end + 2 if end >= 0 else at)
        if end < 0 or (m is not None and m.group(1).lower() not in _PLAIN_ENCODINGS):
            return False
        at = end + 2
    while True:
        while at < len(data) and data[at] in _SPACE:
            at += 1
        if data.startswith(b"<!--", at):
            end = data.find(b"-->", at + 4)
        elif data.startswith(b"<?", at):
            end = data.find(b"?>", at + 2)
        else:
            return data[at:at + 1] == b"<" and data[at + 1:at + 2].isalpha()
        if end < 0:
            return False
        at = end + 3 if data[end:end + 1] == b"-" else end + 2


def tree_estimate(data: bytes) -> tuple[int, int, int]:
    """(start tags, attributes, bytes): an upper bound on the memory ElementTree takes for the document.

    Start tags are the ``<`` not followed by ``/`` (comments and processing instructions count too,
    and cost less); attributes the ``="`` / ``='``.  An element costs at most 150 bytes (with its
    text or tail), its attribute dict 250 with the first entry and 30 a further one."""
    return _estimate(data.count(b"<") - data.count(b"</"), data.count(b'="') + data.count(b"='"))


def _estimate(starts: int, attrs: int) -> tuple[int, int, int]:
    first = min(attrs, starts)
    return starts, attrs, 150 * starts + 250 * first + 30 * (attrs - first)


_SMALL = (TREE_SLACK // (150 - TREE_PER_BYTE))
"""Documents up to this size are within the bound whatever they hold (``_estimate_within``'s first test)."""


def _estimate_within(data: bytes) -> bool:
    """Whether ``tree_estimate(data)`` is surely within the bound, from cheaper counts: below 150 bytes a byte of the
    document (every byte a start tag) and, past that size, for ``<`` and ``=`` counted in place of start tags and
    attributes (one-byte counts, several times faster than the two-byte ones; the estimate only grows with its
    counts).  False: count exactly."""
    limit = TREE_PER_BYTE * len(data) + TREE_SLACK
    if 150 * len(data) <= limit:
        return True
    return _estimate(data.count(b"<"), data.count(b"="))[2] <= limit


def _check_size(data: bytes, path: SourcePath) -> None:
    if _COUNTS is not None and len(data) > _SMALL:  # the exact counts, in one memchr pass
        lt, closes, dq, sq = _COUNTS(data)
        starts, attrs, tree = _estimate(lt - closes, dq + sq)
    else:
        starts, attrs, tree = (0, 0, 0) if _estimate_within(data) else tree_estimate(data)
    if tree > TREE_PER_BYTE * len(data) + TREE_SLACK:
        raise FormatError(f"{starts} elements and {attrs} attributes in {len(data)} bytes would take about "
                          f"{tree >> 20} MiB as a tree, over {TREE_PER_BYTE} x the document + {TREE_SLACK >> 20} MiB",
                          path)


def parse_xml(data: bytes, path: SourcePath = None) -> ET.Element:
    """The document's root element with namespace-free tags; FormatError with line and column on bad XML."""
    _check_size(data, path)
    return _parse_whole(data, path)


def _parse_whole(data: bytes, path: SourcePath) -> ET.Element:
    parser = ET.XMLParser() if no_doctype(data) else ET.XMLParser(target=_NoDoctype())
    try:
        parser.feed(data)
        root = parser.close()
    except _Refused as exc:
        at = data.find(b"<!DOCTYPE")
        raise FormatError(f"refused {exc}", path, offset=at if at >= 0 else None) from None
    except (LookupError, ValueError) as exc:  # expat asks Python's codecs for an encoding it does not know itself
        raise FormatError(f"the XML declaration's encoding cannot be read ({type(exc).__name__}: {str(exc)[:80]})",
                          path, line=1) from None
    except ET.ParseError as exc:
        line, column = exc.position
        raise FormatError(f"not well-formed XML: {exc} (column {column})",
                          path, line=line) from None
    for el in root.iter():
        tag = el.tag
        if isinstance(tag, str) and tag[:1] == "{":
            el.tag = tag.rpartition("}")[2]
    return root


MIN_RUN = 64
"""Number runs shorter than this (bytes) stay in the document expat reads (``parse_document``)."""


class Cut:
    """The number runs ``parse_document`` cut out of a document: ``text(el)`` is an element's text, the run's bytes
    of the original document for one that held a run (its text is then the marker and the run's number).
    ``stripped`` (the document expat read) and ``breaks`` (``dae_strip``'s int64 (offset in ``stripped``, line ends)
    of each cut-out piece that held line ends) give an element's line without the original bytes
    (``reader.element_line``), so that the loader lets those go once the numbers are read."""

    def __init__(self, data: bytes, marker: str, runs: bytes, stripped: bytes, breaks: bytes) -> None:
        self.data = data
        self.marker = marker
        self.runs = memoryview(runs).cast("q")
        self.stripped = stripped
        self.breaks = breaks

    def _span(self, text: str | None) -> tuple[int, int] | None:
        """(start, end) in the original bytes of the run an element's text marks, None for any other text."""
        if text is None or not text.startswith(self.marker):
            return None
        k = 2 * int(text[len(self.marker):])
        return self.runs[k], self.runs[k + 1]

    def text(self, el: ET.Element) -> str | bytes:
        span = self._span(el.text)
        if span is None:
            return el.text or ""
        return self.data[span[0]:span[1]]

    def numbers(self, el: ET.Element, integer: bool, hint: int = -1) -> np.ndarray | None:
        """``numtext.decimals`` of the element's text (int64 with ``integer``, else float64), a run read in place;
        ``hint``: how many numbers the file says it holds (-1: not said), only a guess at the result's size."""
        span = self._span(el.text)
        if span is None or _NUMBERS is None:
            return decimals(self.text(el), np.int64 if integer else np.float64)
        out = _NUMBERS(self.data, span[0], span[1], integer, hint)
        return None if out is None else np.frombuffer(out, np.int64 if integer else np.float64)


def as_text(raw: str | bytes) -> str:
    """``Cut.text``'s value as the str expat gives for it (a run's bytes are ASCII; its line ends read as ``\\n``)."""
    if isinstance(raw, str):
        return raw
    return raw.decode("ascii").replace("\r\n", "\n").replace("\r", "\n")


def parse_document(data: bytes, path: SourcePath = None) -> tuple[ET.Element, Cut | None]:
    """``parse_xml``'s root, and its number runs when they were cut out first (the compiled ``dae_strip``: expat
    then reads a document of a few KB of markup; ``Cut.text`` gives the elements' texts back); None: the whole
    document was read, as ``parse_xml`` reads it (no compiled scanner, or a document it leaves to expat: its
    errors are then expat's on the original bytes)."""
    _check_size(data, path)
    if _STRIP is not None and no_doctype(data):
        marker = "~" + os.urandom(6).hex() + "~"  # text no document can hold by chance
        got = _STRIP(data, marker.encode("ascii"), MIN_RUN)
        if got is not None:
            stripped, runs, breaks = got
            parser = ET.XMLParser()
            try:
                parser.feed(stripped)
                root = parser.close()
            except (ET.ParseError, LookupError, ValueError):
                pass  # the original's own error, below
            else:
                return root, Cut(data, marker, runs, stripped, breaks)
    return _parse_whole(data, path), None


def describe(el: ET.Element) -> str:
    """``<tag id="...">`` (or sid / name / no attribute) for error messages."""
    for key in ("id", "sid", "name", "symbol", "semantic", "material", "url", "target", "source"):
        value = el.get(key)
        if value:
            return f"<{el.tag} {key}={value[:60]!r}>"
    return f"<{el.tag}>"




def _inflate(archive: zipfile.ZipFile, info: zipfile.ZipInfo, budget: int, path: SourcePath) -> bytes:
    """A member's bytes, at most ``budget``; errors name the member and its local header's offset."""
    at = max(info.header_offset, 0)
    if info.flag_bits & 0x1:  # zipfile would raise RuntimeError ("password required")
        raise FormatError(f"member {info.filename!r} is encrypted; animkit reads no password-protected archives", path,
                          offset=at)
    try:
        with archive.open(info) as fh:
            data = fh.read(budget + 1)
    except ZIP_ERRORS as exc:
        raise FormatError(f"member {info.filename!r} cannot be read: {type(exc).__name__}: {str(exc)[:100]}", path,
                          offset=at) from None
    if len(data) > budget:
        raise FormatError(f"{info.filename!r} inflates to more than {budget} bytes; refused", path, offset=at)
    return data


def read_zae(data: bytes, path: SourcePath = None) -> tuple[bytes, str, dict[str, bytes]]:
    """(the .dae bytes, its name in the archive, every other member's bytes by name)."""
    budget = min(MAX_INFLATED, MAX_RATIO * max(len(data), 1))
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = [i for i in archive.infolist() if not i.filename.endswith("/")]  # is_dir(): IndexError on ""
        if len(infos) > MAX_MEMBERS:
            raise FormatError(f"the archive has {len(infos)} members (at most {MAX_MEMBERS})", path)
        names = {i.filename: i for i in infos}
        root = _dae_root(archive, names, budget, path)
        members: dict[str, bytes] = {}
        dae = b""
        for name, info in names.items():
            blob = _inflate(archive, info, budget, path)
            budget -= len(blob)
            if name == root:
                dae = blob
            elif name != "manifest.xml":
                members[name] = blob
        return dae, root, members
    except ZIP_ERRORS as exc:
        if isinstance(exc, FormatError):
            raise
        end = data.rfind(b"PK\x05\x06")  # the end of central directory record, where zipfile starts reading
        where = f"end of central directory at byte {end}" if end >= 0 else "no end of central directory record"
        raise FormatError(f"not a readable .zae (zip) archive: {exc} ({where})", path,
                          offset=end if end >= 0 else len(data)) from None


def _dae_root(archive: zipfile.ZipFile, names: dict[str, zipfile.ZipInfo], budget: int, path: SourcePath) -> str:
    """The member manifest.xml names (``<dae_root>``), else the first .dae."""
    if "manifest.xml" in names:
        manifest = parse_xml(_inflate(archive, names["manifest.xml"], min(budget, 1 << 20), path), path)
        node = manifest if manifest.tag == "dae_root" else manifest.find(".//dae_root")
        text = (node.text or "").strip() if node is not None else ""
        if text:
            name = unquote(text)
            name = name[2:] if name.startswith("./") else name
            if name not in names:
                raise FormatError(f"manifest.xml names {name!r}, which is not in the archive", path)
            return name
    daes = [n for n in names if n.lower().endswith(".dae")]
    if not daes:
        raise FormatError("the archive holds no .dae document", path)
    return daes[0]
