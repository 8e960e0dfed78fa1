"""DirectX .x data objects -> the file's own structures (``XFile``), no conversion yet.

Two steps, both iterative (no recursion, so 10,000 nested braces cannot
overflow the stack; nesting deeper than ``MAX_DEPTH`` is rejected):

1. ``parse_objects``: tokens -> a tree of generic ``XObject`` (template name,
   object name, the object's numbers / strings / references / children).
   Template declarations are skipped by brace counting.
2. ``read_file``: the standard templates read into typed records (``XFrame``,
   ``XMesh``, ``XMaterial``, ``XAnimationSet`` ...).  Each object's numbers
   are one flat float64 stream (``tokens.numbers``), read by position; counts
   are checked against what is there before anything is allocated.

Template names are matched case-insensitively (as Wine does).  Unknown and
user templates are kept out of the result (counted in ``XFile.skipped``).
Coordinates stay as the file has them (left-handed, row vectors): see
``convert`` for the conversion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from animkit.errors import FormatError
from animkit.io.x import tokens as tk
from animkit.io.x.tokens import TokenStream, error

try:  # the compiled object tree, built with the tokenizer
    from animkit.io.x import _xtext
except ImportError:  # pragma: no cover - depends on the build
    _xtext = None  # type: ignore[assignment]  # not built: parse_objects_py runs

MAX_DEPTH = 1000
"""Deepest nesting of data objects accepted."""


@dataclass(slots=True)
class XObject:
    """One data object as written: ``template [name] { [<GUID>] data... }``."""

    template: str
    name: str
    offset: int
    nums: list[Any] = field(default_factory=list)
    strings: list[str] = field(default_factory=list)
    refs: list[str] = field(default_factory=list)
    children: list[XObject] = field(default_factory=list)


@dataclass
class XMaterial:
    """Material: face colour RGBA, power, specular RGB, emissive RGB, texture file names."""

    name: str
    color: np.ndarray
    power: float
    specular: np.ndarray
    emissive: np.ndarray
    textures: list[str] = field(default_factory=list)


@dataclass
class XBone:
    """SkinWeights: vertex indices (n,), weights (n,) and the offset matrix (4, 4) as stored."""

    name: str
    vertices: np.ndarray
    weights: np.ndarray
    offset: np.ndarray


@dataclass
class XMesh:
    """Mesh with its children, in file terms.

    positions : (V, 3) float64; face_sizes : (F,) int64; face_indices :
    (sum(face_sizes),) int64, the polygons back to back; normals (N, 3) with
    their own normal_face_indices (same layout); uvs : list of (V, 2) (one per
    MeshTextureCoords); colors (V, 4) or None; face_materials (F,) or None;
    materials : XMaterial or the name of a referenced one.
    """

    name: str
    offset: int
    positions: np.ndarray
    face_sizes: np.ndarray
    face_indices: np.ndarray
    normals: np.ndarray | None = None
    normal_face_indices: np.ndarray | None = None
    uvs: list[np.ndarray] = field(default_factory=list)
    colors: np.ndarray | None = None
    face_materials: np.ndarray | None = None
    materials: list[XMaterial | str] = field(default_factory=list)
    bones: list[XBone] = field(default_factory=list)
    skin_header: tuple[int, ...] | None = None
    duplication: np.ndarray | None = None


@dataclass
class XFrame:
    """Frame: ``parent`` indexes ``XFile.frames`` (-1 at the top); matrix (4, 4) as stored or None."""

    name: str
    parent: int
    matrix: np.ndarray | None = None
    meshes: list[XMesh] = field(default_factory=list)
    mesh_refs: list[str] = field(default_factory=list)


@dataclass
class XKeys:
    """AnimationKey: key type (0 rotation wxyz, 1 scale, 2 position, 3/4 matrix), times (K,) ticks, values (K, C)."""

    key_type: int
    times: np.ndarray
    values: np.ndarray


@dataclass
class XAnimation:
    """Animation: the referenced frame name (None when missing), its keys and AnimationOptions."""

    name: str
    frame: str | None
    keys: list[XKeys] = field(default_factory=list)
    open_closed: int | None = None
    position_quality: int | None = None


@dataclass
class XAnimationSet:
    """One AnimationSet: its animations and the file's AnimTicksPerSecond (None when the file has none)."""

    name: str
    animations: list[XAnimation]
    ticks_per_second: float | None


@dataclass
class XFile:
    """Everything read from one .x file, in the file's own terms."""

    version: str
    encoding: str
    float_bits: int
    frames: list[XFrame] = field(default_factory=list)
    meshes: list[XMesh] = field(default_factory=list)
    materials: list[XMaterial] = field(default_factory=list)
    animation_sets: list[XAnimationSet] = field(default_factory=list)
    ticks_per_second: float | None = None
    skipped: dict[str, int] = field(default_factory=dict)
    templates: int = 0


# -- step 1: tokens -> generic objects ---------------------------------------------------------


def _skip_template(ts: TokenStream, i: int) -> int:
    """Index just past a ``template Name { ... }`` declaration starting at token ``i``."""
    kinds = ts.kinds
    j, depth = i + 1, 0
    while j < len(kinds):
        if kinds[j] == tk.OPEN:
            depth += 1
        elif kinds[j] == tk.CLOSE:
            depth -= 1
            if depth == 0:
                return j + 1
            if depth < 0:
                break
        j += 1
    raise error(ts, ts.offsets[i], "a template declaration is not closed")


def _reference(ts: TokenStream, i: int) -> tuple[str, int] | None:
    """``{ name [<GUID>] }`` or ``{ <GUID> }`` at token ``i``: (name, next index), else None."""
    kinds, values = ts.kinds, ts.values
    j = i + 1
    name = ""
    if j < len(kinds) and kinds[j] == tk.WORD:
        name = values[j]
        j += 1
    if j < len(kinds) and kinds[j] == tk.GUID:
        name = name or "<" + values[j] + ">"
        j += 1
    if name and j < len(kinds) and kinds[j] == tk.CLOSE:
        return name, j + 1
    return None


def _numeric_name(ts: TokenStream, i: int) -> str | None:
    """A text object name made of digits only (``Frame 01 {``), which the tokenizer read as numbers."""
    if ts.binary or i + 1 >= len(ts.kinds) or ts.kinds[i + 1] != tk.OPEN:
        return None
    s, e = ts.values[i]
    text = ts.data[s:e].strip()
    return text.decode("ascii") if text and all(chr(c).isalnum() for c in text) else None


def _header(ts: TokenStream, i: int) -> tuple[str, int] | None:
    """After the template identifier at ``i``: (object name, index just past '{'), or None."""
    kinds = ts.kinds
    j, name = i + 1, ""
    if j < len(kinds) and kinds[j] == tk.WORD:
        name = ts.values[j]
        j += 1
    elif j < len(kinds) and kinds[j] == tk.NUMS:
        numeric = _numeric_name(ts, j)
        if numeric is not None:
            name, j = numeric, j + 1
    if j < len(kinds) and kinds[j] == tk.OPEN:
        return name, j + 1
    return None


def parse_objects(ts: TokenStream, compiled: bool | None = None) -> tuple[list[XObject], int]:
    """Top-level data objects of a token stream, and the number of template declarations.

    ``compiled``: None builds the tree with the compiled ``_xtext.objects``
    when ``tokens.COMPILED`` (falling back here wherever that returns None: any
    error, a name made of digits, stray top-level data), True requires it,
    False runs ``parse_objects_py``, the reference; both give the same tree.
    """
    if compiled or (compiled is None and tk.COMPILED):
        if _xtext is None:
            raise ImportError("animkit.io.x._xtext is not built (it is compiled when animkit is installed)")
        found = _xtext.objects(ts.kinds, ts.values, ts.offsets, XObject, MAX_DEPTH)
        if found is not None:
            return cast(tuple[list[XObject], int], found)
    return parse_objects_py(ts)


def parse_objects_py(ts: TokenStream) -> tuple[list[XObject], int]:
    """``parse_objects`` in Python: one pass over the tokens; the current object's lists are held in locals
    (this loop runs once per token, the most frequent step of a text load)."""
    kinds, values, offsets = ts.kinds, ts.values, ts.offsets
    nums_kind, string_kind, word_kind, open_kind, close_kind = tk.NUMS, tk.STRING, tk.WORD, tk.OPEN, tk.CLOSE
    top = XObject("", "", 0)
    stack = [top]
    nums, strings, children = top.nums, top.strings, top.children
    templates = 0
    i, n = 0, len(kinds)
    while i < n:
        k = kinds[i]
        if k == nums_kind:
            nums.append(values[i])
            i += 1
        elif k == word_kind:
            if i + 2 < n and kinds[i + 1] == word_kind and kinds[i + 2] == open_kind:  # Template name {
                head: tuple[str, int] = (values[i + 1], i + 3)
            elif i + 1 < n and kinds[i + 1] == open_kind:  # Template {
                head = ("", i + 2)
            else:
                header = _header(ts, i)
                if header is None:
                    raise error(ts, offsets[i], f"expected '{{' after {values[i][:80]!r}")
                head = header
            if len(stack) > MAX_DEPTH:
                raise error(ts, offsets[i], f"data objects nested more than {MAX_DEPTH} deep")
            obj = XObject(values[i], head[0], offsets[i])
            children.append(obj)
            stack.append(obj)
            nums, strings, children = obj.nums, obj.strings, obj.children
            i = head[1]
        elif k == close_kind:
            if len(stack) == 1:
                raise error(ts, offsets[i], "a '}' without a matching '{'")
            stack.pop()
            cur = stack[-1]
            nums, strings, children = cur.nums, cur.strings, cur.children
            i += 1
        elif k == string_kind:
            strings.append(values[i])
            i += 1
        elif k == open_kind:
            ref = _reference(ts, i)
            if ref is None:
                raise error(ts, offsets[i], "a '{' that opens neither a data object nor a reference")
            stack[-1].refs.append(ref[0])
            children.append(XObject("", ref[0], offsets[i]))  # keeps the order of references and objects
            i = ref[1]
        elif k == tk.TEMPLATE:
            i = _skip_template(ts, i)
            templates += 1
        else:  # GUIDs of objects, stray punctuation
            i += 1
    if len(stack) > 1:
        obj = stack[-1]
        raise error(ts, obj.offset, f"{obj.template} {obj.name!r} is not closed: the file ends first")
    return top.children, templates


# -- step 2: generic objects -> typed records --------------------------------------------------


@dataclass
class Numbers:
    """An object's flat number stream and what to say when it runs short."""

    values: np.ndarray
    ts: TokenStream
    obj: XObject

    def fail(self, what: str) -> FormatError:
        return error(self.ts, self.obj.offset, f"{self.obj.template} {self.obj.name!r}: {what}")

    def take(self, i: int, count: int, what: str) -> np.ndarray:
        if i + count > self.values.shape[0]:
            have = max(0, self.values.shape[0] - i)
            raise self.fail(f"{what} needs {count} numbers, only {have} are there")
        return self.values[i:i + count]

    def count(self, i: int, what: str, limit: int | None = None) -> int:
        v = self.take(i, 1, what)[0]
        room = self.values.shape[0] - i if limit is None else limit
        if not (v >= 0 and v == np.floor(v)):
            raise self.fail(f"{what} is {v:g}, not a count")
        if v > room:
            raise self.fail(f"{what} is {v:g}, more than the {max(room, 0)} the data can hold")
        return int(v)

    def indices(self, i: int, count: int, bound: int, what: str) -> np.ndarray:
        raw = self.take(i, count, what)
        bad = ~((raw >= 0) & (raw < bound) & (raw == np.floor(raw)))
        if np.any(bad):
            first = int(np.flatnonzero(bad)[0])
            raise self.fail(f"{what}: index {raw[first]:g} (entry {first}) is outside 0..{bound - 1}")
        return raw.astype(np.int64)


def numbers_of(ts: TokenStream, obj: XObject) -> Numbers:
    return Numbers(tk.numbers(ts, obj.nums), ts, obj)


def record_starts(values: np.ndarray, start: int, count: int, extra: int = 0) -> np.ndarray | None:
    """Start of each of ``count`` records ``[n, v1 .. vn]`` packed from ``values[start]``.

    ``extra`` more numbers follow each record but the last (1 for timed keys,
    where the next key's time precedes its count).

    Vectorised: uniform records are one strided check; mixed sizes use pointer
    doubling (each record start knows the next; doubling the jump length
    log2(count) times lists all starts without a loop per record).  Returns
    None when a size is not a count or the records run past the data.
    """
    seg = values[start:]
    length = seg.shape[0]
    if count == 0:
        return np.zeros(0, np.int64)
    if length == 0:
        return None
    k = seg[0]
    if 0 <= k < length and k == int(k):
        step = int(k) + 1 + extra
        if (count - 1) * step + int(k) + 1 <= length and np.all(seg[0:(count - 1) * step + 1:step] == k):
            return np.arange(count, dtype=np.int64) * step + start
    ok = (seg >= 0) & (seg < length) & (seg == np.floor(seg))
    nxt = np.where(ok, np.arange(length) + 1 + extra + np.where(ok, seg, 0).astype(np.int64), length + 1)
    nxt = np.append(np.minimum(nxt, length + 1), [length + 1, length + 1])
    starts = np.zeros(1, np.int64)
    jump = nxt
    while starts.shape[0] < count:
        starts = np.concatenate([starts, jump[starts]])
        jump = jump[jump]
    starts = starts[:count]
    if starts[-1] >= length or not ok[starts].all():
        return None
    return starts + start


def read_polygons(nums: Numbers, i: int, count: int, bound: int, what: str) -> tuple[np.ndarray, np.ndarray, int]:
    """``count`` MeshFace records at ``i``: (sizes (F,), indices (sum,), next position)."""
    starts = record_starts(nums.values, i, count)
    if starts is None:
        raise nums.fail(f"{what}: {count} faces do not fit in the data that follows")
    sizes = nums.values[starts].astype(np.int64)
    end = int(starts[-1] + sizes[-1] + 1) if count else i
    if end > nums.values.shape[0]:
        raise nums.fail(f"{what}: the last face runs past the data")
    k = int(sizes[0]) if count else 0
    if count and end - i == count * (k + 1) and not (sizes != k).any():  # all faces of k corners: one block
        raw = nums.values[i:end].reshape(count, k + 1)[:, 1:].reshape(-1)
    else:
        firsts = np.repeat(starts + 1 - np.concatenate([[0], np.cumsum(sizes)[:-1]]), sizes)
        raw = nums.values[firsts + np.arange(int(sizes.sum()))]
    bad = ~((raw >= 0) & (raw < bound) & (raw == np.floor(raw)))
    if np.any(bad):
        first = int(np.flatnonzero(bad)[0])
        raise nums.fail(f"{what}: vertex index {raw[first]:g} is outside 0..{bound - 1}")
    return sizes, raw.astype(np.int64), end


def matrix_values(nums: Numbers, i: int, what: str) -> np.ndarray:
    return nums.take(i, 16, what).reshape(4, 4).copy()
