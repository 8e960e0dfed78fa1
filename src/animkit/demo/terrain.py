"""``animkit demo --terrain``: the study's argument made visible, on rolling hills.

The demo character walks across a height field (hills of +-20 cm) twice, side by side:

- **adapted** (skeletal, implicit): the walk clip sampled every frame and adapted to the ground by
  ``animkit.anim.footplant.FootPlanter`` (each planted sole on the ground under it, the foot along
  the normal, the pelvis lowered or raised as the legs allow, the knees solved by two-bone IK);
- **baked** (explicit): the same walk baked to frames (``animkit.ops.bake``) and moved as a whole
  along the path, raised to the ground under the pelvis: all stored frames can do.  Its feet sink
  into the slopes and float over the dips.

Both move forward at the in-place clip's ground speed (``FootPlanter.velocity``).  The report gives,
per foot over all its stance frames (the frames where the stance weight is 1), the largest gap
between the sole (the point under the ankle, ``foot_height`` down its up axis) and the ground for
both methods, the knees' largest interior angle (180 is straight) and the IK's time per frame.

Files written to ``out_dir`` (never replaced without ``force``): ``terrain_report.json``,
``terrain_walk.npz`` (``times`` (F,) s, ``clip_times``, ``node_names`` (N,), ``terrain_heights``
(H, W) and ``terrain_extent`` (xmin, xmax, zmin, zmax), ``adapted_node_world`` / ``baked_node_world``
(F, N, 4, 4), ``adapted_gap`` / ``baked_gap`` (F, 2) metres, ``planted`` (F, 2) bool) and, where
rendering is available, ``terrain_adapted_vs_baked.mp4`` (side view; ``video=False`` skips it).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from animkit.anim.evaluate import deform_meshes
from animkit.anim.footplant import FootPlanter, Planted
from animkit.anim.morph import frame_lerp
from animkit.anim.playback import clip_time
from animkit.anim.sampling import segments
from animkit.anim.terrain import Terrain
from animkit.demo.character import build_character, grid_indices
from animkit.demo.run import check_outputs
from animkit.io.atomic import Outputs
from animkit.ops.bake import BakedFrames, bake, frame_times, sample_instances
from animkit.scene.model import Animation, Mesh, Node, Scene

if TYPE_CHECKING:
    from animkit.anim.frame import MeshFrame

AMPLITUDE = 0.20  # metres: the hills go 20 cm up and down
WAVELENGTH = (6.0, 3.0)  # metres across x and along z (the walking direction)
EXTENT = (-1.2, 1.2, -1.0, 5.0)  # xmin, xmax, zmin, zmax metres
CELL = 0.05  # metres between grid points
START_Z = -0.25  # where the walk starts
REPORT, NPZ, VIDEO = "terrain_report.json", "terrain_walk.npz", "terrain_adapted_vs_baked.mp4"
GROUND_COLOR = (0.42, 0.55, 0.30, 1.0)


def hills(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Heights (metres) of the demo's rolling hills: 0.2 sin(2 pi z / 3) cos(2 pi x / 6)."""
    return AMPLITUDE * np.sin(2.0 * np.pi * np.asarray(z) / WAVELENGTH[1]) * np.cos(2.0 * np.pi * np.asarray(x) /
                                                                                  WAVELENGTH[0])


def demo_terrain() -> Terrain:
    """The hills as the grid the demo uses and files store: 5 cm cells over ``EXTENT``."""
    xmin, xmax, zmin, zmax = EXTENT
    shape = (int(round((zmax - zmin) / CELL)) + 1, int(round((xmax - xmin) / CELL)) + 1)
    return Terrain.from_function(hills).sample_grid(shape, EXTENT)


def walk_clock(planter: FootPlanter, clock: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip times (F,) (looping) and clip origins (F, 3) of a character walking up +Z from ``START_Z``
    at the clip's ground speed, at clock times ``clock`` (F,) seconds."""
    clock = np.asarray(clock, dtype=np.float64).reshape(-1)
    anim = planter.animation
    assert anim is not None  # terrain_walk resolved the clip
    clip = clip_time(clock, anim.duration, "loop", start=anim.start)
    offsets = np.zeros((clock.size, 3))
    offsets[:, 2] = START_Z
    offsets += clock[:, None] * planter.velocity
    return clip, offsets


def terrain_walk(scene: Scene | None = None, animation: Animation | str | int | None = "walk") -> FootPlanter:
    """A FootPlanter of ``animation`` on the demo hills (the demo character by default)."""
    return FootPlanter(scene if scene is not None else build_character(), animation, demo_terrain())


def adapted(planter: FootPlanter, clock: np.ndarray) -> Planted:
    """The adapted walk at clock times (F,)."""
    clip, offsets = walk_clock(planter, clock)
    return planter.apply(clip, offsets)


def baked_world(planter: FootPlanter, clock: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World matrices (F, N, 4, 4) of the unadapted walk moved as a whole (along the path, up to the ground
    under the pelvis), and of the walk where the clip has it (on its flat floor)."""
    clip, offsets = walk_clock(planter, clock)
    clip_world = planter.plan.world(planter.plan.sample(clip))
    world = clip_world.copy()
    world[..., :3, 3] += offsets[:, None]
    pelvis = world[:, planter.pelvis, :3, 3]
    world[..., 1, 3] += (planter.terrain.height(pelvis[:, 0], pelvis[:, 2]) - planter.ground)[:, None]
    return world, clip_world


def gaps(planter: FootPlanter, res: Planted, baked: np.ndarray, clip_world: np.ndarray) -> dict[str, Any]:
    """Per foot over its stance frames: the largest sole-ground gap (cm) of both methods, and the knees.

    ``clip_on_flat_cm`` is the walk's own gap on the flat floor it was made on (its heel lifts before
    the foot leaves the ground): the part of the baked gap that the hills did not make.
    """
    _, baked_gap = planter.sole_gap(baked)
    flat_gap = planter.soles(clip_world)[..., 1] - planter.ground
    baked_knee = planter.knee_angles(baked)
    out: dict[str, Any] = {"adapted_cm": {}, "baked_cm": {}, "baked_sinks_cm": {}, "baked_floats_cm": {},
                           "clip_on_flat_cm": {}, "stance_frames": {}}
    for f, leg in enumerate(planter.legs):
        down = res.planted[:, f]
        out["stance_frames"][leg.name] = int(down.sum())
        out["adapted_cm"][leg.name] = 100.0 * float(np.abs(res.gap[down, f]).max(initial=0.0))
        out["baked_cm"][leg.name] = 100.0 * float(np.abs(baked_gap[down, f]).max(initial=0.0))
        out["baked_sinks_cm"][leg.name] = 100.0 * float(max(-baked_gap[down, f].min(initial=0.0), 0.0))
        out["baked_floats_cm"][leg.name] = 100.0 * float(max(baked_gap[down, f].max(initial=0.0), 0.0))
        out["clip_on_flat_cm"][leg.name] = 100.0 * float(np.abs(flat_gap[down, f]).max(initial=0.0))
    degrees = {"adapted": np.degrees(res.knee_angle), "baked": np.degrees(baked_knee)}  # to 1e-6: float rounding
    out["knee_max_deg"] = {k: round(float(v.max()), 6) for k, v in degrees.items()}
    out["knee_min_deg"] = {k: round(float(v.min()), 6) for k, v in degrees.items()}
    out["baked_gap"] = baked_gap
    return out


def ik_time_us(planter: FootPlanter, clock: np.ndarray, repeats: int = 3) -> float:
    """Median microseconds of ``FootPlanter.solve`` per frame for this one character (pose already sampled)."""
    clip, offsets = walk_clock(planter, clock[:16])
    poses = [planter.plan.sample(clip[k:k + 1]) for k in range(clip.size)]
    best = []
    for _ in range(max(repeats, 1)):
        start = time.perf_counter()
        for k, pose in enumerate(poses):
            planter.solve(pose, clip[k:k + 1], offsets[k])
        best.append((time.perf_counter() - start) / len(poses))
    return float(np.median(best) * 1e6)


# -- pictures -------------------------------------------------------------------------------------


def terrain_mesh(terrain: Terrain, xrange: tuple[float, float] = (-0.8, 0.8)) -> Mesh:
    """The terrain grid (only columns within ``xrange``) as a mesh, with 50 cm checks to show motion."""
    assert terrain.heights is not None and terrain.extent is not None  # a grid terrain
    xmin, _, zmin, _ = terrain.extent
    h, w = terrain.heights.shape
    cx, cz = terrain.cell
    cols = np.flatnonzero((xmin + cx * np.arange(w) >= xrange[0] - 1e-9) & (xmin + cx * np.arange(w) <= xrange[1] + 1e-9))
    x, z = np.meshgrid(xmin + cx * cols, zmin + cz * np.arange(h), indexing="xy")
    heights = terrain.heights[:, cols]
    positions = np.stack([x, heights, z], axis=-1).reshape(-1, 3)
    normals = terrain.grid_normals[:, cols].reshape(-1, 3)
    check = (np.floor(x / 0.5) + np.floor(z / 0.5)).astype(int) % 2
    shade = (0.85 + 0.15 * check + 0.4 * heights).reshape(-1, 1)
    colors = np.concatenate([np.clip(np.asarray(GROUND_COLOR[:3]) * shade, 0, 1), np.ones((positions.shape[0], 1))], 1)
    return Mesh(name="terrain", positions=positions, normals=normals, colors=colors,
                indices=grid_indices(h, cols.size), material=0)


def recording(scene: Scene, clock: np.ndarray, positions: np.ndarray, normals: np.ndarray, terrain: Mesh,
              label: str) -> Scene:
    """A Scene playing per-frame vertex positions (F, V, 3) at ``clock`` (F,), with the terrain mesh beside."""
    node, mesh = next((i, n.mesh) for i, n in enumerate(scene.nodes) if n.mesh is not None)
    assert mesh is not None
    frames = BakedFrames(clock, positions.astype(np.float32), normals.astype(np.float32), node, mesh)
    out = bake(scene, scene.animation("walk"), frames=[frames])
    out.name = label
    out.meshes.append(terrain)
    out.nodes.append(Node(name="terrain", mesh=len(out.meshes) - 1))
    return out


def lerp_frames(frames: BakedFrames, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions and normals (T, V, 3) of explicit frames played by frame lerp at clip times (T,)."""
    i0, i1, alpha, _ = segments(frames.times, times)
    assert frames.normals is not None  # sample_instances keeps the mesh's normals
    p = np.stack([frame_lerp(frames.positions, int(a), int(b), float(t)) for a, b, t in zip(i0, i1, alpha, strict=True)])
    n = np.stack([frame_lerp(frames.normals, int(a), int(b), float(t), renormalize=True)
                  for a, b, t in zip(i0, i1, alpha, strict=True)])
    return p, n


def write_video(out_dir: Path, planter: FootPlanter, clock: np.ndarray, res: Planted, baked: np.ndarray,
                fps: float, force: bool, size: tuple[int, int] = (640, 288)) -> Path | None:
    """Side-by-side MP4 (adapted left, baked right), side view; None (with a warning) without rendering."""
    import warnings

    from animkit.errors import MissingDependencyError
    from animkit.render.context import OpenGLUnavailableError
    from animkit.render.video import Panel, render_to_file

    scene = planter.scene
    meshes = [deform_meshes(scene, {}, res.world[k])[0] for k in range(clock.size)]  # one pose per frame
    adapted_scene = recording(scene, clock, np.stack([m.positions for m in meshes]),
                              np.stack([cast(np.ndarray, m.normals) for m in meshes]),  # the figure has normals
                              terrain_mesh(planter.terrain), "adapted")
    clip, _ = walk_clock(planter, clock)
    anim = planter.animation
    assert anim is not None  # terrain_walk resolved the clip
    stored = sample_instances(scene, anim, frame_times(0.0, anim.duration, fps))[0]
    p, n = lerp_frames(stored, clip)
    p += (baked[:, planter.pelvis, :3, 3] - planter.plan.world(planter.plan.sample(clip))[:, planter.pelvis, :3, 3])[:, None]
    baked_scene = recording(scene, clock, p, n, terrain_mesh(planter.terrain), "baked")
    try:
        report = render_to_file([Panel(adapted_scene, 0, "skeletal + foot IK"), Panel(baked_scene, 0, "baked frames")],
                                out_dir / VIDEO, clock, size=size, fps=fps, view="side", ground=False,
                                force=force)
    except (MissingDependencyError, OpenGLUnavailableError) as exc:
        warnings.warn(f"terrain video not written: {exc}", stacklevel=2)
        return None
    return Path(report["path"])


# -- the command ----------------------------------------------------------------------------------


def _report(planter: FootPlanter, res: Planted, measured: dict[str, Any], seconds: float, fps: float,
            clock: np.ndarray) -> dict[str, Any]:
    """The report's numbers (``baked_gap`` (F, 2) still in it, for the .npz)."""
    terrain, anim = planter.terrain, planter.animation
    assert anim is not None and terrain.heights is not None and terrain.extent is not None  # a clip on a grid
    report: dict[str, Any] = {
        "animation": anim.name, "seconds": float(seconds), "fps": float(fps), "frames": int(clock.size),
        "terrain": {"amplitude_m": AMPLITUDE, "wavelength_m": list(WAVELENGTH), "extent": list(terrain.extent),
                    "shape": list(terrain.heights.shape)},
        "walk_speed_m_s": float(np.linalg.norm(planter.velocity)), "foot_height_m": planter.foot_heights.tolist(),
        "gap_cm": {"adapted": measured.pop("adapted_cm"), "baked": measured.pop("baked_cm"),
                   "clip_on_flat": measured.pop("clip_on_flat_cm")},
        "pelvis_offset_m": [float(res.pelvis_offset.min()), float(res.pelvis_offset.max())],
        "ik_time_per_frame_us": ik_time_us(planter, clock),
    }
    report.update(measured)
    return report


def run_terrain_demo(out_dir: Path | str = "demo-out", animation: str = "walk", fps: float = 30.0,
                     seconds: float = 3.0, force: bool = False, video: bool = True,
                     size: tuple[int, int] = (640, 288), step: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Walk the demo character across the hills, adapted and baked; measure; write the files.

    Returns the report (also ``terrain_report.json``): ``gap_cm`` per method and foot (the largest
    sole-ground distance over the stance frames), ``knee_max_deg``, ``pelvis_offset_m``,
    ``ik_time_per_frame_us``, ``files``, ``video``.  ``size``: pixels of each of the two video panels.
    ``step(description)`` is called as each stage ends (``terrain_stages(video)`` of them: progress).
    """
    started = time.perf_counter()
    if not fps > 0 or not seconds > 0:
        raise ValueError(f"run_terrain_demo: fps and seconds must be > 0, got {fps}, {seconds}")
    out_dir = Path(out_dir)
    check_outputs(out_dir, (REPORT, NPZ) + ((VIDEO,) if video else ()), force)  # before anything is written
    step = step or (lambda _stage: None)
    planter = terrain_walk(animation=animation)
    clock = np.arange(int(round(seconds * fps))) / fps
    res = adapted(planter, clock)
    assert planter.animation is not None  # terrain_walk resolved the clip
    step(f"adapted {clock.size} frames of {planter.animation.name!r} to the hills")
    baked, clip_world = baked_world(planter, clock)
    report = _report(planter, res, gaps(planter, res, baked, clip_world), seconds, fps, clock)
    step("measured the soles of both methods")
    with Outputs(overwrite=force) as outputs:  # the files appear together, or (error, Ctrl-C) not at all
        report_tmp = outputs.reserve(out_dir / REPORT)  # reserved first: moved into place last
        with open(outputs.reserve(out_dir / NPZ), "wb") as fh:
            terrain = planter.terrain
            assert terrain.heights is not None  # a grid terrain
            np.savez(fh, times=clock, clip_times=walk_clock(planter, clock)[0], terrain_heights=terrain.heights,
                     terrain_extent=np.array(terrain.extent),
                     node_names=np.array([n.name for n in planter.scene.nodes], dtype=str),
                     adapted_node_world=res.world, baked_node_world=baked, adapted_gap=res.gap,
                     baked_gap=report.pop("baked_gap"), planted=res.planted)
        step("wrote the frames")
        path = write_video(out_dir, planter, clock, res, baked, fps, force, size) if video else None
        if video:
            step("rendered the video" if path else "no video (rendering is not available here)")
        report["video"] = None if path is None else str(path)
        report["files"] = {"report": str(out_dir / REPORT), "frames": str(out_dir / NPZ)}
        report["elapsed_s"] = time.perf_counter() - started
        report_tmp.write_text(json.dumps(report, indent=2) + "\n")
    return report


def terrain_stages(video: bool = True) -> int:
    """How many times ``run_terrain_demo`` calls ``step``."""
    return 3 + int(video)


def sample_terrain(scene: Scene, animation: Animation | str | int | None, t: float) -> tuple[Planted, list[MeshFrame], Terrain]:
    """The adapted walk of ``scene`` on the demo hills at clock time ``t`` seconds: (Planted with C = 1,
    its deformed meshes (MeshFrame list), the terrain)."""
    planter = terrain_walk(scene, animation)
    res = adapted(planter, np.array([float(t)]))
    return res, deform_meshes(scene, {i: w[0] for i, w in res.pose.weights.items()}, res.world[0]), planter.terrain
