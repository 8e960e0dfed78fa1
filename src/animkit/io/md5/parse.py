"""``.md5mesh`` / ``.md5anim`` text -> the files' own structures (no coordinate conversion).

The layout is id Software's (Doom 3 ``Model_md5.cpp`` and ``Anim.cpp``): ``//``
comments, quoted strings, vectors in ``( )``, blocks in ``{ }``.  The text is cut
into tokens once; each block of fixed-size records (``vert``, ``tri``, ``weight``,
joints, hierarchy, bounds, base frame, frame values) is then checked and converted
as one NumPy array.  Every count is checked against the tokens left before anything
is allocated, every index against what it indexes; a problem raises ``FormatError``
with the file and the 1-based line of the token at fault.

Two token readers run the same block code: ``CompiledTokens`` over the arrays of the compiled
``_numtext.md5_tokens`` (kinds, offsets and the numbers, read in one pass), the fast path, and
``Tokens`` over the Python token list, the reference.  The compiled one reads only well-formed
text: at the first thing it would report (or does not read the way the reference does) it gives
up, and ``Tokens`` reads the file again and names the problem, so that errors are the reference's.

Quaternions stay as the file writes them, ``(x, y, z)`` of a unit quaternion whose
w is implied (``animkit.io.md5.convert`` completes them).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io import numtext
from animkit.io.numtext import decimals

try:  # the compiled tokenizer, built with the package when a C compiler is there
    from animkit.io import _numtext
except ImportError:  # pragma: no cover - depends on the build
    _numtext = None  # type: ignore[assignment]  # not built: the reference Tokens reads every file

VERSION = 10
TOKEN = re.compile(r'//[^\n]*|"[^"\n]*"|[(){}]|[^\s(){}"]+|"')
STRING_OR_COMMENT = re.compile(r'"[^"\n]*"|//[^\n]*')
MAX_FLAGS = 63  # ANIM_TX | ANIM_TY | ANIM_TZ | ANIM_QX | ANIM_QY | ANIM_QZ
COMPONENT_BITS = np.array([1, 2, 4, 8, 16, 32])
T = TypeVar("T")
Records = Any
"""What a reader's ``records`` returns and its ``numbers`` / ``integers`` / ``names`` take: ``Tokens``' (count, k)
object array of token strings, ``CompiledTokens``' ``CompiledBlock``."""
Block = tuple[np.ndarray, np.ndarray, int, int, int]
"""A mesh's ``numverts`` / ``numtris`` / ``numweights`` records (``_block``): float values, int values,
first token, tokens per record, count."""
# Every vertex gets K influence slots (K its mesh's largest weight count, ``convert.skin_arrays``): V x K is capped
# by the records the file holds, so that a few verts with many (or overlapping) weight ranges cannot make memory
# grow as verts x weights.  Real meshes use far less (K <= 8, most verts 1-4 weights).
MAX_SLOTS_BASE = 1 << 18
SLOTS_PER_RECORD = 4


@dataclass
class MD5Mesh:
    """One ``mesh { }`` block.

    uvs : (V, 2) float64 as written (v = 0 at the image top); weight_start,
    weight_count : (V,) int64; tris : (T, 3) int64 vertex indices in file order;
    weight_joint : (W,) int64; weight_bias : (W,) float64; weight_pos : (W, 3)
    float64 offsets in the joint's frame.
    """

    shader: str
    uvs: np.ndarray
    weight_start: np.ndarray
    weight_count: np.ndarray
    tris: np.ndarray
    weight_joint: np.ndarray
    weight_bias: np.ndarray
    weight_pos: np.ndarray


@dataclass
class MD5MeshFile:
    """An .md5mesh: joints in object (model) space and the meshes.

    joint_parents : (J,) int64, -1 for roots; joint_pos : (J, 3) float64;
    joint_orient : (J, 3) float64, the x, y, z of each joint's unit quaternion.
    """

    commandline: str
    joint_names: list[str]
    joint_parents: np.ndarray
    joint_pos: np.ndarray
    joint_orient: np.ndarray
    meshes: list[MD5Mesh] = field(default_factory=list)


@dataclass
class MD5AnimFile:
    """An .md5anim: the hierarchy, per-frame bounds, the base frame and the animated components.

    parents, flags, starts : (J,) int64; bounds : (F, 2, 3) float64 (min, max);
    base_pos, base_orient : (J, 3) float64, parent-relative; frames : (F, C) float64.
    """

    commandline: str
    frame_rate: int
    joint_names: list[str]
    parents: np.ndarray
    flags: np.ndarray
    starts: np.ndarray
    bounds: np.ndarray
    base_pos: np.ndarray
    base_orient: np.ndarray
    frames: np.ndarray


class _Reader:
    """What both token readers share: the scalar reads, built on ``next`` and ``error``."""

    i: int
    size: int

    def error(self, reason: str, index: int | None = None) -> Exception:
        raise NotImplementedError

    def next(self, what: str) -> str:
        raise NotImplementedError

    def expect(self, word: str) -> None:
        tok = self.next(repr(word))
        if tok != word:
            raise self.error(f"expected {word!r}, found {tok[:40]!r}", self.i - 1)

    def string(self, what: str) -> str:
        tok = self.next(what)
        if len(tok) < 2 or tok[0] != '"':
            raise self.error(f"{what}: expected a quoted string, found {tok[:40]!r}", self.i - 1)
        return tok[1:-1]

    def integer(self, what: str, low: int = 0, high: int = 2**31 - 1) -> int:
        tok = self.next(what)
        try:
            value = int(tok)
        except ValueError:
            raise self.error(f"{what}: {tok[:40]!r} is not an integer", self.i - 1) from None
        if not low <= value <= high:
            raise self.error(f"{what} {value} is outside {low}..{high}", self.i - 1)
        return value


class Tokens(_Reader):
    """The file's tokens (comments dropped) and a read position; errors name the token's line.  The reference."""

    def __init__(self, text: str, path: SourcePath) -> None:
        self.text = text
        self.path = path
        self.items = tokenize(text)
        self.size = len(self.items)
        self.i = 0

    def line_of(self, index: int) -> int:
        """1-based line of token ``index`` (found again by scanning: only errors need it)."""
        seen = -1
        for m in TOKEN.finditer(self.text):
            if m.group(0).startswith("//"):
                continue
            seen += 1
            if seen >= index:
                return self.text.count("\n", 0, m.start()) + 1
        return self.text.count("\n") + 1

    def error(self, reason: str, index: int | None = None) -> FormatError:
        at = self.i if index is None else index
        return FormatError(reason, self.path, line=self.line_of(max(min(at, len(self.items) - 1), 0)))

    def peek(self) -> str | None:
        return self.items[self.i] if self.i < len(self.items) else None

    def next(self, what: str) -> str:
        if self.i >= len(self.items):
            raise self.error(f"the file ends where {what} was expected")
        tok = self.items[self.i]
        if tok == '"':
            raise self.error("a string is not closed on its line")
        self.i += 1
        return tok

    def names(self, block: Records, column: int) -> list[str]:
        """The quoted strings of ``block[:, column]`` without their quotes."""
        return [s[1:-1] for s in block[:, column].tolist()]

    def records(self, count: int, layout: str, what: str) -> np.ndarray:
        """``count`` records of ``layout`` -> (count, k) str array.

        ``layout`` has one word a token: ``n`` a number (converted later), ``s`` a quoted
        string, anything else that literal token (``vert``, ``(`` ...), checked here.
        """
        words = layout.split()
        width = len(words)
        if count > (len(self.items) - self.i) // max(width, 1):
            raise self.error(f"{count} {what} records need {count * width} tokens; the file has "
                             f"{len(self.items) - self.i} left")
        flat = self.items[self.i:self.i + count * width]
        block = np.array(flat, dtype=object).reshape(count, width)
        literal = [c for c, w in enumerate(words) if w not in ("n", "s")]
        strings = [c for c, w in enumerate(words) if w == "s"]
        quoted = np.array([[len(t) > 1 and t[0] == '"' for t in flat[c::width]] for c in strings],
                          bool).reshape(len(strings), count)
        if all(flat[c::width].count(words[c]) == count for c in literal) and quoted.all():
            self.i += count * width  # every literal and string where it belongs (the usual case)
            return block
        wrong = np.concatenate([(block[:, literal] != np.array([words[c] for c in literal], dtype=object)).astype(bool),
                                ~quoted.T], axis=1)
        columns = literal + strings
        if wrong.any():  # the first wrong token in file order
            row, k = min((int(r), columns[int(c)]) for r, c in zip(*np.nonzero(wrong), strict=True))
            expected = "a quoted name" if words[k] == "s" else repr(words[k])
            raise self.error(f"{what} {row}: expected {expected}, found {block[row, k][:40]!r}",
                             self.i + row * width + k)
        self.i += count * width
        return block

    def numbers(self, block: Records, columns: list[int], what: str, start: int) -> np.ndarray:
        """float64 values of ``block[:, columns]``; ``start`` is the block's first token index."""
        width = block.shape[1]
        part = block[:, columns]
        words = part.reshape(-1).tolist()
        fast = decimals(" ".join(words)) if words else None  # compiled scan; None: NumPy reads (and names) them
        try:
            if fast is not None and fast.shape[0] == part.size:
                values = fast.reshape(part.shape)
            else:
                values = np.array(words, dtype=np.float64).reshape(part.shape)
        except ValueError:
            flat = part.reshape(-1)
            k = next(i for i, s in enumerate(flat.tolist()) if not _is_number(s))
            row, col = divmod(k, len(columns))
            raise self.error(f"{what} {row}: {flat[k][:40]!r} is not a number",
                             start + row * width + columns[col]) from None
        bad = _first(np.asarray(~np.isfinite(values).all(axis=1)))
        if bad >= 0:
            raise self.error(f"{what} {bad} has a non-finite number", start + bad * width)
        return values

    def integers(self, block: Records, columns: list[int], what: str, start: int) -> np.ndarray:
        width = block.shape[1]
        values = self.numbers(block, columns, what, start)
        bad = _first((values != np.round(values)).any(axis=1) | (np.abs(values) > 2**31).any(axis=1))
        if bad >= 0:
            raise self.error(f"{what} {bad}: an index is not an integer", start + bad * width)
        return values.astype(np.int64)


class _Fallback(Exception):
    """``CompiledTokens`` met something it does not read: ``Tokens`` reads the file (and names the problem)."""


_KIND = {"n": 0, "s": 2, "(": 3, ")": 4, "{": 5, "}": 6}
"""``md5_tokens`` kind of each layout word (any other word: 1, a word token spelled so)."""
INTEGER_KIND = 7
"""``md5_tokens`` kind of a plain integer (which ``records`` takes for a number, kind 0)."""
_AS_NUMBER = bytes.maketrans(bytes([INTEGER_KIND]), b"\0")
CompiledBlock = tuple[int, int, int]
"""Records of ``CompiledTokens.records``: first token, count, tokens per record."""


def _word_code(word: str) -> float:
    """``md5_tokens``' value of a word of at most 6 bytes: its bytes as a base-256 number, first byte lowest."""
    return float(int.from_bytes(word.encode("latin-1"), "little"))


class CompiledTokens(_Reader):
    """The tokens of the compiled ``md5_tokens`` as arrays: kinds, offsets, numbers.  Reads well-formed text
    only: ``error`` gives ``_Fallback`` (the caller then reads the file with ``Tokens``).

    Its checks are done on bytes where they can (a block's kinds against its layout, a column of
    integers) and on whole blocks, a few NumPy calls a block whatever its size."""

    _layouts: dict[str, tuple[bytes, list[tuple[int, float]]]] = {}

    def __init__(self, text: str, path: SourcePath, scanned: tuple[bytearray, bytearray, bytearray, bytearray]) -> None:
        self.text = text
        self.path = path
        self.kinds, starts, ends, values = scanned
        self.starts = np.frombuffer(starts, np.int64)
        self.ends = np.frombuffer(ends, np.int64)
        self.values = np.frombuffer(values, np.float64)
        self.size = len(self.kinds)
        self.i = 0

    def error(self, reason: str, index: int | None = None) -> Exception:
        return _Fallback(reason)

    def _token(self, k: int) -> str:
        return self.text[int(self.starts[k]):int(self.ends[k])]

    def peek(self) -> str | None:
        return self._token(self.i) if self.i < self.size else None

    def next(self, what: str) -> str:
        if self.i >= self.size:
            raise _Fallback(what)
        self.i += 1
        return self._token(self.i - 1)

    @classmethod
    def _layout(cls, layout: str) -> tuple[bytes, list[tuple[int, float]]]:
        """(kinds of one record, [(column, code)] of its literal words), once per layout."""
        got = cls._layouts.get(layout)
        if got is None:
            words = layout.split()
            if any(len(w) > 6 for w in words if w not in _KIND):
                raise ValueError(f"a literal of {layout!r} is longer than md5_tokens' word codes")
            got = (bytes(_KIND.get(w, 1) for w in words), [(c, _word_code(w)) for c, w in enumerate(words)
                                                             if w not in _KIND])
            cls._layouts[layout] = got
        return got

    def records(self, count: int, layout: str, what: str) -> CompiledBlock:
        """``count`` records of ``layout`` (as ``Tokens.records``): every token of the kind its word says,
        every literal word spelled so, else ``_Fallback``."""
        kinds, literals = self._layout(layout)
        width = len(kinds)
        if count > (self.size - self.i) // max(width, 1):
            raise _Fallback(what)
        lo, hi = self.i, self.i + count * width
        if self.kinds[lo:hi].translate(_AS_NUMBER) != kinds * count:
            raise _Fallback(what)
        for col, code in literals:
            if count and (self.values[lo + col:hi:width] != code).any():
                raise _Fallback(what)
        self.i = hi
        return lo, count, width

    def numbers(self, block: Records, columns: list[int], what: str, start: int) -> np.ndarray:
        """float64 values of the number ``columns`` of ``block`` (``md5_tokens`` reads only finite ones)."""
        lo, count, width = block
        rows = self.values[lo:lo + count * width].reshape(count, width)
        if columns and columns == list(range(columns[0], columns[-1] + 1)):  # [] (no animated components): rows[:, []]
            return rows[:, columns[0]:columns[-1] + 1]
        return rows[:, columns]

    def integers(self, block: Records, columns: list[int], what: str, start: int) -> np.ndarray:
        """int64 values of ``columns``, every one a plain integer of at most 9 digits, else ``_Fallback``."""
        lo, count, width = block
        whole = bytes([INTEGER_KIND]) * count
        for col in columns:
            if self.kinds[lo + col:lo + count * width:width] != whole:
                raise _Fallback(what)
        return self.numbers(block, columns, what, start).astype(np.int64)

    def names(self, block: Records, column: int) -> list[str]:
        lo, count, width = block
        at = slice(lo + column, lo + count * width, width)
        return [self.text[s + 1:e - 1] for s, e in zip(self.starts[at].tolist(), self.ends[at].tolist(), strict=True)]


Reader = Tokens | CompiledTokens
COMPILED = numtext.COMPILED and _numtext is not None and hasattr(_numtext, "md5_tokens")
"""Whether the compiled token reader runs first (``_numtext`` built with ``md5_tokens``, ANIMKIT_NO_NATIVE
unset); False: ``Tokens`` reads every file."""


def _read(reader: Callable[[Reader], T], text: str, path: SourcePath) -> T:
    """``reader`` over the compiled tokens when they read the file, else over the reference ``Tokens``."""
    scanned = _numtext.md5_tokens(text) if COMPILED else None
    if scanned is not None:
        try:
            return reader(CompiledTokens(text, path, scanned))
        except _Fallback:
            pass
    return reader(Tokens(text, path))


def _first(mask: np.ndarray) -> int:
    """Index of the first True of a 1-D mask, -1 when none (two array methods: no Python-level NumPy wrapper)."""
    return int(mask.argmax()) if mask.any() else -1


def _split(text: str) -> list[str]:
    return text.replace("(", " ( ").replace(")", " ) ").replace("{", " { ").replace("}", " } ").split()


def tokenize(text: str) -> list[str]:
    """The tokens of ``TOKEN`` without comments: strings (quotes kept), ``( ) { }`` and words.

    Fast path: only strings and comments are found by the regular expression, the text
    between them is split by ``str.split``; a stray quote falls back to ``TOKEN`` (whose
    lone ``"`` token is then reported as an unclosed string).
    """
    out: list[str] = []
    last = 0
    for start, end in _strings_and_comments(text):
        if end < 0:  # a quote not closed on its line
            return [t for t in TOKEN.findall(text) if not t.startswith("//")]
        out += _split(text[last:start])
        if text[start] == '"':
            out.append(text[start:end])
        last = end
    out += _split(text[last:])
    return out


def _strings_and_comments(text: str) -> Iterator[tuple[int, int]]:
    """(start, end) of each string and ``//`` comment of ``STRING_OR_COMMENT`` in order, found with ``str.find``
    (a few in a file: the text between is not scanned character by character); end -1 for a string not
    closed on its line (and nothing after it)."""
    at, quote, comment = 0, text.find('"'), text.find("//")
    while quote >= 0 or comment >= 0:
        if comment < 0 or 0 <= quote < comment:
            close = text.find('"', quote + 1)
            if close < 0 or text.find("\n", quote + 1, close) >= 0:
                yield quote, -1
                return
            yield quote, close + 1
            at = close + 1
        else:
            line = text.find("\n", comment)
            at = len(text) if line < 0 else line
            yield comment, at
        # each position is searched for again only once passed: the text is scanned about twice in all
        quote = text.find('"', at) if 0 <= quote < at else quote
        comment = text.find("//", at) if 0 <= comment < at else comment


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def read_header(tok: Reader) -> None:
    tok.expect("MD5Version")
    version = tok.integer("MD5Version", -(2**31), 2**31 - 1)
    if version != VERSION:
        raise tok.error(f"MD5Version {version} is not {VERSION} (Doom 3)", tok.i - 1)


def _in_range(values: np.ndarray, low: int, high: int) -> bool:
    """Whether every ``values`` is in low..high (the quick test of a check; its error path finds the record)."""
    return not values.size or (values.min() >= low and values.max() <= high)


def _check_index(tok: Reader, values: np.ndarray, low: int, high: int, what: str, start: int, width: int,
                 col: int) -> None:
    """Every ``values`` in low..high, else the record at fault is named."""
    if _in_range(values, low, high):
        return
    row = _first((values < low) | (values > high))  # one is outside: _in_range said so
    raise tok.error(f"{what} {row}: index {int(values[row])} is outside {low}..{high}", start + row * width + col)


# -- .md5mesh ---------------------------------------------------------------------------------


def read_joints(tok: Reader, count: int) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    """``joints { "name" parent ( x y z ) ( qx qy qz ) ... }``."""
    tok.expect("{")
    start = tok.i
    block = tok.records(count, "s n ( n n n ) ( n n n )", "joint")
    tok.expect("}")
    parents = tok.integers(block, [1], "joint", start)[:, 0]
    _check_index(tok, parents, -1, count - 1, "joint", start, 12, 1)
    later = _first(parents >= np.arange(count))  # parents come first (Doom 3 poses joints in file order)
    if later >= 0:
        row = later
        what = "is its own parent" if parents[row] == row else f"has parent {int(parents[row])}, not an earlier joint"
        raise tok.error(f"joint {row} {what}", start + row * 12 + 1)
    values = tok.numbers(block, [3, 4, 5, 8, 9, 10], "joint", start)
    return tok.names(block, 0), parents, values[:, :3], values[:, 3:]


def read_mesh(tok: Reader, num_joints: int) -> MD5Mesh:
    """One ``mesh { shader ... numverts ... numtris ... numweights ... }`` block (any key order)."""
    tok.expect("{")
    shader = ""
    verts = tris = weights = None
    while (key := tok.next("a mesh key or '}'")) != "}":
        if key == "shader":
            shader = tok.string("shader")
        elif key == "numverts":
            verts = _block(tok, "vert", "vert n ( n n ) n n", [3, 4], [1, 6, 7])
        elif key == "numtris":
            tris = _block(tok, "tri", "tri n n n n", [], [1, 2, 3, 4])
        elif key == "numweights":
            weights = _block(tok, "weight", "weight n n n ( n n n )", [3, 5, 6, 7], [1, 2])
        else:
            raise tok.error(f"unknown mesh key {key[:40]!r}", tok.i - 1)
    for name, part in (("numverts", verts), ("numtris", tris), ("numweights", weights)):
        if part is None:
            raise tok.error(f"a mesh has no {name}", tok.i - 1)
    assert verts is not None and tris is not None and weights is not None  # each checked just above
    return _mesh(tok, shader, verts, tris, weights, num_joints)


def _block(tok: Reader, what: str, layout: str, floats: list[int],
           ints: list[int]) -> Block:
    """``num<what>s N`` then N numbered records: (float values, int values, first token, width, N)."""
    count = tok.integer(f"num{what}s")
    start = tok.i
    width = len(layout.split())
    block = tok.records(count, layout, what)
    f = tok.numbers(block, floats, what, start) if floats else np.zeros((count, 0))
    i = tok.integers(block, ints, what, start)
    order = _first(i[:, 0] != np.arange(count))
    if order >= 0:
        row = order
        raise tok.error(f"{what} {row} is numbered {int(i[row, 0])}", start + row * width + 1)
    return f, i[:, 1:], start, width, count


def _mesh(tok: Reader, shader: str, verts: Block, tris: Block, weights: Block, num_joints: int) -> MD5Mesh:
    """Cross-checks: triangle -> vertex, vertex -> weight range, weight -> joint."""
    (uv, vi, vstart, vwidth, nv), (_, ti, tstart, twidth, _), (wf, wi, wstart, wwidth, nw) = verts, tris, weights
    for col in range(0 if _in_range(ti, 0, nv - 1) else 3):  # each column in turn only to name the first bad one
        _check_index(tok, ti[:, col], 0, nv - 1, "tri", tstart, twidth, 2 + col)
    counts = vi[:, 1]
    empty = -1 if _in_range(counts, 1, 2**31) else _first(counts < 1)
    if empty >= 0:
        raise tok.error(f"vert {empty} has {int(counts[empty])} weights", vstart + empty * vwidth + 7)
    _check_index(tok, vi[:, 0], 0, max(nw - 1, 0), "vert", vstart, vwidth, 6)
    ends = vi[:, 0] + counts
    row = -1 if _in_range(ends, -2**62, nw) else _first(ends > nw)
    if row >= 0:
        raise tok.error(f"vert {row}: weights {int(vi[row, 0])}..{int(vi[row, 0] + counts[row] - 1)} run past "
                        f"the {nw} weights", vstart + row * vwidth + 6)
    if nv and nv * int(counts.max()) > MAX_SLOTS_BASE + SLOTS_PER_RECORD * (nv + nw):
        row = int(np.argmax(counts))
        raise tok.error(f"vert {row} has {int(counts[row])} weights: {nv} vertices x {int(counts[row])} influence "
                        f"slots for {nw} weights (at most {MAX_SLOTS_BASE} + {SLOTS_PER_RECORD} a vert or weight)",
                        vstart + row * vwidth + 7)
    _check_index(tok, wi[:, 0], 0, num_joints - 1, "weight", wstart, wwidth, 2)
    negative = -1 if _in_range(wf[:, 0], 0, np.inf) else _first(wf[:, 0] < 0)  # type: ignore[arg-type]
    if negative >= 0:
        raise tok.error(f"weight {negative} has a negative bias", wstart + negative * wwidth + 3)
    return MD5Mesh(shader, uv, vi[:, 0], counts, ti, wi[:, 0], wf[:, 0], wf[:, 1:])


def read_md5mesh(text: str, path: SourcePath = None) -> MD5MeshFile:
    """Parse .md5mesh text into ``MD5MeshFile``: the compiled ``md5_mesh`` when it reads the text, else
    ``_md5mesh`` over the compiled tokens or the reference ``Tokens`` (which names a problem)."""
    got = compiled_mesh(text)
    return got if got is not None else _read(_md5mesh, text, path)


def compiled_mesh(text: str | bytes) -> MD5MeshFile | None:
    """``MD5MeshFile`` of the compiled ``md5_mesh`` (``compiled_mesh_file``), None where it does not read the text
    (a str, or the file's bytes: read as the Latin-1 text they decode to)."""
    got = _numtext.md5_mesh(text, MAX_SLOTS_BASE, SLOTS_PER_RECORD) if MESH_COMPILED else None
    return None if got is None else compiled_mesh_file(got)


MESH_COMPILED = COMPILED and hasattr(_numtext, "md5_mesh")
"""Whether ``read_md5mesh`` tries the compiled whole-file reader ``_numtext.md5_mesh`` first."""


def compiled_mesh_file(got: tuple[str, list[str], bytearray, bytearray,
                                     list[tuple[str, bytearray, bytearray, bytearray]]]) -> MD5MeshFile:
    """``MD5MeshFile`` of ``md5_mesh``'s result, its arrays views of the returned bytearrays: a mesh's
    verts hold u, v (float64) then first weight and weight count (int64) a vertex, its weights the joint
    (int64) then bias, x, y, z (float64) a weight."""
    commandline, names, parents, joints, meshes = got
    values = np.frombuffer(joints, np.float64).reshape(-1, 6)
    out = MD5MeshFile(commandline, names, np.frombuffer(parents, np.int64), values[:, :3], values[:, 3:])
    for shader, verts, tris, weights in meshes:
        vf = np.frombuffer(verts, np.float64).reshape(-1, 4)
        vi = np.frombuffer(verts, np.int64).reshape(-1, 4)
        wf = np.frombuffer(weights, np.float64).reshape(-1, 5)
        out.meshes.append(MD5Mesh(shader, vf[:, :2], vi[:, 2], vi[:, 3], np.frombuffer(tris, np.int64).reshape(-1, 3),
                                  np.frombuffer(weights, np.int64)[::5], wf[:, 1], wf[:, 2:]))
    return out


def _md5mesh(tok: Reader) -> MD5MeshFile:
    read_header(tok)
    out = MD5MeshFile("", [], np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3)))
    num_joints = num_meshes = None
    while (key := tok.peek()) is not None:
        tok.next("a key")
        if key == "commandline":
            out.commandline = tok.string("commandline")
        elif key == "numJoints":
            num_joints = tok.integer("numJoints", 1)
        elif key == "numMeshes":
            num_meshes = tok.integer("numMeshes")
        elif key == "joints" and num_joints is not None:
            out.joint_names, out.joint_parents, out.joint_pos, out.joint_orient = read_joints(tok, num_joints)
        elif key == "mesh" and out.joint_names:
            if num_meshes is not None and len(out.meshes) >= num_meshes:
                raise tok.error(f"more mesh blocks than numMeshes {num_meshes}", tok.i - 1)
            out.meshes.append(read_mesh(tok, len(out.joint_names)))
        elif key in ("joints", "mesh"):
            raise tok.error(f"'{key}' comes before numJoints and the joints", tok.i - 1)
        else:
            raise tok.error(f"unknown key {key[:40]!r}", tok.i - 1)
    if not out.joint_names:
        raise tok.error("the file has no joints block")
    if num_meshes is not None and len(out.meshes) != num_meshes:
        raise tok.error(f"numMeshes is {num_meshes} but the file has {len(out.meshes)} mesh blocks")
    return out


# -- .md5anim ---------------------------------------------------------------------------------


def _hierarchy(tok: Reader, count: int, num_components: int) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    """``hierarchy { "name" parent flags startIndex ... }``: parents before children, flags 0..63,
    every joint's animated components inside the frame."""
    tok.expect("{")
    start = tok.i
    block = tok.records(count, "s n n n", "hierarchy joint")
    tok.expect("}")
    values = tok.integers(block, [1, 2, 3], "hierarchy joint", start)
    parents, flags, starts = values.T
    bad = _first((parents < -1) | (parents >= np.arange(count)))
    if bad >= 0:
        row = bad
        raise tok.error(f"hierarchy joint {row}: parent {int(parents[row])} is not an earlier joint", start + row * 4 + 1)
    _check_index(tok, flags, 0, MAX_FLAGS, "hierarchy joint", start, 4, 2)
    used = (flags[:, None] & COMPONENT_BITS[None, :] != 0).sum(axis=1)
    over = _first((used > 0) & ((starts < 0) | (starts + used > num_components)))
    if over >= 0:
        row = over
        raise tok.error(f"hierarchy joint {row}: components {int(starts[row])}..{int(starts[row] + used[row] - 1)} "
                        f"are outside the {num_components} animated components", start + row * 4 + 3)
    return tok.names(block, 0), parents, flags, starts


def _vectors(tok: Reader, count: int, what: str) -> np.ndarray:
    """``{ ( a b c ) ( d e f ) ... }`` -> (count, 6) float64."""
    tok.expect("{")
    start = tok.i
    block = tok.records(count, "( n n n ) ( n n n )", what)
    tok.expect("}")
    return tok.numbers(block, [1, 2, 3, 6, 7, 8], what, start)


def _frames(tok: Reader, count: int, num_components: int) -> np.ndarray:
    """All ``frame i { C numbers }`` blocks, numbered 0..count-1 in order -> (count, C) float64."""
    start = tok.i
    width = num_components + 4
    if count * width > tok.size - tok.i:  # before the layout string is built
        raise tok.error(f"{count} frame records need {count * width} tokens; the file has {tok.size - tok.i} left")
    block = tok.records(count, "frame n { " + "n " * num_components + "}", "frame")
    numbers = tok.integers(block, [1], "frame", start)[:, 0]
    order = _first(numbers != np.arange(count))
    if order >= 0:
        row = order
        raise tok.error(f"frame {int(numbers[row])} where frame {row} was expected", start + row * width + 1)
    return tok.numbers(block, list(range(3, 3 + num_components)), "frame", start)


def read_md5anim(text: str, path: SourcePath = None) -> MD5AnimFile:
    """Parse .md5anim text into ``MD5AnimFile``: the compiled ``md5_anim`` when it reads the text, else
    ``_md5anim`` over the compiled tokens or the reference ``Tokens`` (which names a problem)."""
    got = compiled_anim(text)
    return got if got is not None else _read(_md5anim, text, path)


ANIM_COMPILED = COMPILED and hasattr(_numtext, "md5_anim")
"""Whether ``read_md5anim`` tries the compiled whole-file reader ``_numtext.md5_anim`` first."""


def compiled_anim(text: str | bytes) -> MD5AnimFile | None:
    """``MD5AnimFile`` of the compiled ``md5_anim`` (of a str, or the file's bytes as ``compiled_mesh`` takes them),
    its arrays views of the returned bytearrays (the hierarchy's parent, flags and start index (int64) a joint, the
    bounds' and base frame's 6 float64 a row, the frames' C float64 a frame); None where it does not read the text."""
    got = _numtext.md5_anim(text) if ANIM_COMPILED else None
    if got is None:
        return None
    commandline, frame_rate, count, names, hierarchy, bounds, base, frames = got
    parents, flags, starts = np.frombuffer(hierarchy, np.int64).reshape(-1, 3).T
    base_rows = np.frombuffer(base, np.float64).reshape(-1, 6)
    box = np.zeros((count, 6)) if bounds is None else np.frombuffer(bounds, np.float64)
    return MD5AnimFile(commandline, frame_rate, names, parents, flags, starts, box.reshape(-1, 2, 3),
                       base_rows[:, :3], base_rows[:, 3:], np.frombuffer(frames, np.float64).reshape(count, -1)
                       if len(frames) else np.zeros((count, 0)))


def _md5anim(tok: Reader) -> MD5AnimFile:
    read_header(tok)
    head: dict[str, int] = {}
    commandline = ""
    hierarchy = bounds = base = None
    frames = None
    limits = {"numFrames": 1, "numJoints": 1, "frameRate": 1, "numAnimatedComponents": 0}
    while (key := tok.peek()) is not None:
        tok.next("a key")
        if key == "commandline":
            commandline = tok.string("commandline")
        elif key in limits:
            if key in head:
                raise tok.error(f"{key} is given twice", tok.i - 1)
            head[key] = tok.integer(key, limits[key])
        elif key in ("hierarchy", "bounds", "baseframe", "frame") and len(head) < len(limits):
            missing = ", ".join(k for k in limits if k not in head)
            raise tok.error(f"'{key}' comes before {missing}", tok.i - 1)
        elif key == "hierarchy":
            hierarchy = _hierarchy(tok, head["numJoints"], head["numAnimatedComponents"])
        elif key == "bounds":
            bounds = _vectors(tok, head["numFrames"], "bounds")
        elif key == "baseframe":
            base = _vectors(tok, head["numJoints"], "baseframe joint")
        elif key == "frame" and frames is None:
            tok.i -= 1
            frames = _frames(tok, head["numFrames"], head["numAnimatedComponents"])
        elif key == "frame":
            raise tok.error(f"more frames than numFrames {head['numFrames']}", tok.i - 1)
        else:
            raise tok.error(f"unknown key {key[:40]!r}", tok.i - 1)
    if hierarchy is None or base is None:
        raise tok.error("the file has no " + ("hierarchy" if hierarchy is None else "baseframe") + " block")
    if frames is None:
        raise tok.error("the file has no frames")
    if head["numAnimatedComponents"] > 6 * head["numJoints"]:
        raise tok.error(f"numAnimatedComponents {head['numAnimatedComponents']} is more than 6 x numJoints")
    names, parents, flags, starts = hierarchy
    bounds = np.zeros((head["numFrames"], 6)) if bounds is None else bounds
    return MD5AnimFile(commandline, head["frameRate"], names, parents, flags, starts, bounds.reshape(-1, 2, 3),
                       base[:, :3], base[:, 3:], frames)
