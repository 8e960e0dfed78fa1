"""FBX 6.x ``Takes`` animation -> the 7.x object graph (AnimationStack / Layer / CurveNode / Curve).

Before 7.0 a file keeps its animation in a top-level ``Takes`` section, not in objects (ufbx, github.com/ufbx/ufbx ``ufbx.c``)::

    Takes:  {
        Take: "Walk" {
            LocalTime: 0,46186158000
            Model: "Model::Hips" {
                Channel: "Transform" {
                    Channel: "T" { Channel: "X" { Default: 0  KeyVer: 4005  KeyCount: 2
                                                  Key: 0,0,L,46186158000,3,L } ... }
                    Channel: "R" { ... }   Channel: "S" { ... } } } } }

ufbx (``ufbxi_read_take`` and ``ufbxi_read_take_anim_channel``) is the reference followed here,
as the only open reader of 6.x animation; Assimp, Blender and three.js refuse 6.x files.  Each
``Take`` becomes a stack with one layer; ``LocalTime`` gives ``LocalStart`` / ``LocalStop``.
Each ``Model: "Model::Name"`` names the 6.x object with that full name.  Its ``Transform`` channel
holds ``T`` / ``R`` / ``S``, each with ``X`` / ``Y`` / ``Z`` curves, and these become curve nodes on
``Lcl Translation`` / ``Lcl Rotation`` / ``Lcl Scaling``.  A component's ``Default`` is the curve
node's ``d|X`` value.  Other channels (``Visibility``, 6.x blend-shape names, camera and light
properties) have no glTF target: those with keys are listed as ``Model.Channel`` in ``dropped``
(the loader reports them as ``channels_dropped``).

``Key`` is a flat list: ``time, value, mode`` and then data that depends on the mode:

* ``L``: linear, nothing more.
* ``C``: constant, then ``n`` (hold the next key's value) or ``s`` (hold this one).  From KeyVer
  4004 on; before that no letter follows and the key holds its own value.
* ``U``: cubic, then a slope mode:
  * ``s`` / ``b``: two numbers, the right slope and the next key's left slope (value per second,
    as in 7.x ``KeyAttrDataFloat``);
  * ``a``: an automatic slope;
  * ``p`` / ``q`` (two numbers), ``t`` (three) and ``d`` (one): read and treated as automatic, as
    ufbx does (it calls their meaning unknown).

  Then 0 to 2 weight modes follow (how many depends on the slope mode and KeyVer, as in ufbx):
  ``n`` / ``c`` (none: 1/3), ``a`` (two numbers: the right weight and the next key's left weight),
  ``r`` (one: the right weight) and ``l`` (one: the next key's left weight); a later mode overrides
  an earlier one.  A segment with weights is the cubic Bezier in (time, value) whose inner control
  points sit at ``w_r h`` and ``h - w_l h`` along the segment, as ufbx builds its tangents.  The
  weights are written as the 7.x weighted flags (0x01000000 right, 0x02000000 next-left) and
  int16 / 9999 packed in the 3rd data float, as the FBX SDK stores them (so 0.3333 is 1/3 exactly,
  and a weight is clipped to the SDK's [1/9999, 0.99]); the 7.x curve code then evaluates them.
  Velocities have no place in a 6.x key (ufbx reads none either).

Automatic slopes are ufbx's time-independent, progressively clamped ones.  The slope is
``(v[i+1] - v[i-1]) / (t[i+1] - t[i-1])``, cut to what keeps the tangent within each
neighbouring key's value over the key's tangent weight of the segment (1/3 unless given).  The first key's automatic slope is 0.
The keys are then written as the 7.x arrays: ``KeyTime``, ``KeyValueFloat``, ``KeyAttrFlags``
(0x2 constant, 0x100 next, 0x4 linear, 0x8 cubic) and ``KeyAttrDataFloat``.  From there they go
through the 7.x curve code unchanged.

Key boundaries are found without a loop over keys: a key starts at two numbers followed by an
upper-case mode letter (every other letter in the list is lower case).  A list that does not
decode to ``KeyCount`` keys with the right data after each mode is a FormatError naming the
channel's line.  In binary 6.x files the mode letters are ``C`` properties; the binary
tokenizer keeps them as characters.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit.io.fbx.animation import THIRD as WEIGHT  # the default tangent weight (ufbx: 0.333333)
from animkit.io.fbx.animation import WEIGHT_DIVIDER, WEIGHT_RANGE, WEIGHTED
from animkit.io.fbx.document import Document, Obj
from animkit.io.fbx.tree import FBXNode

PATHS = {"T": "Lcl Translation", "R": "Lcl Rotation", "S": "Lcl Scaling"}
AXES = {"X": "d|X", "Y": "d|Y", "Z": "d|Z"}
# letters -> small codes; numbers are coded NUMBER
NUMBER, L_, C_, U_ = 0, 1, 2, 3
LETTERS = {"L": L_, "C": C_, "U": U_}
SLOPE_DATA = {"s": 2, "b": 2, "a": 0, "p": 2, "q": 2, "t": 3, "d": 1}
WEIGHT_DATA = {"n": 0, "c": 0, "a": 2, "l": 1, "r": 1}


def _tokens(node: FBXNode) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(numbers, codes, words) of a ``Key`` node's values: ``codes`` is NUMBER or 100 + word index.

    The values (a binary file's scalars one by one, an ASCII file's short number runs between letters)
    are gathered in lists that become two arrays once, not an array per value."""
    nums: list[float] = []
    codes: list[int] = []
    words: list[str] = []
    for p in node.props:
        if isinstance(p, np.ndarray):
            run = p.reshape(-1).astype(np.float64).tolist()
            nums.extend(run)
            codes.extend([NUMBER] * len(run))
        elif isinstance(p, str) and len(p) == 1:
            nums.append(0.0)
            codes.append(100 + len(words))
            words.append(p)
        elif isinstance(p, (int, float)) and not isinstance(p, bool):
            nums.append(float(p))
            codes.append(NUMBER)
        else:
            raise ValueError(f"{p!r} is neither a number nor a key letter")
    return np.array(nums, np.float64), np.array(codes, np.int64), words


def _auto_slopes(t: np.ndarray, v: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """ufbx's automatic slope of every key (time independent, progressively clamped by the key's left and right
    tangent weights ``left`` / ``right`` (K,); 0 at the ends)."""
    k = t.shape[0]
    out = np.zeros(k)
    if k < 3:
        return out
    tp, tn, vp, vn, tc, vc = t[:-2], t[2:], v[:-2], v[2:], t[1:-1], v[1:-1]
    span = tn - tp
    slope = np.where(span > 0, (vn - vp) / np.where(span > 0, span, 1.0), 0.0)
    sign = np.sign(slope)
    with np.errstate(divide="ignore", invalid="ignore"):
        max_left = (vc - vp) * sign / (left[1:-1] * (tc - tp))
        max_right = (vn - vc) * sign / (right[1:-1] * (tn - tc))
    max_left = np.where(np.isfinite(max_left) & (max_left > 0), max_left, 0.0)
    max_right = np.where(np.isfinite(max_right) & (max_right > 0), max_right, 0.0)
    out[1:-1] = sign * np.minimum(np.abs(slope), np.minimum(max_left, max_right))
    return out


def _lookup(words: np.ndarray, table: dict[str, int], default: int = -1) -> np.ndarray:
    """``table[w]`` for every word (vectorised), ``default`` for the others."""
    return np.select([words == w for w in table], list(table.values()), default) if words.size else \
        np.zeros(0, np.int64)


def decode_keys(node: FBXNode, key_ver: int, count: int | None, ticks_per_second: float) -> dict[str, np.ndarray]:
    """A 6.x ``Key`` list as 7.x curve arrays: KeyTime (ticks), KeyValueFloat, KeyAttrFlags, KeyAttrDataFloat."""
    nums, codes, word_list = _tokens(node)
    words = np.array(word_list + [""], dtype="<U1")
    n = nums.shape[0]
    is_num = codes == NUMBER
    word_of = np.where(is_num, len(word_list), codes - 100)  # numbers point at the empty word
    word = words[word_of]
    mode_at = _lookup(word, LETTERS)
    start = np.zeros(n, bool)
    if n >= 3:
        start[:-2] = is_num[:-2] & is_num[1:-1] & (mode_at[2:] > 0)
    starts = np.flatnonzero(start)
    k = starts.shape[0]
    if count is not None and k != count:
        raise ValueError(f"KeyCount {count} but the list holds {k} keys")
    if n and (k == 0 or starts[0] != 0):
        raise ValueError("the list does not start with a key (time, value, mode letter)")
    length = np.append(starts[1:], n) - starts  # tokens of each key
    mode = mode_at[starts + 2]
    times, values = nums[starts], nums[starts + 1]
    if not (np.abs(times) < 2.0 ** 62).all():
        raise ValueError("a key time is not a finite number of ticks")
    flags = np.where(mode == L_, 0x4, np.where(mode == C_, 0x2, 0x8)).astype(np.int64)
    data = np.zeros((k, 4))
    data[:, 2] = WEIGHT
    const = mode == C_
    want = 4 if key_ver >= 4004 else 3  # 'n' / 's' after C from KeyVer 4004 on
    if (length[const] != want).any() or (want == 4 and is_num[starts[const] + 3].any()):
        raise ValueError(f"a constant key needs {'one letter' if want == 4 else 'nothing'} after C")
    if want == 4:
        flags[const & (word[np.minimum(starts + 3, n - 1)] == "n")] |= 0x100
    if ((mode == L_) & (length != 3)).any():
        raise ValueError("a linear key has values after L")
    cubic = np.flatnonzero(mode == U_)
    auto = np.zeros(k, bool)
    given = np.full((k, 2), np.nan)  # (right, next-left) weights the keys give
    if cubic.size:
        _cubic(cubic, starts, length, nums, is_num, word, key_ver, data, auto, given)
    order = np.argsort(times, kind="stable")  # out of order: sorted, as the 7.x reader sorts
    times, values, flags, data, auto = times[order], values[order], flags[order], data[order], auto[order]
    weights = _pack_weights(given[order], flags, data)
    if auto.any():  # an automatic key: both its slopes; its left one is the previous key's next-left slot
        left = np.concatenate([[WEIGHT], weights[:-1, 1]])  # a key's left weight is the previous key's next-left
        slopes = _auto_slopes(times / ticks_per_second, values, left, weights[:, 0])  # value per second
        data[auto, 0] = slopes[auto]
        prev = np.flatnonzero(auto[1:])
        data[prev, 1] = slopes[prev + 1]
    return {"KeyTime": np.rint(times).astype(np.int64), "KeyValueFloat": values, "KeyAttrFlags": flags,
            "KeyAttrDataFloat": data.reshape(-1), "KeyAttrRefCount": np.ones(k, np.int64)}


def _pack_weights(given: np.ndarray, flags: np.ndarray, data: np.ndarray) -> np.ndarray:
    """(K, 2) right and next-left weights of the keys, 1/3 where ``given`` (K, 2) is NaN; the given ones set the
    keys' 7.x weighted flags and are packed in their 3rd data float (int16 / 9999, low half: right, as float32
    bits), so that they read back as the SDK's quantised weights, which are returned."""
    has = ~np.isnan(given)
    if not has.any():
        return np.full(given.shape, WEIGHT)
    units = np.rint(np.clip(np.where(has, given, WEIGHT), *WEIGHT_RANGE) * WEIGHT_DIVIDER).astype(np.uint32)
    rows = has.any(axis=1)
    flags[has[:, 0]] |= WEIGHTED[0]
    flags[has[:, 1]] |= WEIGHTED[1]
    data[rows, 2] = (units[rows, 0] | units[rows, 1] << 16).view(np.float32)
    out: np.ndarray = np.where(has & (units != 3333), units / WEIGHT_DIVIDER, WEIGHT)
    return out


def _cubic(cubic: np.ndarray, starts: np.ndarray, length: np.ndarray, nums: np.ndarray, is_num: np.ndarray,
           word: np.ndarray, key_ver: int, data: np.ndarray, auto: np.ndarray, given: np.ndarray) -> None:
    """Slope and weight data of the cubic keys (``U``), checked to fill each key exactly; the weights the weight
    modes give go to ``given`` (K, 2: right, next-left), the others stay NaN."""
    n = nums.shape[0]
    first, end = starts[cubic], starts[cubic] + length[cubic]
    s = first + 3
    if ((length[cubic] < 4) | is_num[np.minimum(s, n - 1)]).any():
        raise ValueError("a cubic key needs a slope mode after U")
    slope_mode = word[s]
    extra = _lookup(slope_mode, SLOPE_DATA)
    if (extra < 0).any():
        raise ValueError(f"unknown slope mode {str(slope_mode[extra < 0][0])!r}")
    old = key_ver <= 4004
    explicit = (slope_mode == "s") | (slope_mode == "b")
    weights = np.select([explicit, slope_mode == "a", (slope_mode == "p") | (slope_mode == "q"), slope_mode == "t"],
                        [0 if key_ver == 4003 else 1, 0 if old else 1, 1 if old else 2, 0], 1)
    ok = np.ones(cubic.shape[0], bool)
    for j in range(3):  # the numbers after the slope mode
        pos = np.minimum(s + 1 + j, n - 1)
        ok &= (j >= extra) | ((s + 1 + j < end) & is_num[pos])
    pos = s + 1 + extra
    right, next_left = np.full(cubic.shape[0], np.nan), np.full(cubic.shape[0], np.nan)
    for j in range(2):  # weight modes and their numbers
        take = (j < weights) & ok & (pos < end)
        ok &= ~((j < weights) & (pos >= end))
        here = np.minimum(pos, n - 1)
        size = np.where(take & ~is_num[here], _lookup(word[here], WEIGHT_DATA), -1)
        ok &= ~take | (size >= 0)
        first_number, second_number = nums[np.minimum(here + 1, n - 1)], nums[np.minimum(here + 2, n - 1)]
        mode_here = np.where(take & (size > 0), word[here], "")
        right = np.where((mode_here == "a") | (mode_here == "r"), first_number, right)
        next_left = np.where(mode_here == "a", second_number, np.where(mode_here == "l", first_number, next_left))
        pos = np.where(take, pos + 1 + np.maximum(size, 0), pos)
    if not (ok & (pos == end)).all():
        raise ValueError("a cubic key's slope or weight data does not fit the key")
    given[cubic, 0], given[cubic, 1] = right, next_left
    rows = cubic[explicit]
    data[rows, 0] = nums[s[explicit] + 1]
    data[rows, 1] = nums[s[explicit] + 2]
    auto[cubic[~explicit]] = True


def _key_ver(node: FBXNode, version: int) -> int:
    kv = node.child("KeyVer")
    v = kv.scalar() if kv is not None else None
    if isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0:
        return int(v)
    return 4003 if version < 5000 else 4004 if version < 6000 else 4005


def _curve_node(doc: Document, channel: FBXNode, label: str) -> tuple[dict[str, list[Any]], dict[str, FBXNode]]:
    """(curve-node properties d|X..., curve nodes by component) of one T / R / S channel."""
    props: dict[str, list[Any]] = {}
    curves: dict[str, FBXNode] = {}
    for axis in channel.all("Channel"):
        comp = AXES.get(str(axis.scalar("")))
        if comp is None:
            continue
        default = axis.child("Default")
        d = default.scalar() if default is not None else None
        if isinstance(d, (int, float)) and not isinstance(d, bool):
            props[comp] = [float(d)]
        key = axis.child("Key")
        if key is None or not key.props:
            continue
        count_node = axis.child("KeyCount")
        count = count_node.scalar() if count_node is not None else None
        try:
            arrays = decode_keys(key, _key_ver(axis, doc.version), int(count) if isinstance(count, (int, float))
                                 else None, doc.ticks_per_second)
        except ValueError as exc:
            raise doc.where.error(f"Take channel {label}/{axis.scalar('')}: {exc}", key.where) from None
        if arrays["KeyTime"].shape[0]:
            curves[comp] = FBXNode("AnimationCurve", [], [FBXNode(name, [a], [], key.where)
                                                         for name, a in arrays.items()], key.where)
    return props, curves


def _link(doc: Document, child: Any, parent: Any, prop: str | None) -> None:
    doc.children.setdefault(parent, []).append((child, prop))
    doc.parents.setdefault(child, []).append((parent, prop))


def _add(doc: Document, obj: Obj) -> None:
    doc.objects[obj.id] = obj
    doc.order.append(obj.id)


def _keyed(channel: FBXNode) -> bool:
    """True when the channel or a channel inside it holds at least one key."""
    key = channel.child("Key")
    return (key is not None and bool(key.props)) or any(_keyed(c) for c in channel.all("Channel"))


def add_takes(doc: Document, dropped: list[str] | None = None) -> int:
    """Turn a pre-7.0 file's ``Takes`` into stacks in ``doc``; returns how many takes were read."""
    takes = doc.root.child("Takes")
    if doc.version >= 7000 or takes is None:
        return 0
    read = 0
    for i, take in enumerate(takes.all("Take")):
        name = str(take.scalar(f"Take {i}"))
        props: dict[str, list[Any]] = {}
        local = take.child("LocalTime")
        span = local.values() if local is not None else []
        if len(span) >= 2 and all(isinstance(v, (int, float)) for v in span[:2]):
            props = {"LocalStart": [span[0]], "LocalStop": [span[1]]}
        stack_id, layer_id = ("take", i), ("take", i, "layer")
        _add(doc, Obj(stack_id, "AnimationStack", name, "", take, props))
        _add(doc, Obj(layer_id, "AnimationLayer", "BaseLayer", "", take, {}))
        _link(doc, layer_id, stack_id, None)
        for model in take.all("Model"):
            target = model.scalar()
            if target not in doc.objects:
                continue
            name = doc.objects[target].name
            transform = None
            for channel in model.all("Channel"):
                if channel.scalar() == "Transform" and transform is None:
                    transform = channel
                elif dropped is not None and _keyed(channel):
                    dropped.append(f"{name}.{channel.scalar('')}")
            for channel in transform.all("Channel") if transform is not None else []:
                prop = PATHS.get(str(channel.scalar("")))
                if prop is None:
                    if dropped is not None and _keyed(channel):
                        dropped.append(f"{name}.Transform.{channel.scalar('')}")
                    continue
                values, curves = _curve_node(doc, channel, f"{target}/{channel.scalar('')}")
                if not curves:
                    continue
                cn_id = ("take", i, target, prop)
                _add(doc, Obj(cn_id, "AnimationCurveNode", prop, "", channel, values))
                _link(doc, cn_id, layer_id, None)
                _link(doc, cn_id, target, prop)
                for comp, node in curves.items():
                    cid = cn_id + (comp,)
                    _add(doc, Obj(cid, "AnimationCurve", "", "", node, {}))
                    _link(doc, cid, cn_id, comp)
        read += 1
    return read
