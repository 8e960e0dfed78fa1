"""A soft contact shadow on the floor under the model: cheap, no light maps.

Each frame the meshes are drawn once more, seen from straight above by an
orthographic camera, into a small one-channel mask (``RESOLUTION`` pixels square
over the floor under the clip's bounds).  Each fragment writes how close it is to
the floor (1 on the floor, falling to 0 at ``CONTACT_HEIGHT`` of the model's height,
with a faint tail up to ``AMBIENT_HEIGHT``) and the mask keeps the maximum, so a foot
on the floor marks a dark spot and a body above it a faint one.  The mask is
blurred on the CPU (a separable Gaussian: one shifted add per tap and axis, not a
matrix product, whose BLAS threads fight the software rasteriser's) and the floor
shader darkens by it (``STRENGTH`` at most).  The floor drawn or not, the shadow
lies on its plane (``y`` = the bottom of the bounds).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

RESOLUTION = 128
STRENGTH = 0.6
CONTACT_HEIGHT = 0.15  # of the model's height: where the dark contact term has faded
AMBIENT_HEIGHT = 0.6  # where the faint broad term has faded
BLUR = 0.05  # Gaussian sigma, as a fraction of the model's height


def shadow_box(lo: np.ndarray, hi: np.ndarray) -> tuple[float, float, float, float, float]:
    """(x0, z0, size, floor_y, height): the floor square the mask covers, its height, the model's height.

    The square is centred under the bounds, 1.5 times their widest floor extent
    (at least half the model's height), so the blur never reaches its edge.
    """
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    height = max(float(hi[1] - lo[1]), 1e-6)
    size = 1.5 * max(float(hi[0] - lo[0]), float(hi[2] - lo[2]), 0.5 * height)
    cx, cz = (lo[0] + hi[0]) / 2.0, (lo[2] + hi[2]) / 2.0
    return cx - size / 2.0, cz - size / 2.0, size, float(lo[1]), height


def top_view(box: tuple[float, float, float, float, float]) -> np.ndarray:
    """(4, 4) orthographic projection of world x -> mask u, world z -> mask v (depth 0, no clipping in y)."""
    x0, z0, size = box[:3]
    m = np.zeros((4, 4))
    m[0, 0], m[0, 3] = 2.0 / size, -1.0 - 2.0 * x0 / size
    m[1, 2], m[1, 3] = 2.0 / size, -1.0 - 2.0 * z0 / size
    m[3, 3] = 1.0
    return m


def gaussian_taps(sigma: float) -> np.ndarray:
    """(2r + 1,) normalised Gaussian weights, r = ceil(3 sigma) pixels (sigma at least half a pixel)."""
    sigma = max(sigma, 0.5)
    offsets = np.arange(-int(np.ceil(3.0 * sigma)), int(np.ceil(3.0 * sigma)) + 1)
    taps = np.exp(-0.5 * (offsets / sigma) ** 2)
    weights: np.ndarray = taps / taps.sum()
    return weights


def blur(mask: np.ndarray, taps: np.ndarray) -> np.ndarray:
    """(n, n) ``mask`` convolved with ``taps`` along both axes, zero past the edges (the same size back)."""
    r, n = taps.size // 2, mask.shape[0]
    out = mask
    for axis in (0, 1):
        padded = np.pad(out, [(r, r) if a == axis else (0, 0) for a in (0, 1)])
        acc = np.zeros_like(mask)
        for k, w in enumerate(taps):  # one shifted add per tap (2r + 1 of them), not per pixel
            acc += w * (padded[k:k + n] if axis == 0 else padded[:, k:k + n])
        out = acc
    return out


class ContactShadow:
    """The mask framebuffer and the blurred mask texture of one renderer (``ctx``: its moderngl context)."""

    def __init__(self, ctx: Any, resolution: int = RESOLUTION) -> None:
        self.ctx, self.resolution = ctx, resolution
        self.mask = ctx.texture((resolution, resolution), 1)
        self.fbo = ctx.framebuffer([self.mask])
        self.soft = ctx.texture((resolution, resolution), 1, dtype="f4")
        self.soft.repeat_x = self.soft.repeat_y = False
        self.box: tuple[float, float, float, float, float] | None = None
        self._taps = gaussian_taps(1.0)

    def update(self, bounds: tuple[np.ndarray, np.ndarray], draw: Callable[[np.ndarray], None]) -> None:
        """Redraw the mask: ``draw(view_proj)`` draws the meshes (the mesh shader in its shadow mode)."""
        c, n = self.ctx, self.resolution
        box = shadow_box(*bounds)
        if box != self.box:
            self.box, self._taps = box, gaussian_taps(BLUR * box[4] / box[2] * n)
        previous = c.fbo
        self.fbo.use()
        c.viewport = (0, 0, n, n)
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)
        c.disable(c.DEPTH_TEST)
        c.enable(c.BLEND)
        c.blend_equation = c.MAX
        try:
            draw(top_view(box))
        finally:
            c.blend_equation = c.FUNC_ADD
            c.disable(c.BLEND)
            c.enable(c.DEPTH_TEST)
            if previous is not None:
                previous.use()
        raw = np.frombuffer(self.fbo.read(components=1, alignment=1), np.uint8).reshape(n, n).astype(np.float32) / 255
        soft = blur(raw, self._taps)
        soft[[0, -1], :] = soft[:, [0, -1]] = 0.0  # clamped sampling past the square reads 0
        self.soft.write(soft.astype(np.float32).tobytes())

    def release(self) -> None:
        for obj in (self.fbo, self.mask, self.soft):
            obj.release()
