"""One ``SourceReport`` per source format: what each file held and what was dropped or converted (``Scene.source``).

A loader fills its report where it has the facts; ``animkit info`` prints it (a
table per section, then the changes) and ``animkit info --json`` writes
``to_json()`` as ``details``.  The sections keep the key layout the loaders'
``extras["info"]`` dicts had (see CHANGELOG); ``changes`` is new.

The reasons for the FBX and COLLADA counters are in ``FBX_CHANGES`` and
``COLLADA_CHANGES`` (counter key -> action, reason); ``changes_from_counts``
turns a loader's counter dict into ``Change`` rows.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from animkit.scene.report import Action, Change, SourceReport
from animkit.scene.report import row as _row

__all__ = [
    "COLLADA_CHANGES", "FBX_CHANGES", "BVHReport", "Change", "ColladaReport", "FBXReport", "GLTFReport", "MD2Report",
    "MD3Report", "MD5Anim", "MD5Report", "MemoryComparison", "PlayerReport", "QuakeClip", "QuakeSurface",
    "SourceReport", "TDSCamera", "TDSLight", "TDSReport", "XReport", "changes_from_counts",
]


def changes_from_counts(counts: Mapping[str, int | list[str]], reasons: Mapping[str, tuple[Action, str]]) -> list[Change]:
    """A Change per non-zero counter (a list counts its names), in the counters' order; unknown keys are conversions."""
    out = []
    for key, value in counts.items():
        names = tuple(value) if isinstance(value, list) else ()
        count = len(value) if isinstance(value, list) else int(value)
        if count:
            action, reason = reasons.get(key, ("converted", ""))
            out.append(Change(key, count, action, reason, names))
    return out


# --------------------------------------------------------------------------- DirectX .x


@dataclass(kw_only=True)
class XReport(SourceReport):
    """A DirectX .x file: its header, frames and template declarations; skipped objects are ``changes``."""

    format: ClassVar[str] = "x"
    section: ClassVar[str] = "x_file"
    repeats_changes: ClassVar[tuple[str, ...]] = ("x_skipped_objects",)
    version: str
    encoding: str
    float_bits: int
    frames: int
    template_declarations: int
    #: the animation sets' AnimTicksPerSecond, comma separated ("-" without sets)
    ticks_per_second: str

    @staticmethod
    def skipped(counts: Mapping[str, int]) -> list[Change]:
        """Objects of templates the reader does not convert, by template name."""
        why = "an object the reader skips whole (an unknown template, or FVFData / DeclData / EffectInstance)"
        return [Change(name, count, "dropped", why) for name, count in sorted(counts.items())]

    def held_json(self) -> dict[str, Any]:
        """``x_file`` and, when objects were skipped, ``x_skipped_objects`` [{template, count}]."""
        out = super().held_json()
        if self.changes:
            out["x_skipped_objects"] = [{"template": c.what, "count": c.count} for c in self.changes]
        return out


# --------------------------------------------------------------------------- 3D Studio .3ds


@dataclass
class TDSCamera:
    """A 3DS camera (a Scene node) and its optics."""

    name: str
    lens_mm: float | None
    fov_deg: float | None
    target: str | None


@dataclass
class TDSLight:
    """A 3DS light (a Scene node): ``kind`` light or spotlight."""

    name: str
    kind: str


@dataclass(kw_only=True)
class TDSReport(SourceReport):
    """A 3D Studio file: editor and keyframer counts, cameras and lights (kept as nodes)."""

    format: ClassVar[str] = "3ds"
    fps: float
    master_scale: float
    objects: int
    keyframer_nodes: int
    frames: int | None
    #: the keyframer's segment "first..last" (None without one)
    segment: str | None
    #: M3D_VERSION; None until ``tds.load`` has read it (``to_scene`` alone does not know it)
    version: int | None = None
    cameras: list[TDSCamera] = field(default_factory=list)
    lights: list[TDSLight] = field(default_factory=list)

    def held_json(self) -> dict[str, Any]:
        """``3ds`` (``version`` once known), ``cameras`` and ``lights`` when there are any."""
        out: dict[str, Any] = {self.format: self.held_fields("cameras", "lights")}
        if self.cameras:
            out["cameras"] = [_row(c) for c in self.cameras]
        if self.lights:
            out["lights"] = [_row(x) for x in self.lights]
        return out


# --------------------------------------------------------------------------- Quake md2 / md3 / player


@dataclass(kw_only=True)
class QuakeClip:
    """A row of the ``clips`` table: model frames first..last played at ``fps`` (``part`` for a player)."""

    name: str
    part: str | None = None
    first: int
    last: int
    frames: int
    loop: int
    fps: float
    reversed: bool
    duration_s: float


@dataclass(kw_only=True)
class QuakeSurface:
    """An md3 surface: its vertices, triangles and first shader (``part`` for a player)."""

    part: str | None = None
    name: str
    vertices: int
    triangles: int
    shader: str


@dataclass(kw_only=True)
class MemoryComparison:
    """Bytes of the same motion three ways (``quake.common.memory_comparison``; ``part`` for a player)."""

    part: str | None = None
    frames: int
    render_vertices: int
    file_frames_bytes: int
    float32_frames_bytes: int
    skeleton_joints_assumed: int
    skeleton_bytes: int
    float32_vs_file: float
    float32_vs_skeleton: float


@dataclass(kw_only=True)
class MD2Report(SourceReport):
    """A Quake 2 .md2: frames, vertices, skins, the clips found in frame names and the memory study."""

    format: ClassVar[str] = "md2"
    frames: int
    vertices_per_frame: int
    render_vertices: int
    triangles: int
    skin_size: str
    skins: str
    fps: float
    interpolation: str
    clips: list[QuakeClip]
    memory: MemoryComparison

    def held_json(self) -> dict[str, Any]:
        """``md2``, ``clips`` and ``memory``."""
        return {self.format: self.held_fields("clips", "memory"), "clips": [_row(c) for c in self.clips],
                "memory": _row(self.memory)}


@dataclass(kw_only=True)
class MD3Report(SourceReport):
    """A Quake 3 .md3: its name, frames, tags and surfaces, the one clip and the memory study."""

    format: ClassVar[str] = "md3"
    name: str
    frames: int
    tags: str
    surfaces: int
    fps: float
    interpolation: str
    surface_rows: list[QuakeSurface]
    clips: list[QuakeClip]
    memory: MemoryComparison

    def held_json(self) -> dict[str, Any]:
        """``md3``, ``surfaces``, ``clips`` and ``memory``."""
        return {self.format: self.held_fields("surface_rows", "clips", "memory"),
                "surfaces": [_row(s) for s in self.surface_rows], "clips": [_row(c) for c in self.clips],
                "memory": _row(self.memory)}


@dataclass(kw_only=True)
class PlayerReport(SourceReport):
    """A Quake 3 player folder: animation.cfg's options, the parts' frames, clips, surfaces and memory per part."""

    format: ClassVar[str] = "q3player"
    section: ClassVar[str] = "player"
    model: str
    skin: str
    weapon: str
    lod: int
    sex: str
    footsteps: str
    headoffset: str
    fixedlegs: bool
    fixedtorso: bool
    legs_frame_skip: int
    #: part name (lower, upper, head ...) -> its md3's frames
    part_frames: dict[str, int]
    clips: list[QuakeClip]
    surfaces: list[QuakeSurface]
    memory: list[MemoryComparison]

    def held_json(self) -> dict[str, Any]:
        """``player`` (with ``<part>_frames``), ``clips``, ``surfaces`` and ``memory``."""
        held = {**self.held_fields("part_frames", "clips", "surfaces", "memory"),
                **{f"{k}_frames": v for k, v in self.part_frames.items()}}
        return {self.section: held, "clips": [_row(c) for c in self.clips], "surfaces": [_row(s) for s in self.surfaces],
                "memory": [_row(m) for m in self.memory]}


# --------------------------------------------------------------------------- BVH, glTF


@dataclass(kw_only=True)
class BVHReport(SourceReport):
    """A BVH file's motion section: frames, frame time, channels and joints."""

    format: ClassVar[str] = "bvh"
    section: ClassVar[str] = "motion"
    frames: int
    frame_time_s: float
    fps: float
    channels: int
    joints: int


@dataclass(kw_only=True)
class GLTFReport(SourceReport):
    """A glTF asset: its generator and version."""

    format: ClassVar[str] = "gltf"
    section: ClassVar[str] = "glTF"
    generator: str
    version: str


# --------------------------------------------------------------------------- FBX, COLLADA, MD5


FBX_CHANGES: dict[str, tuple[Action, str]] = {
    "inherit_type_approximated": ("converted", "a Model's InheritType is not RrSs and its parent scales unevenly: "
                                               "composed as RrSs (glTF's only inheritance)"),
    "dropped_polygons": ("dropped", "polygons of fewer than 3 corners"),
    "ear_clipped": ("converted", "concave polygons triangulated by ear clipping instead of a fan"),
    "inbetween_shapes_dropped": ("dropped", "blend shapes repeating a full weight already used in their channel"),
    "influences_dropped": ("dropped", "skin weights past a control point's 32 largest"),
    "keys_added_by_resampling": ("converted", "curves baked to T R S keys: keys added where the rotation order or "
                                              "cubic tangents needed resampling within the tolerance"),
    "empty_stacks": ("dropped", "animation stacks with no curve on any node or blend shape"),
    "channels_dropped": ("dropped", "animated properties with no glTF target (visibility, camera, light and custom "
                                    "properties)"),
    "axes_replaced": ("converted", "GlobalSettings axes are not a permutation of X, Y, Z: +Y up assumed"),
    "unit_scale_replaced": ("converted", "UnitScaleFactor is not a positive number: centimetres assumed"),
}

COLLADA_CHANGES: dict[str, tuple[Action, str]] = {
    "shear_dropped": ("dropped", "node matrices with shear: decomposed to T R S, the shear lost"),
    "skew_ignored": ("dropped", "<skew> transforms"),
    "holes_dropped": ("dropped", "holes of <polygons> (<ph> <h>)"),
    "lines_dropped": ("dropped", "<lines> and <linestrips> primitives"),
    "ear_clipped": ("converted", "concave polygons triangulated by ear clipping instead of a fan"),
    "missing_joints": ("converted", "skin joints found in no node: added as nodes under the root at their bind pose"),
    "bind_shape_influences_dropped": ("dropped", "skin influences that name no joint or weigh nothing"),
    "cameras": ("dropped", "camera instances (their nodes stay)"),
    "lights": ("dropped", "light instances (their nodes stay)"),
    "unresolved_instances": ("dropped", "instance_* elements whose url names nothing in the document"),
    "unresolved_materials": ("dropped", "bind_material symbols that name no material"),
    "unresolved_targets": ("dropped", "animation channels whose target is no node transform or morph weight"),
    "keys_added_by_resampling": ("converted", "transform stacks baked to T R S keys: keys added where the stack "
                                              "needed resampling within the tolerance"),
    "cubic_translations": ("converted", "translation-only channels kept as exact CUBICSPLINE keys"),
}


@dataclass(kw_only=True)
class _CountersReport(SourceReport):
    """A format whose loader keeps counters (``changes_from_counts``): its section also has them as ``report``."""

    repeats_changes: ClassVar[tuple[str, ...]] = ("report",)

    def held_json(self) -> dict[str, Any]:
        """The format's section with ``report``: counter -> count (or the names, where kept), the non-zero ones
        (the layout the FBX and COLLADA loaders wrote)."""
        counts = {c.what: list(c.names) if c.names else c.count for c in self.changes}
        return {self.format: {**self.held_fields(), "report": counts}}


@dataclass(kw_only=True)
class FBXReport(_CountersReport):
    """An FBX document: version, encoding, objects, time base; its counters of dropped and converted things."""

    format: ClassVar[str] = "fbx"
    version: int
    binary: bool
    objects: int
    ticks_per_second: int


@dataclass(kw_only=True)
class ColladaReport(_CountersReport):
    """A COLLADA document: version, name (inside a .zae), units and its libraries' sizes; counters as changes."""

    format: ClassVar[str] = "collada"
    version: str
    document: str
    up_axis: str
    meter: float
    geometries: int
    skins: int
    morphs: int
    clips: int
    library_cameras: int
    library_lights: int


@dataclass
class MD5Anim:
    """An .md5anim beside the mesh (or loaded alone): frames, rate, animated components; why it was skipped."""

    name: str
    frames: int
    frame_rate: float | None = None
    animated_components: int | None = None
    skipped: str | None = None


@dataclass(kw_only=True)
class MD5Report(SourceReport):
    """An .md5mesh (or .md5anim alone): joints, meshes, the exporter's command line and the anims; skipped anims are
    ``changes``."""

    format: ClassVar[str] = "md5"
    joints: int
    meshes: int
    commandline: str | None = None
    animations: list[MD5Anim] = field(default_factory=list)

    @staticmethod
    def skipped(animations: list[MD5Anim]) -> list[Change]:
        """A dropped change per anim that was skipped (it does not fit the skeleton), with why."""
        return [Change(f"{a.name}.md5anim", 1, "dropped", a.skipped) for a in animations if a.skipped]

    def held_json(self) -> dict[str, Any]:
        """``md5``: joints, meshes, commandline (from a mesh), animations."""
        return {self.format: {**self.held_fields("animations"), "animations": [_row(a) for a in self.animations]}}
