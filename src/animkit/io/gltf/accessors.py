"""glTF 2.0 accessors: packing NumPy arrays into one binary buffer, and reading them back.

Writing: ``BufferBuilder`` appends arrays to one byte buffer (4-byte aligned,
as the spec requires for every accessor offset) and adds the matching
``bufferView`` / ``accessor`` objects to a ``pygltflib.GLTF2``.

Reading: ``read_accessor`` turns an accessor into a ``(count, width)`` NumPy
array.  Every offset, stride and count is checked against the buffer before
anything is allocated; a bad index or range raises ``FormatError``.  Supports
strided views, normalized integers (dequantised to float, glTF's formulas)
and sparse accessors.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit._env import native_disabled
from animkit.errors import FormatError, SourcePath

try:
    from animkit import _native as _built
except ImportError:  # not built: the Python reference runs
    _built = None
NATIVE: Any = _built  # the compiled module (a C extension: no type information), or None
"""animkit._native for the reader's modules (its glTF kernels: gltf_runs, gltf_gather, gltf_tracks, one_hot_rows), or
None."""
COMPILED = NATIVE is not None and not native_disabled() and hasattr(NATIVE, "gltf_runs")
"""Whether ``plain_runs`` asks ``_native.gltf_runs`` first (built, and ANIMKIT_NO_NATIVE unset at import)."""

# componentType -> little-endian dtype
COMPONENT_DTYPES: dict[int, np.dtype] = {
    5120: np.dtype("<i1"),
    5121: np.dtype("<u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
DTYPE_COMPONENTS = {dt: ct for ct, dt in COMPONENT_DTYPES.items()}
TYPE_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
WIDTH_TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963


def _align(n: int, to: int = 4) -> int:
    return (n + to - 1) // to * to


class BufferBuilder:
    """Accumulates the binary chunk of a glTF file and its bufferViews / accessors."""

    def __init__(self, gltf: Any) -> None:
        self.gltf = gltf
        self.chunks: list[bytes] = []
        self.size = 0

    def add_bytes(self, data: bytes, target: int | None = None, stride: int | None = None) -> int:
        """Append raw bytes (4-byte aligned) as a new bufferView; returns its index."""
        import pygltflib

        pad = _align(self.size) - self.size
        if pad:
            self.chunks.append(b"\0" * pad)
            self.size += pad
        view = pygltflib.BufferView(buffer=0, byteOffset=self.size, byteLength=len(data), target=target,
                                    byteStride=stride)
        self.chunks.append(bytes(data))
        self.size += len(data)
        self.gltf.bufferViews.append(view)
        return len(self.gltf.bufferViews) - 1

    def add_accessor(
        self,
        array: np.ndarray,
        target: int | None = None,
        min_max: bool = False,
        normalized: bool = False,
        accessor_type: str | None = None,
    ) -> int:
        """Append ``array`` (count, width) as an accessor; returns its index.

        The dtype must be one of glTF's component types (float32, uint8/16/32,
        int8/16).  ``min_max`` writes the per-component bounds (required for
        POSITION and animation inputs).
        """
        import pygltflib

        arr = np.ascontiguousarray(array)
        if arr.ndim == 1:
            arr = arr[:, None]
        count, width = arr.shape[0], int(np.prod(arr.shape[1:]))
        arr = arr.reshape(count, width)
        dt = arr.dtype.newbyteorder("<")
        if dt not in DTYPE_COMPONENTS:
            raise ValueError(f"add_accessor: {arr.dtype} is not a glTF component type")
        stride = None
        if target == ARRAY_BUFFER and (width * dt.itemsize) % 4:
            # vertex attributes need 4-byte aligned elements: pad each row
            row = _align(width * dt.itemsize)
            padded = np.zeros((count, row), np.uint8)
            padded[:, :width * dt.itemsize] = arr.astype(dt).view(np.uint8).reshape(count, -1)
            view = self.add_bytes(padded.tobytes(), target, stride=row)
        else:
            view = self.add_bytes(arr.astype(dt, copy=False).tobytes(), target, stride)
        acc = pygltflib.Accessor(bufferView=view, byteOffset=0, componentType=DTYPE_COMPONENTS[dt], count=count,
                                 type=accessor_type or WIDTH_TYPE[width], normalized=normalized or None)
        if min_max and count:
            acc.min = [_num(v) for v in arr.min(axis=0)]
            acc.max = [_num(v) for v in arr.max(axis=0)]
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def blob(self) -> bytes:
        """The whole buffer, padded to a multiple of 4 bytes."""
        data = b"".join(self.chunks)
        return data + b"\0" * (_align(len(data)) - len(data))


def _num(v: Any) -> float | int:
    return int(v) if np.issubdtype(type(v), np.integer) else float(v)


# -- reading ------------------------------------------------------------------------------------


def _item(items: list[Any] | None, index: Any, what: str, path: SourcePath) -> Any:
    if not isinstance(index, int) or isinstance(index, bool) or items is None or not 0 <= index < len(items):
        n = 0 if items is None else len(items)
        raise FormatError(f"{what} index {index!r} is out of range (the file has {n})", path)
    return items[index]


def _int_field(value: Any, what: str, path: SourcePath, default: int | None = None) -> int:
    if value is None and default is not None:
        return default
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise FormatError(f"{what} must be a non-negative integer, got {value!r}", path)
    return value


def view_bytes(gltf: Any, buffers: list[bytes], view_index: int, path: SourcePath) -> tuple[memoryview, int | None]:
    view = _item(gltf.bufferViews, view_index, "bufferView", path)
    data = buffers[_int_field(view.buffer, "bufferView.buffer", path)] if isinstance(view.buffer, int) and \
        0 <= view.buffer < len(buffers) else None
    if data is None:
        raise FormatError(f"bufferView {view_index} names buffer {view.buffer!r} of {len(buffers)}", path)
    start = _int_field(view.byteOffset, f"bufferView {view_index} byteOffset", path, default=0)
    length = _int_field(view.byteLength, f"bufferView {view_index} byteLength", path)
    if start + length > len(data):
        raise FormatError(f"bufferView {view_index} ({length} bytes at {start}) runs past the end of its "
                          f"buffer ({len(data)} bytes)", path)
    stride = view.byteStride
    if stride is not None:
        stride = _int_field(stride, f"bufferView {view_index} byteStride", path)
    return memoryview(data)[start:start + length], stride


def _strided(data: memoryview, offset: int, count: int, dtype: np.dtype, width: int, stride: int | None,
             what: str, path: SourcePath, copy: bool = True) -> np.ndarray:
    """(count, width) array of ``dtype`` read from ``data`` with bounds checks.

    ``copy=False``: tightly packed elements come back as a read-only view of ``data``.
    """
    elem = dtype.itemsize * width
    stride = elem if not stride else stride
    if stride < elem:
        raise FormatError(f"{what}: byteStride {stride} is smaller than an element ({elem} bytes)", path)
    if count == 0:
        return np.zeros((0, width), dtype)
    need = offset + stride * (count - 1) + elem
    if offset < 0 or need > len(data):
        raise FormatError(f"{what}: {count} elements of {elem} bytes (stride {stride}) at {offset} need {need} "
                          f"bytes, but the bufferView has {len(data)}", path)
    if offset % dtype.itemsize or stride % dtype.itemsize:
        raw = np.frombuffer(data, np.uint8, count=need - offset, offset=offset)
        rows = np.lib.stride_tricks.as_strided(raw, (count, elem), (stride, 1))
        return np.ascontiguousarray(rows).view(dtype).reshape(count, width)
    flat = np.frombuffer(data, dtype, count=(need - offset) // dtype.itemsize, offset=offset)
    if stride == elem:  # tightly packed: a reshape, and one contiguous copy (or none)
        rows = flat.reshape(count, width)
        return rows.copy() if copy else rows
    return np.lib.stride_tricks.as_strided(flat, (count, width), (stride, dtype.itemsize)).copy()


def dequantize(values: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """glTF's normalized-integer to float mapping (KHR_mesh_quantization formulas)."""
    v = values.astype(np.float32)
    if dtype == np.uint8:
        return v / 255.0
    if dtype == np.uint16:
        return v / 65535.0
    if dtype == np.int8:
        signed: np.ndarray = np.maximum(v / 127.0, -1.0)
        return signed
    if dtype == np.int16:
        signed = np.maximum(v / 32767.0, -1.0)
        return signed
    return v


def read_accessor(gltf: Any, buffers: list[bytes], index: int, path: SourcePath = None, what: str = "accessor",
                  copy: bool = True) -> np.ndarray:
    """Accessor ``index`` as a (count, width) array (float32 when normalized).

    MAT4 accessors come back as (count, 16) in the file's column-major order.
    ``copy=False`` allows a read-only view of the buffer (for callers that copy
    the values into arrays of their own).
    """
    acc = _item(gltf.accessors, index, what, path)
    label = f"{what} {index}"
    dtype = COMPONENT_DTYPES.get(acc.componentType)
    width = TYPE_WIDTH.get(acc.type)
    if dtype is None or width is None:
        raise FormatError(f"{label} has componentType {acc.componentType!r} / type {acc.type!r}", path)
    count = _int_field(acc.count, f"{label} count", path)
    if acc.bufferView is None:
        limit = 16 * sum(len(b) for b in buffers) + (1 << 20)
        if count * width * dtype.itemsize > limit:
            raise FormatError(f"{label}: {count} zero-filled elements are more than the file could describe", path)
        out = np.zeros((count, width), dtype)
    else:
        data, stride = view_bytes(gltf, buffers, acc.bufferView, path)
        offset = _int_field(acc.byteOffset, f"{label} byteOffset", path, default=0)
        out = _strided(data, offset, count, dtype, width, stride, label, path, copy or acc.sparse is not None)
    if acc.sparse is not None:
        out = _apply_sparse(gltf, buffers, acc, out, dtype, width, label, path)
    if acc.normalized:
        return dequantize(out, dtype)
    return out


def _apply_sparse(gltf: Any, buffers: list[bytes], acc: Any, out: np.ndarray, dtype: np.dtype, width: int,
                  label: str, path: SourcePath) -> np.ndarray:
    sp = acc.sparse
    n = _int_field(sp.count, f"{label} sparse count", path)
    idx_dtype = COMPONENT_DTYPES.get(sp.indices.componentType)
    if idx_dtype is None or idx_dtype.kind != "u":
        raise FormatError(f"{label} sparse indices have componentType {sp.indices.componentType!r}", path)
    data, _ = view_bytes(gltf, buffers, sp.indices.bufferView, path)
    idx = _strided(data, _int_field(sp.indices.byteOffset, "sparse byteOffset", path, 0), n, idx_dtype, 1, None,
                   f"{label} sparse indices", path)[:, 0].astype(np.int64)
    data, _ = view_bytes(gltf, buffers, sp.values.bufferView, path)
    vals = _strided(data, _int_field(sp.values.byteOffset, "sparse byteOffset", path, 0), n, dtype, width, None,
                    f"{label} sparse values", path)
    if idx.size and (idx.max() >= out.shape[0]):
        raise FormatError(f"{label} sparse index {int(idx.max())} >= count {out.shape[0]}", path)
    out = np.array(out, copy=True)
    out[idx] = vals
    return out


def plain_vec3_block(tables: tuple[list[dict[str, Any]], list[dict[str, Any]]] | None, buffers: list[bytes],
                     indices: list[Any], count: int, out: np.ndarray) -> bool:
    """Copy accessors ``indices`` (one per row of ``out``, (T, count, 3) float32) in one step, if they are plain.

    Plain: float32 VEC3 of ``count`` elements, tightly packed, not sparse or
    normalized, in one buffer, at offsets a fixed step apart (how morph targets
    are written, animkit's writer included).  Returns False, copying nothing,
    for anything else: the caller then reads them one by one with
    ``read_accessor`` and its checks and errors.  Many targets cost one copy
    rather than a Python call each.  ``tables``: the document's accessors and
    bufferViews as plain JSON dicts (``raw_tables``; field access on them costs
    less than the copy), None when they are not available.
    """
    if tables is None or not indices or len(indices) != out.shape[0] or count == 0:
        return False
    runs = plain_runs(tables, buffers, indices)  # read_plain's checks of each (in C when compiled)
    if runs is None or any(c != 5126 or w != 3 or n != count or b != runs[0][0] for b, _, n, w, c in runs):
        return False
    buffer, offsets = runs[0][0], [run[1] for run in runs]
    step = offsets[1] - offsets[0] if len(offsets) > 1 else 12 * count
    if offsets[0] % 4 or step % 4 or step <= 0 or offsets != list(range(offsets[0], offsets[0] + step * len(offsets), step)):
        return False
    flat = np.frombuffer(buffers[buffer], np.float32, count=(offsets[-1] - offsets[0]) // 4 + 3 * count,
                         offset=offsets[0])
    out[...] = np.lib.stride_tricks.as_strided(flat, (len(offsets), count, 3), (step, 12, 4))
    return True


def raw_tables(gltf: Any) -> tuple[list[dict[str, Any]], list[dict[str, Any]]] | None:
    """(accessors, bufferViews) of a document read by the reader (JsonObjects) as their plain JSON dicts, else None.

    Taken from the parsed JSON under the wrapper (``_items``), without wrapping each entry first."""
    items = getattr(gltf, "_items", None)
    if not isinstance(items, dict):
        return None
    out: list[list[dict[str, Any]]] = []
    for key in ("accessors", "bufferViews"):
        raw = items.get(key) or []
        if not isinstance(raw, list) or not {*map(type, raw)} <= {dict}:  # every entry a dict (a C-level pass)
            return None
        out.append(raw)
    return out[0], out[1]


def plain_run(tables: tuple[list[dict[str, Any]], list[dict[str, Any]]] | None, buffers: list[bytes],
              index: Any) -> tuple[int, int, int, int, int] | None:
    """(buffer, first byte, count, width, componentType) of accessor ``index`` when it is plain, else None.

    Plain: a bufferView, tightly packed, aligned, not sparse or normalized,
    every field of the right type and in bounds.  Read from the raw JSON dicts
    of ``tables`` (``raw_tables``) with a few comparisons: a file of many small
    accessors (animation keys) spends most of its time in the checks otherwise.
    """
    if tables is None or not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(tables[0]):
        return None
    acc = tables[0][index]
    try:
        dtype, width = COMPONENT_DTYPES.get(acc.get("componentType", -1)), TYPE_WIDTH.get(acc.get("type", ""))
    except TypeError:  # a list or object there: read_accessor names it
        return None
    view_index, count, offset = acc.get("bufferView"), acc.get("count"), acc.get("byteOffset", 0)
    if (dtype is None or width is None or "sparse" in acc or acc.get("normalized") or type(view_index) is not int
            or type(count) is not int or type(offset) is not int or count <= 0 or offset < 0
            or not 0 <= view_index < len(tables[1])):
        return None
    view = tables[1][view_index]
    b, start, length, stride = view.get("buffer"), view.get("byteOffset", 0), view.get("byteLength"), view.get("byteStride")
    elem = dtype.itemsize * width
    if (type(b) is not int or type(start) is not int or type(length) is not int or not 0 <= b < len(buffers)
            or stride not in (None, elem) or start < 0 or offset + elem * count > length
            or start + length > len(buffers[b]) or (start + offset) % dtype.itemsize):
        return None
    return b, start + offset, count, width, DTYPE_COMPONENTS[dtype]  # (5126.0 and 5126 are one key: the int)


def read_plain(tables: tuple[list[dict[str, Any]], list[dict[str, Any]]] | None, buffers: list[bytes], index: Any,
               copy: bool = True, compiled: bool | None = None) -> np.ndarray | None:
    """Accessor ``index`` as ``read_accessor`` gives it, when it is plain (``plain_run``), else None (then call
    read_accessor).  ``compiled``: None asks ``_native.gltf_runs`` (plain_run's rules in C) first when ``COMPILED``,
    False only ``plain_run`` (which also decides whatever the C call declines)."""
    packed = NATIVE.gltf_runs(tables[0], tables[1], [len(x) for x in buffers], [index]) \
        if (COMPILED if compiled is None else compiled) and tables is not None else None
    run = plain_run(tables, buffers, index) if packed is None else memoryview(packed).cast("q").tolist()
    if run is None:
        return None
    b, first, count, width, component = run
    rows = np.frombuffer(buffers[b], COMPONENT_DTYPES[component], count * width, first).reshape(count, width)
    return rows.copy() if copy else rows


def plain_runs(tables: tuple[list[dict[str, Any]], list[dict[str, Any]]] | None, buffers: list[bytes],
               indices: list[Any], compiled: bool | None = None) -> list[tuple[int, int, int, int, int]] | None:
    """``plain_run`` of every accessor of ``indices``, or None when one is not plain.

    ``compiled``: None asks ``_native.gltf_runs`` (the same rules in one C call) when ``COMPILED``, False only
    the Python reference (which also decides whatever the C call declines)."""
    return _runs(tables, buffers, indices, compiled)[0]


Run = tuple[int, int, int, int, int]


def _runs(tables: tuple[list[dict[str, Any]], list[dict[str, Any]]] | None, buffers: list[bytes], indices: list[Any],
          compiled: bool | None) -> tuple[list[Run] | None, bytes | None]:
    """(``plain_runs``, the C call's packed int64 rows of them or None where the Python reference answered)."""
    if tables is None:
        return None, None
    if (COMPILED if compiled is None else compiled) and type(indices) is list:
        packed = NATIVE.gltf_runs(tables[0], tables[1], [len(b) for b in buffers], indices)
        if packed is not None:
            flat = memoryview(packed).cast("q").tolist()  # the int64 rows (a memoryview costs a tenth of NumPy's)
            rows = iter(flat)
            return list(zip(rows, rows, rows, rows, rows, strict=True)), packed  # its 5-tuples (one iterator)
    runs = [plain_run(tables, buffers, i) for i in indices]
    return (None if None in runs else runs), None  # type: ignore[return-value]


def read_plain_many(tables: tuple[list[dict[str, Any]], list[dict[str, Any]]] | None, buffers: list[bytes],
                    indices: list[Any], compiled: bool | None = None, limit: int | None = None) -> list[np.ndarray] | None:
    """``[read_plain(tables, buffers, i) for i in indices]`` when every one is plain, else None (``plain_runs``,
    ``compiled`` as there); None too, nothing copied, when the accessors come to more than ``limit`` bytes (an
    accessor named many times counts each time: it is copied each time).

    The accessors come back as consecutive pieces of a few blocks (one copy of their runs out of the buffer:
    ``_native.gltf_gather`` for accessors of one buffer and component type when compiled, else one block per
    buffer, component type and width), with the numbers, dtype and shapes ``read_plain`` gives: a file of
    many small accessors (animation keys) pays the per-accessor costs once over lists.
    """
    runs, packed = _runs(tables, buffers, indices, compiled)
    if runs is None or (limit is not None and sum(n * w * COMPONENT_DTYPES[c].itemsize for _, _, n, w, c in runs) > limit):
        return None
    if packed is not None and len({(run[0], run[4]) for run in runs}) == 1:
        dtype = COMPONENT_DTYPES[runs[0][4]]
        block = np.frombuffer(NATIVE.gltf_gather(buffers[runs[0][0]], packed, dtype.itemsize), dtype)
        pieces, at = [], 0
        for _, _, n, w, _ in runs:
            pieces.append(block[at:at + n * w].reshape(n, w))
            at += n * w
        return pieces
    groups: dict[tuple[int, int, int], list[int]] = {}
    for k, (b, _, _, w, c) in enumerate(runs):
        groups.setdefault((b, c, w), []).append(k)
    out: list[np.ndarray] = [None] * len(runs)  # type: ignore[list-item]  # every slot is filled below
    for (b, c, w), members in groups.items():
        dtype, data = COMPONENT_DTYPES[c], buffers[b]
        size = dtype.itemsize
        flat = np.frombuffer(data, dtype, len(data) // size)
        block = np.concatenate([flat[runs[k][1] // size:runs[k][1] // size + runs[k][2] * w] for k in members])
        rows, at = block.reshape(-1, w), 0
        for k in members:
            out[k] = rows[at:at + runs[k][2]]
            at += runs[k][2]
    return out
