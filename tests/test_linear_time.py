"""Every loader takes time linear in the file: an adversarial input at size n and 2n, time(2n) / time(n) < 3.

Each case is built by code to stress one parser: padding and runs of separators,
long comments, many tiny objects or chunks, deep or wide hierarchies, high
valence, and the backtracking text the number pattern used to take exponential
time on.  n is chosen so that loading the smaller input takes some tens of
milliseconds here (the fixed cost of a load is then small beside the part that
grows); quadratic work would make the ratio about 4, linear work about 2.

Times are CPU seconds of this process (``time.process_time``: other processes
on a shared machine do not count), the best of 5 loads of each size, n and 2n
taking turns, with the garbage collector held off; a ratio out of bounds is
measured up to twice more before it fails.  Run with ``-s`` to see the figures.
"""

from __future__ import annotations

import base64
import gc
import json
import struct
import time
import warnings
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import animkit
import tds_writer as tw
from animkit.errors import FormatError
from animkit.io.x import from_bytes as x_from_bytes
from animkit.io.x import mszip
from animkit.io.x.transcode import text_to_binary
from helpers import corpus_dir
from test_md2 import write_md2
from test_md3 import surface, write_md3

RATIO_LIMIT = 3.0
"""Linear growth doubles the time; quadratic quadruples it.  3 leaves room for noise."""
RATIO_FLOOR = 1.2
"""The larger input must take clearly longer, or the case is not measuring what grows."""


def _seconds(load: Callable[[], object]) -> float:
    """CPU seconds of one load, with the cyclic garbage collector held off.

    A full collection walks every object the test session holds (hundreds of
    milliseconds late in a full run) and lands in whichever load happens to
    cross the threshold: it is the session's size, not the file's, so it is
    kept out of the measurement.
    """
    gc.collect()
    gc.disable()
    try:
        start = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                load()
            except FormatError:
                pass  # refusing the input is a fine outcome; how long it took is what is measured
        return time.process_time() - start
    finally:
        gc.enable()


def _ratio(small: Callable[[], object], large: Callable[[], object]) -> tuple[float, float]:
    """Best of 5 CPU times of each loader, taking turns (after one warm-up each: imports, tables)."""
    _seconds(small), _seconds(large)
    t1 = t2 = float("inf")
    for _ in range(5):
        t1 = min(t1, _seconds(small))
        t2 = min(t2, _seconds(large))
    return t1, t2


def assert_linear(case: str, build: Callable[[int], Callable[[], object]], n: int) -> None:
    """``build(n)`` returns a loader of an input of size ~n; the 2n one must take < 3x as long.

    A ratio outside (RATIO_FLOOR, RATIO_LIMIT) is measured up to twice more, at
    twice the size when it was too low (a fixed cost or a noisy moment weighed
    too much), before it fails: a parser that really grows too fast fails all three.
    """
    for _attempt in range(3):
        t1, t2 = _ratio(build(n), build(2 * n))
        ratio = t2 / t1
        print(f"\n{case}: n={n} t(n)={t1 * 1e3:.1f} ms t(2n)={t2 * 1e3:.1f} ms ratio={ratio:.2f}")
        if RATIO_FLOOR < ratio < RATIO_LIMIT:
            return
        if ratio <= RATIO_FLOOR:
            n *= 2
    assert ratio < RATIO_LIMIT, f"{case}: time x{ratio:.2f} for twice the input ({t1:.3f} s -> {t2:.3f} s)"
    assert ratio > RATIO_FLOOR, f"{case}: time x{ratio:.2f} only: the input does not dominate the load"


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _on_disk(tmp_path: Path, name: str, data: bytes) -> Callable[[], object]:
    """A loader of ``data`` written to ``tmp_path / name`` (through the registry, as a user loads it)."""
    path = _write(tmp_path / name, data)
    return lambda: animkit.load(path)


def _assert_kind_linear(tmp_path: Path, ext: str, kind: str, data: Callable[[int], bytes], n: int) -> None:
    """``assert_linear`` of a parametrized ``kind``: ``data(size)`` loaded from ``<kind>-<size><ext>`` (spaces as
    '_'), reported as '<ext> <kind>'."""
    assert_linear(f"{ext} {kind}", lambda size: _on_disk(tmp_path, f"{kind}-{size}{ext}".replace(" ", "_"), data(size)),
                  n)


# -- DirectX .x: text (both tokenizers), binary, MSZIP ----------------------------------------------------


def _cube() -> bytes:
    return (corpus_dir() / "assimp" / "X" / "test_cube_text.x").read_bytes()


def _x_text(kind: str, n: int) -> bytes:
    """A valid cube .x with about n bytes of adversarial text of ``kind`` added."""
    cube = _cube()
    at = cube.index(b"Frame")
    if kind == "separators":  # a run between two tokens and NUL padding at the end
        return cube[:at] + b" ,;\t\r\n" * (n // 12) + cube[at:] + b"\0" * (n // 2)
    if kind == "comments":  # long ones (a memchr-speed scan, whose time moves with the memory system) and short ones
        return (cube[:at] + (b"// " + b"c" * 60 + b"\n") * (n // 256) + (b"# " + b"d" * 60 + b"\n") * (n // 512)
                + b"//c\n# c\n" * (n // 16) + cube[at:])
    if kind == "tiny objects":  # unknown templates, skipped and counted
        return cube + b"Junk{1;}\n" * (n // 9)
    if kind == "numbers":  # one mesh of many vertices and faces
        v = n // 40
        verts = b"".join(b"%d.5;-%d.25;0.125;," % (i, i) for i in range(v))
        faces = b"".join(b"3;%d,%d,%d;," % (i, (i + 1) % v, (i + 2) % v) for i in range(v))
        return cube[:at] + b"Mesh big {\n%d;\n" % v + verts[:-1] + b";\n%d;\n" % v + faces[:-1] + b";\n}\n" + cube[at:]
    if kind == "backtracking":  # '1#AE1#AE...' glued to a name: once exponential; a FormatError now
        return cube + b"Header {" + b"1#AE" * (n // 4) + b"x }\n"
    raise ValueError(kind)


X_TEXT_SIZES = {"separators": (8_000_000, 1_000_000), "comments": (8_000_000, 1_000_000), "tiny objects": (60_000, 60_000),
                "numbers": (1_600_000, 600_000), "backtracking": (8_000_000, 250_000)}
"""n per kind for (the compiled tokenizer, the regex reference): the compiled one is the faster by far.  The regex
one's backtracking text costs 32 ns a byte up to 500 KB and 51-56 from 1 MB (its token lists outgrow the cache), so
it is measured below that step: at 1M its t(n) fell on either side of it, ratios 1.9 or 3.5."""


@pytest.mark.parametrize("kind", list(X_TEXT_SIZES))
def test_x_text(kind: str, tokenizer: str) -> None:
    n = X_TEXT_SIZES[kind][tokenizer == "regex"]
    def build(size: int) -> Callable[[], object]:
        # the header and the body apart, as animkit.load reads a file: from_bytes(data) alone copies data[16:], and
        # that fresh buffer of 12 MB or more is mapped anew (page faults) on every load past glibc's mmap threshold,
        # a step in the allocator (3.1x for 2x bytes at 8M here and in CI) and not growth in the tokenizer
        data = _x_text(kind, size)
        head, body = data[:16], data[16:]
        return lambda: x_from_bytes(head, body=body)

    assert_linear(f".x text {kind} ({tokenizer})", build, n)


@pytest.mark.parametrize("kind, n", [("tiny objects", 30_000), ("numbers", 2_000_000)])
def test_x_binary(kind: str, n: int) -> None:
    def build(size: int) -> Callable[[], object]:
        data = text_to_binary(_x_text(kind, size), 32, False)
        return lambda: x_from_bytes(data)

    assert_linear(f".x binary {kind}", build, n)


def _mszip_blocks(body: bytes, block: int) -> bytes:
    """A tzip file of ``body`` in MSZIP blocks of ``block`` bytes (each with the previous 32 KiB as history)."""
    out, done = [struct.pack("<I", len(body) + 16)], 0
    while done < len(body):
        chunk = body[done:done + block]
        comp = zlib.compressobj(6, zlib.DEFLATED, -15, zdict=body[max(0, done - mszip.WINDOW):done] or None) \
            if done else zlib.compressobj(6, zlib.DEFLATED, -15)
        deflated = comp.compress(chunk) + comp.flush()
        out.append(struct.pack("<HH", len(chunk), len(deflated) + 2) + b"CK" + deflated)
        done += len(chunk)
    return b"xof 0303tzip0032" + b"".join(out)


@pytest.mark.parametrize("kind, n", [("tiny blocks", 60_000), ("zero padding", 16_000_000)])
def test_x_mszip(kind: str, n: int) -> None:
    def build(size: int) -> Callable[[], object]:
        if kind == "tiny blocks":  # 64-byte blocks: the per-block cost (history, header checks) dominates
            data = _mszip_blocks(_x_text("tiny objects", size)[16:], 64)
        else:  # a small file inflating to ``size`` bytes of NUL after the cube
            data = mszip_zeros(size)
        return lambda: x_from_bytes(data, max_inflated_bytes=1 << 30)

    assert_linear(f".x MSZIP {kind}", build, n)


def mszip_zeros(size: int) -> bytes:
    from test_x_hostile import _zeros_file

    return _zeros_file(_cube()[16:], size)


# -- 3D Studio .3ds -----------------------------------------------------------------------------------------


def _tds(kind: str, n: int) -> bytes:
    if kind == "tiny chunks":  # unknown 6-byte chunks inside an object and in the editor section
        junk = tw.chunk(0x7777) * n
        points = tw.chunk(0x4110, struct.pack("<H", 3) + np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "<f4").tobytes())
        faces = tw.chunk(0x4120, struct.pack("<H4H", 1, 0, 1, 2, 7))
        return tw.file([tw.chunk(0x4000, tw.cstr("box"), tw.chunk(0x4100, b"", junk, points, faces)), junk])
    if kind == "objects":  # many one-triangle objects, each in its own keyframer node
        objs = [tw.tri_object(f"o{i}", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)]) for i in range(n)]
        nodes = [tw.node(f"o{i}", node_id=i) for i in range(n)]
        return tw.file(objs, nodes)
    if kind == "materials":  # one object whose every face has its own material
        verts = [(i % 97, i // 97, (i * 7) % 5) for i in range(n + 2)]
        faces = [(i, i + 1, i + 2) for i in range(n)]
        mats = [tw.material(f"m{i}") for i in range(n)]
        return tw.file(mats + [tw.tri_object("many", verts, faces, groups=[(f"m{i}", [i]) for i in range(n)])])
    if kind == "fan":  # every face around vertex 0, one smoothing group
        return tw.file([tw.fan("fan", n, smoothing=[1] * (n - 1))])
    if kind == "fan of masks":  # every face around vertex 0, each its own mask: n^2 pairs of masks, refused
        return tw.file([tw.fan("fan", n, smoothing=np.arange(1, n))])
    if kind == "deep mirrored chain":  # each node a child of the one before, each with a mirrored mesh
        mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
        objs = [tw.tri_object(f"o{i}", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)], matrix=mirror) for i in range(n)]
        nodes = [tw.node(f"o{i}", node_id=i, parent=0xFFFF if i == 0 else i - 1) for i in range(n)]
        return tw.file(objs, nodes)
    if kind == "pivots":  # n keyframer nodes naming one object of n / 2 vertices, each at its own pivot (refused)
        ring = [(np.cos(a), np.sin(a), 0.1 * a) for a in np.linspace(0, 6.0, n // 2)]
        obj = tw.tri_object("o", ring, [(0, i + 1, i + 2) for i in range(n // 2 - 2)])
        return tw.file([obj], [tw.node("o", node_id=i, pivot=(0.01 * i, 0, 0)) for i in range(n)])
    raise ValueError(kind)


@pytest.mark.parametrize("kind, n", [("tiny chunks", 15_000), ("objects", 60), ("materials", 60), ("fan", 30_000),
                                     ("fan of masks", 30_000), ("deep mirrored chain", 80), ("pivots", 2_000)])
def test_3ds(kind: str, n: int, tmp_path: Path) -> None:
    assert_linear(f".3ds {kind}", lambda size: _on_disk(tmp_path, f"{kind}-{size}.3ds".replace(" ", "_"), _tds(kind, size)), n)


def test_3ds_an_object_at_too_many_pivots_is_refused(tmp_path: Path) -> None:
    """Each pivot is a copy of the object's vertices: 2,000 pivots of a 1,000-vertex object are refused before any
    is built; 200 of a 100-vertex one load, a mesh each."""
    from animkit.io.tds.convert import INSTANCE_BASE

    with pytest.raises(FormatError, match=rf"'o' \(id \d+\): the objects at \d+ distinct pivots need more than "
                                          rf"{INSTANCE_BASE + 16 * 1000} vertices") as info:
        animkit.load(_write(tmp_path / "many.3ds", _tds("pivots", 2000)))
    assert info.value.offset is not None
    assert len(animkit.load(_write(tmp_path / "some.3ds", _tds("pivots", 200))).meshes) == 200


# -- Quake 2 .md2, Quake 3 .md3 -----------------------------------------------------------------------------


def _md2(frames: int, named: bool) -> bytes:
    """``frames`` frames of 3 vertices; each frame its own clip when ``named`` (distinct names), else one clip."""
    rng = np.random.default_rng(0)
    packed = rng.integers(0, 256, (frames, 3, 4)).astype(np.uint8)
    names = [(f"f{i}x" if named else f"run{i % 100:02d}") for i in range(frames)]
    return write_md2([((0.1, 0.1, 0.1), (0, 0, 0), names[i], packed[i]) for i in range(frames)],
                     [(0, 0), (63, 0), (0, 63)], [(0, 1, 2, 0, 1, 2)], skins=[])


@pytest.mark.parametrize("named, n", [(True, 1_000), (False, 20_000)], ids=["a clip per frame", "one long clip"])
def test_md2_many_frames(named: bool, n: int, tmp_path: Path) -> None:
    assert_linear(f".md2 {'clip per frame' if named else 'many frames'}",
                  lambda size: _on_disk(tmp_path, f"m{size}.md2", _md2(size, named)), n)


def _md3(frames: int) -> bytes:
    """``frames`` frames (up to ioq3's 1,024), 2 surfaces of 400 vertices, 16 tags spinning 170 degrees a frame."""
    rng = np.random.default_rng(1)
    surfaces = [surface(f"s{k}", rng.integers(-2000, 2000, (frames, 400, 3)), [(0, 1, 2)] * 50,
                        normal=rng.integers(0, 65536, (frames, 400))) for k in range(2)]
    angles = np.radians(170.0) * np.arange(frames)
    spin = np.zeros((frames, 3, 3))
    spin[:, 0, 0], spin[:, 0, 1], spin[:, 1, 0], spin[:, 1, 1], spin[:, 2, 2] = (np.cos(angles), np.sin(angles),
                                                                                 -np.sin(angles), np.cos(angles), 1.0)
    tags = {f"tag_{t}": rng.normal(size=(frames, 3)) for t in range(16)}
    return write_md3(frames, tags, surfaces, axes={name: spin for name in tags})


def test_md3_frames_and_spinning_tags(tmp_path: Path) -> None:
    assert_linear(".md3 frames + 16 spinning tags", lambda size: _on_disk(tmp_path, f"m{size}.md3", _md3(size)), 100)


# -- Quake 3 player folders: animation.cfg and .skin text -----------------------------------------------------


def _player(tmp_path: Path, kind: str, n: int) -> Callable[[], object]:
    """A synthetic player folder whose animation.cfg (comment and blank-line padding, many unknown option words)
    or lower_default.skin (many surface lines) holds about n bytes."""
    from test_md3_player import CFG_EXAMPLE, write_player

    folder = tmp_path / f"{kind}-{n}".replace(" ", "_")
    cfg = CFG_EXAMPLE
    if kind == "cfg comments":
        cfg = CFG_EXAMPLE.replace("sex m\n", "sex m\n" + ("// " + "c" * 40 + "\n\n  \t\n") * (n // 48), 1)
    elif kind == "cfg words":  # each one an unknown option word, skipped (one warning for all)
        cfg = CFG_EXAMPLE.replace("sex m\n", "sex m\n" + "junk " * (n // 5) + "\n", 1)
    write_player(folder, cfg)
    if kind == "skin lines":
        (folder / "lower_default.skin").write_text("".join(f"s{i},models/players/x/t{i}.tga\n" for i in range(n // 28)))
    return lambda: animkit.load(folder)


@pytest.mark.parametrize("kind, n", [("cfg comments", 400_000), ("cfg words", 200_000), ("skin lines", 400_000)])
def test_q3player(kind: str, n: int, tmp_path: Path) -> None:
    assert_linear(f"q3player {kind}", lambda size: _player(tmp_path, kind, size), n)


def test_q3player_text_files_past_the_cap_are_refused(tmp_path: Path) -> None:
    from animkit.io.quake.player import MAX_TEXT_FILE
    from test_md3_player import CFG_EXAMPLE, write_player

    write_player(tmp_path / "p", CFG_EXAMPLE + "//" * MAX_TEXT_FILE)
    with pytest.raises(FormatError, match=r"animation.cfg is \d+ bytes; animkit reads at most") as info:
        animkit.load(tmp_path / "p")
    assert info.value.offset == MAX_TEXT_FILE


# -- Biovision .bvh -----------------------------------------------------------------------------------------


def _bvh(kind: str, n: int) -> bytes:
    head = "HIERARCHY\nROOT hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    if kind == "blank lines":  # padding inside the hierarchy (the MOTION search rescanned it per line)
        return (head + "\n \t\n" * (n // 4) + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0\n").encode()
    if kind == "deep joints":  # a chain of n joints, each one level deeper
        text = head + "".join(f"JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n" for i in range(n))
        text += "End Site\n{\nOFFSET 0 1 0\n}\n" + "}\n" * (n + 1)
        return (text + "MOTION\nFrames: 2\nFrame Time: 0.1\n" + ("0 " * (6 + 3 * n) + "\n") * 2).encode()
    if kind == "frames":  # many frames, numbers spread over many lines with runs of blanks
        return (head + f"}}\nMOTION\nFrames: {n}\nFrame Time: 0.01\n" + "1.5 \t -2  \n 3 4.25\n\n 5 6\n" * n).encode()
    raise ValueError(kind)


@pytest.mark.parametrize("kind, n", [("blank lines", 600_000), ("deep joints", 100), ("frames", 30_000)])
def test_bvh(kind: str, n: int, tmp_path: Path) -> None:
    assert_linear(f".bvh {kind}", lambda size: _on_disk(tmp_path, f"{kind}-{size}.bvh".replace(" ", "_"), _bvh(kind, size)), n)


# -- glTF 2.0: .gltf (JSON, data URI) and .glb ---------------------------------------------------------------


def _gltf_doc(kind: str, n: int) -> tuple[dict, bytes]:
    """(document, binary buffer) of an adversarial glTF with ``n`` of something."""
    if kind == "animated nodes":  # n nodes, a channel with a 2-key sampler each, accessors all tiny
        times = np.array([0.0, 1.0], np.float32).tobytes()
        values = np.array([[0, 0, 0], [1, 2, 3]], np.float32).tobytes()
        buf = times + values
        views = [{"buffer": 0, "byteOffset": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": 24}]
        accessors = [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
                     {"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3"}]
        samplers = [{"input": 0, "output": 1} for _ in range(n)]
        channels = [{"sampler": i, "target": {"node": i, "path": "translation"}} for i in range(n)]
        nodes = [{"name": f"n{i}"} for i in range(n)]
        doc = {"bufferViews": views, "accessors": accessors, "nodes": nodes, "scenes": [{"nodes": list(range(n))}],
               "animations": [{"samplers": samplers, "channels": channels}]}
    elif kind == "shared output":  # n channels of one sampler of n / 16 keys: each copied them (n * n bytes) before
        k = n // 16  # (its arrays stay under glibc's mmap threshold: page faults would weigh on one size only)
        times, values = np.arange(k, dtype=np.float32), np.tile(np.float32([1, 2, 3]), (k, 1))
        buf = times.tobytes() + values.tobytes()
        views = [{"buffer": 0, "byteOffset": 0, "byteLength": 4 * k}, {"buffer": 0, "byteOffset": 4 * k, "byteLength": 12 * k}]
        accessors = [{"bufferView": 0, "componentType": 5126, "count": k, "type": "SCALAR", "min": [0], "max": [k - 1]},
                     {"bufferView": 1, "componentType": 5126, "count": k, "type": "VEC3"}]
        channels = [{"sampler": 0, "target": {"node": 0, "path": "translation"}}] * n
        doc = {"bufferViews": views, "accessors": accessors, "nodes": [{"name": "n"}], "scenes": [{"nodes": [0]}],
               "animations": [{"samplers": [{"input": 0, "output": 1}], "channels": channels}]}
    elif kind == "synthetic roots":  # every node marked as the writer's synthetic root (fold_holders' worst case)
        nodes = [{"name": f"r{i}", "children": [n + i], "extras": {"animkit": {"synthetic_root": True}}} for i in range(n)]
        nodes += [{"name": f"c{i}"} for i in range(n)]
        doc, buf = {"nodes": nodes, "scenes": [{"nodes": list(range(n))}]}, b"\0" * 4
    elif kind == "deep chain":
        nodes = [{"name": f"n{i}", "children": [i + 1], "translation": [0, 1, 0]} for i in range(n - 1)] + [{"name": "leaf"}]
        doc, buf = {"nodes": nodes, "scenes": [{"nodes": [0]}]}, b"\0" * 4
    elif kind == "shared image":  # n materials naming one embedded image of 100n bytes (was a copy per material)
        buf = bytes(100 * n)
        mats = [{"name": f"m{i}", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}} for i in range(n)]
        doc = {"bufferViews": [{"buffer": 0, "byteLength": len(buf)}], "images": [{"bufferView": 0, "mimeType": "image/png"}],
               "textures": [{"source": 0}], "materials": mats, "nodes": [{"name": "n"}], "scenes": [{"nodes": [0]}]}
    elif kind == "skinned meshes":  # n one-triangle skinned meshes, a node each, and 8n plain nodes (validate's skin
        # check looked through every node for each skinned mesh)
        one = (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes() + bytes(12)
               + np.tile(np.array([1, 0, 0, 0], np.float32), (3, 1)).tobytes())  # POSITION, JOINTS_0 (u8), WEIGHTS_0
        buf = np.eye(4, dtype=np.float32).tobytes() + one * n
        views = [{"buffer": 0, "byteLength": 64}]
        accessors = [{"bufferView": 0, "componentType": 5126, "count": 1, "type": "MAT4"}]
        for i in range(n):
            at = 64 + 96 * i
            views += [{"buffer": 0, "byteOffset": at + a, "byteLength": b} for a, b in ((0, 36), (36, 12), (48, 48))]
            accessors += [{"bufferView": 3 * i + 1, "componentType": 5126, "count": 3, "type": "VEC3",
                           "min": [0, 0, 0], "max": [1, 1, 0]},
                          {"bufferView": 3 * i + 2, "componentType": 5121, "count": 3, "type": "VEC4"},
                          {"bufferView": 3 * i + 3, "componentType": 5126, "count": 3, "type": "VEC4"}]
        meshes = [{"primitives": [{"attributes": {"POSITION": 3 * i + 1, "JOINTS_0": 3 * i + 2, "WEIGHTS_0": 3 * i + 3}}]}
                  for i in range(n)]
        nodes = ([{"name": "joint"}] + [{"name": f"m{i}", "mesh": i, "skin": 0} for i in range(n)]
                 + [{"name": f"p{i}"} for i in range(8 * n)])
        doc = {"bufferViews": views, "accessors": accessors, "meshes": meshes, "nodes": nodes,
               "skins": [{"joints": [0], "inverseBindMatrices": 0}], "scenes": [{"nodes": list(range(len(nodes)))}]}
    elif kind == "primitives x nodes":  # n nodes on one mesh of n primitives: n^2 child nodes to make (refused)
        buf = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes() * n
        doc = {"bufferViews": [{"buffer": 0, "byteOffset": 36 * i, "byteLength": 36} for i in range(n)],
               "accessors": [{"bufferView": i, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0],
                              "max": [1, 1, 0]} for i in range(n)],
               "meshes": [{"primitives": [{"attributes": {"POSITION": i}} for i in range(n)]}],
               "nodes": [{"name": f"n{i}", "mesh": 0} for i in range(n)], "scenes": [{"nodes": list(range(n))}]}
    elif kind == "shared skinned mesh":  # n nodes on one skinned mesh of 20n vertices (its joints checked per node)
        v = 20 * n
        buf = (np.eye(4, dtype=np.float32).tobytes() + bytes(16 * v)  # POSITION (0), JOINTS_0 (u8 0)
               + np.tile(np.array([1, 0, 0, 0], np.float32), (v, 1)).tobytes())
        views = [{"buffer": 0, "byteOffset": a, "byteLength": b} for a, b in ((0, 64), (64, 12 * v), (64 + 12 * v, 4 * v),
                                                                             (64 + 16 * v, 16 * v))]
        accessors = [{"bufferView": 0, "componentType": 5126, "count": 1, "type": "MAT4"},
                     {"bufferView": 1, "componentType": 5126, "count": v, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]},
                     {"bufferView": 2, "componentType": 5121, "count": v, "type": "VEC4"},
                     {"bufferView": 3, "componentType": 5126, "count": v, "type": "VEC4"}]
        nodes = [{"name": "joint"}] + [{"name": f"m{i}", "mesh": 0, "skin": 0} for i in range(n)]
        doc = {"bufferViews": views, "accessors": accessors, "nodes": nodes, "scenes": [{"nodes": list(range(n + 1))}],
               "meshes": [{"primitives": [{"attributes": {"POSITION": 1, "JOINTS_0": 2, "WEIGHTS_0": 3}}]}],
               "skins": [{"joints": [0], "inverseBindMatrices": 0}]}
    else:
        raise ValueError(kind)
    doc = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": len(buf)}], **doc}
    return doc, buf


def _gltf_file(kind: str, n: int, glb: bool) -> bytes:
    doc, buf = _gltf_doc(kind, n)
    if not glb:
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
        return json.dumps(doc, indent=2).encode()
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    buf += b"\0" * (-len(buf) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(buf), b"BIN\0") + buf
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


@pytest.mark.parametrize("kind, n", [("animated nodes", 300), ("synthetic roots", 1_000), ("deep chain", 2_000),
                                     ("shared output", 32_000), ("shared image", 1_000), ("skinned meshes", 500),
                                     ("shared skinned mesh", 3_000), ("primitives x nodes", 400)])
@pytest.mark.parametrize("glb", [False, True], ids=["gltf", "glb"])
def test_gltf(kind: str, n: int, glb: bool, tmp_path: Path) -> None:
    ext = ".glb" if glb else ".gltf"
    assert_linear(f"{ext} {kind}", lambda size: _on_disk(tmp_path, f"{kind}-{size}{ext}".replace(" ", "_"),
                                                         _gltf_file(kind, size, glb)), n)


def test_gltf_nodes_on_a_mesh_of_many_primitives_past_their_share_are_refused(tmp_path: Path) -> None:
    """400 nodes on a mesh of 400 primitives (106 KB) would make 159,600 child nodes (0.73 s): refused before any
    node is made; 100 on 100 load, 9,900 child nodes."""
    from animkit.io.gltf.reader import PRIMITIVE_NODES_BASE

    with pytest.raises(FormatError, match=rf"need 159600 nodes for them, more than {PRIMITIVE_NODES_BASE + 16 * 800} "):
        animkit.load(_write(tmp_path / "many.glb", _gltf_file("primitives x nodes", 400, True)))
    assert len(animkit.load(_write(tmp_path / "some.glb", _gltf_file("primitives x nodes", 100, True))).nodes) == 10_000


# -- FBX: ASCII numbers and comments, binary records, many Models, 6.x Take keys -------------------------------------------


def _fbx(kind: str, n: int) -> bytes:
    import fbx_writer as fw
    from test_fbx import model

    if kind == "ascii mesh":  # one mesh of n control points in triangles; long number runs over many lines
        v = np.arange(3 * n, dtype=np.float64) * 0.5
        pvi = np.arange(n - n % 3, dtype=np.int32).reshape(-1, 3)
        pvi[:, 2] = ~pvi[:, 2]
        geo = fw.obj("Geometry", 20, "G", "Mesh", fw.arr("Vertices", v), fw.arr("PolygonVertexIndex", pvi, "i4"))
        text = fw.ascii(fw.scene([model(10, "M"), geo], [(10, 0), (20, 10)])).decode()
        return text.replace(",", ",\n ;c\n", n // 4).encode()  # comments and line breaks inside the first run
    if kind == "ascii blank-separated":  # n numbers without commas: each its own token after a failed run scan
        text = fw.ascii(fw.scene([model(10, "M")], [(10, 0)])).decode()
        return (text + "\nJunk: " + "1 " * n + "\n").encode()
    if kind == "binary records":  # n small unknown objects (each a record with children and a null record)
        objs = [("Junk", [fw.L(1000 + i), "j\x00\x01Junk", ""], [fw.field("V", 1.5)]) for i in range(n)]
        return fw.binary(fw.scene([model(10, "M"), *objs], [(10, 0)]), 7500)
    if kind == "models":  # n Models in a chain of parents, the deepest first in the file
        objs = [model(10 + i, f"m{i}", fw.P("Lcl Translation", "Lcl Translation", 1.0, 0.0, 0.0)) for i in range(n)]
        conns = [(10 + i, 10 + i - 1 if i else 0) for i in range(n)]
        return fw.binary(fw.scene(objs[::-1], conns[::-1]))
    if kind == "take keys":  # a 6.1 Take of n keys: linear, constant, cubic with slopes and automatic
        from test_fbx_features import C, _axis, _take61

        cycle = [[C("L")], [C("C"), C("n")], [C("U"), C("s"), 0.5, -0.5, C("n")], [C("U"), C("a"), C("n")]]
        keys = [v for i in range(n) for v in (fw.L(i * 1539538600), float(i % 7), *cycle[i % 4])]
        return fw.ascii(_take61([_axis("X", 0.0, keys)], local=(0, n * 1539538600)), 6100)
    if kind == "instanced geometry":  # n Models sharing one Geometry of 3n control points in triangles (refused)
        v = np.arange(9 * n, dtype=np.float64)
        pvi = np.arange(3 * n, dtype=np.int32).reshape(-1, 3)
        pvi[:, 2] = ~pvi[:, 2]
        geo = fw.obj("Geometry", 20, "G", "Mesh", fw.arr("Vertices", v), fw.arr("PolygonVertexIndex", pvi, "i4"))
        return fw.binary(fw.scene([geo] + [model(1000 + i, f"m{i}") for i in range(n)],
                                  [(1000 + i, 0) for i in range(n)] + [(20, 1000 + i) for i in range(n)]))
    if kind == "shared video":  # n Models, each its own Material on one Texture whose Video holds 200n bytes (base64)
        content = base64.b64encode(b"\x89PNG\r\n\x1a\n" + bytes(200 * n)).decode()
        objs = [fw.cube_geometry(20), fw.obj("Texture", 60, "t", "", fw.field("RelativeFilename", "skin.png")),
                fw.obj("Video", 61, "v", "Clip", fw.field("RelativeFilename", "skin.png"), fw.field("Content", content))]
        conns = [(61, 60)]
        for i in range(n):
            objs += [model(1000 + i, f"m{i}"), fw.obj("Material", 100_000 + i, f"M{i}", "")]
            conns += [(1000 + i, 0), (20, 1000 + i), (100_000 + i, 1000 + i), (60, 100_000 + i, "DiffuseColor")]
        return fw.ascii(fw.scene(objs, conns))
    raise ValueError(kind)


@pytest.mark.parametrize("kind, n", [("ascii mesh", 20_000), ("ascii blank-separated", 20_000), ("binary records", 4_000),
                                     ("models", 400), ("take keys", 4_000), ("shared video", 300),
                                     ("instanced geometry", 2_000)])
def test_fbx(kind: str, n: int, tmp_path: Path) -> None:
    assert_linear(f".fbx {kind}", lambda size: _on_disk(tmp_path, f"{kind}-{size}.fbx".replace(" ", "_"), _fbx(kind, size)), n)


def test_fbx_geometry_instanced_past_its_share_is_refused(tmp_path: Path) -> None:
    """2,000 Models on one Geometry of 6,000 control points (12M vertices from 500 KB) are refused once the copies
    pass 2^20 + 16 x 6,000 vertices (the fixed cap was 2^26, some 1.3 GB); 100 Models on 300 load, a mesh each."""
    from animkit.io.fbx.convert import INSTANCE_BASE

    with pytest.raises(FormatError, match=rf"more than {INSTANCE_BASE + 16 * 6000} vertices in all, 16 x the "
                                          r"geometries' 6000 plus") as err:
        animkit.load(_write(tmp_path / "many.fbx", _fbx("instanced geometry", 2000)))
    assert err.value.offset is not None or err.value.line is not None  # the Model whose mesh passed the cap
    assert len(animkit.load(_write(tmp_path / "some.fbx", _fbx("instanced geometry", 100))).meshes) == 100


# -- Doom 3 MD5: blank lines, many joints, frames x joints, weights per vertex -------------------------------


def _md5_mesh(kind: str, n: int) -> str:
    """An .md5mesh with n of something: blank lines or comments before the first key, joints, weights per vertex."""
    joints = n if kind == "joints" else 2
    lines = [f'"j{i}" {i - 1} ( {i} 0 0 ) ( 0 0 {0.01 * (i % 50)} )' for i in range(joints)]
    if kind == "weights":  # n verts of 4 weights each, every weight on its own (cycled) joint
        verts = [f"vert {i} ( 0.5 0.5 ) {4 * i} 4" for i in range(n)]
        weights = [f"weight {i} {i % 2} 0.25 ( {i % 7} 1 0 )" for i in range(4 * n)]
        tris = [f"tri {i} {i} {(i + 1) % n} {(i + 2) % n}" for i in range(n)]
    else:
        verts, weights, tris = ["vert 0 ( 0 0 ) 0 1", "vert 1 ( 1 0 ) 0 1", "vert 2 ( 0 1 ) 0 1"], \
            ["weight 0 0 1 ( 0 0 0 )"], ["tri 0 0 1 2"]
    blank = {"blank lines": "\n \t\n" * (n // 4), "comments": "// c\n" * (n // 5)}.get(kind, "")  # comments: then a string
    return (f"MD5Version 10\n{blank}commandline \"\"\nnumJoints {joints}\nnumMeshes 1\njoints {{\n" + "\n".join(lines)
            + f'\n}}\nmesh {{\nshader "s"\nnumverts {len(verts)}\n' + "\n".join(verts) + f"\nnumtris {len(tris)}\n"
            + "\n".join(tris) + f"\nnumweights {len(weights)}\n" + "\n".join(weights) + "\n}\n")


def _md5_anim(joints: int, frames: int, animated: int) -> str:
    """An .md5anim of a joint chain where the first ``animated`` joints animate Tx and Qz."""
    hierarchy = "\n".join(f'"j{i}" {i - 1} {33 if i < animated else 0} {2 * i if i < animated else 0}'
                          for i in range(joints))
    base = "( 0 0 0 ) ( 0 0 0 )\n" * joints
    values = " ".join(["0.5 0.1"] * animated)
    body = "".join(f"frame {k} {{\n{values}\n}}\n" for k in range(frames))
    return (f"MD5Version 10\nnumFrames {frames}\nnumJoints {joints}\nframeRate 24\nnumAnimatedComponents {2 * animated}\n"
            f"hierarchy {{\n{hierarchy}\n}}\nbaseframe {{\n{base}}}\n{body}")


@pytest.mark.parametrize("kind, n", [("blank lines", 400_000), ("comments", 400_000), ("joints", 3_000),
                                     ("weights", 6_000)])
def test_md5mesh(kind: str, n: int, tmp_path: Path) -> None:
    _assert_kind_linear(tmp_path, ".md5mesh", kind, lambda size: _md5_mesh(kind, size).encode(), n)


@pytest.mark.parametrize("kind, n", [("frames x joints", 600), ("animated joints", 600)])
def test_md5anim(kind: str, n: int, tmp_path: Path) -> None:
    """frames x joints: n joints, n frames, one joint animated (the frame arrays were frames x joints);
    animated joints: n joints, all animated, 100 frames."""
    def text(size: int) -> bytes:
        return (_md5_anim(size, size, 1) if kind == "frames x joints" else _md5_anim(size, 100, size)).encode()

    _assert_kind_linear(tmp_path, ".md5anim", kind, text, n)


def test_md5_one_vertex_with_many_weights_is_refused_in_linear_time(tmp_path: Path) -> None:
    """n verts, the last with n weights: verts x largest weight count grew as n^2 (300 MB at 61 KB); refused."""
    text = _one_vertex_many_weights
    with pytest.raises(FormatError, match=r"vert 1999 has 2000 weights: 2000 vertices x 2000 influence slots") as info:
        animkit.load(_write(tmp_path / "many.md5mesh", text(2000).encode()))
    assert info.value.line == 2008  # the last vert (9 lines of header and joints before vert 0)
    assert_linear(".md5mesh one vertex, many weights (refused)",
                  lambda size: _on_disk(tmp_path, f"many-{size}.md5mesh", text(size).encode()), 20_000)


def _one_vertex_many_weights(n: int) -> str:
    verts = "\n".join(f"vert {i} ( 0 0 ) {i} 1" for i in range(n - 1)) + f"\nvert {n - 1} ( 0 0 ) 0 {n}"
    weights = "\n".join(f"weight {i} 0 1 ( 0 0 0 )" for i in range(n))
    return (f'MD5Version 10\nnumJoints 1\nnumMeshes 1\njoints {{\n"r" -1 ( 0 0 0 ) ( 0 0 0 )\n}}\nmesh {{\n'
            f"numverts {n}\n{verts}\nnumtris 0\nnumweights {n}\n{weights}\n}}\n")


@pytest.mark.parametrize("case", ["md5anim frames x joints", "md5mesh one vertex, many weights", "dae many inputs",
                                  "glb shared image", "fbx shared video", "3ds pivots"])
def test_memory_stays_in_proportion_to_the_file(case: str, tmp_path: Path) -> None:
    """Peak traced memory of a load under 8 MiB + 20x the file.  Before the fixes (same files): 108 MiB for the
    87 KB anim (frames x joints x 6 float64), 737 MiB for the 99 KB mesh (verts x largest weight count slots),
    35 MiB for the 46 KB document (every VERTEX input expanding every <vertices> input), 100 MiB for the 178 KB .glb
    (a copy of its 100 KB image for each of the 1,000 materials naming it), 56 MiB for the 231 KB .fbx (the same of
    its Video for 500 Materials), 993 MiB for the 112 KB .3ds (its object built at each of 2,000 pivots)."""
    import tracemalloc

    name, data = {"md5anim frames x joints": ("a.md5anim", _md5_anim(1500, 1500, 1).encode()),
                  "md5mesh one vertex, many weights": ("m.md5mesh", _one_vertex_many_weights(2000).encode()),
                  "dae many inputs": ("i.dae", _dae("many inputs", 300)),
                  "glb shared image": ("s.glb", _gltf_file("shared image", 1000, True)),
                  "fbx shared video": ("v.fbx", _fbx("shared video", 500)),
                  "3ds pivots": ("p.3ds", _tds("pivots", 2000))}[case]
    path = _write(tmp_path / name, data)
    tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                animkit.load(path)
            except FormatError:
                pass  # the weights case is refused (test_md5_one_vertex_with_many_weights_is_refused_in_linear_time)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < (8 << 20) + 20 * len(data), f"{peak >> 20} MiB for a {len(data)}-byte file"


# -- COLLADA: nesting, long arrays, many inputs / sources / nodes, skeleton roots, clips, .zae inflation --------


def _dae(kind: str, n: int) -> bytes:
    import dae_writer as w

    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)
    tri = f'<triangles count="2">{w.vertex_input("q")}<p>0 1 2 0 2 3</p></triangles>'
    if kind == "deep nesting":
        nodes = "".join(f'<node id="n{k}"><translate sid="t">0 1 0</translate>' for k in range(n)) + "</node>" * n
        return w.document(nodes=nodes).encode()
    if kind == "long arrays":  # one mesh of n vertices in n - 2 fan triangles, normals and uvs
        ring = np.column_stack([np.cos(np.arange(n)), np.sin(np.arange(n)), np.zeros(n)])
        extra = w.source("uv", ring[:, :2], ("S", "T")) + w.source("nrm", np.tile([0.0, 0.0, 1.0], (n, 1)))
        fan = np.stack([np.zeros(n - 2, int), np.arange(1, n - 1), np.arange(2, n)], axis=1).reshape(-1)
        p = " ".join(map(str, np.repeat(fan, 3)))
        prim = (f'<triangles count="{n - 2}">{w.vertex_input("g")}<input semantic="NORMAL" source="#nrm" offset="1"/>'
                f'<input semantic="TEXCOORD" source="#uv" offset="2" set="0"/><p>{p}</p></triangles>')
        return w.document(geometries=w.geometry("g", ring, prim, extra),
                          nodes='<node id="n"><instance_geometry url="#g"/></node>').encode()
    if kind == "many inputs":  # n VERTEX and n TEXCOORD inputs on one primitive over a <vertices> of n inputs
        vert = '<vertices id="q-v">' + '<input semantic="POSITION" source="#q-pos"/>' * n + "</vertices>"
        inputs = (w.vertex_input("q") + '<input semantic="TEXCOORD" source="#q-pos" offset="0"/>') * n
        geo = (f'<geometry id="q"><mesh>{w.source("q-pos", quad)}{vert}<triangles count="2">{inputs}'
               "<p>0 1 2 0 2 3</p></triangles></mesh></geometry>")
        return w.document(geometries=geo, nodes='<node id="n"><instance_geometry url="#q"/></node>').encode()
    if kind == "many sources":  # n unused sources in a mesh, n geometries each instanced by its own node
        geos = "".join(w.geometry(f"q{i}", quad, tri.replace('"#q-v"', f'"#q{i}-v"'), w.source(f"s{i}", [i, 0, 0]))
                       for i in range(n))
        nodes = "".join(f'<node id="n{i}"><instance_geometry url="#q{i}"/></node>' for i in range(n))
        return w.document(geometries=geos, nodes=nodes).encode()
    if kind == "instanced nodes":  # a 3-node subtree instanced n times
        lib = ('<library_nodes><node id="tree"><translate sid="t">0 1 0</translate><node id="b1"/><node id="b2"/>'
               "</node></library_nodes>")
        nodes = "".join(f'<node id="i{k}"><translate sid="t">{k} 0 0</translate><instance_node url="#tree"/></node>'
                        for k in range(n))
        return w.document(nodes=nodes).replace("<library_visual_scenes>", lib + "<library_visual_scenes>").encode()
    if kind == "skeleton roots":  # a chain of n joints, n skin instances each naming another joint as root
        chain = "".join(f'<node id="b{i}" sid="j{i}" type="JOINT">' for i in range(n)) + "</node>" * n
        skin = w.skin("sk", "q", ["j0", f"j{n - 1}"], np.stack([np.eye(4)] * 2), [1, 1, 1, 1], [0, 0, 1, 0, 0, 0, 1, 0],
                      [1.0])
        holders = "".join(f'<node id="h{i}"><instance_controller url="#sk"><skeleton>#b{i}</skeleton>'
                          "</instance_controller></node>" for i in range(n))
        return w.document(geometries=w.geometry("q", quad, tri), controllers=skin, nodes=chain + holders).encode()
    if kind == "clips":  # n clips, each a window of the same animation of 8 channels
        anims = "".join(w.animation(f"a{i}", f"m{i}/r.ANGLE", [0.0, 1.0, 2.0], [0.0, 50.0, 10.0], "LINEAR")
                        for i in range(8))
        nodes = "".join(f'<node id="m{i}"><translate sid="t">1 0 0</translate><rotate sid="r">0 0 1 0</rotate>'
                        f'<rotate sid="q">1 0 0 30</rotate></node>' for i in range(8))
        clips = "".join(f'<animation_clip id="c{k}" start="{k % 7 * 0.1}" end="{1 + k % 5 * 0.1}">'
                        '<instance_animation url="#all"/><instance_animation url="#all"/></animation_clip>'
                        for k in range(n))
        return w.document(animations=f'<animation id="all">{anims}</animation>', clips=clips, nodes=nodes).encode()
    raise ValueError(kind)


@pytest.mark.parametrize("kind, n", [("deep nesting", 4000), ("long arrays", 30_000), ("many inputs", 300),
                                     ("many sources", 150), ("instanced nodes", 500), ("skeleton roots", 600),
                                     ("clips", 60)])
def test_collada(kind: str, n: int, tmp_path: Path) -> None:
    _assert_kind_linear(tmp_path, ".dae", kind, lambda size: _dae(kind, size), n)


def _zae_members(n: int) -> bytes:
    """A .zae of 4n empty members and a document of n materials on one effect, whose image no member holds (every
    material's look-up by file name scanned the members)."""
    import io
    import zipfile

    import dae_writer as w

    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)
    prims = "".join(f'<triangles count="1" material="s{i}">{w.vertex_input("q")}<p>0 1 2</p></triangles>' for i in range(n))
    effects = ('<effect id="e"><profile_COMMON><technique sid="t"><phong><diffuse><texture texture="d/no.png" '
               'texcoord="uv"/></diffuse></phong></technique></profile_COMMON></effect>')
    mats = "".join(f'<material id="m{i}"><instance_effect url="#e"/></material>' for i in range(n))
    binds = "".join(f'<instance_material symbol="s{i}" target="#m{i}"/>' for i in range(n))
    node = (f'<node id="n"><instance_geometry url="#q"><bind_material><technique_common>{binds}</technique_common>'
            "</bind_material></instance_geometry></node>")
    doc = w.document(geometries=w.geometry("q", quad, prims), nodes=node,
                     materials=f"<library_effects>{effects}</library_effects><library_materials>{mats}</library_materials>")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("model.dae", doc)
        for i in range(4 * n):
            zf.writestr(f"t/x{i}.bin", b"")
    return buf.getvalue()


def test_zae_many_members_and_materials(tmp_path: Path) -> None:
    assert_linear(".zae members x materials", lambda size: _on_disk(tmp_path, f"m-{size}.zae", _zae_members(size)), 600)


def _zae_bomb(n: int) -> bytes:
    """A .zae whose PNG member inflates to n bytes of zeros (about 1,000 to 1 deflated)."""
    import io
    import zipfile

    import dae_writer as w

    buf, mib = io.BytesIO(), bytes(1 << 20)
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("model.dae", w.document())
        with zf.open("skin.png", "w", force_zip64=True) as fh:
            for _ in range(n >> 20):
                fh.write(mib)
    return buf.getvalue()


def test_zae_inflation_is_capped_in_proportion_to_the_archive(tmp_path: Path) -> None:
    """Inflating stops at MAX_RATIO x the archive's size: the work is the archive's size times a constant."""
    from animkit.io.collada.xmlsafe import MAX_RATIO

    bomb = _zae_bomb(128 << 20)
    with pytest.raises(FormatError, match=r"'skin.png' inflates to more than (\d+) bytes; refused") as info:
        animkit.load(_write(tmp_path / "bomb.zae", bomb))
    assert int(info.value.reason.split()[-3]) <= MAX_RATIO * len(bomb) and info.value.offset is not None
    # 256 MiB: the refused member's buffer (200x the archive: 52 and 104 MB) is past glibc's largest mmap threshold
    # (32 MB) at both sizes, so it is mapped anew on every load at both; at 128 MiB the 26 MB one was sometimes
    # reused from the heap and sometimes not, which gave ratios of 2.0 or 3.0 from the allocator alone
    assert_linear(".zae member of zeros (refused)",
                  lambda size: _on_disk(tmp_path, f"bomb-{size}.zae", _zae_bomb(size)), 256 << 20)
