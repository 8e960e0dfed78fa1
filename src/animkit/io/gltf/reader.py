"""glTF 2.0 (.gltf with .bin or data URIs, .glb) -> Scene.

Spec: Khronos glTF 2.0.  The JSON is read into light attribute objects named as in
pygltflib (``JsonObject``); the writer builds its documents with pygltflib.
Reads nodes (TRS or matrix), meshes (one Scene mesh per primitive; the extra
primitives of a mesh go on child nodes), skins, morph
targets, STEP / LINEAR / CUBICSPLINE animations (a weights sampler whose every
key is one 1 and zeros becomes the compact ``Sampler.one_hot``) and materials
(base colour factor and texture, normal texture).  Normalized-integer attributes and
outputs are dequantised; sparse accessors are applied.  Not supported: Draco
and meshopt compression (UnsupportedFeatureError), cameras and lights
(ignored), point and line primitives (skipped, with a LossyConversionWarning).

Safety: the GLB container and every accessor range are checked before use;
a buffer or image URI that leaves the file's folder (``..``, absolute paths,
any scheme but ``data:``) is never read (FormatError for buffers).  Invalid
JSON, out-of-bounds accessors and truncated files raise FormatError.

Memory: one accessor may be named by any number of channels, primitives, morph
targets and skins, each of which gets a copy of its values (the Scene's arrays
are its own).  A load therefore keeps a count of the bytes of arrays it makes
(``Reader.charge``: every accessor read that is copied, each animation sampler's
times and values, triangle lists, morph target blocks, and ``NODE_BYTES`` /
``CHANNEL_BYTES`` for each node and channel made for a mesh's extra primitives)
and refuses, with a FormatError naming what it was reading, past
``MADE_PER_BYTE`` (64) bytes per byte of the file and its .bin files, plus
``MADE_SLACK`` (16 MiB).  The charged arrays, the JSON's Python objects (at most
about 1 KiB per JSON object of the file: one node, sampler, channel ... each)
and the largest single accessor read bound what a load allocates.  An image
stored in a bufferView is copied once, however many textures use it.
"""

from __future__ import annotations

import base64
import binascii
import functools
import json
import math
import os
import re
import struct
import warnings
from pathlib import Path
from typing import Any, cast
from urllib.parse import unquote

import numpy as np

from animkit.errors import FormatError, LossyConversionWarning, SourcePath, UnsupportedFeatureError, ValidationError
from animkit.io.gltf.accessors import COMPILED, NATIVE, plain_vec3_block, raw_tables, read_accessor, read_plain, read_plain_many
from animkit.io.gltf.animation import read_sampler
from animkit.io.gltf.fixups import check_skin_joints, check_weights_channels, normalise_weights, unit_scale
from animkit.io.gltf.materials import read_material
from animkit.io.numtext import base64_strict
from animkit.io.paths import as_path
from animkit.io.report import GLTFReport
from animkit.scene.model import (
    CHANNELS_MADE,
    MESH_MADE,
    NODES_MADE,
    PATH_WIDTH,
    PATHS,
    SAMPLERS_STORED,
    Animation,
    Channel,
    ChannelPath,
    Interpolation,
    Mesh,
    Node,
    Sampler,
    Scene,
    Skin,
)
from animkit.scene.normalize import sort_nodes
from animkit.scene.transforms import decompose
from animkit.scene.validate import QUAT_TOL, UNIT_BOUNDS, WEIGHT_TOL, strictly_increasing, surely_unit

try:
    import orjson as _orjson
except ImportError:  # pragma: no cover - a core dependency; the standard json module reads the same documents
    _orjson = None  # type: ignore[assignment]

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942
UNSUPPORTED_REQUIRED = ("KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_texture_basisu")
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")
_F32 = np.dtype(np.float32)
MADE_PER_BYTE = 64
"""Bytes of arrays a load may make per byte of the file and of the buffer files it names (``Reader.charge``)."""
MADE_SLACK = 16 << 20
"""Bytes of arrays any load may make, on top of ``MADE_PER_BYTE``."""
NODE_BYTES = 1024
"""What a node made for a mesh's extra primitive is charged (a Node and its three arrays: about 900 bytes)."""
CHANNEL_BYTES = 256
"""What a weights channel made for such a node is charged (a Channel: about 200 bytes)."""
PRIMITIVE_NODES_BASE = 1 << 16  # the child nodes that carry a mesh's second and later primitives on each node
PRIMITIVE_NODES_FACTOR = 16  # naming it: at most this base plus this many times the file's nodes and primitives
_PRIMITIVES = hasattr(NATIVE, "gltf_primitive")
"""Whether the built ``_native`` has ``gltf_primitive`` (``Reader.primitive`` asks it when ``COMPILED``)."""
_TRS_DEFAULTS = (("translation", np.zeros(3)), ("rotation", np.array([0.0, 0.0, 0.0, 1.0])), ("scale", np.ones(3)))
"""A node's transform where the file gives none (Node's defaults)."""


def split_glb(data: bytes, path: SourcePath) -> tuple[bytes, memoryview | None]:
    """(JSON chunk, BIN chunk or None) of a GLB file, every length checked.  The BIN chunk is a memoryview of
    ``data`` (a file's worth of bytes not copied again: accessors read it through the buffer protocol)."""
    if len(data) < 20:
        raise FormatError(f"GLB header needs 20 bytes, the file has {len(data)}", path, offset=0)
    _, version, length = struct.unpack_from("<4sII", data, 0)
    if version != 2:
        raise UnsupportedFeatureError(f"{path}: GLB version {version} (only glTF 2.0 is read)")
    if length > len(data):
        raise FormatError(f"truncated GLB: the header says {length} bytes, the file has {len(data)}", path, offset=8)
    offset, chunks = 12, []
    while offset + 8 <= length:
        size, kind = struct.unpack_from("<II", data, offset)
        if offset + 8 + size > length:
            raise FormatError(f"truncated GLB: chunk of {size} bytes at {offset} runs past the end ({length})",
                              path, offset=offset)
        chunks.append((kind, offset + 8, offset + 8 + size))
        offset += 8 + ((size + 3) // 4 * 4)
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise FormatError("GLB does not start with a JSON chunk", path, offset=12)
    binary = memoryview(data)[chunks[1][1]:chunks[1][2]] if len(chunks) > 1 and chunks[1][0] == CHUNK_BIN else None
    return data[chunks[0][1]:chunks[0][2]], binary


class JsonObject:
    """A glTF JSON object with attribute access, ``None`` for absent properties.

    The same names as pygltflib's classes (``gltf.nodes[0].children``), wrapping the
    parsed JSON lazily: a property is wrapped when first read (then kept), so a
    read costs what it looks at.  pygltflib's own ``from_json`` (dataclasses_json)
    costs about 0.7 ms per object, a second for a file with two thousand accessors.
    ``extras`` and ``extensions`` stay plain dicts.
    """

    def __init__(self, items: dict[str, Any]) -> None:
        self._items = items

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):  # copy / pickle protocol probes: not glTF properties
            raise AttributeError(name)
        value = self._items.get(name)
        if name not in ("extras", "extensions"):
            value = _wrap(value)
        self.__dict__[name] = value
        return value


def _wrap(value: Any) -> Any:
    if isinstance(value, dict):
        return JsonObject(value)
    if isinstance(value, list):
        return [JsonObject(v) if isinstance(v, dict) else _wrap(v) if isinstance(v, list) else v for v in value]
    return value


def fast_json(text: bytes, start: int) -> Any:
    """``text[start:]`` decoded by orjson (about 3x the standard library's speed on glTF), or None where the
    standard ``json`` module must read it: orjson is not installed, or it refuses the text (every error, and
    what only ``json`` accepts: ``NaN``, ``1e400``, lone surrogates, nesting past 1,024, are then ``json``'s).
    Two differences are left.  An integer past 64 bits becomes a float (``json`` keeps an int), the reading a
    browser's ``JSON.parse`` (three.js) gives every number; such an index or count is refused either way.
    Nesting of about 990 to 1,024 levels is read (``json`` runs out of Python frames a little sooner);
    the glTF writer drops extras nested past ``writer.EXTRAS_DEPTH``."""
    if _orjson is None:
        return None
    try:
        return _orjson.loads(memoryview(text)[start:])
    except _orjson.JSONDecodeError:
        return None


def parse_document(text: bytes, path: SourcePath, base: int | None = None) -> JsonObject:
    """The glTF document of a JSON text; FormatError for anything but a glTF 2.0 object.

    ``base``: the byte offset of the text in a GLB (errors then name that offset), None for a .gltf
    (errors name the line and the byte offset)."""
    start = 3 if text.startswith(b"\xef\xbb\xbf") else 0
    obj = fast_json(text, start)
    try:
        if obj is None:
            decoded = text[start:].decode("utf-8")
            obj = json.loads(decoded)
    except UnicodeDecodeError as exc:
        raise FormatError(f"invalid JSON: {exc}", path, offset=(base or 0) + start + exc.start) from None
    except json.JSONDecodeError as exc:
        at = (base or 0) + start + len(decoded[:exc.pos].encode("utf-8"))
        raise FormatError(f"invalid JSON: {exc}", path, offset=at, line=exc.lineno if base is None else None) from None
    except RecursionError:
        raise FormatError("invalid JSON: nested too deeply", path, offset=base or 0) from None
    if not isinstance(obj, dict) or not isinstance(obj.get("asset"), dict):
        raise FormatError("not a glTF document (no 'asset' object)", path, offset=base or 0)
    version = str(obj["asset"].get("version", ""))
    if not version.startswith("2."):
        raise UnsupportedFeatureError(f"{path}: glTF version {version!r} (only 2.0 is read)")
    required = [e for e in obj.get("extensionsRequired", []) or [] if e in UNSUPPORTED_REQUIRED]
    if required:
        raise UnsupportedFeatureError(f"{path}: needs {', '.join(required)}, which animkit does not read")
    return JsonObject(obj)


def resolve_uri(folder: Path, uri: Any, path: SourcePath, what: str) -> Path:
    """The file a relative URI names inside ``folder``; FormatError (never read) for anything outside."""
    if not isinstance(uri, str) or not uri:
        raise FormatError(f"{what} has an invalid uri {uri!r}", path)
    name = unquote(uri).replace("\\", "/")
    if _SCHEME.match(name) or name.startswith("/"):
        raise FormatError(f"{what} uri {uri!r} points outside the file's folder; not read", path)
    root = folder.resolve()
    target = (root / name).resolve()
    if root not in target.parents:
        raise FormatError(f"{what} uri {uri!r} points outside the file's folder; not read", path)
    return target


def data_uri(uri: str, path: SourcePath, what: str) -> tuple[bytes, str]:
    """(bytes, MIME type) of a base64 ``data:`` URI."""
    head, _, body = uri.partition(",")
    if ";base64" not in head:
        raise FormatError(f"{what}: only base64 data URIs are supported", path)
    fast = base64_strict(body)
    if fast is not None:
        return fast, head[5:].split(";")[0]
    try:
        return base64.b64decode(body, validate=True), head[5:].split(";")[0]
    except (binascii.Error, ValueError) as exc:
        raise FormatError(f"{what}: invalid base64 data URI ({exc})", path) from None


def load_buffers(gltf: Any, folder: Path, glb_bin: bytes | memoryview | None, path: SourcePath) -> list[bytes]:
    """Bytes of every buffer (GLB chunk, data URI or file inside the folder), lengths checked."""
    out: list[bytes] = []
    for b, buf in enumerate(gltf.buffers or []):
        what = f"buffer {b}"
        if buf.uri is None:
            if b != 0 or glb_bin is None:
                raise FormatError(f"{what} has no uri and there is no GLB binary chunk", path)
            data = cast(bytes, glb_bin)  # (a memoryview of the file: read as bytes are, by len and the buffer protocol)
        elif buf.uri.startswith("data:"):
            data = data_uri(buf.uri, path, what)[0]
        else:
            target = resolve_uri(folder, buf.uri, path, what)
            try:
                data = target.read_bytes()
            except OSError as exc:
                raise FormatError(f"{what}: cannot read {buf.uri!r} ({exc.strerror})", path) from None
        length = buf.byteLength
        if not isinstance(length, int) or length < 0 or length > len(data):
            raise FormatError(f"{what} declares {length!r} bytes but holds {len(data)}", path)
        out.append(data[:length])
    return out


Track = tuple[int, ChannelPath, Interpolation, int, int]
"""(node, path, interpolation, input accessor, output accessor) of one glTF animation channel."""
_MODES: tuple[Interpolation, ...] = ("STEP", "LINEAR", "CUBICSPLINE")


def plain_tracks(channels: list[Any], samplers: list[Any], n: int, compiled: bool | None = None) -> list[Track] | None:
    """The tracks of an animation's raw JSON channels (those without a node or with another path left out: they
    are not ours) when each targets a node of the ``n`` in range through a sampler in range with one of glTF's
    interpolations and integer input and output; None when one does not (then ``checked_animation`` reads it).

    ``compiled``: None asks ``_native.gltf_tracks`` (the same rules in one C call) when ``COMPILED``, False only
    this Python reference (which also decides whatever the C call declines)."""
    if COMPILED if compiled is None else compiled:
        packed = NATIVE.gltf_tracks(channels, samplers, n)
        if packed is not None:
            flat = memoryview(packed).cast("q").tolist()  # the int64 rows
            return list(zip(flat[0::5], map(PATHS.__getitem__, flat[1::5]), map(_MODES.__getitem__, flat[2::5]),
                            flat[3::5], flat[4::5], strict=True))  # (node, path, mode, input, output) of each row
    tracks: list[Track] = []
    for ch in channels:
        target = ch.get("target") if isinstance(ch, dict) else None
        if not isinstance(target, dict):
            return None
        node, path, si = target.get("node"), target.get("path"), ch.get("sampler")
        if node is None or path not in PATHS:
            continue  # animation pointers and unknown paths are not ours
        if (type(node) is not int or not 0 <= node < n or type(si) is not int or not 0 <= si < len(samplers)
                or not isinstance(samplers[si], dict)):
            return None
        gs = samplers[si]
        mode, ti, oi = gs.get("interpolation", "LINEAR"), gs.get("input"), gs.get("output")
        if mode not in _MODES or type(ti) is not int or type(oi) is not int:
            return None
        tracks.append((node, path, mode, ti, oi))
    return tracks


class Reader:
    """State of one read: the document, its buffers, and where things landed in the Scene."""

    def __init__(self, gltf: Any, buffers: list[bytes], folder: Path, path: SourcePath, size: int | None = None) -> None:
        """``size``: the bytes of the file and of the buffer files it names (None: its buffers'), what ``charge``
        allows is proportional to."""
        self.gltf, self.buffers, self.folder, self.path = gltf, buffers, folder, path
        self.size = sum(map(len, buffers)) if size is None else size
        self.allowed = MADE_PER_BYTE * self.size + MADE_SLACK  # bytes of arrays this read may make
        self.made = 0  # bytes charged so far
        self.images: dict[int, bytes] = {}  # bufferView -> the image bytes copied out of it
        self.scene = Scene(source_format="gltf")
        self.prim_meshes: dict[int, list[int]] = {}  # glTF mesh -> Scene meshes (one per primitive)
        self.extra_nodes: dict[int, list[int]] = {}  # glTF node -> child nodes carrying extra primitives
        self.proven: list[Animation] = []  # made by gltf_key_tracks, every number finite: validate(proven=)
        self.embedded: dict[int, tuple[str, None, bytes, str]] = {}  # image -> its decoded bytes, once for all uses

    @functools.cached_property
    def tables(self) -> Any:
        """``accessors.raw_tables`` of the document (None where not plain), made when first needed."""
        return raw_tables(self.gltf)

    def accessor(self, index: Any, what: str, copy: bool = True) -> np.ndarray:
        """Accessor ``index`` (``read_accessor``); a copy (``copy``) is charged, a view may come back uncharged
        otherwise (the caller charges what it makes of it)."""
        plain = read_plain(self.tables, self.buffers, index, copy)
        out = read_accessor(self.gltf, self.buffers, index, self.path, what, copy) if plain is None else plain
        if copy:
            self.charge(out.nbytes, what)
        return out

    def charge(self, nbytes: int, what: str) -> None:
        """Count ``nbytes`` more of arrays made; FormatError naming ``what`` once they pass ``allowed``."""
        self.made += nbytes
        if self.made > self.allowed:
            raise FormatError(f"{what}: refused, the arrays read come to {self.made} bytes, more than the "
                              f"{self.allowed} allowed for a file of {self.size} bytes ({MADE_PER_BYTE} per byte + "
                              f"{MADE_SLACK >> 20} MiB; one accessor shared by many users?)", self.path)

    def warn(self, message: str) -> None:
        warnings.warn(f"{self.path}: {message}", LossyConversionWarning, stacklevel=4)

    # -- meshes ---------------------------------------------------------------------------------

    def primitive(self, m: int, p: int, prim: Any, mesh: Any, compiled: bool | None = None) -> Mesh | None:
        """The Scene mesh of primitive ``p`` of mesh ``m``, None where it is skipped (with a warning).  ``compiled``:
        None first asks ``_native.gltf_primitive`` (``plain_primitive``) when ``COMPILED``; False only the Python path
        (which also reads whatever the C call declines)."""
        if (COMPILED and _PRIMITIVES) if compiled is None else compiled:
            made = self.plain_primitive(m, p, prim, mesh)
            if made is not None:
                return made
        label = f"mesh {m} primitive {p}"
        attrs = prim.attributes
        if getattr(attrs, "POSITION", None) is None:
            self.warn(f"{label} has no POSITION; skipped")
            return None
        positions = self.accessor(attrs.POSITION, f"{label} POSITION")
        if positions.shape[1] != 3:
            raise FormatError(f"{label} POSITION has {positions.shape[1]} components, not 3 (VEC3)", self.path)
        v = positions.shape[0]
        indices = self.triangles(prim, v, label)
        if indices is None:
            return None
        out = Mesh(name=mesh.name or "", positions=positions, indices=indices, material=prim.material)
        self.vertex_attributes(out, attrs, v, label)
        self.morph_targets(out, prim, mesh, v, label)
        return out

    def plain_primitive(self, m: int, p: int, prim: Any, mesh: Any) -> Mesh | None:
        """``primitive``'s mesh made by ``_native.gltf_primitive`` in one call (plain float32 positions, normals, uvs
        and colours, uint8 / uint16 joints, float32 weights that need no fix, unsigned triangle indices in range,
        every accessor plain), then its morph targets read by ``morph_targets``; None where the C call declines
        (then the Python path reads the primitive, with its errors and warnings)."""
        items = getattr(prim, "_items", None)
        if type(items) is not dict or self.tables is None:
            return None
        out: Mesh | None = NATIVE.gltf_primitive(items, mesh.name or "", *self.tables, self.buffers, WEIGHT_TOL,
                                                 _vertex_rows, MESH_MADE)
        if out is None:
            return None
        cost = self.primitive_cost(out, items)
        if self.made + cost > self.allowed:  # the Python path charges the same bytes one by one and names the refusal
            return None
        self.charge(cost, f"mesh {m} primitive {p}")
        if items.get("targets") is not None:  # (else morph_targets finds none)
            self.morph_targets(out, prim, mesh, out.positions.shape[0], f"mesh {m} primitive {p}")
        return out

    def primitive_cost(self, out: Mesh, items: dict[str, Any]) -> int:
        """The bytes the Python path charges for the plain primitive ``out`` that ``gltf_primitive`` made of
        ``items``: each accessor's copy as read (colours VEC3 or VEC4, joints uint8 or uint16) and the triangles,
        with the int64 index list it makes where the primitive has no indices."""
        v = out.positions.shape[0]
        cost = out.positions.nbytes + out.indices.nbytes + (8 * v if items.get("indices") is None else 0)
        for array in (out.normals, out.uvs, out.weights):
            cost += 0 if array is None else array.nbytes
        attrs, accessors = items["attributes"], self.gltf._items["accessors"]  # (the C call read both: plain)
        if out.colors is not None:
            cost += v * (12 if accessors[attrs["COLOR_0"]]["type"] == "VEC3" else 16)
        if out.joints is not None:
            cost += out.joints.nbytes // (2 if accessors[attrs["JOINTS_0"]]["componentType"] == 5121 else 1)
        return cost

    def triangles(self, prim: Any, v: int, label: str) -> np.ndarray | None:
        mode = 4 if prim.mode is None else prim.mode
        if not isinstance(mode, int) or isinstance(mode, bool) or not 0 <= mode <= 6:
            raise FormatError(f"{label} has an invalid primitive mode {mode!r}", self.path)
        if prim.indices is None:
            idx = np.arange(v, dtype=np.int64)
        else:
            # (a view of the file may come back: each branch below copies, astype(uint32) or astype(int64))
            idx = self.accessor(prim.indices, f"{label} indices", copy=False).reshape(-1)
            if mode == 4 and idx.dtype.kind == "u":  # no negative index; the int64 copy below gives these numbers
                if idx.size and idx.max() >= v:
                    raise FormatError(f"{label}: vertex index {int(idx.max())} is out of bounds for {v} vertices",
                                      self.path)
                self.charge(idx.size // 3 * 12, f"{label} indices")
                return idx[: idx.size // 3 * 3].reshape(-1, 3).astype(np.uint32)  # a copy of our own
            idx = idx.astype(np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= v):
            raise FormatError(f"{label}: vertex index {int(idx.max())} is out of bounds for {v} vertices", self.path)
        self.charge(idx.nbytes + (idx.size // 3 if mode == 4 else max(idx.size - 2, 0)) * 12, f"{label} indices")
        if mode == 4:
            tris = idx[: idx.size // 3 * 3].reshape(-1, 3)
        elif mode == 5:
            k = np.arange(max(idx.size - 2, 0))
            tris = np.stack([idx[k], idx[k + 1 + (k % 2)], idx[k + 2 - (k % 2)]], axis=1)
        elif mode == 6:
            k = np.arange(1, max(idx.size - 1, 1))
            tris = np.stack([np.full(k.shape, idx[0] if idx.size else 0), idx[k], idx[k + 1]], axis=1) \
                if idx.size >= 3 else np.zeros((0, 3), np.int64)
        else:
            self.warn(f"{label} uses primitive mode {mode} (points or lines); skipped")
            return None
        return tris.astype(np.uint32)

    def vertex_attributes(self, out: Mesh, attrs: Any, v: int, label: str) -> None:
        def get(name: str, width: int) -> np.ndarray | None:
            index = getattr(attrs, name, None)
            if index is None:
                return None
            a = self.accessor(index, f"{label} {name}")
            if a.shape[0] != v or a.shape[1] < width:
                raise FormatError(f"{label} {name} has {a.shape} elements for {v} vertices", self.path)
            return a

        out.normals = _f32(get("NORMAL", 3), 3)
        out.uvs = _f32(get("TEXCOORD_0", 2), 2)
        colors = get("COLOR_0", 3)
        if colors is not None:
            c = colors.astype(np.float32)
            out.colors = c if c.shape[1] == 4 else np.concatenate([c, np.ones((v, 1), np.float32)], axis=1)
        joints: list[np.ndarray] = []
        weights: list[np.ndarray] = []
        s = 0
        while getattr(attrs, f"JOINTS_{s}", None) is not None and getattr(attrs, f"WEIGHTS_{s}", None) is not None:
            js, ws = get(f"JOINTS_{s}", 4), get(f"WEIGHTS_{s}", 4)
            assert js is not None and ws is not None  # both attributes are there
            joints.append(js)
            weights.append(ws.astype(np.float32, copy=False))  # the accessor's own copy
            s += 1
        if joints:
            out.set_influences(*(x[0] if len(x) == 1 else np.concatenate(x, axis=1) for x in (joints, weights)))
        out.__post_init__()
        normalise_weights(out, label, self.path, self.warn)

    def morph_targets(self, out: Mesh, prim: Any, mesh: Any, v: int, label: str) -> None:
        items = getattr(prim, "_items", None)
        raw = items.get("targets") if isinstance(items, dict) else None
        # the JSON dicts themselves when they hold accessor indices only (no JsonObject per target: a file
        # may hold hundreds); anything else as JsonObjects, which the errors below name as before
        plain = isinstance(raw, list) and all(type(t) is dict and all(type(i) is int for i in t.values()) for t in raw)
        targets = raw if plain else prim.targets or []
        if not targets:
            return
        self.charge(len(targets) * v * 12 * (1 + (out.normals is not None)), f"{label} targets")
        pos = np.zeros((len(targets), v, 3), np.float32)
        nrm = np.zeros((len(targets), v, 3), np.float32) if out.normals is not None else None
        done = {name: dest is not None and plain_vec3_block(self.tables, self.buffers, [
            target.get(name) if isinstance(target, dict) else getattr(target, name, None) for target in targets], v, dest)
            for name, dest in (("POSITION", pos), ("NORMAL", nrm))}
        for t, target in enumerate(targets):
            for name, dest in (("POSITION", pos), ("NORMAL", nrm)):
                index = target.get(name) if isinstance(target, dict) else getattr(target, name, None)
                if index is None or dest is None or done[name]:
                    continue
                a = self.accessor(index, f"{label} target {t} {name}", copy=False)  # copied into dest below
                if a.shape != (v, 3):
                    raise FormatError(f"{label} target {t} {name} has shape {a.shape} for {v} vertices", self.path)
                dest[t] = a
        names = (mesh.extras or {}).get("targetNames") if isinstance(mesh.extras, dict) else None
        out.set_morph_targets(pos, nrm, [str(n) for n in names] if isinstance(names, list) and len(names) == len(targets)
                              else None)
        if mesh.weights:
            out.extras["default_weights"] = np.asarray(mesh.weights, np.float64)

    def meshes(self) -> None:
        for m, mesh in enumerate(self.gltf.meshes or []):
            self.prim_meshes[m] = []
            for p, prim in enumerate(mesh.primitives or []):
                out = self.primitive(m, p, prim, mesh)
                if out is not None:
                    self.prim_meshes[m].append(len(self.scene.meshes))
                    self.scene.meshes.append(out)

    # -- nodes, skins ---------------------------------------------------------------------------

    def nodes(self, compiled: bool | None = None) -> None:
        """The Scene's nodes, their meshes attached.  ``compiled``: None first asks ``_native.gltf_nodes`` (the
        parents, ``plain_nodes`` and the nodes naming a mesh, in one C call) when ``COMPILED``; False only the
        Python path (which also reads whatever the C call declines)."""
        raw = self.raw_nodes()
        self.check_primitive_nodes(raw)
        if (COMPILED if compiled is None else compiled) and raw is not None:
            made = NATIVE.gltf_nodes(raw, _rows, NODES_MADE, QUAT_TOL / 2)
            if made is not None:
                self.scene.nodes.extend(made[0])
                for i in made[1]:
                    self.attach_mesh(i, JsonObject(raw[i]))  # (what gltf.nodes[i] wraps)
                return
        gnodes = self.gltf.nodes or []
        parents = [-1] * len(gnodes)  # (a list: item reads and writes cost a tenth of an int64 array's)
        for i, gn in enumerate(gnodes):
            items = getattr(gn, "_items", None)
            kids = items.get("children") if isinstance(items, dict) else None
            if not (type(kids) is list and all(type(c) is int for c in kids)):
                kids = gn.children  # as JsonObject wraps it (a plain list of ints is the same)
            for c in kids or []:
                if not isinstance(c, int) or not 0 <= c < len(gnodes) or parents[c] >= 0 or c == i:
                    raise FormatError(f"node {i} has an invalid or second-parent child {c!r}", self.path)
                parents[c] = i
        made = self.plain_nodes(gnodes, parents)
        if made is None:
            made = [self.node(i, gn, parents[i]) for i, gn in enumerate(gnodes)]
        self.scene.nodes.extend(made)
        for i, gn in enumerate(gnodes):
            items = getattr(gn, "_items", None)
            if not (type(items) is dict and items.get("mesh") is None):  # else attach_mesh returns at once
                self.attach_mesh(i, gn)

    def check_primitive_nodes(self, raw: list[Any] | None) -> None:
        """FormatError, before any node is made, when the nodes naming meshes of several primitives need more
        child nodes for them than ``PRIMITIVE_NODES_BASE`` + ``PRIMITIVE_NODES_FACTOR`` x the file's nodes and
        primitives: n nodes on a mesh of n primitives made n^2 nodes of a file of size n."""
        extra = 0
        for it in raw or []:
            mesh = it.get("mesh") if isinstance(it, dict) else None
            extra += max(len(self.prim_meshes.get(mesh, ())) - 1, 0) if type(mesh) is int else 0
        allowed = PRIMITIVE_NODES_BASE + PRIMITIVE_NODES_FACTOR * (len(raw or []) + len(self.scene.meshes))
        if extra > allowed:
            raise FormatError(f"the nodes on meshes of several primitives need {extra} nodes for them, more than "
                              f"{allowed} ({PRIMITIVE_NODES_FACTOR} x the file's nodes and primitives plus "
                              f"{PRIMITIVE_NODES_BASE}); refused", self.path)

    def raw_nodes(self) -> list[Any] | None:
        """The document's ``nodes`` as parsed (a list, JSON objects unwrapped), None where it is not a list."""
        items = getattr(self.gltf, "_items", None)
        raw = items.get("nodes") if isinstance(items, dict) else None
        return raw if type(raw) is list else None

    def plain_nodes(self, gnodes: list[Any], parents: list[int]) -> list[Node] | None:
        """The nodes ``node`` makes of ``gnodes``, all at once, when every one is plain; else None (then ``node``
        reads them one by one, with its errors in its order).

        Plain: a JSON object with no matrix, a string name or none, translation / rotation / scale each absent
        or a list of that many items that NumPy reads as numbers (as ``node`` reads them).  The transforms
        become three blocks (one NumPy conversion each, the nodes' arrays are their rows); the rotations not
        plainly of unit length (all nodes in one test) go through ``unit_scale`` in node order, as ``node``
        sends them, so its warnings and errors are the same.
        """
        raw = [getattr(gn, "_items", None) for gn in gnodes]
        if not all(type(it) is dict and it.get("matrix") is None for it in raw):
            return None
        items: list[dict[str, Any]] = raw  # type: ignore[assignment]  # every one a dict (checked above)
        names = [it.get("name") for it in items]
        if not all(type(name) is str or name is None for name in names):
            return None
        n = len(items)
        blocks = []
        for attr, default in _TRS_DEFAULTS:
            values = [it.get(attr) for it in items]
            given = [i for i, value in enumerate(values) if value is not None]
            block = np.empty((n, default.shape[0]))
            block[:] = default
            if given:
                rows = [values[i] for i in given]
                if not all(type(row) is list and len(row) == default.shape[0] for row in rows):
                    return None
                try:  # the numbers ``node``'s np.asarray(value, np.float64) makes of each row
                    block[given] = np.array(rows, np.float64)
                except (TypeError, ValueError, OverflowError):  # ``node`` names the node in its turn
                    return None
            blocks.append(block)
        rotations = blocks[1]
        c = rotations.T
        lengths = np.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3])
        for i in np.flatnonzero(~(np.abs(lengths - 1.0) <= QUAT_TOL / 2)).tolist():  # else plainly unit
            scale = unit_scale(rotations[i], f"node {i}", self.path, self.warn)
            if scale is not None:
                rotations[i] = rotations[i] * scale
        extras = [it.get("extras") for it in items]  # extras are not wrapped
        return Node.from_blocks([name or "" for name in names], parents, blocks[0], rotations, blocks[2],
                                [dict(x) if isinstance(x, dict) and x else {} for x in extras])

    def node(self, i: int, gn: Any, parent: int) -> Node:
        items = getattr(gn, "_items", None)
        name = items.get("name") if isinstance(items, dict) else None
        if not (type(name) is str or (name is None and isinstance(items, dict))):
            name = gn.name  # as JsonObject wraps it (a string or None is the same)
        node = Node(name=name or "", parent=parent)
        if (items.get("matrix") if isinstance(items, dict) else gn.matrix) is not None:
            m = np.asarray(gn.matrix, np.float64)
            if m.shape != (16,):
                raise FormatError(f"node {i} matrix has {m.size} numbers", self.path)
            node.translation, node.rotation, node.scale = decompose(m.reshape(4, 4).T)
        else:
            for attr, size in (("translation", 3), ("rotation", 4), ("scale", 3)):
                value = items.get(attr) if isinstance(items, dict) else None
                if not (type(value) is list and all(type(v) is float or type(v) is int for v in value)):
                    value = getattr(gn, attr)  # the JSON as JsonObject gives it (a plain list of numbers is the same)
                if value is not None:
                    if len(value) != size:
                        raise FormatError(f"node {i} {attr} has {len(value)} numbers", self.path)
                    setattr(node, attr, np.asarray(value, np.float64))
        x, y, z, w = node.rotation.tolist()
        if not abs(math.sqrt(x * x + y * y + z * z + w * w) - 1.0) <= QUAT_TOL / 2:  # else plainly unit: no NumPy
            scale = unit_scale(node.rotation, f"node {i}", self.path, self.warn)
            if scale is not None:
                node.rotation = node.rotation * scale
        extras = items.get("extras") if isinstance(items, dict) else gn.extras  # extras are not wrapped
        if isinstance(extras, dict) and extras:
            node.extras = dict(extras)
        return node

    def attach_mesh(self, i: int, gn: Any) -> None:
        items = getattr(gn, "_items", None)
        mesh, skin = (items.get("mesh"), items.get("skin")) if isinstance(items, dict) else (gn.mesh, gn.skin)
        if mesh is None:
            return
        if not isinstance(mesh, int) or mesh not in self.prim_meshes:
            raise FormatError(f"node {i} names mesh {gn.mesh!r} of {len(self.prim_meshes)}", self.path)
        if skin is not None and (not isinstance(skin, int) or not 0 <= skin < len(self.gltf.skins or [])):
            raise FormatError(f"node {i} names skin {gn.skin!r}", self.path)
        prims = self.prim_meshes[mesh]
        if len(prims) > 1:
            self.charge((len(prims) - 1) * NODE_BYTES, f"node {i} (mesh {mesh}: a node for each of its {len(prims)} primitives)")
        node = self.scene.nodes[i]
        for k, sm in enumerate(prims):
            target = node
            if k:
                target = Node(name=f"{node.name}_primitive{k}", parent=i)
                self.scene.nodes.append(target)
                self.extra_nodes.setdefault(i, []).append(len(self.scene.nodes) - 1)
            target.mesh, target.skin = sm, skin

    def skins(self) -> None:
        listed = self.raw_nodes()
        n = len(listed) if listed is not None else len(self.gltf.nodes or [])  # (the list, without wrapping its nodes)
        for s, gs in enumerate(self.gltf.skins or []):
            joints = list(gs.joints or [])
            if not all(isinstance(j, int) and 0 <= j < n for j in joints):
                raise FormatError(f"skin {s} names a joint outside the {n} nodes", self.path)
            if gs.inverseBindMatrices is None:
                ibm = np.broadcast_to(np.eye(4, dtype=np.float32), (len(joints), 4, 4))
            else:
                raw = self.accessor(gs.inverseBindMatrices, f"skin {s} inverseBindMatrices")
                if raw.shape != (len(joints), 16):
                    raise FormatError(f"skin {s} has {raw.shape[0]} inverse bind matrices for {len(joints)} joints",
                                      self.path)
                ibm = np.transpose(raw.reshape(-1, 4, 4), (0, 2, 1))
            skeleton = gs.skeleton if isinstance(gs.skeleton, int) and 0 <= gs.skeleton < n else None
            self.scene.skins.append(Skin(joints=np.asarray(joints, np.int64), inverse_bind=ibm, name=gs.name or "",
                                         skeleton=skeleton))

    # -- animations, materials ------------------------------------------------------------------

    def animation(self, a: int, ga: Any) -> Animation:
        """Animation ``a``: ``plain_animation`` when it applies, else every channel read and checked in turn."""
        fast = self.plain_animation(a, ga)
        return fast if fast is not None else self.checked_animation(a, ga)

    def plain_animation(self, a: int, ga: Any, compiled: bool | None = None) -> Animation | None:
        """Animation ``a`` when every channel is plain, else None (``checked_animation`` then reads it).

        Plain: each channel targets a node in range with a TRS path (or weights, read as
        ``read_sampler`` reads them), through a sampler in range whose input is a plain float32
        scalar accessor and whose output a plain float32 accessor of the path's width
        (``read_plain``), the keys strictly increasing and the rotations unit quaternions.  The
        accessors are read together (``read_plain_many``: the TRS outputs in one block, the inputs
        in another, each input once, samplers with one input sharing its times array), and the
        key-time and quaternion checks run once over all the samplers, not once per sampler (a
        file of many short tracks spends its time in the per-call costs); the numbers are the ones
        ``checked_animation`` gives, and anything it would reject, warn about or fix goes to it,
        so its errors and warnings are unchanged.

        ``compiled``: None first asks ``_native.gltf_key_tracks`` (all of this for STEP / LINEAR TRS tracks, the
        samplers and channels ``key_tracks`` makes, in one C call) when ``COMPILED``; False only this Python
        reference (which also decides whatever the C call declines).
        """
        items = getattr(ga, "_items", None)
        if not isinstance(items, dict) or self.tables is None:
            return None
        channels, samplers = items.get("channels") or [], items.get("samplers")
        if not isinstance(channels, list) or not isinstance(samplers, list):
            return None
        if COMPILED if compiled is None else compiled:
            made = NATIVE.gltf_key_tracks(channels, samplers, len(self.scene.nodes), *self.tables, self.buffers,
                                          *UNIT_BOUNDS, _block, PATHS, _MODES, SAMPLERS_STORED, CHANNELS_MADE,
                                          self.allowed - self.made)
            if made is not None:
                anim = Animation(name=ga.name or f"animation_{a}")
                anim.samplers, anim.channels, finite, cost = made
                self.made += cost
                if finite:  # what validate's checks of its samplers would find: nothing (see ``load``)
                    self.proven.append(anim)
                return anim
        accessors = self.tables[0]
        tracks = plain_tracks(channels, samplers, len(self.scene.nodes))
        if tracks is None:
            return None
        # what the animation's arrays come to (its float64 key times, once per input, and each track's values):
        # past what is left of ``allowed``, checked_animation reads it and names the channel refused
        left = self.allowed - self.made
        inputs = list(dict.fromkeys(track[3] for track in tracks))
        raw_times = self.plain_many(inputs, left)
        if raw_times is None or any(accessors[ti].get("type") != "SCALAR" or raw.dtype != np.float32
                                    for ti, raw in zip(inputs, raw_times, strict=True)):
            return None
        seen = {ti: raw.reshape(-1).astype(np.float64) for ti, raw in zip(inputs, raw_times, strict=True)}
        cost = sum(t.nbytes for t in seen.values())
        outputs = self.plain_many([track[4] for track in tracks if track[1] != "weights"], left - cost)
        if outputs is None:
            return None
        cost += sum(out.nbytes for out in outputs)
        anim = Animation(name=ga.name or f"animation_{a}")
        if all(path != "weights" and mode != "CUBICSPLINE" for _, path, mode, _, _ in tracks):
            if cost > left:
                return None
            made_anim = self.key_tracks(anim, tracks, [seen[track[3]] for track in tracks], outputs)
            self.made += cost if made_anim is not None else 0
            return made_anim
        made, bound = anim.samplers, anim.channels
        rotations: list[np.ndarray] = []
        trs = iter(outputs)
        for node, path, mode, ti, oi in tracks:
            times = seen[ti]
            if path == "weights":
                output = read_plain(self.tables, self.buffers, oi, copy=False)  # read_sampler copies what it keeps
                if output is None:
                    return None
                try:
                    smp = read_sampler(times, output, mode, path)
                except ValueError:
                    return None
                cost += self.track_cost(smp, node, path) - smp.times.nbytes  # (its times are seen's, counted)
                if cost > left:
                    return None
                self.add_track(anim, smp, node, path)
                continue
            output = next(trs)
            per_key = 3 if mode == "CUBICSPLINE" else 1
            if output.dtype != np.float32 or output.shape != (times.shape[0] * per_key, PATH_WIDTH[path]):
                return None
            if per_key == 1:  # what Sampler(times, output, mode) keeps of them: the arrays themselves
                smp = Sampler.stored(times, output, mode)
            else:
                rows = output.reshape(times.shape[0], 3, -1)
                cost += output.nbytes  # the three copies
                if cost > left:
                    return None
                smp = Sampler(times, rows[:, 1].copy(), mode, rows[:, 0].copy(), rows[:, 2].copy())
            if path == "rotation":
                rotations.append(smp.values)
            made.append(smp)
            bound.append(Channel(len(made) - 1, node, path))
        if cost > left or not strictly_increasing(list(seen.values())) or (rotations and not surely_unit(rotations)):
            return None
        self.made += cost
        return anim

    @staticmethod
    def key_tracks(anim: Animation, tracks: list[Track], times: list[np.ndarray],
                   outputs: list[np.ndarray]) -> Animation | None:
        """``anim`` with the STEP / LINEAR TRS ``tracks`` (their key times and outputs), each a sampler and
        a channel, as ``plain_animation``'s loop makes them, in a few list passes; None where it would."""
        if not all(out.dtype == _F32 and out.shape == (t.shape[0], PATH_WIDTH[track[1]])
                   for out, t, track in zip(outputs, times, tracks, strict=True)):
            return None
        # what Sampler(times, output, mode) keeps of them: the arrays themselves
        anim.samplers = Sampler.stored_many(times, outputs, [track[2] for track in tracks])
        anim.channels = Channel.many(list(range(len(tracks))), [track[0] for track in tracks],
                                     [track[1] for track in tracks])
        rotations = [out for out, track in zip(outputs, tracks, strict=True) if track[1] == "rotation"]
        if not strictly_increasing(list({id(t): t for t in times}.values())) or (rotations and not surely_unit(rotations)):
            return None
        return anim

    def plain_many(self, indices: list[int], limit: int) -> list[np.ndarray] | None:
        """``read_plain`` of each accessor of ``indices`` (together: ``read_plain_many``), None when one is not plain
        or, read together, they pass ``limit`` bytes."""
        arrays = read_plain_many(self.tables, self.buffers, indices, limit=limit) if len(indices) > 2 else None  # few: one by one
        if arrays is None:
            arrays, size = [], 0
            for i in indices:
                one = read_plain(self.tables, self.buffers, i)
                if one is None or (size := size + one.nbytes) > limit:
                    return None
                arrays.append(one)
        return arrays

    def track_cost(self, smp: Sampler, node: int, path: ChannelPath) -> int:
        """The bytes ``charge`` counts for ``smp`` and the channels ``add_track`` makes of it."""
        arrays = (smp.times, smp.values, smp.in_tangents, smp.out_tangents, smp.frames)
        extra = len(self.extra_nodes.get(node, [])) if path == "weights" else 0
        return sum(x.nbytes for x in arrays if x is not None) + extra * CHANNEL_BYTES

    def add_track(self, anim: Animation, smp: Sampler, node: int, path: ChannelPath) -> None:
        """Append ``smp`` and its channel to ``node``; a weights channel goes to the nodes that carry the
        node's extra primitives too (``extra_nodes``), all through the one sampler."""
        anim.samplers.append(smp)
        for target in [node] + (self.extra_nodes.get(node, []) if path == "weights" else []):
            anim.channels.append(Channel(len(anim.samplers) - 1, target, path))

    def checked_animation(self, a: int, ga: Any) -> Animation:
        anim = Animation(name=ga.name or f"animation_{a}")
        n = len(self.scene.nodes)
        for c, ch in enumerate(ga.channels or []):
            target = ch.target
            if target is None or target.node is None or target.path not in PATHS:
                continue  # animation pointers and unknown paths are not ours
            if not isinstance(target.node, int) or not 0 <= target.node < n:
                raise FormatError(f"animation {a} channel {c} targets node {target.node!r}", self.path)
            gs = ga.samplers[ch.sampler] if isinstance(ch.sampler, int) and 0 <= ch.sampler < len(ga.samplers) else None
            if gs is None:
                raise FormatError(f"animation {a} channel {c} names sampler {ch.sampler!r}", self.path)
            times = self.accessor(gs.input, f"animation {a} sampler {ch.sampler} input").reshape(-1)
            output = self.accessor(gs.output, f"animation {a} sampler {ch.sampler} output")
            mode = gs.interpolation or "LINEAR"
            if mode not in ("STEP", "LINEAR", "CUBICSPLINE"):
                raise FormatError(f"animation {a} sampler {ch.sampler} has interpolation {mode!r}", self.path)
            seconds = times.astype(np.float64)
            if seconds.shape[0] > 1 and (seconds[1:] - seconds[:-1] <= 0).any():  # np.diff's rule, without its cost
                raise FormatError(f"animation {a} sampler {ch.sampler} times are not strictly increasing", self.path)
            try:
                smp = read_sampler(times, output, mode, target.path)
            except ValueError as exc:
                raise FormatError(f"animation {a} sampler {ch.sampler}: {exc}", self.path) from None
            label = f"animation {a} sampler {ch.sampler}"
            self.charge(self.track_cost(smp, target.node, target.path), f"animation {a} channel {c}")
            scale = unit_scale(smp.values, label, self.path, self.warn) if target.path == "rotation" else None
            if scale is not None:  # tangents scale with their key, so the curve keeps its shape
                for attr in ("values", "in_tangents", "out_tangents"):
                    if getattr(smp, attr) is not None:
                        setattr(smp, attr, (getattr(smp, attr) * scale).astype(np.float32))
            self.add_track(anim, smp, target.node, target.path)
        return anim

    def image(self, index: int) -> tuple[str, Path | None, bytes | None, str]:
        """(name, file inside the folder or None, embedded bytes or None, MIME type) of image ``index``."""
        images = self.gltf.images or []
        if not 0 <= index < len(images):
            raise FormatError(f"texture names image {index} of {len(images)}", self.path)
        if index in self.embedded:  # every material naming it shares one bytes object: not a copy per use
            return self.embedded[index]
        img = images[index]
        if img.uri:
            if img.uri.startswith("data:"):
                data, mime = data_uri(img.uri, self.path, f"image {index}")
                self.embedded[index] = img.name or f"image_{index}", None, data, mime
                return self.embedded[index]
            name = unquote(img.uri)
            try:
                target = resolve_uri(self.folder, img.uri, self.path, f"image {index}")
            except FormatError:
                self.warn(f"image {index} uri {img.uri!r} points outside the file's folder; not read")
                return name, None, None, ""
            return name, (target if target.is_file() else None), None, img.mimeType or ""
        if img.bufferView is not None:
            from animkit.io.gltf.accessors import view_bytes

            stored = self.images.get(img.bufferView) if type(img.bufferView) is int else None
            if stored is None:  # (images of one bufferView share its bytes, which cannot change: one copy)
                stored = self.images[img.bufferView] = bytes(view_bytes(self.gltf, self.buffers, img.bufferView, self.path)[0])
            self.embedded[index] = img.name or f"image_{index}", None, stored, img.mimeType or "image/png"
            return self.embedded[index]
        return img.name or f"image_{index}", None, None, ""

    def fold_holders(self) -> None:
        """Undo the writer's glTF-only nodes: move meshes written on ``extras.animkit.mesh_of_node``
        holder nodes back to their own node, and drop ``extras.animkit.synthetic_root`` nodes."""
        nodes, remove = self.scene.nodes, []
        marks = {h: mark for h, node in enumerate(nodes)
                 if node.extras and isinstance(node.extras, dict) and isinstance(mark := node.extras.get("animkit"), dict)}
        if not marks:  # nothing of the writer's: the loops below would find nothing (nodes in order, as they go)
            return
        has_children = {n.parent for n in nodes}
        for h, mark in marks.items():
            node, target = nodes[h], mark.get("mesh_of_node")
            if (isinstance(target, int) and 0 <= target < len(nodes) and target != h and node.parent < 0
                    and h not in has_children and node.mesh is not None and nodes[target].mesh is None):
                nodes[target].mesh, nodes[target].skin = node.mesh, node.skin
                remove.append((h, target))
        moved = {h for h, _ in remove}
        children: dict[int, list[Node]] = {}
        for node in nodes:
            children.setdefault(node.parent, []).append(node)
        for h, mark in marks.items():
            node = nodes[h]
            if mark.get("synthetic_root") is True and node.parent < 0 \
                    and node.mesh is None and h not in moved and _identity(node):
                for child in children.get(h, []):
                    child.parent = -1
                remove.append((h, -1))
        if remove:
            _remove_nodes(self.scene, dict(remove))


def _remove_nodes(scene: Scene, redirect: dict[int, int]) -> None:
    """Delete nodes ``redirect`` keys (leaves), pointing their channels at the values."""
    keep = [i for i in range(len(scene.nodes)) if i not in redirect]
    new = np.full(len(scene.nodes), -1, np.int64)
    new[keep] = np.arange(len(keep))
    for old, tgt in redirect.items():
        new[old] = new[tgt] if tgt >= 0 else -1
    scene.nodes = [scene.nodes[i] for i in keep]
    moved = new.tolist()  # the same ints as int(new[i]), without a NumPy scalar per node
    for node in scene.nodes:
        node.parent = moved[node.parent] if node.parent >= 0 else -1
    for anim in scene.animations:
        for ch in anim.channels:  # (a channel's node is a node's index: in range)
            ch.node = moved[ch.node]
    for skin in scene.skins:
        skin.joints = new[skin.joints]
        skin.skeleton = None if skin.skeleton is None or new[skin.skeleton] < 0 else int(new[skin.skeleton])


def _identity(node: Node) -> bool:
    """np.allclose of translation to 0, scale to 1 and |w| to 1 (its tolerances), on plain floats (it costs 100x)."""
    close = 1e-8 + 1e-5  # allclose: |a - b| <= atol + rtol * |b|, b = 1
    return (all(abs(v) <= 1e-8 for v in node.translation.tolist()) and all(abs(v - 1.0) <= close for v in node.scale.tolist())
            and abs(abs(float(node.rotation[3])) - 1.0) <= close)


def _block(data: bytearray, width: int) -> np.ndarray:
    """The array ``_native.gltf_key_tracks`` cuts its views from: float64 key times (``width`` 0), else (R, width)
    float32 rows."""
    return np.frombuffer(data, np.float64) if width == 0 else np.frombuffer(data, np.float32).reshape(-1, width)


_VERTEX_DTYPES = (_F32, np.dtype(np.uint32), np.dtype(np.uint16))


def _vertex_rows(count: int, kind: int, width: int) -> np.ndarray:
    """A new (count, width) array that ``_native.gltf_primitive`` fills (a mesh array owning its memory, as a copy
    does): ``kind`` 0 float32 (vertex attributes), 1 uint32 (triangles), 2 uint16 (joints)."""
    return np.empty((count, width), _VERTEX_DTYPES[kind])


def _rows(data: bytearray, width: int) -> np.ndarray:
    """The (N, width) float64 block ``_native.gltf_nodes`` gives each node a row of."""
    return np.frombuffer(data, np.float64).reshape(-1, width)


def _f32(a: np.ndarray | None, width: int) -> np.ndarray | None:
    """The first ``width`` columns (a VEC3 TEXCOORD keeps two: its rows are still vertices)."""
    return None if a is None else np.ascontiguousarray(a[:, :width], np.float32)


def read_document(data: bytes, path: Path) -> Scene:
    """Scene of the glTF / GLB bytes ``data`` of the file ``path`` (its folder holds .bin and images)."""
    return read(data, path).scene


def read(data: bytes, path: Path) -> Reader:
    """The read of ``read_document`` (its ``scene``, and what it proved: ``proven``)."""
    if data[:4] == GLB_MAGIC:
        text, glb_bin = split_glb(data, path)
    else:
        text, glb_bin = data, None
    gltf = parse_document(text, path, 20 if data[:4] == GLB_MAGIC else None)  # a GLB's JSON chunk starts at byte 20
    buffers = load_buffers(gltf, path.parent, glb_bin, path)
    files = sum(len(b) for b, buf in zip(buffers, gltf.buffers or [], strict=True)
                if buf.uri and not buf.uri.startswith("data:"))  # (load_buffers read each uri: a str)
    r = Reader(gltf, buffers, path.parent, path, len(data) + files)  # the file's bytes and its buffer files'
    r.meshes()
    r.nodes()
    r.skins()
    r.scene.animations = [r.animation(a, ga) for a, ga in enumerate(gltf.animations or [])]
    r.scene.materials = [read_material(gltf, m, path.parent, r.image) for m in range(len(gltf.materials or []))]
    for mesh in r.scene.meshes:
        if mesh.material is not None and not 0 <= mesh.material < len(r.scene.materials):
            raise FormatError(f"mesh {mesh.name!r} names material {mesh.material}", path)
    r.fold_holders()
    check_skin_joints(r.scene, path, r.warn)
    check_weights_channels(r.scene, path, r.warn)
    scenes = gltf.scenes or []
    r.scene.name = (scenes[0].name or "") if scenes else path.stem
    r.scene.source = GLTFReport(file=str(path), generator=gltf.asset.generator or "", version=gltf.asset.version)
    parents = r.scene.parents
    if np.any(parents >= np.arange(parents.shape[0])):  # keep the file's order when it already fits
        try:
            sort_nodes(r.scene)
        except ValidationError as exc:
            raise FormatError(f"bad node hierarchy: {exc}", path) from None
    return r


def load(path: str | os.PathLike[str], **options: Any) -> Scene:
    """Read a .gltf or .glb file into a Scene (no options yet)."""
    p = as_path(path)
    try:
        data = p.read_bytes()
    except IsADirectoryError:
        raise FormatError("is a folder, not a glTF file", p) from None
    if not data:
        raise FormatError("the file is empty", p, offset=0)
    try:
        reader = read(data, p)
        scene = reader.scene
    except (FormatError, UnsupportedFeatureError):
        raise
    except (TypeError, ValueError, AttributeError, KeyError, IndexError, OverflowError) as exc:
        # JSON fields of the wrong type (a string where a list of numbers belongs ...)
        raise FormatError(f"malformed glTF structure ({type(exc).__name__}: {exc})", p) from None
    from animkit.scene.validate import validate

    # indices, weights and channels the file got wrong (fuzz); the animations gltf_key_tracks made, every key
    # finite, strictly increasing and of the path's width, rotations plainly unit, STEP / LINEAR, channels naming
    # their own sampler (only their nodes changed since, by fold_holders and sort_nodes): ``proven``
    findings = validate(scene, raise_errors=False, proven=reader.proven)
    if findings:
        more = f" (and {len(findings) - 1} more)" if len(findings) > 1 else ""
        raise FormatError(f"the file's data breaks scene invariants: {findings[0]}{more}", p)
    return scene
