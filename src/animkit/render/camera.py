"""Cameras framed on the bounds of a whole animation, so the figure never leaves the picture.

``animation_bounds`` evaluates a clip at evenly spaced times (CPU, once per
render) and unions the deformed vertices (or the node positions when the scene
has no meshes, e.g. BVH).  ``framed_camera`` then places a perspective camera
at an azimuth / elevation so that the box's eight corners fit the view with a
margin: the distance is solved exactly from the corners, not from a sphere.
Matrices are column-vector 4x4 float64 (``clip = projection @ view @ world``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from animkit.anim.evaluate import deform_meshes
from animkit.anim.frame import resolve_animation
from animkit.anim.pose import PosePlan
from animkit.scene.model import Animation, Mesh, Scene

VIEWS = ("front", "side", "orbit")
VIEW_AZIMUTH = {"front": 0.0, "side": 90.0, "orbit": 35.0}


@dataclass
class Camera:
    """A perspective camera.  eye, target, up : (3,) world units; fov_y in degrees."""

    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    fov_y: float = 35.0
    near: float = 0.01
    far: float = 100.0

    def view(self) -> np.ndarray:
        """(4, 4) world -> camera (right-handed, camera looks down -Z)."""
        f = np.asarray(self.target, float) - np.asarray(self.eye, float)
        f /= np.linalg.norm(f)
        r = np.cross(f, self.up)
        r /= np.linalg.norm(r)
        u = np.cross(r, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = r, u, -f
        m[:3, 3] = -m[:3, :3] @ np.asarray(self.eye, float)
        return m

    def projection(self, aspect: float) -> np.ndarray:
        """(4, 4) OpenGL perspective projection for width / height ``aspect``."""
        t = 1.0 / np.tan(np.radians(self.fov_y) / 2.0)
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = t / aspect, t
        m[2, 2], m[2, 3] = (f + n) / (n - f), 2.0 * f * n / (n - f)
        m[3, 2] = -1.0
        return m


def drawable(mesh: Mesh) -> bool:
    """True when ``mesh`` has vertices and triangles: the renderer draws and frames only those.

    A Quake 3 surface may hold vertices but no triangles (valid in the game); it has nothing to draw.
    """
    return mesh.num_vertices > 0 and mesh.num_triangles > 0


def bounds_of_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(3,) min and max of (P, 3) points, widened to a non-degenerate box.

    No points, or points all in one place (the nodes of a model with nothing to draw),
    give a 2-unit box around them, so the camera and the floor have a size.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if p.shape[0] == 0:
        return -np.ones(3), np.ones(3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    if np.array_equal(lo, hi):
        return lo - 1.0, hi + 1.0
    pad = max(float(np.max(hi - lo)), 1e-3) * 1e-3
    return lo - pad, hi + pad


def animation_bounds(
    scene: Scene, animation: Animation | str | int | None = None, samples: int = 48,
    start: float | None = None, end: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(3,) min and max over ``samples`` evenly spaced times of the clip (or [start, end]).

    Only meshes the renderer draws count (see ``drawable``); without any, the node positions do.
    """
    anim = resolve_animation(scene, animation)
    plan = PosePlan(scene, anim)
    t0 = anim.start if anim is not None and start is None else (start or 0.0)
    t1 = anim.duration if anim is not None and end is None else (end if end is not None else t0)
    times = np.linspace(t0, t1, samples if t1 > t0 else 1)
    shown = [drawable(m) for m in scene.meshes]
    has_meshes = any(n.mesh is not None and shown[n.mesh] for n in scene.nodes)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    poses = plan.sample(times)
    worlds = plan.world(poses)
    for k in range(times.shape[0]):
        world = worlds[k]
        if has_meshes:
            pose_k = type(poses)(poses.translation[k], poses.rotation[k], poses.scale[k],
                                 {i: w[k] for i, w in poses.weights.items()})
            pts = np.concatenate([mf.positions for mf in deform_meshes(scene, pose_k, world) if shown[mf.mesh]])
        else:
            pts = world[:, :3, 3]
        a, b = bounds_of_points(pts)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    return lo, hi


def _orbit_axes(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(back, right, up): back points from the target towards the eye."""
    az, el = np.radians(azimuth), np.radians(elevation)
    back = np.array([np.sin(az) * np.cos(el), np.sin(el), np.cos(az) * np.cos(el)])
    right = np.cross([0.0, 1.0, 0.0], back)
    right /= np.linalg.norm(right)
    return back, right, np.cross(back, right)


def fit_distance(lo: np.ndarray, hi: np.ndarray, azimuth: float, elevation: float,
                 fov_y: float, aspect: float, margin: float = 1.08) -> float:
    """Smallest eye distance from the box centre at which all 8 corners are in view."""
    centre = (lo + hi) / 2.0
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(3, -1).T - centre
    back, right, up = _orbit_axes(azimuth, elevation)
    ty = np.tan(np.radians(fov_y) / 2.0) / margin
    tx = ty * aspect
    x, y, z = corners @ right, corners @ up, corners @ back
    return float(max(np.max(z + np.abs(x) / tx), np.max(z + np.abs(y) / ty), 1e-3))


def framed_camera(
    lo: np.ndarray, hi: np.ndarray, view: str = "front", aspect: float = 1.0, *,
    azimuth: float | None = None, elevation: float = 12.0, fov_y: float = 35.0, zoom: float = 1.0,
    distance: float | None = None,
) -> Camera:
    """A camera looking at the box centre from ``view`` (front = from +Z, side = from +X).

    ``azimuth`` (degrees about +Y, 0 = from +Z, 90 = from +X) overrides the view's;
    ``elevation`` (degrees above the horizon) and ``fov_y`` (vertical, degrees) as named.
    The distance from the box centre fits the box (for ``orbit`` at every azimuth, so a
    turning camera never cuts it), or ``distance`` (scene units), divided by ``zoom``.
    """
    if view not in VIEWS:
        raise ValueError(f"framed_camera: view must be one of {VIEWS}, got {view!r}")
    if not 0.0 < fov_y < 180.0:
        raise ValueError(f"framed_camera: fov_y must be between 0 and 180 degrees, got {fov_y:g}")
    if distance is not None and not distance > 0.0:
        raise ValueError(f"framed_camera: distance must be positive, got {distance:g}")
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    az = VIEW_AZIMUTH[view] if azimuth is None else float(azimuth)
    if distance is not None:
        dist = float(distance)
    elif view == "orbit":
        dist = max(fit_distance(lo, hi, a, elevation, fov_y, aspect) for a in range(0, 360, 15))
    else:
        dist = fit_distance(lo, hi, az, elevation, fov_y, aspect)
    dist /= zoom
    centre = (lo + hi) / 2.0
    back, _, _ = _orbit_axes(az, elevation)
    radius = float(np.linalg.norm(hi - lo)) / 2.0
    return Camera(centre + back * dist, centre, fov_y=fov_y,
                  near=max(dist - 4.0 * radius, dist * 1e-3), far=dist + 6.0 * radius)
