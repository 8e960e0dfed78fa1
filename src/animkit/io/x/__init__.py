"""DirectX .x: text, binary and MSZIP-compressed files with frames, skinned meshes and animation sets.

Spec: Microsoft's DirectX file format (text / binary encodings, standard
templates), cross-checked with Wine's d3dxof and assimp's XFileParser; the
format page is ``docs/formats/x.md``.

Supported: headers ``xof 03xx`` with ``txt `` / ``bin `` / ``tzip`` / ``bzip``
and 32- or 64-bit floats; Header, Frame (nested), FrameTransformMatrix, Mesh
(polygons of any size, fan-triangulated), MeshNormals, MeshTextureCoords,
MeshVertexColors, MeshMaterialList, Material, TextureFilename,
XSkinMeshHeader, SkinWeights, VertexDuplicationIndices, AnimTicksPerSecond,
AnimationSet, Animation (frame reference before or after the keys),
AnimationKey types 0-4, AnimationOptions; references to named objects
(materials, meshes, frames); template declarations, comments and unknown
objects skipped.  Not supported: FVFData / DeclData / EffectInstance contents
(skipped), UNICODE strings, files whose templates redefine the standard ones.

The conversion to animkit's right-handed Scene is assimp's (mirror Z, flip
winding, conjugate stored quaternions): see ``animkit.io.x.convert``.
Ticks become seconds with AnimTicksPerSecond; without it 4800 is used
(``convert.DEFAULT_TICKS_PER_SECOND``, with a warning) unless
``animkit.load(path, ticks_per_second=...)`` says otherwise.

Compressed files: the decompressed size the header declares may be at most
64x the file size or 512 MiB, the smaller (``mszip.inflation_cap``); past it
the file is a FormatError before anything is allocated, and
``animkit.load(path, max_inflated_bytes=...)`` sets another cap.

Pipeline: ``read_x(bytes) -> XFile`` (faithful), ``convert.to_scene(XFile) -> Scene``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from animkit.errors import FormatError, SourcePath
from animkit.io.numtext import nonfinite_at
from animkit.io.registry import Format, gc_paused
from animkit.io.x import mszip
from animkit.io.x.bintokens import nonfinite_offset, tokenize_binary
from animkit.io.x.convert import DEFAULT_TICKS_PER_SECOND, NonFiniteData, to_scene
from animkit.io.x.parser import XFile, parse_objects
from animkit.io.x.templates import read_file
from animkit.io.x.tokens import IND_VALUE, TokenStream, error, strict_numbers, tokenize_text
from animkit.scene.model import Scene

ENCODINGS = {b"txt ": "text", b"bin ": "binary", b"tzip": "text (MSZIP)", b"bzip": "binary (MSZIP)"}
FLOAT_SIZES = {b"0032": 32, b"0064": 64}

__all__ = ["DEFAULT_TICKS_PER_SECOND", "FORMAT", "from_bytes", "load", "parse_header", "read_x", "sniff"]


def sniff(head: bytes) -> bool:
    """True for the 16-byte ``xof 03xx<format><float size>`` header."""
    return len(head) >= 12 and head[:4] == b"xof " and head[8:12] in ENCODINGS


def parse_header(data: bytes, path: SourcePath = None) -> dict[str, Any]:
    """version (``"03.03"``), encoding, float_bits, compressed, binary from the header."""
    if not data:
        raise FormatError("the file is empty", path, offset=0)
    if len(data) < 16:
        raise FormatError(f"the file has {len(data)} bytes, less than the 16-byte .x header", path, offset=0)
    if data[:4] != b"xof ":
        raise FormatError(f"not a .x file: the magic is {data[:4]!r}, not b'xof '", path, offset=0)
    version = data[4:8]
    if not version.isdigit():
        raise FormatError(f"the version {version!r} is not four digits", path, offset=4)
    if data[8:12] not in ENCODINGS:
        raise FormatError(f"unknown .x format {data[8:12]!r} (txt , bin , tzip, bzip)", path, offset=8)
    if data[12:16] not in FLOAT_SIZES:
        raise FormatError(f"unsupported float size {data[12:16]!r} (0032 or 0064)", path, offset=12)
    kind = data[8:12]
    return {"version": f"{version[:2].decode()}.{version[2:].decode()}", "encoding": ENCODINGS[kind],
            "float_bits": FLOAT_SIZES[data[12:16]], "compressed": kind in (b"tzip", b"bzip"),
            "binary": kind in (b"bin ", b"bzip")}


def _body(data: bytes, head: dict[str, Any], path: SourcePath, max_inflated_bytes: int | None,
          body: bytes | None) -> bytes | bytearray:
    """The bytes after the header, inflated when the file is compressed (``read_x``'s arguments)."""
    if head["compressed"]:
        return mszip.decompress(data if body is None else data[:16] + body, path, max_inflated_bytes)
    return data[16:] if body is None else body


def read_x(data: bytes, path: SourcePath = None, max_inflated_bytes: int | None = None,
           body: bytes | None = None) -> XFile:
    """Parse .x bytes into the file's own structures (no coordinate conversion).

    ``max_inflated_bytes``: cap on the decompressed size of a compressed file
    (header included); None for ``mszip.inflation_cap(len(data))``.  ``body``: the
    bytes after the 16-byte header when the caller read them apart (``data`` is then
    the header alone), so that the body is not copied out of ``data``.
    """
    head = parse_header(data, path)
    text = _body(data, head, path, max_inflated_bytes, body)
    if head["binary"]:
        ts = tokenize_binary(text, head["float_bits"], path, head["compressed"])
    else:
        ts = tokenize_text(text, path, head["compressed"])
    objects, templates = parse_objects(ts)
    with strict_numbers():
        xf = read_file(ts, objects, head)
    xf.templates = templates
    return xf


_NOT_A_NUMBER = re.compile(IND_VALUE.pattern + rb"|(?://|#)[^\n]*")
"""What ``place_nonfinite`` blanks in text: MSVC's ``1.#INF``-style values (they read as 0.0, see
``tokens.numbers``; the rest of their line is still searched) and comments (``//`` or ``#`` to the end of the line)."""


def place_nonfinite(err: FormatError, data: bytes, max_inflated_bytes: int | None = None,
                    body: bytes | None = None) -> FormatError:
    """``err`` with the line (text) or byte (binary; of the decompressed data when compressed) of the file's
    first number that is not finite, else of the first past float32's range: found again, on error only
    (``read_x``'s arguments)."""
    head = parse_header(data, err.path)
    text = _body(data, head, err.path, max_inflated_bytes, body)
    if head["binary"]:
        ts = tokenize_binary(text, head["float_bits"], err.path, head["compressed"])
        at = nonfinite_offset(ts)
    else:
        ts = TokenStream(text, False, compressed=head["compressed"], path=err.path)
        at = nonfinite_at(_NOT_A_NUMBER.sub(lambda m: b" " * len(m.group()), text))  # offsets kept
    return err if at is None else error(ts, at[0], f"{err.reason}; {at[1]}")


def from_bytes(data: bytes, path: str | os.PathLike[str] | None = None, ticks_per_second: float | None = None,
               max_inflated_bytes: int | None = None, body: bytes | None = None) -> Scene:
    """A Scene from .x bytes; ``path`` names the file in errors and locates its textures (``body`` as for
    ``read_x``)."""
    try:
        with gc_paused():
            return to_scene(read_x(data, path, max_inflated_bytes, body), path, ticks_per_second)
    except NonFiniteData as err:
        raise place_nonfinite(err, data, max_inflated_bytes, body) from None
    except RecursionError:  # pragma: no cover - everything is iterative; a safety net with a clear reason
        raise FormatError("the file nests too deeply", path) from None
    except MemoryError:  # pragma: no cover
        raise FormatError("the file's counts need more memory than is available", path) from None


def load(path: str | os.PathLike[str], ticks_per_second: float | None = None,
         max_inflated_bytes: int | None = None) -> Scene:
    """Load a .x file.

    ``ticks_per_second`` is used for animation sets the file gives no rate
    for; ``max_inflated_bytes`` caps the decompressed size of a compressed file
    (default: 64x the file size or 512 MiB, the smaller).
    """
    p = Path(path)
    with open(p, "rb", buffering=0) as f:  # the header and the body apart: the body is tokenized as read
        head = f.read(16)
        body = f.read() if len(head) == 16 else None
    return from_bytes(head, p, ticks_per_second, max_inflated_bytes, body)


FORMAT = Format(
    "x",
    (".x",),
    sniff=sniff,
    load=load,
    description="DirectX .x (text, binary, MSZIP-compressed; frames, skinned meshes, animation sets)",
    checks_finite=True,  # convert.check_finite, every array the registry would check
    options={"ticks_per_second": "rate for animation sets without AnimTicksPerSecond (default 4800)",
             "max_inflated_bytes": "cap on a compressed file's decompressed size (default 64x the file, at most 512 MiB)"},
)
