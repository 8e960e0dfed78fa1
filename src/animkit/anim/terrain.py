"""Ground under a character: a height field y = height(x, z) with normals (metres, +Y up).

``Terrain(heights, extent)``: a grid of heights (H, W) over extent (xmin, xmax, zmin, zmax);
row i lies at z = zmin + i (zmax - zmin) / (H - 1), column j at x = xmin + j (xmax - xmin) / (W - 1).
Heights are bilinear between the grid points; normals are the grid points' normals (central
differences, one-sided at the border) interpolated bilinearly and renormalised, so they turn
smoothly across cells.  Outside the extent the border continues (coordinates are clamped).

``Terrain.from_function(heights, extent=None)``: any callable heights(x, z) -> y over arrays
(a procedural ground); normals by central differences of step ``step`` metres.  With an extent
(and ``shape``), ``sample_grid`` turns it into a grid Terrain, which is what files store.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

HeightFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


class Terrain:
    """A height field; see the module docstring.  heights (H, W) float64 with H, W >= 2, or a callable."""

    def __init__(self, heights: np.ndarray | HeightFunction, extent: tuple[float, float, float, float] | None = None,
                 *, step: float = 1e-3) -> None:
        self.function: HeightFunction | None = None
        self.step = float(step)
        self.heights: np.ndarray | None = None
        self.extent: tuple[float, float, float, float] | None = None
        if callable(heights):
            self.function = heights
            if extent is not None:
                xmin, xmax, zmin, zmax = (float(e) for e in extent)
                self.extent = (xmin, xmax, zmin, zmax)
            return
        grid = np.asarray(heights, dtype=np.float64)
        if grid.ndim != 2 or grid.shape[0] < 2 or grid.shape[1] < 2:
            raise ValueError(f"Terrain: heights must be (H, W) with H, W >= 2, got {grid.shape}")
        if extent is None or len(extent) != 4:
            raise ValueError("Terrain: a height grid needs its extent (xmin, xmax, zmin, zmax)")
        xmin, xmax, zmin, zmax = (float(e) for e in extent)
        if not (xmax > xmin and zmax > zmin):
            raise ValueError(f"Terrain: extent must have xmax > xmin and zmax > zmin, got {extent}")
        if not np.all(np.isfinite(grid)):
            raise ValueError("Terrain: heights must be finite")
        self.heights = grid
        self.extent = (xmin, xmax, zmin, zmax)
        self.cell = ((xmax - xmin) / (grid.shape[1] - 1), (zmax - zmin) / (grid.shape[0] - 1))
        gz, gx = np.gradient(grid, self.cell[1], self.cell[0])
        n = np.stack([-gx, np.ones_like(grid), -gz], axis=-1)
        self.grid_normals = n / np.linalg.norm(n, axis=-1, keepdims=True)
        self._stacked = np.concatenate([grid[..., None], self.grid_normals], axis=-1)  # one gather for both

    @classmethod
    def from_function(cls, heights: HeightFunction, extent: tuple[float, float, float, float] | None = None,
                      *, step: float = 1e-3) -> Terrain:
        """A procedural Terrain: heights(x, z) -> y over arrays of any (matching) shape."""
        return cls(heights, extent, step=step)

    def sample_grid(self, shape: tuple[int, int], extent: tuple[float, float, float, float] | None = None) -> Terrain:
        """A grid Terrain of ``shape`` (H, W) points sampled from this one over ``extent`` (default its own)."""
        extent = extent if extent is not None else self.extent
        if extent is None:
            raise ValueError("Terrain.sample_grid: give the extent (xmin, xmax, zmin, zmax)")
        xmin, xmax, zmin, zmax = extent
        x, z = np.meshgrid(np.linspace(xmin, xmax, shape[1]), np.linspace(zmin, zmax, shape[0]), indexing="xy")
        return Terrain(self.height(x, z), extent)

    def _grid(self) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """The height grid and its extent (a grid Terrain has both)."""
        if self.heights is None or self.extent is None:
            raise ValueError("Terrain: this terrain is a function, not a grid")
        return self.heights, self.extent

    def _cells(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Cell indices (row, column) and fractions (fz, fx) of points, clamped to the grid."""
        heights, extent = self._grid()
        h, w = heights.shape
        u = np.clip((np.asarray(x, np.float64) - extent[0]) / self.cell[0], 0.0, w - 1.0)
        v = np.clip((np.asarray(z, np.float64) - extent[2]) / self.cell[1], 0.0, h - 1.0)
        j = np.minimum(np.floor(u).astype(np.int64), w - 2)
        i = np.minimum(np.floor(v).astype(np.int64), h - 2)
        return i, j, v - i, u - j

    def _bilinear(self, grid: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Bilinear interpolation of grid (H, W) or (H, W, K) at points x, z (...)."""
        i, j, fz, fx = self._cells(x, z)
        w = grid.shape[1]
        flat = grid.reshape(grid.shape[0] * w, -1)
        k = i * w + j
        a, b, c, d = (np.take(flat, k + o, axis=0) for o in (0, 1, w, w + 1))
        fz, fx = fz[..., None], fx[..., None]
        out: np.ndarray = (a * (1.0 - fx) + b * fx) * (1.0 - fz) + (c * (1.0 - fx) + d * fx) * fz
        return out[..., 0] if grid.ndim == 2 else out

    def height(self, x: np.ndarray | float, z: np.ndarray | float) -> np.ndarray:
        """Ground heights y (...) at points x, z (...) metres."""
        x, z = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(z, np.float64))
        if self.function is not None:
            return np.broadcast_to(np.asarray(self.function(x, z), dtype=np.float64), x.shape)
        return self._bilinear(self._grid()[0], x, z)

    def normal(self, x: np.ndarray | float, z: np.ndarray | float) -> np.ndarray:
        """Unit ground normals (..., 3) at points x, z (...); y > 0."""
        x, z = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(z, np.float64))
        if self.function is not None:
            e = self.step
            gx = (self.height(x + e, z) - self.height(x - e, z)) / (2 * e)
            gz = (self.height(x, z + e) - self.height(x, z - e)) / (2 * e)
            n = np.stack([-gx, np.ones_like(gx), -gz], axis=-1)
        else:
            n = self._bilinear(self.grid_normals, x, z)
        unit: np.ndarray = n / np.linalg.norm(n, axis=-1, keepdims=True)
        return unit

    def under(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ground points (..., 3) straight below / above ``points`` (..., 3), and the unit normals there."""
        p = np.asarray(points, dtype=np.float64)
        ground = p.copy()
        if self.function is not None:
            ground[..., 1] = self.height(p[..., 0], p[..., 2])
            return ground, self.normal(p[..., 0], p[..., 2])
        both = self._bilinear(self._stacked, p[..., 0], p[..., 2])
        ground[..., 1] = both[..., 0]
        n = both[..., 1:]
        return ground, n / np.linalg.norm(n, axis=-1, keepdims=True)
