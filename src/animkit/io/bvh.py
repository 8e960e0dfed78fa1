"""Biovision BVH motion capture reader.

Spec: the Biovision BVH description (research.cs.wisc.edu/graphics/Courses/
cs-838-1999/Jeff/BVH.html) as implemented by Assimp's BVHLoader and Blender's
import_bvh; the format page is docs/formats/bvh.md.

Supported: one or more ROOT hierarchies, JOINT and End Site (an End Site becomes a
node named ``EndSite_<parent>``, as Assimp names it), any channel order per joint,
position channels on any joint (they replace OFFSET), channel names matched
case-insensitively, motion read as one token stream (line breaks do not matter).
Rotations are Euler degrees multiplied in the listed order (R = R1 R2 R3 for
column vectors).  Each frame becomes a key at ``frame * Frame Time`` seconds; the
clip is named "Motion".  Units and axes are kept as the file has them (BVH does
not say; Y up is usual).  No mesh: BVH carries none.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from animkit.errors import FormatError
from animkit.io.numtext import line_at
from animkit.io.registry import Format
from animkit.io.report import BVHReport
from animkit.io.x import decimals, tokens
from animkit.scene.model import Animation, Channel, Node, Sampler, Scene

MAX_CHANNELS = 6
F32_MAX = float(np.finfo(np.float32).max)  # keys are stored as float32: a larger number would become infinity
MAX_JOINTS = 100_000
TOKEN = re.compile(r"\{|\}|[^\s{}]+")
CHANNEL_NAMES = frozenset(axis + kind for axis in "xyz" for kind in ("position", "rotation"))


@dataclass
class Joint:
    """One joint as the file wrote it."""

    name: str
    parent: int
    offset: np.ndarray
    channels: list[str] = field(default_factory=list)
    end_site: bool = False


class _Tokens:
    """Tokens of the HIERARCHY part with their character positions (for line numbers)."""

    def __init__(self, text: str, path: Path) -> None:
        self.text = text
        self.path = path
        self.items = [(m.group(0), m.start()) for m in TOKEN.finditer(text)]
        self.i = 0

    def peek(self) -> str | None:
        return self.items[self.i][0] if self.i < len(self.items) else None

    def next(self, what: str) -> str:
        if self.i >= len(self.items):
            raise FormatError(f"file ends where {what} was expected", self.path, line=line_at(self.text, len(self.text)))
        tok = self.items[self.i][0]
        self.i += 1
        return tok

    def error(self, reason: str) -> FormatError:
        pos = self.items[min(self.i, len(self.items) - 1)][1] if self.items else 0
        return FormatError(reason, self.path, line=line_at(self.text, pos))

    def expect(self, word: str) -> None:
        tok = self.next(repr(word))
        if tok.lower() != word.lower():
            self.i -= 1
            raise self.error(f"expected {word!r}, found {tok[:40]!r}")

    def number(self, what: str) -> float:
        tok = self.next(what)
        try:
            value = float(tok)
        except ValueError:
            self.i -= 1
            raise self.error(f"{what}: {tok[:40]!r} is not a number") from None
        if not abs(value) <= F32_MAX:  # 'inf' and 'nan' parse as floats but are no numbers of a skeleton
            self.i -= 1
            raise self.error(f"{what}: {tok[:40]!r} is not a finite number (as a 32-bit float)")
        return value


def _parse_block(tok: _Tokens, joints: list[Joint], parent: int, end_site: bool, name: str) -> None:
    """Parse a joint block and all of its descendants with an explicit stack."""
    # frames: (joint index, state) where state says we are inside its child list
    work: list[tuple[int, bool, str]] = [(parent, end_site, name)]
    open_blocks: list[int] = []
    while work or open_blocks:
        if work:
            parent, end_site, name = work.pop()
            open_blocks.append(_open_block(tok, joints, parent, end_site, name))
            continue
        word = tok.next("JOINT, End Site or '}'")
        if word == "}":
            open_blocks.pop()
        elif word.upper() == "JOINT":
            work.append((open_blocks[-1], False, _joint_name(tok)))
        elif word.lower() == "end":
            tok.expect("Site")
            while tok.peek() not in (None, "{"):
                tok.next("End Site")
            work.append((open_blocks[-1], True, ""))
        else:
            tok.i -= 1
            raise tok.error(f"expected JOINT, End Site or '}}', found {word[:40]!r}")


def _open_block(tok: _Tokens, joints: list[Joint], parent: int, end_site: bool, name: str) -> int:
    """Read '{ OFFSET x y z [CHANNELS n ...]' and add the joint; returns its index."""
    if len(joints) >= MAX_JOINTS:
        raise tok.error(f"more than {MAX_JOINTS} joints")
    if end_site:
        name = f"EndSite_{joints[parent].name}"
    tok.expect("{")
    tok.expect("OFFSET")
    offset = np.array([tok.number("OFFSET x"), tok.number("OFFSET y"), tok.number("OFFSET z")])
    joint = Joint(name, parent, offset, end_site=end_site)
    joints.append(joint)
    if not end_site and (tok.peek() or "").upper() == "CHANNELS":
        tok.next("CHANNELS")
        count = tok.number("channel count")
        if count != int(count) or not 0 <= count <= MAX_CHANNELS:
            raise tok.error(f"channel count {count:g} is not 0..{MAX_CHANNELS}")
        for _ in range(int(count)):
            ch = tok.next("channel name").lower()
            if ch not in CHANNEL_NAMES:
                raise tok.error(f"unknown channel {ch[:40]!r}")
            joint.channels.append(ch)
    return len(joints) - 1


def _joint_name(tok: _Tokens) -> str:
    """A joint name: the words up to '{' joined with '_' (as Blender does)."""
    words = []
    while tok.peek() not in (None, "{"):
        words.append(tok.next("joint name"))
    if not words:
        raise tok.error("a JOINT has no name")
    return "_".join(words)[:1024]


def parse_hierarchy(text: str, path: Path) -> tuple[list[Joint], int]:
    """Joints of every ROOT and the character offset where MOTION starts."""
    # MOTION first on its line.  Not r"^\s*MOTION": from each line start of a run of blank lines \s* ran to the
    # run's end before failing, which took time quadratic in the run; [^\S\n]* stops at the line's end.
    motion = re.search(r"^[^\S\n]*MOTION\b", text, re.M | re.I)
    if motion is None:
        raise FormatError("no MOTION section", path, line=line_at(text, len(text)))
    tok = _Tokens(text[: motion.start()], path)
    tok.expect("HIERARCHY")
    joints: list[Joint] = []
    while tok.peek() is not None:
        tok.expect("ROOT")
        _parse_block(tok, joints, -1, False, _joint_name(tok))
    if not joints:
        raise FormatError("HIERARCHY has no ROOT", path, line=1)
    return joints, motion.end()


def parse_motion(text: str, start: int, num_channels: int, path: Path) -> tuple[np.ndarray, float]:
    """(F, C) channel values and the frame time in seconds."""
    head = re.compile(r"\s*Frames\s*:\s*(\S+)\s+Frame\s+Time\s*:\s*(\S+)", re.I).match(text, start)
    if head is None:
        raise FormatError("MOTION must be followed by 'Frames: N' and 'Frame Time: T'", path, line=line_at(text, start))
    try:
        frames = int(head.group(1))
        frame_time = float(head.group(2))
    except ValueError:
        raise FormatError("bad Frames or Frame Time value", path, line=line_at(text, head.start(1))) from None
    if frames < 0 or not np.isfinite(frame_time) or frame_time <= 0:
        raise FormatError(f"Frames {frames} / Frame Time {frame_time} out of range", path, line=line_at(text, head.start(1)))
    body = text[head.end():]
    need = frames * num_channels
    # each value takes at least 2 characters ("0 "): reject absurd counts before allocating
    if need > len(body) // 2 + 1:
        raise FormatError(f"{frames} frames x {num_channels} channels need more numbers than the file holds",
                          path, line=line_at(text, head.start(1)))
    values = _plain_numbers(body, need)
    if values is not None:
        return values.reshape(frames, num_channels), frame_time  # plain decimals of <= 15 digits: finite in float32
    words = body.split()
    if len(words) < need:
        raise FormatError(f"motion has {len(words)} numbers, {frames} frames x {num_channels} channels need {need}",
                          path, line=line_at(text, len(text)))
    try:
        values = np.array(words[:need], dtype=np.float64)
    except ValueError:
        bad = next(w for w in words[:need] if not _is_number(w))
        raise FormatError(f"motion value {bad[:40]!r} is not a number", path,
                          line=line_at(text, head.end() + body.find(bad))) from None
    bad = ~(np.abs(values) <= F32_MAX)  # NaN, infinity, or past float32 (1e39 would become inf in the keys)
    if bad.any():
        word = next(itertools.islice(re.finditer(r"\S+", body), int(np.argmax(bad)), None))
        raise FormatError(f"motion value {word.group(0)[:40]!r} is not a finite number (as a 32-bit float)", path,
                          line=line_at(text, head.end() + word.start()))
    return values.reshape(frames, num_channels), frame_time


_BLANKS = bytes.maketrans(b"\t\r\n\x0b\x0c", b"     ")


def _plain_numbers(body: str, need: int) -> np.ndarray | None:
    """The first ``need`` numbers of ``body`` in one vectorised pass, or None unless all of it is plain decimals.

    ``decimals.plain_values`` (the .x reader's converter: ``[-]digits[.digits]``
    of up to 15 digits, the values ``float`` gives, bit for bit), about 2x
    faster than ``float`` per word.  Anything else (exponents, other bytes, too
    few numbers) takes the word-by-word path, which also reports the errors.
    """
    if need == 0:
        return np.zeros(0)
    chunk = b" " * decimals.PAD + body.encode("latin-1").translate(_BLANKS) + b" "
    if decimals.odd_bytes(chunk).shape[0]:
        return None
    values = _compiled_values(chunk)
    if values is None:
        _, values, bad = decimals.plain_values(chunk)
        if bad.any():
            return None
    return values[:need] if values.shape[0] >= need else None


def _compiled_values(chunk: bytes) -> np.ndarray | None:
    """Every number of ``chunk`` (plain decimals and spaces only) by the .x reader's compiled tokenizer, when it
    is built: the body is then one run of numbers, converted in C to the values ``decimals.plain_values``
    gives (tests/io/x/test_x_tokenizer.py compares the two).  None when it is not built, or when some word is not
    a plain decimal (``plain_values`` then marks it)."""
    if not tokens.COMPILED:
        return None
    ts = tokens.tokenize_text(chunk)
    if len(ts.kinds) != 1 or ts.kinds[0] != tokens.NUMS:
        return None
    span = ts.ranges.get(ts.values[0][0])
    return None if span is None or ts.every is None else ts.every[span[0]:span[1]]


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def euler_to_quat(degrees: np.ndarray, axes: list[str]) -> np.ndarray:
    """(..., n) Euler angles in degrees, applied as R = R(axes[0]) R(axes[1]) ... -> (..., 4) xyzw.

    ``quat_mul(q, quat_from_axis_angle(axis, angle))`` per axis with the product written for a
    rotation about one coordinate axis (two of its four components are zero): the same values, in
    half the arithmetic and without a (..., 4) temporary per step.
    """
    q: list[np.ndarray] = []  # x, y, z, w
    for k, axis in enumerate(axes):
        half = 0.5 * np.radians(degrees[..., k])
        s, c = np.sin(half), np.cos(half)
        a = "xyz".index(axis)
        i, j = (a + 1) % 3, (a + 2) % 3  # the other two, in cyclic order
        if k == 0:  # the identity times this rotation is this rotation
            q = [np.zeros_like(s) for _ in range(3)] + [c]
            q[a] = s
            continue
        out = list(q)
        out[a] = q[3] * s + q[a] * c
        out[i] = q[i] * c + q[j] * s
        out[j] = q[j] * c - q[i] * s
        out[3] = q[3] * c - q[a] * s
        q = out
    if not q:
        return np.broadcast_to([0.0, 0.0, 0.0, 1.0], degrees.shape[:-1] + (4,))
    quat = np.stack(q, axis=-1)
    quat += 0.0  # -0 as +0, as the four-term products give it (their other two terms are +0)
    return quat


def _rotations(joints: list[Joint], values: np.ndarray) -> dict[int, np.ndarray]:
    """(F, 4) rotation keys of every joint with rotation channels, joints with the same axis order in one batch."""
    columns: dict[tuple[str, ...], list[tuple[int, list[int]]]] = {}
    column = 0
    for index, joint in enumerate(joints):
        rot = [(column + k, name[0]) for k, name in enumerate(joint.channels) if name.endswith("rotation")]
        column += len(joint.channels)
        if rot:
            columns.setdefault(tuple(a for _, a in rot), []).append((index, [c for c, _ in rot]))
    out: dict[int, np.ndarray] = {}
    for axes, group in columns.items():
        quats = euler_to_quat(values[:, [cols for _, cols in group]], list(axes))  # (F, joints, 4)
        out.update((index, quats[:, j]) for j, (index, _) in enumerate(group))
    return out


def to_scene(joints: list[Joint], values: np.ndarray, frame_time: float, path: Path) -> Scene:
    """Nodes in file order (parents first) and one 'Motion' animation."""
    nodes = [Node(j.name, j.parent, translation=j.offset, extras={"bvh_channels": list(j.channels)}) for j in joints]
    times = np.arange(values.shape[0], dtype=np.float64) * frame_time
    samplers: list[Sampler] = []
    channels: list[Channel] = []
    rotations = _rotations(joints, values) if values.shape[0] else {}
    column = 0
    for index, joint in enumerate(joints):
        cols = np.arange(column, column + len(joint.channels))
        column += len(joint.channels)
        if not joint.channels or values.shape[0] == 0:
            continue
        pos = [c for c, name in zip(cols, joint.channels, strict=True) if name.endswith("position")]
        rot = [(c, name[0]) for c, name in zip(cols, joint.channels, strict=True) if name.endswith("rotation")]
        if pos:
            translation = np.tile(joint.offset, (values.shape[0], 1))
            for c in pos:
                translation[:, "xyz".index(joint.channels[c - cols[0]][0])] = values[:, c]
            samplers.append(Sampler(times, translation))
            channels.append(Channel(len(samplers) - 1, index, "translation"))
        if rot:
            samplers.append(Sampler(times, rotations[index]))
            channels.append(Channel(len(samplers) - 1, index, "rotation"))
    anims = [Animation("Motion", samplers, channels, extras={"fps": 1.0 / frame_time})] if samplers else []
    info = BVHReport(file=str(path), frames=int(values.shape[0]), frame_time_s=frame_time, fps=round(1.0 / frame_time, 6),
                     channels=int(values.shape[1]), joints=sum(not j.end_site for j in joints))
    return Scene(nodes, animations=anims, name=path.stem, source_format="bvh", source=info)


def load(path: str | Path, **_options: object) -> Scene:
    """Read a .bvh file into a Scene (skeleton nodes and one 'Motion' animation)."""
    path = Path(path)
    data = path.read_bytes()
    if not data.strip():
        raise FormatError("the file is empty", path, offset=0)
    if b"\0" in data[:4096]:
        raise FormatError("binary data in a text BVH file", path, offset=data.index(b"\0"))
    text = data.decode("latin-1")
    joints, motion_start = parse_hierarchy(text, path)
    num_channels = sum(len(j.channels) for j in joints)
    values, frame_time = parse_motion(text, motion_start, num_channels, path)
    return to_scene(joints, values, frame_time, path)


def sniff(head: bytes) -> bool:
    return head.lstrip().upper().startswith(b"HIERARCHY")


FORMAT = Format("bvh", (".bvh",), sniff=sniff, load=load, description="Biovision motion capture")
