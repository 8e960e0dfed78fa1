"""The 3D editor section (0x3D3D MDATA) in the file's own terms.

Triangle objects, materials, cameras and lights, read as NumPy structured
arrays; every count is checked against its chunk before anything is allocated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath
from animkit.io.tds import chunks as c

try:
    from animkit import _native as _built
except ImportError:  # not built (no compiler at install time): the Python walk runs
    _built = None
_native: Any = _built
COMPILED = _native is not None and not native_disabled() and hasattr(_native, "tds_tri")
"""Whether ``read_tri_object`` asks ``_native.tds_tri`` first (built, and ANIMKIT_NO_NATIVE unset at import)."""

VERTEX = np.dtype([("xyz", "<f4", (3,))])
FACE = np.dtype([("abc", "<u2", (3,)), ("flags", "<u2")])
UV = np.dtype([("uv", "<f4", (2,))])
CAM_RANGES = 0x4720


@dataclass
class TriObject:
    """A 0x4100 triangle mesh.  vertices (V, 3) float32 world space; faces (F, 3) uint16;
    face_flags (F,) uint16; uvs (V, 2) or None; matrix (4, 4) local->world (column vectors);
    groups: material name -> face indices; smoothing (F,) uint32 or None; offset: the 0x4100 chunk's in the file."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    face_flags: np.ndarray
    uvs: np.ndarray | None = None
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))
    groups: list[tuple[str, np.ndarray]] = field(default_factory=list)
    smoothing: np.ndarray | None = None
    vertex_flags: np.ndarray | None = None
    color: int | None = None
    offset: int | None = None


@dataclass
class CameraObject:
    """0x4700: position, target (3,), roll (degrees), lens (mm; field of view = 2400 / lens degrees,
    lib3ds -- the corpus's 53.33 mm lens comes with a 45 degree FOV track) and 0x4720 near / far ranges."""

    name: str
    position: np.ndarray
    target: np.ndarray
    roll_deg: float
    lens: float
    ranges: tuple[float, float] | None = None

    @property
    def fov_deg(self) -> float:
        return 45.0 if abs(self.lens) < 1e-5 else 2400.0 / self.lens


@dataclass
class LightObject:
    """0x4600 point or spot light: position, colour; spot target and cone angles in degrees."""

    name: str
    position: np.ndarray
    color: np.ndarray | None = None
    spot_target: np.ndarray | None = None
    hotspot_deg: float | None = None
    falloff_deg: float | None = None


@dataclass
class MaterialEntry:
    """0xAFFF material: colours (3,) in [0, 1], fractions, and maps slot -> {file, params}."""

    name: str = ""
    ambient: np.ndarray | None = None
    diffuse: np.ndarray | None = None
    specular: np.ndarray | None = None
    shininess: float | None = None
    shin_strength: float | None = None
    transparency: float | None = None
    self_illum: float | None = None
    two_sided: bool = False
    maps: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass
class EditorData:
    """Everything in MDATA, in file order."""

    objects: list[TriObject] = field(default_factory=list)
    cameras: list[CameraObject] = field(default_factory=list)
    lights: list[LightObject] = field(default_factory=list)
    materials: list[MaterialEntry] = field(default_factory=list)
    master_scale: float = 1.0
    mesh_version: int | None = None
    ambient: np.ndarray | None = None


def _counted(data: bytes, ch: c.Chunk, dtype: np.dtype, what: str, path: SourcePath) -> np.ndarray:
    (n,) = c.unpack("H", data, ch, ch.body, f"{what} count", path)
    return c.array(data, ch, ch.body + 2, dtype, n, what, path)


def read_faces(data: bytes, ch: c.Chunk, obj: TriObject, path: SourcePath) -> None:
    """0x4120: the face list, then its material-group and smoothing sub-chunks."""
    faces = _counted(data, ch, FACE, "face list", path)
    obj.faces = faces["abc"].copy()
    obj.face_flags = faces["flags"].copy()
    nf = faces.shape[0]
    for sub in c.children(data, ch.body + 2 + nf * FACE.itemsize, ch.end, path):
        if sub.id == c.MSH_MAT_GROUP:
            name, off = c.cstr(data, sub, sub.body, "material group name", path)
            (n,) = c.unpack("H", data, sub, off, "material group count", path)
            idx = c.array(data, sub, off + 2, "<u2", n, "material group faces", path).astype(np.int64)
            if idx.size and int(idx.max()) >= nf:
                raise FormatError(f"material group {name!r} names face {int(idx.max())} of {nf}", path, offset=sub.start)
            obj.groups.append((name, idx))
        elif sub.id == c.SMOOTH_GROUP:
            obj.smoothing = c.array(data, sub, sub.body, "<u4", nf, "smoothing groups", path).copy()


def _tri_from(data: bytes, name: str, walk: tuple[Any, ...], offset: int) -> TriObject:
    """The TriObject of a ``_native.tds_tri`` walk (its arrays already copied out, checked, as bytearrays) of the
    0x4100 chunk at ``offset``."""
    vertices, vertex_flags, uvs, mo, color, faces, face_flags, smoothing, groups = walk
    return TriObject(
        name, np.zeros((0, 3), np.float32) if vertices is None else np.frombuffer(vertices, np.float32).reshape(-1, 3),
        np.zeros((0, 3), np.uint16) if faces is None else np.frombuffer(faces, np.uint16).reshape(-1, 3),
        np.zeros(0, np.uint16) if face_flags is None else np.frombuffer(face_flags, np.uint16),
        uvs=None if uvs is None else np.frombuffer(uvs, np.float32).reshape(-1, 2),
        matrix=_mesh_matrix(np.frombuffer(data, "<f4", 12, mo)) if mo >= 0 else np.eye(4),
        groups=[(g, np.frombuffer(at, np.int64)) for g, at in groups],
        smoothing=None if smoothing is None else np.frombuffer(smoothing, np.uint32),
        vertex_flags=None if vertex_flags is None else np.frombuffer(vertex_flags, np.uint16),
        color=None if color < 0 else color, offset=offset)


def _mesh_matrix(values: np.ndarray) -> np.ndarray:
    """The (4, 4) float64 local -> world matrix of MESH_MATRIX's 12 numbers: rows are the X, Y, Z axes, then the
    origin (the rows become the columns)."""
    m = _EYE4.copy()
    m[:3] = values.reshape(4, 3).T
    return m


_EYE4 = np.eye(4)


def read_tri_object(data: bytes, ch: c.Chunk, name: str, path: SourcePath, compiled: bool | None = None) -> TriObject:
    """0x4100 and its sub-chunks; face indices are checked against the vertex count.  ``compiled``: None walks the
    chunks in C where built (``_native.tds_tri``; what it declines, and every error, is the walk below), False
    only below."""
    walk = _native.tds_tri(data, ch.body, ch.end) if (COMPILED if compiled is None else compiled) else None
    if walk is not None:
        return _tri_from(data, name, walk, ch.start)
    obj = TriObject(name, np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint16), np.zeros(0, np.uint16),
                    offset=ch.start)
    face_chunk = None
    for sub in c.children(data, ch.body, ch.end, path):
        if sub.id == c.POINT_ARRAY:
            obj.vertices = _counted(data, sub, VERTEX, "vertex list", path)["xyz"].copy()
        elif sub.id == c.POINT_FLAG_ARRAY:
            obj.vertex_flags = _counted(data, sub, np.dtype("<u2"), "vertex flags", path).copy()
        elif sub.id == c.TEX_VERTS:
            obj.uvs = _counted(data, sub, UV, "texture coordinates", path)["uv"].copy()
        elif sub.id == c.MESH_MATRIX:
            obj.matrix = _mesh_matrix(np.array(c.unpack("12f", data, sub, sub.body, "mesh matrix", path), np.float64))
        elif sub.id == c.MESH_COLOR:
            obj.color = c.unpack("B", data, sub, sub.body, "mesh colour", path)[0]
        elif sub.id == c.FACE_ARRAY:
            face_chunk = sub
            read_faces(data, sub, obj, path)
    if obj.faces.size and int(obj.faces.max()) >= obj.vertices.shape[0]:
        raise FormatError(f"object {name!r}: face index {int(obj.faces.max())} past its {obj.vertices.shape[0]} vertices",
                          path, offset=face_chunk.start if face_chunk else ch.start)
    return obj


def read_camera(data: bytes, ch: c.Chunk, name: str, path: SourcePath) -> CameraObject:
    v = c.unpack("8f", data, ch, ch.body, "camera", path)
    cam = CameraObject(name, np.array(v[0:3], np.float64), np.array(v[3:6], np.float64), float(v[6]), float(v[7]))
    for sub in c.children(data, ch.body + 32, ch.end, path):
        if sub.id == CAM_RANGES:
            near, far = c.unpack("2f", data, sub, sub.body, "camera ranges", path)
            cam.ranges = (float(near), float(far))
    return cam


def read_light(data: bytes, ch: c.Chunk, name: str, path: SourcePath) -> LightObject:
    pos = np.array(c.unpack("3f", data, ch, ch.body, "light position", path), np.float64)
    light = LightObject(name, pos)
    for sub in c.children(data, ch.body + 12, ch.end, path):
        if sub.id in (c.COLOR_F, c.COLOR_24, c.LIN_COLOR_F, c.LIN_COLOR_24):
            fmt, scale = ("3f", 1.0) if sub.id in (c.COLOR_F, c.LIN_COLOR_F) else ("3B", 255.0)
            light.color = np.array(c.unpack(fmt, data, sub, sub.body, "light colour", path), np.float64) / scale
        elif sub.id == c.DL_SPOTLIGHT:
            v = c.unpack("5f", data, sub, sub.body, "spotlight", path)
            light.spot_target = np.array(v[0:3], np.float64)
            light.hotspot_deg, light.falloff_deg = float(v[3]), float(v[4])
    return light


def read_map(data: bytes, ch: c.Chunk, path: SourcePath) -> dict[str, Any]:
    """A texture map chunk: file name, amount and UV transform parameters."""
    out: dict[str, Any] = {}
    amount = c.percentage(data, ch, path)
    if amount is not None:
        out["amount"] = amount
    scalars = {c.MAT_MAP_USCALE: "u_scale", c.MAT_MAP_VSCALE: "v_scale", c.MAT_MAP_UOFFSET: "u_offset",
               c.MAT_MAP_VOFFSET: "v_offset", c.MAT_MAP_ANG: "angle_deg"}
    for sub in c.children(data, ch.body, ch.end, path):
        if sub.id == c.MAT_MAPNAME:
            out["file"] = c.cstr(data, sub, sub.body, "map file name", path)[0]
        elif sub.id == c.MAT_MAP_TILING:
            out["tiling"] = c.unpack("H", data, sub, sub.body, "map tiling", path)[0]
        elif sub.id in scalars:
            out[scalars[sub.id]] = float(c.unpack("f", data, sub, sub.body, "map parameter", path)[0])
    return out


def read_material(data: bytes, ch: c.Chunk, path: SourcePath) -> MaterialEntry:
    mat = MaterialEntry()
    colours = {c.MAT_AMBIENT: "ambient", c.MAT_DIFFUSE: "diffuse", c.MAT_SPECULAR: "specular"}
    fractions = {c.MAT_SHININESS: "shininess", c.MAT_SHIN2PCT: "shin_strength", c.MAT_TRANSPARENCY: "transparency",
                 c.MAT_SELF_ILPCT: "self_illum"}
    for sub in c.children(data, ch.body, ch.end, path):
        if sub.id == c.MAT_NAME:
            mat.name = c.cstr(data, sub, sub.body, "material name", path)[0]
        elif sub.id in colours:
            setattr(mat, colours[sub.id], c.colour(data, sub, path))
        elif sub.id in fractions:
            setattr(mat, fractions[sub.id], c.percentage(data, sub, path))
        elif sub.id == c.MAT_TWO_SIDE:
            mat.two_sided = True
        elif sub.id in c.MAP_SLOTS:
            mat.maps[c.MAP_SLOTS[sub.id]] = read_map(data, sub, path)
    return mat


def read_named_object(data: bytes, ch: c.Chunk, out: EditorData, path: SourcePath) -> None:
    name, off = c.cstr(data, ch, ch.body, "object name", path)
    for sub in c.children(data, off, ch.end, path):
        if sub.id == c.N_TRI_OBJECT:
            out.objects.append(read_tri_object(data, sub, name, path))
        elif sub.id == c.N_CAMERA:
            out.cameras.append(read_camera(data, sub, name, path))
        elif sub.id == c.N_DIRECT_LIGHT:
            out.lights.append(read_light(data, sub, name, path))


def read_editor(data: bytes, ch: c.Chunk, path: SourcePath) -> EditorData:
    """MDATA (0x3D3D) -> EditorData."""
    out = EditorData()
    for sub in c.children(data, ch.body, ch.end, path):
        if sub.id == c.NAMED_OBJECT:
            read_named_object(data, sub, out, path)
        elif sub.id == c.MAT_ENTRY:
            out.materials.append(read_material(data, sub, path))
        elif sub.id == c.MASTER_SCALE:
            out.master_scale = float(c.unpack("f", data, sub, sub.body, "master scale", path)[0])
        elif sub.id == c.MESH_VERSION:
            out.mesh_version = c.unpack("I", data, sub, sub.body, "mesh version", path)[0]
        elif sub.id == c.AMBIENT_LIGHT:
            out.ambient = c.colour(data, sub, path)
    return out
