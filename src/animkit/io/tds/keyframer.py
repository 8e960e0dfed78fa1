"""The keyframer section (0xB000 KFDATA) in the file's own terms.

Nodes (object, dummy, camera, target, light, spotlight, ambient) with their
header, id, pivot, instance name and tracks.  A track's keys have a variable
size (the spline flags say which TCB floats follow), so keys are read with one
structured dtype when every key has the same flags (the common case, fully
vectorised) and by walking the key offsets otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit.errors import FormatError, SourcePath
from animkit.io.tds import chunks as c

TRACK_NAMES = {
    c.POS_TRACK: "position", c.ROT_TRACK: "rotation", c.SCL_TRACK: "scale", c.FOV_TRACK: "fov",
    c.ROLL_TRACK: "roll", c.COL_TRACK: "color", c.MORPH_TRACK: "morph", c.HOT_TRACK: "hotspot",
    c.FALL_TRACK: "falloff", c.HIDE_TRACK: "hide",
}
VALUE_WIDTH = {"position": 3, "rotation": 4, "scale": 3, "fov": 1, "roll": 1, "color": 3, "hotspot": 1,
               "falloff": 1, "hide": 0}
KEY_HEAD = 6  # i32 frame + u16 spline flags
TRACK_HEAD = 14  # u16 flags, 2 x u32 unused, u32 key count
REPEAT, SMOOTH = 0x0001, 0x0002


@dataclass
class Track:
    """Keys of one track.  frames (K,) int64 (sorted, unique); tcb (K, 5) float64 tension,
    continuity, bias, ease-to, ease-from (0 where absent); values (K, C) float64 (C = 0 for
    hide; rotation = angle radians + axis xyz); names for morph tracks."""

    flags: int
    frames: np.ndarray
    tcb: np.ndarray
    values: np.ndarray
    names: list[str] = field(default_factory=list)

    @property
    def num_keys(self) -> int:
        return int(self.frames.shape[0])


@dataclass
class KfNode:
    """One keyframer node chunk."""

    kind: str
    node_id: int
    name: str = ""
    flags1: int = 0
    flags2: int = 0
    parent_id: int = c.NO_PARENT
    instance: str | None = None
    pivot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bbox: tuple[np.ndarray, np.ndarray] | None = None
    morph_smooth: float | None = None
    tracks: dict[str, Track] = field(default_factory=dict)
    offset: int = 0


@dataclass
class Keyframer:
    """KFDATA: header, active segment, current frame and the nodes in file order."""

    revision: int | None = None
    scene_name: str = ""
    num_frames: int | None = None
    segment: tuple[int, int] | None = None
    current_frame: int | None = None
    nodes: list[KfNode] = field(default_factory=list)


def _key_dtype(spline_flags: int, width: int) -> np.dtype:
    fields: list[tuple[Any, ...]] = [("frame", "<i4"), ("flags", "<u2")]
    for bit, name in ((1, "tension"), (2, "continuity"), (4, "bias"), (8, "ease_to"), (16, "ease_from")):
        if spline_flags & bit:
            fields.append((name, "<f4"))
    if width:
        fields.append(("value", "<f4", (width,)))
    return np.dtype(fields)


def _uniform_keys(data: bytes, ch: c.Chunk, start: int, n: int, width: int, path: SourcePath) -> np.ndarray | None:
    """All n keys as one structured array if they share the first key's spline flags, else None."""
    (flags0,) = c.unpack("H", data, ch, start + 4, "key spline flags", path)
    dt = _key_dtype(flags0, width)
    if start + n * dt.itemsize > ch.end:
        return None
    keys = np.frombuffer(data, dtype=dt, count=n, offset=start)
    if not np.all(keys["flags"] == flags0):
        return None
    return c.array(data, ch, start, dt, n, "keys", path)  # the same records, their floats checked


def _walk_keys(data: bytes, ch: c.Chunk, start: int, n: int, width: int,
               path: SourcePath) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Keys with differing spline flags: walk the offsets (one small step per key), then gather."""
    frames = np.empty(n, np.int64)
    tcb = np.zeros((n, 5))
    values = np.empty((n, width))
    off = start
    for i in range(n):
        frame, flags = c.unpack("iH", data, ch, off, f"key {i}", path)
        count = bin(flags & 0x1F).count("1")
        floats = c.unpack(f"{count + width}f", data, ch, off + KEY_HEAD, f"key {i} values", path)
        frames[i] = frame
        tcb[i, [b for b in range(5) if flags & (1 << b)]] = floats[:count]
        values[i] = floats[count:]
        off += KEY_HEAD + 4 * (count + width)
    return frames, tcb, values


def _morph_keys(data: bytes, ch: c.Chunk, start: int, n: int,
                path: SourcePath) -> tuple[np.ndarray, np.ndarray, list[str]]:
    frames = np.empty(n, np.int64)
    tcb = np.zeros((n, 5))
    names = []
    off = start
    for i in range(n):
        frame, flags = c.unpack("iH", data, ch, off, f"morph key {i}", path)
        count = bin(flags & 0x1F).count("1")
        floats = c.unpack(f"{count}f", data, ch, off + KEY_HEAD, f"morph key {i} values", path)
        tcb[i, [b for b in range(5) if flags & (1 << b)]] = floats
        name, off = c.cstr(data, ch, off + KEY_HEAD + 4 * count, f"morph key {i} name", path)
        frames[i] = frame
        names.append(name)
    return frames, tcb, names


def read_track(data: bytes, ch: c.Chunk, kind: str, path: SourcePath) -> Track:
    """A track chunk: header, then keys; the key count is checked against the chunk first."""
    flags, _, _, n = c.unpack("HIII", data, ch, ch.body, "track header", path)
    start = ch.body + TRACK_HEAD
    width = VALUE_WIDTH.get(kind, 0)
    smallest = KEY_HEAD + (1 if kind == "morph" else 4 * width)
    if n * smallest > ch.end - start:
        raise FormatError(f"{kind} track claims {n} keys but its chunk holds at most {(ch.end - start) // smallest}",
                          path, offset=ch.start)
    names: list[str] = []
    if n == 0:
        frames, tcb, values = np.zeros(0, np.int64), np.zeros((0, 5)), np.zeros((0, width))
    elif kind == "morph":
        frames, tcb, names = _morph_keys(data, ch, start, n, path)
        values = np.zeros((n, 0))
    else:
        keys = _uniform_keys(data, ch, start, n, width, path)
        if keys is None:
            frames, tcb, values = _walk_keys(data, ch, start, n, width, path)
        else:
            frames = keys["frame"].astype(np.int64)
            tcb = np.zeros((n, 5))
            fields = keys.dtype.names or ()  # a structured dtype: its names are there
            for j, name in enumerate(("tension", "continuity", "bias", "ease_to", "ease_from")):
                if name in fields:
                    tcb[:, j] = keys[name]
            values = keys["value"].astype(np.float64).reshape(n, width) if width else np.zeros((n, 0))
    return _sorted_track(Track(int(flags), frames, tcb, values, names))


def _sorted_track(track: Track) -> Track:
    """Keys in frame order; of keys sharing a frame the last one read wins (lib3ds 1.x insert)."""
    f = track.frames
    if f.size < 2 or np.all(np.diff(f) > 0):
        return track
    rev = np.arange(f.size)[::-1]
    _, first_in_rev = np.unique(f[rev], return_index=True)
    keep = np.sort(rev[first_in_rev])
    keep = keep[np.argsort(f[keep], kind="stable")]
    names = [track.names[i] for i in keep] if track.names else []
    return Track(track.flags, f[keep], track.tcb[keep], track.values[keep], names)


def read_node(data: bytes, ch: c.Chunk, kind: str, node_id: int, path: SourcePath) -> KfNode:
    """One node chunk (0xB001..0xB007)."""
    node = KfNode(kind, node_id, offset=ch.start)
    for sub in c.children(data, ch.body, ch.end, path):
        if sub.id == c.NODE_ID:
            node.node_id = c.unpack("H", data, sub, sub.body, "node id", path)[0]
        elif sub.id == c.NODE_HDR:
            node.name, off = c.cstr(data, sub, sub.body, "node name", path)
            node.flags1, node.flags2, node.parent_id = c.unpack("HHH", data, sub, off, "node header", path)
        elif sub.id == c.INSTANCE_NAME:
            node.instance = c.cstr(data, sub, sub.body, "instance name", path)[0]
        elif sub.id == c.PIVOT:
            node.pivot = np.array(c.unpack("3f", data, sub, sub.body, "pivot", path), np.float64)
        elif sub.id == c.BOUNDBOX:
            v = np.array(c.unpack("6f", data, sub, sub.body, "bounding box", path), np.float64)
            node.bbox = (v[:3], v[3:])
        elif sub.id == c.MORPH_SMOOTH:
            node.morph_smooth = float(c.unpack("f", data, sub, sub.body, "morph smoothing", path)[0])
        elif sub.id in TRACK_NAMES:
            name = TRACK_NAMES[sub.id]
            node.tracks[name] = read_track(data, sub, name, path)
    return node


def read_keyframer(data: bytes, ch: c.Chunk, path: SourcePath) -> Keyframer:
    """KFDATA -> Keyframer.  Node ids: a running counter over node chunks, overridden by NODE_ID (lib3ds)."""
    kf = Keyframer()
    counter = 0
    for sub in c.children(data, ch.body, ch.end, path):
        if sub.id == c.KFHDR:
            (kf.revision,) = c.unpack("h", data, sub, sub.body, "keyframer revision", path)
            kf.scene_name, off = c.cstr(data, sub, sub.body + 2, "keyframer scene name", path)
            (kf.num_frames,) = c.unpack("i", data, sub, off, "keyframer frame count", path)
        elif sub.id == c.KFSEG:
            kf.segment = c.unpack("ii", data, sub, sub.body, "keyframer segment", path)
        elif sub.id == c.KFCURTIME:
            (kf.current_frame,) = c.unpack("i", data, sub, sub.body, "keyframer current frame", path)
        elif sub.id in c.NODE_KINDS:
            kf.nodes.append(read_node(data, sub, c.NODE_KINDS[sub.id], counter, path))
            counter += 1
    return kf
