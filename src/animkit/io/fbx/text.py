"""ASCII FBX (6.1 and 7.x) text -> ``FBXNode`` tree.

Grammar [A-FBXTOK, T-FBX]: ``Key: value, value, ... { children }``; ``;`` starts a comment to
the end of the line; strings are double-quoted (no escapes); 7.x arrays are
``Name: *N { a: v, v, ... }`` with ``N`` checked against the values read; bare words (``T``,
``Y``, ``W``) are strings.  A comma-separated run of numbers, over any number of lines, is one
token and becomes one NumPy array (int64 when it has no fraction or exponent, else float64),
so a mesh of a million numbers costs one regular-expression match and one ``np.fromstring``.

One pass of one regular expression (possessive and atomic: a failed part of a token is given back at once,
never retried; see TOKEN) and a stack of open nodes: time linear in the text.  Errors name the 1-based line.  A number run is
first tried as one charset scan (``RUN``) read by the compiled scan; where that fails, TOKEN reads on
and no run scan starts again before the failed one's end (each character scanned once by it).
"""

from __future__ import annotations

import re

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath
from animkit.io.fbx.tree import FBXNode, Where
from animkit.io.numtext import COMPILED as NUMTEXT_COMPILED
from animkit.io.numtext import decimals

try:  # the compiled tokenizer (beside the binary record walk), built with the package when a C compiler is there
    from animkit.io.fbx import _fbxbin
except ImportError:  # pragma: no cover - depends on the build
    _fbxbin = None  # type: ignore[assignment]  # not built: the Python path runs

COMPILED = _fbxbin is not None and NUMTEXT_COMPILED and not native_disabled()
"""Whether ``parse_text`` tokenizes with the compiled ``_fbxbin.text`` by default: whenever it can run (built with
``_numtext``, ANIMKIT_NO_NATIVE unset)."""

# No quantifier on a group is possessive (``(?:...)?+``, ``(...)*+``): CPython 3.11.0 - 3.11.4 (Debian 12 has
# 3.11.2) match those wrongly where the group fails part way (python/cpython#106052, fixed in 3.11.5), e.g. the
# exponent of ``1e`` was kept, so ``1,2,+1e`` was one number that did not parse.  The equivalent atomic forms
# ``(?>(?:...)?)`` / ``(?>(?:...)*)`` match alike on every 3.11 (what 3.11.5 compiles the possessive ones to);
# possessive single characters and classes (``\d++``, ``[ \t]*+``) were not affected.
_NUM = r"[-+]?+(?>\d++(?>(?:\.\d*+)?)|\.\d++)(?>(?:[eE][-+]?+\d++)?)"
TOKEN = re.compile(rf"""
    (?P<skip>(?>(?:[ \t\r\n\x00]++|;[^\n]*+)+))
  | (?P<key>[A-Za-z_][\w|.\-]*+)[ \t]*+:
  | (?P<str>"[^"]*+")
  | (?P<num>{_NUM}(?>(?:[ \t\r\n]*+,[ \t\r\n]*+{_NUM})*))
  | (?P<star>\*\d++)
  | (?P<open>\{{) | (?P<close>\}}) | (?P<comma>,)
  | (?P<word>[A-Za-z_]\w*+)
""", re.X)
FLOATISH = re.compile(r"[.eE]|\d{19}")
NUMBER_START = frozenset("+-.0123456789")
RUN = re.compile(r"[-+.\deE, \t\r\n]*+")
"""The characters a number run can hold: where the compiled scan reads all of them (trailing blanks
dropped) as one comma-separated run, that is the ``num`` token TOKEN would match (the same number grammar
and separators), so TOKEN's character-by-character match is skipped; anything else goes to TOKEN."""


def is_ascii_fbx(head: bytes) -> bool:
    """Text that starts (after blanks and ``;`` comments) with an FBX top-level section."""
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if text.startswith(b"; FBX") or text.startswith(b";FBX"):
        return True
    while text.startswith(b";"):
        text = text.partition(b"\n")[2].lstrip()
    return text.startswith((b"FBXHeaderExtension:", b"FBXHeaderExtension :"))


def _compiled_run(text: str) -> np.ndarray | None:
    """The compiled scan of a comma-separated number run (None: not built, or a form it leaves to NumPy):
    integers of at most 18 digits are what FLOATISH calls int64, and a float run fails that scan at its
    first '.' or 'e'."""
    fast = decimals(text, np.int64, comma=True)
    if fast is None and FLOATISH.search(text):
        fast = decimals(text, np.float64, comma=True)
    return fast


def _numbers(text: str) -> np.ndarray:
    fast = _compiled_run(text)
    if fast is not None:
        return fast
    kind = np.float64 if FLOATISH.search(text) else np.int64
    try:
        return np.fromstring(text, dtype=kind, sep=",")
    except ValueError:  # a form np.fromstring refuses (e.g. "+.5"): Python's float reads it
        return np.array([float(v) for v in text.split(",")], np.float64)


def parse_text(data: bytes, path: SourcePath = None, compiled: bool | None = None) -> tuple[FBXNode, int]:
    """(root node holding the top-level sections, FBX version) of an ASCII FBX file.

    ``compiled``: None tokenizes with the compiled ``_fbxbin.text`` when it is built (``COMPILED``), True
    requires it, False uses the Python tokenizer.  Where the compiled one stops (a token error, a byte over
    0x7f outside strings and comments, a ``*N`` count that does not hold) the Python one reads the file again,
    for its tree or its error.
    """
    where = Where(path, False)
    if COMPILED if compiled is None else compiled:
        if _fbxbin is None:
            raise ImportError("animkit.io.fbx._fbxbin is not built (it is compiled when animkit is installed)")
        root = FBXNode("", [], [], 0)
        checks = _fbxbin.text(data, FBXNode, root, _compiled_run, _numbers)
        if checks is not None:
            try:
                for node, count in checks:
                    _check_count(node, count, where)
            except FormatError:
                pass  # the Python tokenizer raises the file's first error
            else:
                return root, _version(root)
    text = data.decode("utf-8", "replace")
    if text.startswith("\ufeff"):
        text = text[1:]
    root = FBXNode("", [], [], 0)
    stack = [root]
    current: FBXNode | None = None
    declared: dict[int, tuple[FBXNode, int]] = {}
    line, seen = 1, 0
    pos, end = 0, len(text)
    match, run = TOKEN.match, RUN.match
    scanned = 0  # where the last run scan ended: inside it TOKEN reads on (each character scanned once)
    while pos < end:
        if pos >= scanned and text[pos] in NUMBER_START and current is not None:  # one charset scan, one read
            chars = run(text, pos).group()  # type: ignore[union-attr]  # '*': always matches
            scanned = pos + len(chars)
            chars = chars.rstrip(" \t\r\n")
            numbers = _compiled_run(chars)
            if numbers is not None:
                current.props.append(numbers)
                pos += len(chars)
                continue
        m = match(text, pos)
        if m is None:
            line += text.count("\n", seen, pos)
            raise where.error(f"stray character {text[pos]!r} where a token belongs", line)
        kind = m.lastgroup
        assert kind is not None  # every alternative of TOKEN is a named group
        value = m.group(kind)
        start, pos = pos, m.end()
        if kind == "skip" or kind == "comma":
            continue
        if kind == "key":
            line += text.count("\n", seen, start)
            seen = start
            current = FBXNode(value, [], [], line)
            stack[-1].children.append(current)
        elif kind == "open":
            if current is None:
                line += text.count("\n", seen, start)
                raise where.error("'{' without a key before it", line)
            stack.append(current)
            current = None
        elif kind == "close":
            if len(stack) == 1:
                line += text.count("\n", seen, start)
                raise where.error("'}' closes nothing", line)
            node = stack.pop()
            entry = declared.pop(id(node), None)
            if entry is not None:
                _check_count(node, entry[1], where)
            current = None
        elif current is None:
            line += text.count("\n", seen, start)
            raise where.error(f"value {value[:40]!r} outside any key", line)
        elif kind == "str":
            current.props.append(value[1:-1])
        elif kind == "num":
            try:
                current.props.append(_numbers(value))
            except ValueError:
                line += text.count("\n", seen, start)
                raise where.error(f"numbers {value[:40]!r} do not parse", line) from None
        elif kind == "star":
            declared[id(current)] = (current, int(value[1:]))
        else:
            current.props.append(value)
    if len(stack) > 1:
        raise where.error(f"{stack[-1].name!r} (line {stack[-1].where}) is not closed", line + text.count("\n", seen))
    return root, _version(root)


def _check_count(node: FBXNode, count: int, where: Where) -> None:
    """A node's ``*N`` against the values of its ``a:`` child."""
    a = node.child("a")
    got = sum(p.shape[0] if isinstance(p, np.ndarray) else 1 for p in (a.props if a is not None else []))
    if got != count:
        raise where.error(f"{node.name} declares *{count} values and holds {got}", node.where)


def _version(root: FBXNode) -> int:
    head = root.child("FBXHeaderExtension")
    ver = head.child("FBXVersion") if head is not None else None
    value = ver.scalar() if ver is not None else None
    return int(value) if isinstance(value, (int, float)) else 0
