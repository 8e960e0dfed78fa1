"""The glTF-shaped Scene model every loader produces and every operation consumes.

Conventions (the same as glTF 2.0): seconds, right-handed, +Y up, quaternions
stored ``(x, y, z, w)``, column vectors (``world @ point``), local transform
``T @ R @ S``, and references are indices, never names.  Nodes are stored
parents-before-children (``parent[i] < i``); ``animkit.scene.normalize``
restores that order for loaders that build nodes in another order.

Vertex animation (MD2/MD3 frames, baked skeletal motion) is stored as morph
targets: ``Mesh.morph_targets[m]`` is the displacement of frame ``m`` from the
base ``positions`` (glTF semantics), driven by a ``weights`` channel.  STEP
weights give frame animation (nearest stored pose), LINEAR weights give keyframe
animation (lerp of the two frames in play).  Such weights are one-hot (one frame
per key) and are stored as ``Sampler.frames`` (K,) target indices, never as a
dense (K, M) matrix: see ``Sampler.one_hot``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import accumulate
from typing import Any, Literal, TypeVar, get_args

import numpy as np

from animkit._env import native_disabled
from animkit.scene.report import SourceReport

try:
    from animkit import _native as _built
except ImportError:  # not built: the Python loops of ``instances`` run
    _built = None
_NATIVE: Any = _built if _built is not None and not native_disabled() and hasattr(_built, "instances") else None
"""animkit._native when ``instances`` runs its C call (built, ANIMKIT_NO_NATIVE unset at import), else None."""

ChannelPath = Literal["translation", "rotation", "scale", "weights"]
"""What a channel animates (glTF's ``target.path``)."""
Interpolation = Literal["STEP", "LINEAR", "CUBICSPLINE", "TCB"]
"""How a sampler's keys are joined (glTF's three, and 3D Studio's Kochanek-Bartels TCB)."""
PATHS: tuple[ChannelPath, ...] = get_args(ChannelPath)
INTERPOLATIONS: tuple[Interpolation, ...] = get_args(Interpolation)
PATH_WIDTH: dict[ChannelPath, int] = {"translation": 3, "rotation": 4, "scale": 3}
"""Values per key of each TRS path (weights: one per morph target, so the mesh says)."""
ONE_HOT_INTERPOLATIONS: tuple[Interpolation, ...] = ("STEP", "LINEAR")


_F64, _F32 = np.dtype(np.float64), np.dtype(np.float32)
_NARROW_UNSIGNED = (np.dtype(np.uint8), np.dtype(np.uint16))
"""Joint index types whose every value fits uint16 (``set_influences`` need not look at them)."""
_ZERO3, _ONE3, _UNIT_QUAT = np.zeros(3), np.ones(3), np.array([0.0, 0.0, 0.0, 1.0])
"""Node's defaults (each Node gets its own copy)."""
_ONE4, _NO_POSITIONS, _NO_TRIANGLES = np.ones(4), np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
_NO_JOINTS, _NO_MATRICES = np.zeros(0, np.int64), np.zeros((0, 4, 4), np.float32)
"""The array defaults of Material, Mesh and Skin, each object getting its own copy (``ndarray.copy``, one C call: a
default factory runs for every object a loader makes)."""


_T = TypeVar("_T")


def instances(cls: type[_T], template: dict[str, Any], names: tuple[str, ...], columns: tuple[list[Any], ...],
              compiled: bool | None = None) -> list[_T]:
    """For each k, ``obj = cls.__new__(cls)``, then ``obj.__dict__.update(template)`` and
    ``obj.__dict__[names[j]] = columns[j][k]`` for every j in order: dataclass objects made without ``__init__``
    (fields already in their stored form), in bulk.  ``columns``: lists of one length (ValueError otherwise).
    ``compiled``: None runs ``_native.instances`` (the same steps in one C call) when built, False this loop."""
    if (_NATIVE is not None) if compiled is None else compiled:
        made: list[_T] = _NATIVE.instances(cls, template, names, columns)
        return made
    if len({len(c) for c in columns}) > 1:
        raise ValueError("instances: columns of different lengths")
    made = []
    for row in zip(*columns, strict=True):
        obj = cls.__new__(cls)
        fields = obj.__dict__
        fields.update(template)
        for name, value in zip(names, row, strict=True):
            fields[name] = value
        made.append(obj)
    return made


def _f32(a: Any, shape_tail: tuple[int, ...] = ()) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float32)
    if shape_tail and arr.shape[1:] != shape_tail:
        raise ValueError(f"expected shape (n, {', '.join(map(str, shape_tail))}), got {arr.shape}")
    return arr


def _rows(a: np.ndarray) -> np.ndarray:
    """(n, ...) as (n, k): a 2-D view of per-vertex rows, (0, k) for no vertices (reshape's -1 cannot infer it)."""
    if a.ndim == 2:
        return a
    n = a.shape[0] if a.ndim else 0
    return a.reshape(n, a.size // n if n else int(np.prod(a.shape[1:], dtype=np.int64)))


def _targets(a: Any, num_vertices: int) -> np.ndarray:
    """(M, V, 3) float32 morph targets; a flat (M, V*3) array is accepted too."""
    arr = _f32(a)
    if arr.ndim == 3:
        return arr
    return arr.reshape(arr.shape[0] if arr.ndim else 0, num_vertices, 3)


@dataclass
class Node:
    """A transform in the hierarchy.

    translation : (3,) float64, rotation : (4,) float64 unit quaternion xyzw,
    scale : (3,) float64; ``parent`` is -1 for roots.  ``mesh`` and ``skin``
    index ``Scene.meshes`` / ``Scene.skins``.  ``extras`` keeps what the source
    format said about the node (template names, pivots, tag kinds ...).
    """

    name: str = ""
    parent: int = -1
    translation: np.ndarray = field(default_factory=_ZERO3.copy)
    rotation: np.ndarray = field(default_factory=_UNIT_QUAT.copy)
    scale: np.ndarray = field(default_factory=_ONE3.copy)
    mesh: int | None = None
    skin: int | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t, r, s = self.translation, self.rotation, self.scale
        if not (type(t) is np.ndarray and t.dtype == _F64 and t.shape == (3,)):  # else asarray would keep it
            self.translation = np.asarray(t, dtype=np.float64).reshape(3)
        if not (type(r) is np.ndarray and r.dtype == _F64 and r.shape == (4,)):
            self.rotation = np.asarray(r, dtype=np.float64).reshape(4)
        if not (type(s) is np.ndarray and s.dtype == _F64 and s.shape == (3,)):
            self.scale = np.asarray(s, dtype=np.float64).reshape(3)

    @classmethod
    def from_blocks(cls, names: list[str], parents: list[int], translations: np.ndarray, rotations: np.ndarray,
                    scales: np.ndarray, extras: list[dict[str, Any]]) -> list[Node]:
        """Nodes whose transforms are the rows of (N, 3) / (N, 4) / (N, 3) float64 C-contiguous blocks (each node
        gets a view of its row), without the per-node conversions of ``__init__`` (a loader building hundreds of
        nodes at once); what ``__init__`` would make of the rows is the rows themselves, so nothing is checked
        here.  ``mesh`` and ``skin`` are None; each node keeps its ``extras`` dict as given."""
        return instances(cls, _NODE_STORED, _NODE_NAMES, (
            list(names), list(parents), list(translations), list(rotations), list(scales), list(extras)))


_NODE_STORED: dict[str, Any] = {"name": "", "parent": -1, "translation": None, "rotation": None, "scale": None,
                                "mesh": None, "skin": None, "extras": None}
"""The fields of a ``Node.from_blocks`` node, in order (mesh and skin None, the others then set)."""
_NODE_NAMES = ("name", "parent", "translation", "rotation", "scale", "extras")
NODES_MADE: tuple[type, dict[str, Any], tuple[str, ...]] = (Node, _NODE_STORED, _NODE_NAMES)
"""``instances``' (class, template, names) of ``Node.from_blocks`` (for a compiled loader that makes them itself)."""


@dataclass
class Material:
    """Surface description.  Colours are linear RGBA floats in [0, 1].

    ``textures`` maps a slot (``"diffuse"``, ``"specular"``, ``"normal"`` ...) to
    the texture file name as the source gave it; ``texture_paths`` maps the same
    slot to the absolute path of the file found inside the model's folder
    (absent when the file was not found there).
    """

    name: str = ""
    base_color: np.ndarray = field(default_factory=_ONE4.copy)
    ambient: np.ndarray | None = None
    specular: np.ndarray | None = None
    emissive: np.ndarray | None = None
    shininess: float | None = None
    textures: dict[str, str] = field(default_factory=dict)
    texture_paths: dict[str, str] = field(default_factory=dict)
    double_sided: bool = False
    extras: dict[str, Any] = field(default_factory=dict)


class _MorphArray:
    """``Mesh.morph_targets`` / ``morph_normals``, the default of a dataclass field (which asks the class for
    it: None): the stored array, decoded from a pending ``MorphSource`` first; an assignment settles a
    pending source before it replaces the array (so the other of the two keeps its decoded value)."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.key = f"_{name}"

    def __get__(self, mesh: Mesh | None, owner: type | None = None) -> np.ndarray | None:
        if mesh is None:
            return None  # the field's default
        if "_morph_source" in mesh.__dict__:
            mesh._decode_morph()
        return mesh.__dict__.get(self.key)

    def __set__(self, mesh: Mesh, value: np.ndarray | None) -> None:
        if "_morph_source" in mesh.__dict__:
            mesh._decode_morph()
        mesh.__dict__[self.key] = value


@dataclass
class Mesh:
    """Triangle mesh in its node's local space (bind space when skinned).

    positions : (V, 3) float32
    normals : (V, 3) float32 or None
    uvs : (V, 2) float32 or None (glTF convention: v = 0 at the image top)
    colors : (V, 4) float32 or None
    indices : (F, 3) uint32, counter-clockwise front faces
    joints : (V, K) uint16 indices into ``Skin.joints`` (not node indices), or None
    weights : (V, K) float32, each row summing to 1, or None
    morph_targets : (M, V, 3) float32 position displacements, or None
    morph_normals : (M, V, 3) float32 normal displacements, or None
    target_names : M names (frame names for MD2/MD3)

    A loader may give the morph targets as a ``MorphSource`` (``set_morph_source``): they are decoded
    when ``morph_targets`` or ``morph_normals`` is first read (``morph_pending`` until then), so a load
    does not pay for frames nobody plays.
    """

    name: str = ""
    positions: np.ndarray = field(default_factory=_NO_POSITIONS.copy)
    indices: np.ndarray = field(default_factory=_NO_TRIANGLES.copy)
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    joints: np.ndarray | None = None
    weights: np.ndarray | None = None
    # stored arrays (default None) read through the descriptor, which decodes a pending MorphSource first
    morph_targets: np.ndarray | None = _MorphArray()  # type: ignore[assignment]
    morph_normals: np.ndarray | None = _MorphArray()  # type: ignore[assignment]
    target_names: list[str] = field(default_factory=list)
    material: int | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.positions = _f32(self.positions).reshape(-1, 3)
        self.indices = np.ascontiguousarray(self.indices, dtype=np.uint32).reshape(-1, 3)
        if self.normals is not None:
            self.normals = _f32(self.normals).reshape(-1, 3)
        if self.uvs is not None:
            self.uvs = _f32(self.uvs).reshape(-1, 2)
        if self.colors is not None:
            self.colors = _f32(self.colors).reshape(-1, 4)
        if self.joints is not None:
            self.joints = np.ascontiguousarray(_rows(np.asarray(self.joints)), dtype=np.uint16)
        if self.weights is not None:
            self.weights = _f32(_rows(np.asarray(self.weights)))
        if self.morph_targets is not None:
            self.morph_targets = _targets(self.morph_targets, self.positions.shape[0])
        if self.morph_normals is not None:
            self.morph_normals = _targets(self.morph_normals, self.positions.shape[0])

    @property
    def morph_pending(self) -> bool:
        """True while the morph targets are a ``MorphSource`` not yet decoded (reading them decodes)."""
        return self.__dict__.get("_morph_source") is not None

    def set_morph_source(self, source: MorphSource, names: list[str] | None = None) -> None:
        """Give the mesh ``source.count`` morph targets decoded on first read of ``morph_targets`` or
        ``morph_normals`` (a loader's packed frames: loading costs nothing for them until they are used)."""
        self.__dict__.pop("_morph_source", None)
        self.morph_targets = self.morph_normals = None
        self.__dict__["_morph_source"] = source
        self.target_names = list(names) if names is not None else []

    def _decode_morph(self) -> None:
        """Decode the pending MorphSource; the arrays are stored before the source is dropped, so a thread
        reading meanwhile decodes again (the same numbers) rather than seeing no targets."""
        source = self.__dict__.get("_morph_source")
        if source is None:
            return
        targets, normals = source.decode()
        self.__dict__["_morph_targets"] = _targets(targets, self.positions.shape[0])
        self.__dict__["_morph_normals"] = None if normals is None else _targets(normals, self.positions.shape[0])
        self.__dict__.pop("_morph_source", None)

    @property
    def num_vertices(self) -> int:
        return int(self.positions.shape[0])

    @property
    def num_triangles(self) -> int:
        return int(self.indices.shape[0])

    @property
    def num_morph_targets(self) -> int:
        source = self.__dict__.get("_morph_source")
        if source is not None:
            return int(source.count)
        return 0 if self.morph_targets is None else int(self.morph_targets.shape[0])

    @property
    def skinned(self) -> bool:
        return self.joints is not None and self.weights is not None

    def set_morph_targets(self, targets: Any, normals: Any = None, names: list[str] | None = None) -> None:
        """Give the mesh morph targets: (M, V, 3) position deltas (stored float32), normal deltas or None,
        and their names, as the constructor stores them."""
        self.morph_targets = _targets(targets, self.positions.shape[0])
        self.morph_normals = None if normals is None else _targets(normals, self.positions.shape[0])
        self.target_names = list(names) if names is not None else []

    def set_influences(self, joints: Any, weights: Any) -> None:
        """Bind the mesh to its skin: joints (V, K) indices into ``Skin.joints`` (stored uint16) and weights
        (V, K) (stored float32), as the constructor stores them."""
        j, w = np.asarray(joints), np.asarray(weights)
        if j.size and j.dtype not in _NARROW_UNSIGNED and (int(j.min()) < 0 or int(j.max()) > np.iinfo(np.uint16).max):
            raise ValueError(f"joint indices {int(j.min())}..{int(j.max())} do not fit uint16 (a skin of 65,536 joints at most)")
        self.joints = np.ascontiguousarray(_rows(j), dtype=np.uint16)
        self.weights = _f32(_rows(w))

    def nbytes(self) -> int:
        """Bytes of all vertex and index arrays held by this mesh."""
        arrays = (self.positions, self.indices, self.normals, self.uvs, self.colors,
                  self.joints, self.weights, self.morph_targets, self.morph_normals)
        return int(sum(a.nbytes for a in arrays if a is not None))


_MESH_STORED: dict[str, Any] = {"name": "", "positions": None, "indices": None, "normals": None, "uvs": None, "colors": None,
                                "joints": None, "weights": None, "_morph_targets": None, "_morph_normals": None,
                                "target_names": None, "material": None, "extras": None}
"""The ``__dict__`` of a Mesh made by ``__init__``, in order (the morph arrays under their descriptors' keys)."""
MESH_MADE: tuple[type, dict[str, Any], tuple[str, ...]] = (Mesh, _MESH_STORED, (
    "name", "positions", "indices", "normals", "uvs", "colors", "joints", "weights", "target_names", "material", "extras"))
"""``instances``' (class, template, names) of a Mesh whose arrays are in their stored form (for a compiled loader that
makes meshes itself: ``_native.gltf_primitive``)."""


@dataclass(frozen=True)
class MorphSource:
    """Morph targets decoded on first use (``Mesh.set_morph_source``).

    count : M, the number of targets; decode : () -> (targets (M, V, 3), normals (M, V, 3) or None), the
    deltas from the mesh's base as ``Mesh.set_morph_targets`` takes them.  Only for data that is finite
    by construction (e.g. MD3's int16 positions and table normals): a load does not look at them.
    """

    count: int
    decode: Callable[[], tuple[np.ndarray, np.ndarray | None]]


@dataclass
class Skin:
    """A skeleton binding.

    joints : (J,) int node indices; inverse_bind : (J, 4, 4) float32, the bone
    offset matrices taking bind-space (mesh) points into each joint's space.
    """

    joints: np.ndarray = field(default_factory=_NO_JOINTS.copy)
    inverse_bind: np.ndarray = field(default_factory=_NO_MATRICES.copy)
    name: str = ""
    skeleton: int | None = None

    def __post_init__(self) -> None:
        self.joints = np.ascontiguousarray(self.joints, dtype=np.int64).reshape(-1)
        self.inverse_bind = _f32(self.inverse_bind).reshape(-1, 4, 4)

    @property
    def num_joints(self) -> int:
        return int(self.joints.shape[0])


@dataclass
class Sampler:
    """Keyframes of one animated property.

    times : (K,) float64 seconds, strictly increasing
    values : (K, C) float32; C = 3 (translation, scale), 4 (rotation xyzw) or
        M (morph weights).  Empty, (K, 0), for a one-hot sampler (see ``frames``).
    interpolation : STEP, LINEAR (slerp for rotations) or CUBICSPLINE
    in_tangents, out_tangents : (K, C) float32, CUBICSPLINE only; glTF's
        meaning (derivatives per second, scaled by the segment length when
        evaluated)
    tcb : (K, 5) float32 tension, continuity, bias, ease-to, ease-from per key,
        TCB (Kochanek-Bartels, 3D Studio keyframer) only; then the tangents hold
        the derived Hermite tangents (vectors, glTF units) or the squad control
        quaternions (rotations), see ``animkit.anim.tcb``
    frames : (K,) int32 or None.  When set the sampler is *one-hot* morph
        weights (frame animation): key k puts weight 1 on morph target
        ``frames[k]`` and 0 on every other of the ``num_targets`` targets.
        Nothing else is stored (``values`` is (K, 0)), so a clip of F frames costs
        O(F) bytes, not the F x M matrix; ``dense_values()`` builds that matrix
        for the callers that need it (glTF export).  STEP or LINEAR only.
    num_targets : M, the number of morph targets of a one-hot sampler (0 otherwise)

    Build a one-hot sampler with ``Sampler.one_hot(times, frames, num_targets,
    interpolation)``; ``width`` is C (or M) either way.
    """

    times: np.ndarray
    values: np.ndarray
    interpolation: Interpolation = "LINEAR"
    in_tangents: np.ndarray | None = None
    out_tangents: np.ndarray | None = None
    tcb: np.ndarray | None = None
    frames: np.ndarray | None = None
    num_targets: int = 0

    def __post_init__(self) -> None:
        t = self.times
        if not (type(t) is np.ndarray and t.dtype == _F64 and t.ndim == 1 and t.flags.c_contiguous):
            self.times = np.ascontiguousarray(t, dtype=np.float64).reshape(-1)
        if self.frames is not None:
            self._one_hot_post_init()
            return
        v = self.values
        if not (type(v) is np.ndarray and v.dtype == _F32 and v.ndim == 2 and v.size and v.flags.c_contiguous
                and v.shape[0] == self.times.shape[0]):  # else the conversions below would keep it as it is
            v = np.asarray(v)
            self.values = _f32(v.reshape(self.times.shape[0], -1) if v.size else v.reshape(0, 1))
        if self.in_tangents is not None:
            self.in_tangents = _f32(self.in_tangents).reshape(self.values.shape)
        if self.out_tangents is not None:
            self.out_tangents = _f32(self.out_tangents).reshape(self.values.shape)
        if self.tcb is not None:
            self.tcb = _f32(self.tcb).reshape(self.times.shape[0], 5)

    def _one_hot_post_init(self) -> None:
        """Preconditions of the one-hot form; ``values`` becomes the empty (K, 0) array."""
        if self.interpolation not in ONE_HOT_INTERPOLATIONS:
            raise ValueError(f"a one-hot sampler is STEP or LINEAR, not {self.interpolation!r}")
        if self.in_tangents is not None or self.out_tangents is not None or self.tcb is not None:
            raise ValueError("a one-hot sampler has no tangents or tcb parameters")
        if np.asarray(self.values).size:
            raise ValueError("a one-hot sampler stores frames, not values (pass an empty values array)")
        self.frames = np.ascontiguousarray(self.frames, dtype=np.int32).reshape(-1)
        self.num_targets = int(self.num_targets)
        self.values = np.zeros((self.times.shape[0], 0), np.float32)

    @classmethod
    def one_hot(cls, times: Any, frames: Any, num_targets: int, interpolation: Interpolation = "LINEAR") -> Sampler:
        """Morph weights where key k selects target ``frames[k]`` of ``num_targets``.

        times : (K,) seconds; frames : (K,) target indices in [0, num_targets).
        STEP plays the stored frames (frame animation), LINEAR lerps the two in play.
        """
        return cls(times, np.zeros((0, 0), np.float32), interpolation, frames=frames, num_targets=num_targets)

    @classmethod
    def one_hot_many(cls, times: list[np.ndarray], frames: list[np.ndarray], num_targets: int,
                     interpolation: Interpolation = "LINEAR") -> list[Sampler]:
        """``[Sampler.one_hot(t, f, num_targets, interpolation) for t, f in zip(times, frames)]`` of arrays already in
        their stored form ((K,) C-contiguous float64 times, (K,) C-contiguous int32 frames; views of one block are),
        in one ``instances`` call."""
        if interpolation not in ONE_HOT_INTERPOLATIONS:
            raise ValueError(f"a one-hot sampler is STEP or LINEAR, not {interpolation!r}")
        template = {**_STORED, "interpolation": interpolation, "num_targets": int(num_targets)}
        keys = [t.shape[0] for t in times]  # each sampler's (K, 0) values: a view of one empty block
        block = np.zeros((sum(keys), 0), np.float32)
        empty = [block[a:b] for a, b in zip(accumulate(keys, initial=0), accumulate(keys), strict=False)]
        return instances(cls, template, _ONE_HOT_NAMES, (times, empty, frames))

    @classmethod
    def from_blocks(cls, times: list[np.ndarray], values: list[np.ndarray],
                    interpolation: Interpolation = "LINEAR") -> list[Sampler]:
        """Samplers of arrays already in their stored form, without the per-sampler conversion of ``__init__``.

        For loaders that cut thousands of samplers out of a few converted blocks:
        times[i] must be a (K,) C-contiguous float64 array and values[i] a (K, C)
        C-contiguous float32 array (views of one block are); what ``__init__``
        would make of them is then the same arrays, so nothing is checked here.
        """
        times, values = list(times), list(values)
        return cls.stored_many(times, values, [interpolation] * len(times))

    @classmethod
    def stored_many(cls, times: list[np.ndarray], values: list[np.ndarray],
                    interpolations: list[Interpolation]) -> list[Sampler]:
        """``[Sampler.stored(t, v, i) for t, v, i in zip(times, values, interpolations)]`` (lists of one length),
        in one ``instances`` call."""
        return instances(cls, _STORED, _STORED_NAMES, (times, values, interpolations))

    @classmethod
    def stored(cls, times: np.ndarray, values: np.ndarray, interpolation: Interpolation = "LINEAR") -> Sampler:
        """One sampler of arrays already in their stored form (as ``from_blocks`` takes them), nothing checked."""
        s = cls.__new__(cls)
        fields = s.__dict__
        fields.update(_STORED)  # (a copy of a prepared dict costs half what keyword arguments do)
        fields["times"], fields["values"], fields["interpolation"] = times, values, interpolation
        return s

    @property
    def num_keys(self) -> int:
        return int(self.times.shape[0])

    @property
    def width(self) -> int:
        """Components per key: C of ``values``, or M (``num_targets``) for a one-hot sampler."""
        return self.num_targets if self.frames is not None else int(self.values.shape[1])

    def dense_values(self, keys: np.ndarray | None = None) -> np.ndarray:
        """(K, C) float32 values (only the rows ``keys``, an index or mask array, when given).

        For a one-hot sampler the (K, M) matrix is built here, on every call: only
        for callers that must have it (glTF export, slow references), since it is
        the O(K x M) storage the one-hot form exists to avoid.
        """
        if self.frames is None:
            return self.values if keys is None else self.values[keys]
        frames = self.frames if keys is None else self.frames[keys]
        w = np.zeros((frames.shape[0], self.num_targets), np.float32)
        w[np.arange(frames.shape[0]), frames] = 1.0
        return w

    def with_interpolation(self, interpolation: Interpolation) -> Sampler:
        """The same keys (arrays shared, not copied) under another interpolation; tangents are dropped."""
        if self.frames is not None:
            return Sampler.one_hot(self.times, self.frames, self.num_targets, interpolation)
        return Sampler(self.times, self.values, interpolation)

    def nbytes(self) -> int:
        """Bytes stored: times, values (empty when one-hot), frames, tangents, tcb."""
        arrays = (self.times, self.values, self.in_tangents, self.out_tangents, self.tcb, self.frames)
        return int(sum(a.nbytes for a in arrays if a is not None))


_STORED: dict[str, Any] = {"times": None, "values": None, "interpolation": "LINEAR", "in_tangents": None,
                           "out_tangents": None, "tcb": None, "frames": None, "num_targets": 0}
"""The fields of a ``Sampler.stored`` sampler, times and values and interpolation then set (every field, in order)."""
_STORED_NAMES = ("times", "values", "interpolation")
_ONE_HOT_NAMES = ("times", "values", "frames")


@dataclass
class Channel:
    """Binds ``Animation.samplers[sampler]`` to ``Scene.nodes[node].<path>``."""

    sampler: int
    node: int
    path: ChannelPath

    @classmethod
    def many(cls, samplers: list[int], nodes: list[int], paths: list[ChannelPath]) -> list[Channel]:
        """``[Channel(s, n, p) for s, n, p in zip(samplers, nodes, paths)]`` (lists of one length), in one
        ``instances`` call (``__init__`` only stores its three arguments, in that order)."""
        return instances(cls, {}, _CHANNEL_NAMES, (samplers, nodes, paths))


_CHANNEL_NAMES = ("sampler", "node", "path")
SAMPLERS_STORED: tuple[type, dict[str, Any], tuple[str, ...]] = (Sampler, _STORED, _STORED_NAMES)
"""``instances``' (class, template, names) of ``Sampler.stored_many`` (for a compiled loader that makes them itself)."""
CHANNELS_MADE: tuple[type, dict[str, Any], tuple[str, ...]] = (Channel, {}, _CHANNEL_NAMES)
"""``instances``' (class, template, names) of ``Channel.many``."""


@dataclass
class Animation:
    """A named clip: samplers and the channels they drive (storage, no playback state)."""

    name: str = ""
    samplers: list[Sampler] = field(default_factory=list)
    channels: list[Channel] = field(default_factory=list)
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def start(self) -> float:
        starts = [s.times[0] for s in self.samplers if s.num_keys]
        return float(min(starts)) if starts else 0.0

    @property
    def duration(self) -> float:
        """Seconds from 0 to the last key (glTF's notion of a clip's length)."""
        ends = [s.times[-1] for s in self.samplers if s.num_keys]
        return float(max(ends)) if ends else 0.0

    @property
    def num_keys(self) -> int:
        return int(sum(s.num_keys for s in self.samplers))

    def nbytes(self) -> int:
        return int(sum(s.nbytes() for s in self.samplers))


@dataclass
class Scene:
    """Everything a file held, in one glTF-shaped structure."""

    nodes: list[Node] = field(default_factory=list)
    meshes: list[Mesh] = field(default_factory=list)
    skins: list[Skin] = field(default_factory=list)
    animations: list[Animation] = field(default_factory=list)
    materials: list[Material] = field(default_factory=list)
    name: str = ""
    source_format: str = ""
    extras: dict[str, Any] = field(default_factory=dict)
    #: what the loader read: the file's facts and what was dropped or converted (``animkit.io.report``); None when
    #: the Scene was built in code
    source: SourceReport | None = None
    #: players kept by ``animkit.evaluate`` (animkit.anim.player); not part of the scene's content
    runtime_cache: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def parents(self) -> np.ndarray:
        """(N,) int64 parent index of every node, -1 for roots."""
        return np.array([n.parent for n in self.nodes], dtype=np.int64)

    def node_index(self, name: str) -> int:
        """Index of the first node called ``name`` (resolve names once, then use indices)."""
        for i, n in enumerate(self.nodes):
            if n.name == name:
                return i
        raise KeyError(f"no node named {name!r}")

    def animation(self, name: str | int | None = None) -> Animation | None:
        """The animation called ``name`` (or at that index; the first when None)."""
        if not self.animations:
            if name is None:
                return None
            raise KeyError(f"the scene has no animations (asked for {name!r})")
        if name is None:
            return self.animations[0]
        if isinstance(name, int):
            return self.animations[name]
        for a in self.animations:
            if a.name == name:
                return a
        names = ", ".join(a.name for a in self.animations)
        raise KeyError(f"no animation named {name!r}; the scene has: {names}")

    def rest_trs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N,3) translations, (N,4) rotations, (N,3) scales of the rest pose."""
        n = len(self.nodes)
        t = np.array([x.translation for x in self.nodes], dtype=np.float64).reshape(n, 3)
        r = np.array([x.rotation for x in self.nodes], dtype=np.float64).reshape(n, 4)
        s = np.array([x.scale for x in self.nodes], dtype=np.float64).reshape(n, 3)
        return t, r, s

    def memory_bytes(self) -> int:
        """Bytes of all array data: meshes, skins and animations."""
        total = sum(m.nbytes() for m in self.meshes)
        total += sum(s.inverse_bind.nbytes + s.joints.nbytes for s in self.skins)
        total += sum(a.nbytes() for a in self.animations)
        return int(total)
