"""A small .3ds writer for test fixtures (docs/formats.md section 2; layout verified against assimp's reader).

Every function returns bytes; ``chunk`` computes lengths, so a fixture is a
nested expression.  Rotation keys are written as stored: (angle radians, axis),
relative to the previous key.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence

import numpy as np

TCB_BITS = (("tension", 1), ("continuity", 2), ("bias", 4), ("ease_to", 8), ("ease_from", 16))


def chunk(cid: int, payload: bytes = b"", *kids: bytes) -> bytes:
    body = payload + b"".join(kids)
    return struct.pack("<HI", cid, 6 + len(body)) + body


def cstr(text: str) -> bytes:
    return text.encode("latin-1") + b"\0"


def mesh_matrix(matrix: np.ndarray | None = None) -> bytes:
    """0x4160 from a (4, 4) column-vector local->world matrix (identity when None)."""
    m = np.eye(4) if matrix is None else np.asarray(matrix, np.float64)
    rows = np.vstack([m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3]])
    return chunk(0x4160, struct.pack("<12f", *rows.reshape(-1)))


def tri_object(name: str, vertices: Sequence[Sequence[float]], faces: Sequence[Sequence[int]],
               uvs: Sequence[Sequence[float]] | None = None, matrix: np.ndarray | None = None,
               groups: Iterable[tuple[str, Sequence[int]]] = (), smoothing: Sequence[int] | None = None) -> bytes:
    """0x4000 named object holding a 0x4100 triangle mesh; ``vertices`` in world space as 3DS stores them."""
    v = np.asarray(vertices, "<f4").reshape(-1, 3)
    f = np.asarray(faces, "<u2").reshape(-1, 3)
    face_rec = np.zeros((f.shape[0], 4), "<u2")
    face_rec[:, :3] = f
    face_rec[:, 3] = 7
    subs = [chunk(0x4130, cstr(m) + struct.pack("<H", len(idx)) + np.asarray(idx, "<u2").tobytes()) for m, idx in groups]
    if smoothing is not None:
        subs.append(chunk(0x4150, np.asarray(smoothing, "<u4").tobytes()))
    parts = [chunk(0x4110, struct.pack("<H", v.shape[0]) + v.tobytes())]
    if uvs is not None:
        uv = np.asarray(uvs, "<f4").reshape(-1, 2)
        parts.append(chunk(0x4140, struct.pack("<H", uv.shape[0]) + uv.tobytes()))
    parts.append(chunk(0x4120, struct.pack("<H", f.shape[0]) + face_rec.tobytes(), *subs))
    parts.append(mesh_matrix(matrix))
    return chunk(0x4000, cstr(name), chunk(0x4100, b"", *parts))


def camera(name: str, position: Sequence[float], target: Sequence[float], roll: float = 0.0, lens: float = 50.0) -> bytes:
    return chunk(0x4000, cstr(name), chunk(0x4700, struct.pack("<8f", *position, *target, roll, lens)))


def material(name: str, diffuse: Sequence[int] = (200, 100, 50), texture: str | None = None,
             transparency_pct: int | None = None) -> bytes:
    kids = [chunk(0xA000, cstr(name)), chunk(0xA020, b"", chunk(0x0011, bytes(diffuse)))]
    if transparency_pct is not None:
        kids.append(chunk(0xA050, b"", chunk(0x0030, struct.pack("<h", transparency_pct))))
    if texture is not None:
        kids.append(chunk(0xA200, b"", chunk(0x0030, struct.pack("<h", 100)), chunk(0xA300, cstr(texture))))
    return chunk(0xAFFF, b"", *kids)


def key(frame: int, value: Sequence[float], **tcb: float) -> bytes:
    """One key: frame, spline flags, the TCB floats that are given, then the value floats."""
    flags = 0
    floats = []
    for name, bit in TCB_BITS:
        if name in tcb:
            flags |= bit
            floats.append(tcb[name])
    return struct.pack("<iH", frame, flags) + struct.pack(f"<{len(floats) + len(value)}f", *floats, *value)


def track(cid: int, keys: Sequence[bytes], flags: int = 0, count: int | None = None) -> bytes:
    """A track chunk: header (``count`` overrides the key count, for bad-input tests) and keys."""
    n = len(keys) if count is None else count
    return chunk(cid, struct.pack("<HIII", flags, 0, 0, n) + b"".join(keys))


def pos_track(keys: Sequence[tuple[int, Sequence[float]]], **tcb: float) -> bytes:
    return track(0xB020, [key(f, v, **tcb) for f, v in keys])


def rot_track(keys: Sequence[tuple[int, float, Sequence[float]]]) -> bytes:
    """keys: (frame, angle radians, axis) relative to the previous key."""
    return track(0xB021, [key(f, (a, *axis)) for f, a, axis in keys])


def scl_track(keys: Sequence[tuple[int, Sequence[float]]]) -> bytes:
    return track(0xB022, [key(f, v) for f, v in keys])


def node(name: str, *tracks: bytes, kind: int = 0xB002, node_id: int | None = None, parent: int = 0xFFFF,
         pivot: Sequence[float] | None = None, instance: str | None = None) -> bytes:
    kids = [] if node_id is None else [chunk(0xB030, struct.pack("<H", node_id))]
    kids.append(chunk(0xB010, cstr(name) + struct.pack("<HHH", 0, 0, parent)))
    if instance is not None:
        kids.append(chunk(0xB011, cstr(instance)))
    if pivot is not None:
        kids.append(chunk(0xB013, struct.pack("<3f", *pivot)))
    return chunk(kind, b"", *kids, *tracks)


def file(editor: Sequence[bytes] = (), nodes: Sequence[bytes] | None = None, frames: int = 30) -> bytes:
    """The whole file: version, editor chunks (objects, materials) and, unless None, a keyframer."""
    mdata = chunk(0x3D3D, b"", chunk(0x3D3E, struct.pack("<I", 3)), chunk(0x0100, struct.pack("<f", 1.0)), *editor)
    parts = [chunk(0x0002, struct.pack("<I", 3)), mdata]
    if nodes is not None:
        kf = [chunk(0xB00A, struct.pack("<h", 5) + cstr("MAXSCENE") + struct.pack("<i", frames)),
              chunk(0xB008, struct.pack("<ii", 0, frames)), chunk(0xB009, struct.pack("<i", 0)), *nodes]
        parts.append(chunk(0xB000, b"", *kf))
    return chunk(0x4D4D, b"", *parts)


CUBE_VERTICES = [(x, y, z) for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)]
CUBE_FACES = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
              (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]


def cube(name: str, center: Sequence[float] = (0, 0, 0), size: float = 1.0, **kw) -> bytes:
    """A cube of half-size ``size`` whose world-space vertices sit around ``center`` (mesh matrix: T(center))."""
    c = np.asarray(center, np.float64)
    m = np.eye(4)
    m[:3, 3] = c
    return tri_object(name, np.asarray(CUBE_VERTICES) * size + c, CUBE_FACES, matrix=m, **kw)


def fan(name: str, n: int, **kw) -> bytes:
    """A triangle object of n - 1 faces (0, i + 1, i + 2) round vertex 0, on a rising ring of n + 1 vertices
    (n < 65,534); ``kw`` as ``tri_object`` takes them (``smoothing`` n - 1 masks)."""
    a = np.linspace(0, 6.0, n + 1)
    ring = np.column_stack([np.cos(a), np.sin(a), 0.1 * a])
    faces = np.column_stack([np.zeros(n - 1, int), np.arange(1, n), np.arange(2, n + 1)])
    return tri_object(name, np.vstack([[0, 0, 1], ring]), faces, **kw)
