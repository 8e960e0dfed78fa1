"""One accessor named by many users (channels, primitives, morph targets, skins, images): a small hostile file
that once asked for a copy per user (gigabytes) is read, or refused with a FormatError, within the reader's
bound on the arrays it makes (``reader.MADE_PER_BYTE`` per byte of the file + ``reader.MADE_SLACK``), and the
compiled and Python paths agree on where that bound falls.
"""

from __future__ import annotations

import importlib
import json
import struct
import tracemalloc
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from animkit.errors import FormatError
from animkit.io.gltf import accessors, reader
from animkit.io.gltf.reader import load as read_gltf


def _glb(doc: dict[str, Any], blob: bytes) -> bytes:
    text = json.dumps({"asset": {"version": "2.0"}, "buffers": [{"byteLength": len(blob)}], **doc}).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(blob), b"BIN\0") + blob
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def _vec3s(k: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """(bufferView, accessor) of k float32 VEC3 zeros at the start of the buffer."""
    return ({"buffer": 0, "byteLength": 12 * k},
            {"bufferView": 0, "componentType": 5126, "count": k, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]})


def hostile(kind: str, n: int, k: int) -> tuple[bytes, int]:
    """(a GLB whose one accessor of about ``k`` elements has ``n`` users of ``kind``, the bytes a copy per user
    comes to)."""
    if kind in ("channels", "cubic", "weights"):
        per = 3 if kind == "cubic" else 1
        width = 8 if kind == "weights" else 4
        values = np.full((k * per, width), 0.5, np.float32) if kind == "weights" else \
            np.tile(np.float32([0, 0, 0, 1]), (k * per, 1))
        blob = np.arange(k, dtype=np.float32).tobytes() + values.tobytes()
        views = [{"buffer": 0, "byteLength": 4 * k}, {"buffer": 0, "byteOffset": 4 * k, "byteLength": values.nbytes},
                 {"buffer": 0, "byteLength": 12}]
        accs = [{"bufferView": 0, "componentType": 5126, "count": k, "type": "SCALAR", "min": [0], "max": [k - 1]},
                {"bufferView": 1, "componentType": 5126, "count": values.size if kind == "weights" else k * per,
                 "type": "SCALAR" if kind == "weights" else "VEC4"},
                {"bufferView": 2, "componentType": 5126, "count": 1, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]}]
        path = "weights" if kind == "weights" else "rotation"
        mode = "CUBICSPLINE" if kind == "cubic" else "LINEAR"
        doc = {"bufferViews": views, "accessors": accs, "nodes": [{"mesh": 0}],
               "meshes": [{"primitives": [{"attributes": {"POSITION": 2}, "targets": [{"POSITION": 2}] * width}]}],
               "animations": [{"samplers": [{"input": 0, "output": 1, "interpolation": mode}],
                               "channels": [{"sampler": 0, "target": {"node": 0, "path": path}}] * n}]}
        return _glb(doc, blob), n * len(blob)
    if kind in ("primitives", "targets"):
        view, acc = _vec3s(k)
        prims = [{"attributes": {"POSITION": 0}}] * n if kind == "primitives" else \
            [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 0}] * n}]
        doc = {"bufferViews": [view], "accessors": [acc], "meshes": [{"primitives": prims}], "nodes": [{"mesh": 0}]}
        return _glb(doc, bytes(12 * k)), n * 12 * k
    if kind == "skins":  # (each skin lists its k joints: what a copy each costs is bounded by the JSON already)
        doc = {"bufferViews": [{"buffer": 0, "byteLength": 64 * k}],
               "accessors": [{"bufferView": 0, "componentType": 5126, "count": k, "type": "MAT4"}],
               "nodes": [{}], "skins": [{"joints": [0] * k, "inverseBindMatrices": 0}] * n}
        return _glb(doc, np.tile(np.eye(4, dtype=np.float32).reshape(-1), k).tobytes()), n * 64 * k
    if kind == "images":
        doc = {"bufferViews": [{"buffer": 0, "byteLength": k}], "images": [{"bufferView": 0, "mimeType": "image/png"}],
               "textures": [{"source": 0}], "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}] * n}
        return _glb(doc, b"\x89PNG" + bytes(k - 4)), n * k
    if kind == "nodes":  # n nodes naming one mesh of k primitives: a node for each primitive of each
        view, acc = _vec3s(3)
        doc = {"bufferViews": [view], "accessors": [acc], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}] * k}],
               "nodes": [{"mesh": 0}] * n}
        return _glb(doc, bytes(36)), n * k * reader.NODE_BYTES
    raise ValueError(kind)


def _load(path: Path) -> str:
    """'ok', or the FormatError's message."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            read_gltf(path)
    except FormatError as exc:
        return str(exc)
    return "ok"


def _peak(path: Path) -> tuple[str, int]:
    """(``_load``, the peak of the bytes Python and NumPy allocated during it)."""
    tracemalloc.start()
    try:
        outcome = _load(path)
        return outcome, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _python_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """The reader without animkit._native (its Python reference everywhere)."""
    monkeypatch.setattr(reader, "COMPILED", False)
    monkeypatch.setattr(accessors, "COMPILED", False)
    monkeypatch.setattr(importlib.import_module("animkit.io.gltf.animation"), "COMPILED", False)


SIZES = {"channels": (1000, 4000, 10000), "cubic": (1000, 4000, 3000), "weights": (1000, 4000, 3000),
         "primitives": (500, 2000, 10000), "targets": (500, 2000, 10000), "skins": (250, 1000, 500),
         "images": (500, 2000, 100_000), "nodes": (200, 800, 300)}
"""kind: (users, four times as many, elements of the shared accessor)."""


@pytest.mark.parametrize("kind", list(SIZES))
def test_shared_accessors_stay_within_the_bound(kind: str, tmp_path: Path) -> None:
    """At two sizes, the load's peak stays within twice what the reader may make for the file (its arrays, the
    JSON's objects, one accessor's transient copies), where a copy per user once asked for up to gigabytes;
    the outcome is a Scene or a FormatError naming the file and the bound."""
    small, large, k = SIZES[kind]
    for n in (small, large):
        data, asked = hostile(kind, n, k)
        path = tmp_path / f"{kind}-{n}.glb"
        path.write_bytes(data)
        bound = 2 * (reader.MADE_PER_BYTE * len(data) + reader.MADE_SLACK)
        outcome, peak = _peak(path)
        assert peak < bound, (kind, n, outcome, peak, bound)
        # (a refusal of the bytes' cap says what a file of its size is allowed; n nodes on n primitives each meet
        # the cap on the nodes made for extra primitives first, which says how many the file's nodes allow)
        assert outcome == "ok" or (str(path) in outcome and "refused" in outcome and (
            "allowed for a file of" in outcome or "need" in outcome and "nodes for them" in outcome))
        if kind not in ("skins", "images"):  # (those are read, within the bound, one copy or one per skin's joints)
            assert outcome != "ok" and asked > bound


@pytest.mark.parametrize("kind", list(SIZES))
def test_compiled_and_python_refuse_alike(kind: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    small, _, k = SIZES[kind]
    path = tmp_path / f"{kind}.glb"
    path.write_bytes(hostile(kind, small, k)[0])
    compiled = _load(path)
    _python_only(monkeypatch)
    assert _load(path) == compiled


def test_images_of_one_buffer_view_share_its_bytes(tmp_path: Path) -> None:
    path = tmp_path / "images.glb"
    path.write_bytes(hostile("images", 50, 1000)[0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = read_gltf(path)
    data = {id(m.extras["embedded_textures"]["diffuse"]["data"]) for m in scene.materials}
    assert len(scene.materials) == 50 and len(data) == 1


@pytest.mark.parametrize("python", [False, True], ids=["compiled", "python"])
def test_the_bound_falls_where_the_arrays_reach_it(python: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An animation whose arrays come to exactly what is allowed is read, as before, by the fast path
    (``_native.gltf_key_tracks`` or its Python reference, which count the same bytes); a byte less and the fast
    path declines, the channel-by-channel read refusing the channel that passes it."""
    if not python and not accessors.COMPILED:
        pytest.skip("animkit._native is not built (or ANIMKIT_NO_NATIVE is set)")
    if python:
        _python_only(monkeypatch)
    path = tmp_path / "a.glb"
    data = hostile("channels", 40, 100)[0]
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        made = reader.read(data, path).made  # a mesh, 100 key times, 40 tracks of 100 rotations
    assert made == 12 + 8 + 4 * 12 + 800 + 40 * 1600  # (the vertex, its index list, 4 targets)
    monkeypatch.setattr(reader, "MADE_SLACK", made - reader.MADE_PER_BYTE * len(data))
    fast = reader.read(data, path)
    assert fast.made == made and len(fast.scene.animations[0].samplers) == 40
    assert bool(fast.proven) is not python  # gltf_key_tracks read it (or, python, plain_animation's reference)
    monkeypatch.setattr(reader, "MADE_SLACK", made - 1 - reader.MADE_PER_BYTE * len(data))
    message = _load(path)
    assert "animation 0 channel 14: refused, the arrays read come to" in message, message  # (each copies the times)
