"""Readers for the standard .x templates: generic ``XObject`` -> typed records.

Member layouts follow Microsoft's DirectX 9 template reference (docs/formats/x.md) and the
reading order of assimp's XFileParser.  What is checked (each a FormatError
naming the object and line / byte): counts against the numbers present, face
and normal indices against the vertex / normal counts, SkinWeights vertex
indices against the mesh's vertex count (assimp writes out of bounds there),
per-face material indices against the material count, key value counts per
key type.  What is tolerated: any separators, a MeshMaterialList with a
single index for all faces, MeshNormals whose faces do not match the mesh
(dropped with a warning), unknown templates (skipped, counted).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np

from animkit.errors import FormatError, LossyConversionWarning
from animkit.io.x import tokens as tk
from animkit.io.x.keys import batch_keys_flat
from animkit.io.x.parser import (
    Numbers,
    XAnimation,
    XAnimationSet,
    XBone,
    XFile,
    XFrame,
    XKeys,
    XMaterial,
    XMesh,
    XObject,
    matrix_values,
    numbers_of,
    read_polygons,
    record_starts,
)
from animkit.io.x.tokens import TokenStream, error

KEY_WIDTH = {0: 4, 1: 3, 2: 3, 3: 16, 4: 16}


def _skip(skipped: dict[str, int], obj: XObject) -> None:
    if obj.template:  # references ("") are not objects
        skipped[obj.template] = skipped.get(obj.template, 0) + 1


def _warn(ts: TokenStream, obj: XObject, what: str) -> None:
    where = error(ts, obj.offset, "")
    warnings.warn(f"{where}{obj.template} {obj.name!r}: {what}", LossyConversionWarning, stacklevel=4)


def read_material(ts: TokenStream, obj: XObject, skipped: dict[str, int]) -> XMaterial:
    """Material: RGBA face colour, power, specular RGB, emissive RGB; TextureFilename children."""
    nums = numbers_of(ts, obj)
    v = nums.take(0, 11, "the colours")
    mat = XMaterial(obj.name, v[0:4].copy(), float(v[4]), v[5:8].copy(), v[8:11].copy())
    for child in obj.children:
        if child.template.lower() == "texturefilename":
            if not child.strings:
                raise error(ts, child.offset, "TextureFilename without a file name string")
            if child.strings[0]:
                mat.textures.append(child.strings[0])
        else:
            _skip(skipped, child)
    return mat


def read_normals(ts: TokenStream, obj: XObject, mesh: XMesh) -> None:
    nums = numbers_of(ts, obj)
    count = nums.count(0, "nNormals", limit=(nums.values.shape[0] - 1) // 3)
    normals = nums.take(1, 3 * count, "normals").reshape(count, 3)
    nfaces = nums.count(1 + 3 * count, "nFaceNormals")
    sizes, flat, _ = read_polygons(nums, 2 + 3 * count, nfaces, count, "normal faces")
    if not np.array_equal(sizes, mesh.face_sizes):
        _warn(ts, obj, "normal faces do not match the mesh's faces; normals dropped")
        return
    mesh.normals, mesh.normal_face_indices = normals.copy(), flat


def read_uvs(ts: TokenStream, obj: XObject, mesh: XMesh) -> None:
    nums = numbers_of(ts, obj)
    count = nums.count(0, "nTextureCoords")
    nv = mesh.positions.shape[0]
    if count != nv:
        raise nums.fail(f"{count} texture coordinates for {nv} vertices")
    mesh.uvs.append(nums.take(1, 2 * count, "texture coordinates").reshape(count, 2).copy())


def read_colors(ts: TokenStream, obj: XObject, mesh: XMesh) -> None:
    """MeshVertexColors: (index, r, g, b, a) entries; unlisted vertices stay opaque white."""
    nums = numbers_of(ts, obj)
    count = nums.count(0, "nVertexColors", limit=(nums.values.shape[0] - 1) // 5)
    entries = nums.take(1, 5 * count, "vertex colours").reshape(count, 5)
    nv = mesh.positions.shape[0]
    idx = Numbers(entries[:, 0].copy(), ts, obj).indices(0, count, nv, "vertex colour index")
    colors = np.ones((nv, 4))
    colors[idx] = entries[:, 1:5]
    mesh.colors = colors


def read_material_list(ts: TokenStream, obj: XObject, mesh: XMesh, skipped: dict[str, int]) -> None:
    nums = numbers_of(ts, obj)
    nmat = nums.count(0, "nMaterials", limit=1 << 24)
    nidx = nums.count(1, "nFaceIndexes")
    idx = nums.indices(2, nidx, nmat, "face material")
    nf = mesh.face_sizes.shape[0]
    if nidx == 1 and nf > 1:
        idx = np.repeat(idx, nf)  # one index for all faces (some exporters)
    elif nidx != nf:
        raise nums.fail(f"{nidx} face material indices for {nf} faces")
    mesh.face_materials = idx
    for child in obj.children:
        t = child.template.lower()
        if t == "material":
            mesh.materials.append(read_material(ts, child, skipped))
        elif t == "":
            mesh.materials.append(child.name)
        else:
            _skip(skipped, child)


def read_skin_weights(ts: TokenStream, obj: XObject, mesh: XMesh) -> None:
    nums = numbers_of(ts, obj)
    if not obj.strings:
        raise nums.fail("no transformNodeName string")
    count = nums.count(0, "nWeights", limit=max(0, (nums.values.shape[0] - 17) // 2))
    nv = mesh.positions.shape[0]
    vertices = nums.indices(1, count, nv, "skin weight vertex")
    weights = nums.take(1 + count, count, "weights").copy()
    offset = matrix_values(nums, 1 + 2 * count, "matrixOffset")
    mesh.bones.append(XBone(obj.strings[0], vertices, weights, offset))


def batch_skin_weights(ts: TokenStream, objs: list[XObject], nv: int) -> dict[int, XBone]:
    """The XBone of each SkinWeights object of one mesh, read in one vectorised step: ``id(obj) -> XBone``.

    Objects without a name string, with a count that is not one, too few
    numbers or a vertex index outside 0..nv-1 are left out: ``read_skin_weights``
    reads those (and raises its error), so errors are the per-object reader's.
    """
    named = [o for o in objs if o.strings]
    if not named:
        return {}
    flat, start, lens = tk.numbers_spans(ts, [o.nums for o in named])
    if not flat.shape[0]:
        flat = np.zeros(1)
    count = flat[np.minimum(start, flat.shape[0] - 1)]  # an empty object's (never ok) is some other number
    ok = (lens >= 17) & (count >= 0) & (count == np.floor(count)) & (count <= (lens - 17) // 2)
    c = np.where(ok, count, 0).astype(np.int64)
    owner = np.repeat(np.arange(len(named)), c)
    begin = np.cumsum(c) - c
    raw = flat.take((start + 1)[owner] + np.arange(owner.shape[0]) - begin[owner])
    good = (raw >= 0) & (raw < nv) & (raw == np.floor(raw))
    ok &= np.bincount(owner[~good], minlength=len(named)) == 0
    vertices = raw.astype(np.int64)
    out = {}
    for i in np.flatnonzero(ok).tolist():
        n, a, b = int(c[i]), int(start[i]) + 1, int(begin[i])
        out[id(named[i])] = XBone(named[i].strings[0], vertices[b:b + n], flat[a + n:a + 2 * n].copy(),
                                  flat[a + 2 * n:a + 2 * n + 16].reshape(4, 4).copy())
    return out


def _mesh_child(ts: TokenStream, child: XObject, mesh: XMesh, skipped: dict[str, int],
                bones: dict[int, XBone]) -> None:
    t = child.template.lower()
    if t == "meshnormals":
        read_normals(ts, child, mesh)
    elif t == "meshtexturecoords":
        read_uvs(ts, child, mesh)
    elif t == "meshvertexcolors":
        read_colors(ts, child, mesh)
    elif t == "meshmateriallist":
        read_material_list(ts, child, mesh, skipped)
    elif t == "skinweights":
        if id(child) in bones:
            mesh.bones.append(bones[id(child)])
        else:
            read_skin_weights(ts, child, mesh)
    elif t == "xskinmeshheader":
        nums = numbers_of(ts, child)
        mesh.skin_header = tuple(int(x) for x in nums.take(0, 3, "XSkinMeshHeader"))
    elif t == "vertexduplicationindices":
        nums = numbers_of(ts, child)
        count = nums.count(0, "nIndices")
        nums.count(1, "nOriginalVertices", limit=1 << 31)
        raw = nums.take(2, count, "duplication indices")
        if np.all((raw >= 0) & (raw == np.floor(raw))):  # informative only; exporters disagree on its bound
            mesh.duplication = raw.astype(np.int64)
    else:
        _skip(skipped, child)


def read_mesh(ts: TokenStream, obj: XObject, skipped: dict[str, int]) -> XMesh:
    """Mesh: vertices, polygons of any size, then its child objects."""
    nums = numbers_of(ts, obj)
    nv = nums.count(0, "nVertices", limit=(nums.values.shape[0] - 1) // 3)
    positions = nums.take(1, 3 * nv, "vertices").reshape(nv, 3).copy()
    nf = nums.count(1 + 3 * nv, "nFaces")
    sizes, flat, _ = read_polygons(nums, 2 + 3 * nv, nf, nv, "faces")
    mesh = XMesh(obj.name, obj.offset, positions, sizes, flat)
    bones = batch_skin_weights(ts, [c for c in obj.children if c.template.lower() == "skinweights"], nv)
    for child in obj.children:
        _mesh_child(ts, child, mesh, skipped, bones)
    return mesh


BATCH_MATRICES = 4
"""Fewest FrameTransformMatrix objects of a frame tree that ``batch_matrices`` reads in one gather."""


def batch_matrices(ts: TokenStream, objs: list[XObject]) -> dict[int, np.ndarray]:
    """The (4, 4) matrix of each FrameTransformMatrix object with 16 numbers or more, read in one gather:
    ``id(obj) -> matrix``.  The others (and all of them where a number is unreadable, or where there are fewer than
    ``BATCH_MATRICES``, which the gather's fixed cost does not pay for) are left out: ``matrix_values`` reads those in
    turn (and raises its error)."""
    if len(objs) < BATCH_MATRICES:
        return {}
    try:
        flat, first, lens = tk.numbers_spans(ts, [o.nums for o in objs])
    except FormatError:
        return {}
    ok = np.flatnonzero(lens >= 16)
    blocks = flat.take(first[ok][:, None] + np.arange(16)).reshape(-1, 4, 4)
    return dict(zip([id(objs[i]) for i in ok.tolist()], list(blocks), strict=True))


def read_frames(ts: TokenStream, root: XObject, out: XFile) -> None:
    """A Frame and all frames below it, appended depth-first to ``out.frames`` (no recursion).

    The frames are made first, the other children listed in reading order; the matrices of all frames are
    read in one gather (``batch_matrices``); then the children are read in that order (so are errors)."""
    stack: list[tuple[XObject, int]] = [(root, -1)]
    children: list[tuple[XFrame, XObject, str]] = []
    while stack:
        obj, parent = stack.pop()
        frame = XFrame(obj.name, parent)
        index = len(out.frames)
        out.frames.append(frame)
        frame.mesh_refs = list(obj.refs)
        subframes = []
        for child in obj.children:
            t = child.template.lower()
            if t == "frame":
                subframes.append(child)
            else:
                children.append((frame, child, t))
        stack.extend((c, index) for c in reversed(subframes))
    matrices = batch_matrices(ts, [c for _, c, t in children if t == "frametransformmatrix"])
    for frame, child, t in children:
        if t == "frametransformmatrix":
            found = matrices.get(id(child))
            frame.matrix = matrix_values(numbers_of(ts, child), 0, "frameMatrix") if found is None else found
        elif t == "mesh":
            frame.meshes.append(read_mesh(ts, child, out.skipped))
        else:
            _skip(out.skipped, child)


def read_keys(ts: TokenStream, obj: XObject, values: np.ndarray | None = None) -> XKeys:
    """AnimationKey: keyType; nKeys; nKeys x (time; nValues; values).  ``values``: its numbers, if read already."""
    nums = numbers_of(ts, obj) if values is None else Numbers(values, ts, obj)
    key_type = nums.take(0, 1, "keyType")[0]
    if key_type not in KEY_WIDTH:
        raise nums.fail(f"unknown key type {key_type:g} (0 rotation, 1 scale, 2 position, 3/4 matrix)")
    width = KEY_WIDTH[int(key_type)]
    count = nums.count(1, "nKeys", limit=max(0, (nums.values.shape[0] - 2) // 2))
    v = nums.values
    if v.shape[0] == 2 + count * (width + 2) and count and bool(np.all(v[3::width + 2] == width)):
        block = v[2:].reshape(count, width + 2)  # the usual layout: every key has nValues == width
        if not np.all(np.isfinite(block[:, 0])):
            raise nums.fail("a key time is not a number")
        return XKeys(int(key_type), block[:, 0].copy(), block[:, 2:].copy())
    starts = record_starts(nums.values, 3, count, extra=1) if count else np.zeros(0, np.int64)
    if starts is None:
        raise nums.fail(f"{count} keys do not fit in the data that follows")
    sizes = nums.values[starts]
    if np.any(sizes != width):
        bad = int(np.flatnonzero(sizes != width)[0])
        raise nums.fail(f"key {bad} has {sizes[bad]:g} values; key type {int(key_type)} needs {width}")
    if count and starts[-1] + width >= nums.values.shape[0]:
        raise nums.fail("the last key runs past the data")
    times = nums.values[starts - 1]
    if not np.all(np.isfinite(times)):
        raise nums.fail("a key time is not a number")
    values = nums.values[starts[:, None] + 1 + np.arange(width)]
    return XKeys(int(key_type), times.copy(), values)


def read_animation(ts: TokenStream, obj: XObject, skipped: dict[str, int],
                   ready: Iterator[XKeys | None] | None = None,
                   options: Iterator[tuple[int, int] | None] | None = None) -> XAnimation:
    """Animation: one ``{frame}`` reference (before or after the keys), AnimationKey, AnimationOptions.

    ``ready`` yields, for each AnimationKey child in turn, its XKeys when
    ``keys.batch_keys_flat`` read it (else None); ``options`` likewise the two
    values of each AnimationOptions child read in bulk.  The others are read here.
    """
    anim = XAnimation(obj.name, obj.refs[0] if obj.refs else None)
    if len(obj.refs) > 1:
        _warn(ts, obj, f"{len(obj.refs)} frame references; the first ({obj.refs[0]!r}) is used")
    for child in obj.children:
        t = child.template.lower()
        if t == "animationkey":
            done = None if ready is None else next(ready)
            anim.keys.append(read_keys(ts, child) if done is None else done)
        elif t == "animationoptions":
            pair = None if options is None else next(options)
            if pair is None:
                v = numbers_of(ts, child).take(0, 2, "AnimationOptions")
                pair = int(v[0]), int(v[1])
            anim.open_closed, anim.position_quality = pair
        else:
            _skip(skipped, child)
    return anim


def _bulk_options(ts: TokenStream, objs: list[XObject]) -> list[tuple[int, int] | None]:
    """(openclosed, positionquality) of each AnimationOptions object with two finite numbers or more, else None."""
    flat, first, lens = tk.numbers_spans(ts, [o.nums for o in objs])
    ok = lens >= 2
    pairs = flat[np.stack([first, first + 1], axis=1)[ok]].reshape(-1, 2)
    good = np.isfinite(pairs).all(axis=1)
    out: list[tuple[int, int] | None] = [None] * len(objs)
    for i, (x, y) in zip(np.flatnonzero(ok)[good].tolist(), pairs[good].tolist(), strict=True):
        out[i] = int(x), int(y)
    return out


def _set_parts(obj: XObject) -> tuple[list[XObject], list[XObject], list[list[Any]], list[XObject]]:
    """(Animation children, other children, the numbers of every AnimationKey, every AnimationOptions) of a set."""
    anims: list[XObject] = []
    others: list[XObject] = []
    keys: list[list[Any]] = []
    options: list[XObject] = []
    for child in obj.children:
        (anims if child.template.lower() == "animation" else others).append(child)
    for a in anims:
        for k in a.children:
            t = k.template.lower()
            if t == "animationkey":
                keys.append(k.nums)
            elif t == "animationoptions":
                options.append(k)
    return anims, others, keys, options


_Batched = tuple[dict[int, tuple[list[XObject], list[XObject], list[list[Any]], list[XObject]]],
                 Iterator["XKeys | None"], Iterator["tuple[int, int] | None"]]
"""``batch_sets``: each set's ``_set_parts`` by ``id``, and the batched keys and options of all sets in turn."""


def batch_sets(ts: TokenStream, sets: list[XObject]) -> _Batched | None:
    """The keys and options of every AnimationSet of a file read in one vectorised step (not one per set).

    Nothing is reported here: where a set's numbers are unreadable (a FormatError), None, and each set is
    read (and that error raised) in its turn.  ``read_animation_set`` takes the sets in the order given.
    """
    parts = [_set_parts(s) for s in sets]
    keys = [k for p in parts for k in p[2]]
    options = [o for p in parts for o in p[3]]
    try:
        flat, first, lens = tk.numbers_spans(ts, keys)
        ready = batch_keys_flat(flat, lens, first)
        bulk = _bulk_options(ts, options) if options else []
    except FormatError:
        return None
    return {id(s): p for s, p in zip(sets, parts, strict=True)}, iter(ready), iter(bulk)


def read_animation_set(ts: TokenStream, obj: XObject, rate: float | None, skipped: dict[str, int],
                       batched: _Batched | None = None) -> XAnimationSet:
    """AnimationSet: its Animation objects; the numbers of all their keys (and options) are read in one step
    (``batched``: by ``batch_sets``, with those of the file's other sets)."""
    if batched is None:
        anims, others, keys, options = _set_parts(obj)
        flat, first, lens = tk.numbers_spans(ts, keys)
        ready = iter(batch_keys_flat(flat, lens, first))
        bulk = iter(_bulk_options(ts, options) if options else [])
    else:
        anims, others = batched[0][id(obj)][:2]
        ready, bulk = batched[1], batched[2]
    for child in others:
        _skip(skipped, child)
    return XAnimationSet(obj.name, [read_animation(ts, a, skipped, ready, bulk) for a in anims], rate)


def _ticks(ts: TokenStream, obj: XObject) -> float | None:
    v = float(numbers_of(ts, obj).take(0, 1, "AnimTicksPerSecond")[0])
    if not (v > 0 and np.isfinite(v)):
        _warn(ts, obj, f"AnimTicksPerSecond {v:g} ignored")
        return None
    return v


def read_file(ts: TokenStream, objects: list[XObject], head: dict[str, Any]) -> XFile:
    """All top-level objects -> XFile.  ``head``: version, encoding, float_bits from the header."""
    out = XFile(head["version"], head["encoding"], head["float_bits"])
    current: float | None = None
    loose: list[XAnimation] = []
    sets = [obj for obj in objects if obj.template.lower() == "animationset"]
    batched = batch_sets(ts, sets) if sets else None
    for obj in objects:
        t = obj.template.lower()
        if t == "frame":
            read_frames(ts, obj, out)
        elif t == "mesh":
            out.meshes.append(read_mesh(ts, obj, out.skipped))
        elif t == "material":
            out.materials.append(read_material(ts, obj, out.skipped))
        elif t == "animationset":
            out.animation_sets.append(read_animation_set(ts, obj, current, out.skipped, batched))
        elif t == "animation":
            loose.append(read_animation(ts, obj, out.skipped))
        elif t == "animtickspersecond":
            current = _ticks(ts, obj)
            if out.ticks_per_second is None:
                out.ticks_per_second = current
        elif t != "header":
            _skip(out.skipped, obj)
    if loose:
        out.animation_sets.append(XAnimationSet("", loose, current))
    for s in out.animation_sets:
        if s.ticks_per_second is None:
            s.ticks_per_second = out.ticks_per_second
    return out
