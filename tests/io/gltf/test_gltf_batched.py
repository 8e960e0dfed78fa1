"""The glTF reader's batched paths (issue 10: load speed) read what the per-item paths read, bit for bit.

``Reader.plain_nodes`` (every node's transform in three blocks), ``accessors.read_plain_many`` (many plain
accessors in one block), ``reader.plain_tracks`` / ``accessors.plain_runs`` (the JSON checks of the channels and
accessors, in C when ``_native`` is built) against ``Reader.node``, ``read_plain`` and the Python references:
on glTF files animkit writes from corpus models (the corpus holds none), and, for the C calls, on JSON tables
with fields changed at random (the C call may decline, never disagree).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import random
import re
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import animkit
from animkit.errors import FormatError, LossyConversionWarning
from animkit.io.gltf import accessors, reader
from animkit.io.gltf.reader import load as read_gltf
from animkit.io.gltf.writer import write_gltf
from helpers import corpus_dir, same_records

MODELS = ("assimp/X/BCN_Epileptic.X", "assimp/MD2/faerie.md2", "assimp/BVH/01_01.bvh",
          "openarena/models/players/gargoyle/upper.md3", "assimp/Collada/library_animation_clips.dae",
          "assimp/FBX/nonbsd/2013_BINARY/multiple_animations_test.fbx", "assimp/MD5/nonbsd/Bob.md5mesh")
"""Corpus models whose glTF copies are read: skinned, morph (vertex) animation, long and many short tracks."""
NATIVE = pytest.mark.skipif(not accessors.COMPILED, reason="animkit._native is not built (or ANIMKIT_NO_NATIVE is set)")


def _written(tmp_path: Path, rel: str, suffix: str) -> Path:
    source = corpus_dir() / rel
    if not source.exists():
        pytest.skip(f"{rel} is not in the corpus")
    path = tmp_path / (source.stem + suffix)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_gltf(animkit.load(source), path)
    return path


def _per_item(monkeypatch: pytest.MonkeyPatch) -> None:
    """The reader as before its batching: node by node, accessor by accessor, the Python checks only."""
    monkeypatch.setattr(reader.Reader, "plain_nodes", lambda self, gnodes, parents: None)
    monkeypatch.setattr(reader, "read_plain_many", lambda tables, buffers, indices, limit: None)
    monkeypatch.setattr(reader, "COMPILED", False)
    monkeypatch.setattr(accessors, "COMPILED", False)
    monkeypatch.setattr(importlib.import_module("animkit.scene.model"), "_NATIVE", None)  # instances: the Python loop
    validate = importlib.import_module("animkit.scene.validate")
    for switch in ("_OWNERS", "_WEIGHTS"):  # the NumPy checks of the finite arrays and skin weights
        monkeypatch.setattr(validate, switch, False)


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
@pytest.mark.parametrize("rel", MODELS)
def test_batched_reads_equal_the_per_item_reads(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, rel: str,
                                                suffix: str) -> None:
    path = _written(tmp_path, rel, suffix)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = read_gltf(path)
        _per_item(monkeypatch)
        slow = read_gltf(path)
    assert same_records(fast, slow)
    assert fast.nodes and (fast.animations or fast.meshes)


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("rel", MODELS[:3])
def test_animations_are_read_in_blocks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, rel: str, compiled: bool) -> None:
    """Every TRS output of the file is a view of a few blocks (what the finite check then looks at once): out of
    read_plain_many on the Python path, out of one block per width in ``_native.gltf_key_tracks`` when compiled;
    the node transforms are rows of three blocks."""
    if compiled and not accessors.COMPILED:
        pytest.skip("animkit._native is not built (or ANIMKIT_NO_NATIVE is set)")
    path = _written(tmp_path, rel, ".glb")
    calls: list[int] = []
    many = reader.read_plain_many
    monkeypatch.setattr(reader, "read_plain_many", lambda t, b, i, limit: calls.append(len(i)) or many(t, b, i, limit=limit))
    monkeypatch.setattr(reader, "COMPILED", compiled)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = read_gltf(path)
    trs = [s for a in scene.animations for c, s in zip(a.channels, a.samplers, strict=False) if c.path != "weights"]
    assert all(s.values.base is not None for s in trs)
    if compiled:
        assert not calls and len({id(s.values.base) for s in trs}) <= 2 * len(scene.animations)
    else:
        assert sum(calls) >= len(trs)
    assert len({id(n.translation.base) for n in scene.nodes if n.translation.base is not None}) <= 2


def _nodes_doc(nodes: list[dict[str, Any]]) -> dict[str, Any]:
    return {"asset": {"version": "2.0"}, "nodes": nodes, "scenes": [{"nodes": list(range(len(nodes)))}]}


def test_batched_nodes_keep_the_per_node_errors_and_warnings(tmp_path: Path) -> None:
    """A zero quaternion is node 1's FormatError whether or not a later node is broken (then the per-node read
    runs); an off-unit rotation is warned about per node, in order, and normalised; ints, bools and numbers in
    strings are read as NumPy reads them node by node."""
    path = tmp_path / "n.gltf"
    zero = [{"name": "a"}, {"rotation": [0, 0, 0, 0]}, {"translation": [1, 2]}]
    for nodes in (zero[:2], zero):
        path.write_text(json.dumps(_nodes_doc(nodes)))
        with pytest.raises(FormatError, match="node 1 has a zero-length rotation quaternion"):
            read_gltf(path)
    path.write_text(json.dumps(_nodes_doc(zero[:1] + [{"translation": [1, 2]}])))
    with pytest.raises(FormatError, match="node 1 translation has 2 numbers"):
        read_gltf(path)
    nodes = [{"rotation": [0, 0, 0, 2]}, {"name": "b", "translation": [1, True, "2.5"], "scale": [2, 2, 2]},
             {"rotation": [0, 3, 0, 0], "extras": {"k": 1}}]
    path.write_text(json.dumps(_nodes_doc(nodes)))
    with pytest.warns(LossyConversionWarning) as caught:
        scene = read_gltf(path)
    assert [str(w.message).split(": ", 1)[1] for w in caught] == [
        "node 0: 1 rotation(s) not of unit length; normalised", "node 2: 1 rotation(s) not of unit length; normalised"]
    assert scene.nodes[0].rotation.tolist() == [0, 0, 0, 1] and scene.nodes[2].rotation.tolist() == [0, 1, 0, 0]
    assert scene.nodes[1].translation.tolist() == [1, 1, 2.5] and scene.nodes[1].scale.tolist() == [2, 2, 2]
    assert scene.nodes[1].name == "b" and scene.nodes[2].extras == {"k": 1} and scene.nodes[0].extras == {}


_ODD = (None, -1, 0, 1, 3, 4, 12, 16, 5126, 5123, 2 ** 40, 2 ** 70, -2 ** 70, 1.0, 12.0, True, False, "VEC3", "x",
        [], {}, "LINEAR", "CUBICSPLINE", "rotation", "weights")


def _mutated(base: list[dict[str, Any]], rng: random.Random) -> list[dict[str, Any]]:
    out = []
    for item in base:
        item = dict(item)
        if rng.random() < 0.05:
            key = rng.choice(sorted(item) + ["sparse", "normalized", "byteStride", "byteOffset"])
            if rng.random() < 0.2:
                item.pop(key, None)
            else:
                item[key] = rng.choice(_ODD)
        out.append(item)
    return out


@NATIVE
def test_compiled_runs_and_tracks_equal_the_python_references(tmp_path: Path) -> None:
    """``_native.gltf_runs`` / ``gltf_tracks`` give the Python references' results wherever they answer, on a
    real file's tables and on thousands of copies with fields changed at random."""
    path = _written(tmp_path, MODELS[0], ".glb")
    text, binary = reader.split_glb(path.read_bytes(), path)
    doc = json.loads(text)
    assert binary is not None
    buffers = [binary]
    rng = random.Random(10)
    answered = agreed_none = 0
    anim = doc["animations"][0]
    for trial in range(1500):
        tables = (doc["accessors"], doc["bufferViews"]) if trial == 0 else (
            _mutated(doc["accessors"], rng), _mutated(doc["bufferViews"], rng))
        indices = rng.sample(range(len(tables[0])), 6) + ([rng.choice(_ODD)] if trial % 7 == 3 else [])
        c = accessors.plain_runs(tables, buffers, indices, compiled=True)
        py = accessors.plain_runs(tables, buffers, indices, compiled=False)
        assert c == py
        for i in indices:  # one accessor (read_plain asks gltf_runs too)
            one, ref = (accessors.read_plain(tables, buffers, i, compiled=flag) for flag in (True, False))
            assert (one is None and ref is None) or (one is not None and ref is not None and one.dtype == ref.dtype
                                                     and one.shape == ref.shape and one.tobytes() == ref.tobytes())
        answered += py is not None
        agreed_none += py is None
        channels, samplers = (anim["channels"], anim["samplers"]) if trial == 0 else (
            [{**ch, "target": _mutated([ch["target"]], rng)[0]} if isinstance(ch.get("target"), dict) else ch
             for ch in _mutated(anim["channels"], rng)],
            _mutated(anim["samplers"], rng))
        assert reader.plain_tracks(channels, samplers, 60, compiled=True) == reader.plain_tracks(
            channels, samplers, 60, compiled=False)
    assert answered > 100 and agreed_none > 100
    assert accessors.plain_runs((doc["accessors"], doc["bufferViews"]), buffers, list(range(len(doc["accessors"]))),
                                compiled=True) is not None


def test_read_plain_many_equals_read_plain(tmp_path: Path) -> None:
    """Every accessor of a real file, in one call and in random subsets (shared, repeated, mixed types)."""
    path = _written(tmp_path, MODELS[0], ".glb")
    text, binary = reader.split_glb(path.read_bytes(), path)
    doc = json.loads(text)
    assert binary is not None
    tables, rng = (doc["accessors"], doc["bufferViews"]), random.Random(3)
    everything = list(range(len(tables[0])))
    floats = [i for i in everything if tables[0][i]["componentType"] == 5126]  # one block (gltf_gather) when compiled
    subsets = [[rng.choice(pool) for _ in range(rng.randint(1, 40))] for pool in (everything, floats) for _ in range(20)]
    for indices in [everything, floats] + subsets:
        for compiled in (True, False):
            many = accessors.read_plain_many(tables, [binary], indices, compiled=compiled)
            assert many is not None and len(many) == len(indices)
            for got, i in zip(many, indices, strict=True):
                want = accessors.read_plain(tables, [binary], i)
                assert want is not None and got.flags.c_contiguous and got.flags.writeable
                assert got.dtype == want.dtype and got.shape == want.shape and got.tobytes() == want.tobytes()
    broken = [dict(a) for a in tables[0]]
    broken[5]["count"] = 10 ** 9
    assert accessors.read_plain_many((broken, tables[1]), [binary], [4, 5, 6]) is None
    assert accessors.read_plain_many(tables, [binary], []) == []
    first, second = accessors.read_plain_many(tables, [binary], [everything[-1]] * 2) or []
    assert first.base is second.base is not None and not np.shares_memory(first, second)  # two rows of one block


@NATIVE
def test_compiled_one_hot_weights_equal_the_numpy_reading() -> None:
    """``read_sampler``'s one-hot test in C (``_native.one_hot_rows``) against split_output + one_hot_frames:
    one-hot keys, a half weight, a key of zeros, two ones, NaN, negative zeros, flat and (n, 1) outputs."""
    from animkit.io.gltf.animation import read_sampler

    rng = np.random.default_rng(2)
    compact = set()
    for trial in range(1500):
        k, m = int(rng.integers(1, 8)), int(rng.integers(1, 6))
        w = np.zeros((k, m), np.float32)
        w[np.arange(k), rng.integers(0, m, k)] = 1
        change = trial % 10
        if change == 1:
            w[0, 0] = 0.5
        elif change == 2:
            w[rng.integers(k)] = 0
        elif change == 3:
            w[rng.integers(k), rng.integers(m)] = 1
        elif change == 4:
            w[0, 0] = np.nan
        elif change == 5:
            w[0] = -0.0
            w[0, m - 1] = 1
        out = w.reshape(-1) if trial % 2 else w.reshape(-1, 1)
        times = np.arange(k, dtype=np.float64)
        for mode in ("STEP", "LINEAR"):
            fast, slow = (read_sampler(times, out, mode, "weights", compiled=c) for c in (True, False))
            assert same_records(fast, slow)
            compact.add(fast.frames is not None)
    assert compact == {True, False}


@NATIVE
def test_gltf_gather_refuses_runs_outside_the_buffer_before_multiplying():
    """A run's count and width are bounded before their product is formed: a negative count with a negative
    width (a positive product), a count past 2**40 and a run past the end are refused; in-range runs copy."""
    import struct

    from animkit import _native

    buf = bytes(range(64))

    def gather(*rows: tuple[int, int, int, int, int]) -> bytes:
        return bytes(_native.gltf_gather(buf, b"".join(struct.pack("<5q", *r) for r in rows), 1))

    assert gather((0, 60, 1, 4, 0)) == buf[60:64]
    assert gather((0, 0, 2, 16, 0), (0, 32, 1, 3, 0)) == buf[:32] + buf[32:35]
    for bad in [(0, 0, -1, -3, 0), (0, 0, 1 << 39, 16, 0), (0, 61, 1, 4, 0), (0, -1, 1, 1, 0), (0, 0, 1, 17, 0)]:
        with pytest.raises(ValueError, match="outside the buffer"):
            gather(bad)


def _reader_of(doc: dict[str, Any], binary: bytes, path: Path, nodes: int) -> reader.Reader:
    """A Reader of the JSON ``doc`` and its binary chunk, with ``nodes`` plain Scene nodes (what the animations
    then target)."""
    r = reader.Reader(reader.JsonObject(doc), [binary], path.parent, path)
    r.scene.nodes = [reader.Node(name=str(i)) for i in range(nodes)]
    return r


def _damaged(binary: bytes, rng: random.Random) -> bytes:
    """``binary`` with a few float32 items changed: NaN, infinity, a repeated or negative time, a zero."""
    data = bytearray(binary)
    for _ in range(rng.randint(1, 4)):
        at = rng.randrange(0, len(data) - 4) // 4 * 4
        data[at:at + 4] = np.float32(rng.choice([np.nan, np.inf, -1.0, 0.0, 2.0, 1e-3])).tobytes()
    return bytes(data)


@NATIVE
def test_compiled_key_tracks_equal_the_python_reading(tmp_path: Path) -> None:
    """``_native.gltf_key_tracks`` (plain STEP / LINEAR TRS animations in one call) gives what the Python path of
    ``Reader.plain_animation`` gives wherever it answers: on real files' animations and on thousands of copies
    with JSON fields changed at random or float items of the binary damaged (NaN, repeated times, off-unit
    rotations); where it declines, the Python path reads the animation, with its errors and warnings."""
    args = (accessors.NATIVE, reader.UNIT_BOUNDS, reader._block, reader.PATHS, reader._MODES)
    native, bounds, block, paths, modes = args
    rng = random.Random(25)
    answered = declined = 0
    for rel in (MODELS[0], MODELS[2]):
        path = _written(tmp_path, rel, ".glb")
        text, binary = reader.split_glb(path.read_bytes(), path)
        doc = json.loads(text)
        assert binary is not None
        anim = doc["animations"][0]
        for trial in range(600):
            data = binary if trial % 3 else _damaged(binary, rng)
            mutated = dict(doc)
            if trial % 2:
                mutated["accessors"] = _mutated(doc["accessors"], rng)
                mutated["bufferViews"] = _mutated(doc["bufferViews"], rng)
                mutated["animations"] = [{**anim, "samplers": _mutated(anim["samplers"], rng), "channels": [
                    {**ch, "target": _mutated([ch["target"]], rng)[0]} if isinstance(ch.get("target"), dict) else ch
                    for ch in _mutated(anim["channels"], rng)]}]
            r = _reader_of(mutated, data, path, len(doc["nodes"]) + 2)
            ga = r.gltf.animations[0]
            r.tables = accessors.raw_tables(r.gltf)
            items = ga._items
            made = native.gltf_key_tracks(items["channels"], items["samplers"], len(r.scene.nodes), *r.tables,
                                          r.buffers, *bounds, block, paths, modes, reader.SAMPLERS_STORED,
                                          reader.CHANNELS_MADE, r.allowed)
            before = r.made
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref = r.plain_animation(0, ga, compiled=False)
            if made is None:
                declined += 1
                continue
            answered += 1
            assert ref is not None and made[3] == r.made - before  # the bytes Reader.charge counts, the same
            assert same_records(made[0], ref.samplers) and same_records(made[1], ref.channels)
            fast = r.plain_animation(0, ga)
            assert fast is not None and same_records(fast, ref)
    assert answered > 200 and declined > 200


def _read_nodes(doc: dict[str, Any], binary: bytes, path: Path, compiled: bool) -> list[Any] | tuple[str, str]:
    """The Scene nodes ``Reader.nodes`` makes of ``doc`` (its meshes read first), or (the exception or the
    first warning's type, message)."""
    r = _reader_of(doc, binary, path, 0)
    r.meshes()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            r.nodes(compiled=compiled)
    except (FormatError, LossyConversionWarning, TypeError, ValueError, AttributeError) as exc:
        return type(exc).__name__, re.sub(r" at 0x[0-9a-f]+", "", str(exc))  # (a JsonObject's repr names its address)
    for node in r.scene.nodes:  # a name that is a JSON object comes through wrapped: compare what it wraps
        node.name = getattr(node.name, "_items", node.name)
    return r.scene.nodes


@NATIVE
def test_compiled_nodes_equal_the_python_reading(tmp_path: Path) -> None:
    """``_native.gltf_nodes`` (parents, transforms, names, extras and the nodes naming a mesh, in one call) gives
    the nodes of the Python path (``Reader.nodes(compiled=False)``) wherever it answers, on a real file's nodes
    and on thousands of copies with fields changed at random (children naming a node twice, themselves or out of
    range, matrices, off-unit rotations, ints, bools, strings and huge numbers); it declines where the Python
    path raises or warns."""
    path = _written(tmp_path, MODELS[0], ".glb")
    text, binary = reader.split_glb(path.read_bytes(), path)
    doc = json.loads(text)
    assert binary is not None
    odd = _ODD + ([1, 2, 3], [0.0, 0.0, 0.0, 1.0], [0, 0, 0, 2], [1, 2], [1.5, True, 2], [2 ** 53, 0, 0],
                  [1e308, 1e308, 0], {"k": [1]}, [0, 1], [5], [1, 1], "n", 7.5)
    rng = random.Random(7)
    answered = declined = 0
    for trial in range(1500):
        nodes = [dict(n) for n in doc["nodes"]]
        if trial:
            for _ in range(rng.randint(1, 3)):
                node = rng.choice(nodes)
                key = rng.choice(["name", "children", "matrix", "translation", "rotation", "scale", "extras", "mesh"])
                if rng.random() < 0.2:
                    node.pop(key, None)
                else:
                    node[key] = rng.choice(odd)
        made = accessors.NATIVE.gltf_nodes(nodes, reader._rows, reader.NODES_MADE, reader.QUAT_TOL / 2)
        ref, fast = (_read_nodes({**doc, "nodes": nodes}, binary, path, compiled) for compiled in (False, True))
        assert type(ref) is type(fast) and (same_records(ref, fast) if isinstance(ref, list) else ref == fast)
        if made is None:
            declined += 1
            continue
        answered += 1
        assert made[1] == [i for i, n in enumerate(nodes) if n.get("mesh") is not None]
        if isinstance(ref, list):  # (else a node names a mesh or skin it has not: attach_mesh's error, either way)
            assert same_records(made[0], [dataclasses.replace(n, mesh=None, skin=None) for n in ref[:len(nodes)]])
        else:
            assert "names mesh" in ref[1] or "names skin" in ref[1]
    assert answered > 200 and declined > 200


@NATIVE
@pytest.mark.parametrize("rel", [MODELS[0], MODELS[2], MODELS[4]])
def test_proven_animations_leave_the_findings_and_errors_as_they_are(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                     rel: str) -> None:
    """The animations ``_native.gltf_key_tracks`` made (``Reader.proven``) are not checked again by validate but
    for their channels' nodes: the findings are those of the full checks, on the scene read and with channels
    sent to nodes out of range; damaged files (NaN, repeated times, off-unit rotations in the binary) raise
    the errors they raise with every check run."""
    path = _written(tmp_path, rel, ".glb")
    validate = importlib.import_module("animkit.scene.validate")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = reader.read(path.read_bytes(), path)
    assert r.proven and all(any(a is p for a in r.scene.animations) for p in r.proven)
    assert validate.validate(r.scene, raise_errors=False, proven=r.proven) == validate.validate(r.scene, False) == []
    rng = random.Random(5)
    for _ in range(20):
        anim = rng.choice(r.proven)
        ch = rng.choice(anim.channels)
        ch.node = rng.choice([-1, -2, len(r.scene.nodes), len(r.scene.nodes) + 5, 0])
        assert validate.validate(r.scene, False, r.proven) == validate.validate(r.scene, False)
    text, binary = reader.split_glb(path.read_bytes(), path)
    assert binary is not None
    full = validate.validate
    damaged = tmp_path / "damaged.glb"
    outcomes = set()
    for _ in range(150):
        data = _damaged(binary, rng)
        damaged.write_bytes(_glb_of(text, data))
        got = []
        for everything in (False, True):
            if everything:  # every check, whatever the reader proved
                monkeypatch.setattr(validate, "validate", lambda scene, raise_errors=True, proven=(): full(scene, raise_errors))
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    got.append(("ok", len(read_gltf(damaged).animations)))
            except FormatError as exc:
                got.append(("error", str(exc)))
            monkeypatch.setattr(validate, "validate", full)
        assert got[0] == got[1]
        outcomes.add(got[0][0])
    assert outcomes == {"ok", "error"}


def _glb_of(text: bytes, binary: bytes) -> bytes:
    """A GLB of a JSON chunk and a BIN chunk (each padded to 4 bytes)."""
    import struct

    text = text + b" " * (-len(text) % 4)
    binary = binary + b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), reader.CHUNK_JSON) + text + struct.pack("<II", len(binary), reader.CHUNK_BIN) + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def _read_primitives(r: reader.Reader, compiled: bool) -> list[Any]:
    """What ``Reader.primitive`` gives for each primitive of the document: (mesh or None, the warnings' messages), or
    (the exception's type, message) where it raises."""
    out: list[Any] = []
    for m, mesh in enumerate(r.gltf.meshes or []):
        for p, prim in enumerate(mesh.primitives or []):
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    made = r.primitive(m, p, prim, mesh, compiled=compiled)
                out.append((made, [str(w.message) for w in caught]))
            except (FormatError, TypeError, ValueError, AttributeError, KeyError, IndexError, OverflowError) as exc:
                out.append((type(exc).__name__, re.sub(r" at 0x[0-9a-f]+", "", str(exc))))
    return out


def _damaged_prims(doc: dict[str, Any], binary: bytes, rng: random.Random) -> bytes:
    """``binary`` with a few items of the mesh accessors changed: an index past the vertices, a negative, zero or
    unnormalised weight, a joint, a NaN position."""
    data = bytearray(binary)
    prims = [prim for mesh in doc["meshes"] for prim in mesh["primitives"]]
    for _ in range(rng.randint(1, 3)):
        prim = rng.choice(prims)
        attr = rng.choice(["indices", "WEIGHTS_0", "JOINTS_0", "POSITION"])
        index = prim.get("indices") if attr == "indices" else prim["attributes"].get(attr)
        if not isinstance(index, int):
            continue
        acc = doc["accessors"][index]
        view = doc["bufferViews"][acc["bufferView"]]
        size = {5121: 1, 5123: 2, 5125: 4, 5126: 4}[acc["componentType"]]
        at = view.get("byteOffset", 0) + acc.get("byteOffset", 0) + rng.randrange(acc["count"]) * size
        value = rng.choice([-1.0, 0.0, 0.5, 2.0, np.nan]) if size == 4 and acc["componentType"] == 5126 else \
            rng.choice([0, 1, 2 ** (8 * size) - 1, acc["count"]])
        data[at:at + size] = np.array([value], np.float32).tobytes() if acc["componentType"] == 5126 else \
            int(value % 2 ** (8 * size)).to_bytes(size, "little")
    return bytes(data)


@NATIVE
def test_compiled_primitives_equal_the_python_reading(tmp_path: Path) -> None:
    """``_native.gltf_primitive`` (a primitive's plain mesh in one call; ``Reader.plain_primitive``) gives the mesh of
    the Python path (``Reader.primitive(compiled=False)``), its ``__dict__`` in the same order, wherever it answers:
    on real files' primitives (skinned, morph targets) and on thousands of copies with JSON fields changed at random
    (accessors of other types, widths and counts, modes, materials, a second set of influences) or mesh items of
    the binary damaged (indices past the vertices, negative, zero or unnormalised weights); it declines where the
    Python path raises or warns, and the reads with and without it agree, errors and warnings included."""
    odd = _ODD + (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12)
    rng = random.Random(11)
    answered = declined = 0
    for rel in (MODELS[0], MODELS[3], MODELS[6]):
        path = _written(tmp_path, rel, ".glb")
        text, binary = reader.split_glb(path.read_bytes(), path)
        doc = json.loads(text)
        assert binary is not None
        for trial in range(400):
            data, mutated = binary, dict(doc)
            if trial % 3 == 1:
                data = _damaged_prims(doc, bytes(binary), rng)
            elif trial % 3 == 2:
                mutated["accessors"] = _mutated(doc["accessors"], rng)
                mutated["bufferViews"] = _mutated(doc["bufferViews"], rng)
                meshes = json.loads(json.dumps(doc["meshes"]))
                for _ in range(rng.randint(1, 3)):
                    prim = rng.choice([prim for mesh in meshes for prim in mesh["primitives"]])
                    attrs = prim.get("attributes")
                    where = attrs if isinstance(attrs, dict) and rng.random() < 0.6 else prim
                    key = rng.choice(["POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0", "JOINTS_0", "WEIGHTS_0",
                                      "JOINTS_1", "WEIGHTS_1"] if where is not prim else
                                     ["indices", "mode", "material", "attributes", "targets"])
                    if rng.random() < 0.2:
                        where.pop(key, None)
                    else:
                        where[key] = rng.choice(odd)
                mutated["meshes"] = meshes
            ref, fast = (_read_primitives(_reader_of(mutated, data, path, 0), compiled) for compiled in (False, True))
            assert len(ref) == len(fast)
            for want, got in zip(ref, fast, strict=True):
                assert type(want[0]) is type(got[0]) and (want == got if isinstance(want[0], str) else
                                                          same_records(want, got))
                if isinstance(want[0], reader.Mesh):
                    assert list(vars(want[0])) == list(vars(got[0]))
            r = _reader_of(mutated, data, path, 0)
            r.tables = accessors.raw_tables(r.gltf)
            for m, mesh in enumerate(r.gltf.meshes or []):
                for p, prim in enumerate(mesh.primitives or []):
                    before = r.made
                    try:
                        made = r.plain_primitive(m, p, prim, mesh) if r.tables is not None else None
                    except (FormatError, TypeError, ValueError, AttributeError):  # its morph targets' (compared above)
                        continue
                    if made is None:
                        declined += 1
                        continue
                    answered += 1
                    charged, before = r.made - before, r.made
                    with warnings.catch_warnings():
                        warnings.simplefilter("error")  # the Python path neither warns nor raises where C answers
                        want = r.primitive(m, p, prim, mesh, compiled=False)
                    assert same_records(made, want) and list(vars(made)) == list(vars(want))
                    assert charged == r.made - before  # the byte cap counts the same bytes on both paths
    assert answered > 2000 and declined > 500


@NATIVE
def test_compiled_primitive_out_of_memory_is_a_memory_error(tmp_path: Path) -> None:
    """Each allocation in turn made to fail (``_testcapi.set_nomemory``) around ``_native.gltf_primitive``: a
    MemoryError or the mesh, never a decline (None: the error lost) or another error."""
    testcapi = pytest.importorskip("_testcapi")
    if not hasattr(testcapi, "set_nomemory"):
        pytest.skip("no _testcapi.set_nomemory")
    path = _written(tmp_path, MODELS[0], ".glb")
    text, binary = reader.split_glb(path.read_bytes(), path)
    doc = json.loads(text)
    tables, buffers = (doc["accessors"], doc["bufferViews"]), [binary]
    prim = doc["meshes"][0]["primitives"][0]
    args = (prim, "m", *tables, buffers, reader.WEIGHT_TOL, reader._vertex_rows, reader.MESH_MADE)
    want = accessors.NATIVE.gltf_primitive(*args)
    assert isinstance(want, reader.Mesh)
    outcomes = set()
    for k in range(40):
        got: Any = "not run"
        testcapi.set_nomemory(k, k + 1)
        try:
            got = accessors.NATIVE.gltf_primitive(*args)
        except MemoryError:
            got = "MemoryError"
        finally:
            testcapi.remove_mem_hooks()
        assert got == "MemoryError" or same_records(got, want)
        outcomes.add(got if isinstance(got, str) else "mesh")
    assert outcomes == {"MemoryError", "mesh"}


@NATIVE
def test_compiled_primitive_and_key_tracks_take_abused_arguments(tmp_path: Path) -> None:
    """``gltf_primitive`` holds the material it read while ``rows()`` runs (a callback that drops the primitive's
    own reference and makes new ints: the mesh still names that material, not freed memory) and raises TypeError
    for a made class without ``__dict__``; ``gltf_key_tracks`` reads a node count or byte budget past int64 as
    int64's end (an answer, or None for a huge negative budget), not an OverflowError."""
    path = _written(tmp_path, MODELS[0], ".glb")
    text, binary = reader.split_glb(path.read_bytes(), path)
    doc = json.loads(text)
    tables, buffers, native = (doc["accessors"], doc["bufferViews"]), [binary], accessors.NATIVE
    prim = dict(doc["meshes"][0]["primitives"][0])
    prim["material"] = int(str(10**6 + 12345))  # an int object of its own: the dict holds its only reference
    junk: list[int] = []

    def rows(count: int, kind: int, width: int) -> np.ndarray:
        prim["material"] = None
        junk.extend(int(str(i + 777)) for i in range(50))  # what would take the freed int's memory
        return reader._vertex_rows(count, kind, width)

    made = native.gltf_primitive(prim, "m", *tables, buffers, reader.WEIGHT_TOL, rows, reader.MESH_MADE)
    assert isinstance(made, reader.Mesh) and made.material == 10**6 + 12345
    declined = dict(prim, material="".join(["not", " an int"]))  # declined: its (borrowed) reference left as it was
    before = sys.getrefcount(declined["material"])
    answers = {native.gltf_primitive(declined, "m", *tables, buffers, reader.WEIGHT_TOL, reader._vertex_rows,
                                     reader.MESH_MADE) for _ in range(50)}
    after = sys.getrefcount(declined["material"])  # (outside the assert: its rewriting holds what it shows)
    assert answers == {None} and after == before
    with pytest.raises(TypeError):
        native.gltf_primitive(prim, "m", *tables, buffers, reader.WEIGHT_TOL, reader._vertex_rows,
                              (int, {}, reader.MESH_MADE[2]))
    anim = doc["animations"][0]
    head = (anim["channels"], anim["samplers"])
    tail = (*tables, buffers, *reader.UNIT_BOUNDS, reader._block, reader.PATHS, reader._MODES, reader.SAMPLERS_STORED,
            reader.CHANNELS_MADE)
    want = native.gltf_key_tracks(*head, len(doc["nodes"]), *tail, 1 << 40)
    assert want is not None
    for nodes, limit in ((2**64, 1 << 40), (len(doc["nodes"]), 2**64), (2**200, 2**200)):
        got = native.gltf_key_tracks(*head, nodes, *tail, limit)
        assert got is not None and same_records(list(got), list(want))
    assert native.gltf_key_tracks(*head, len(doc["nodes"]), *tail, -(2**64)) is None
    for nodes in (-1, -(2**64), 1.0, None):
        with pytest.raises(TypeError):
            native.gltf_key_tracks(*head, nodes, *tail, 1 << 40)
