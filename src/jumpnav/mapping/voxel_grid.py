"""A voxel grid at 0.1 m, updated incrementally with point clouds in the map frame.

Each voxel keeps the number of points that fell into it and the lowest and highest z among
them (so heights are not quantized to the voxel size). Points within ``floor_tol_m`` of
z = 0 are floor returns: they mark their column as observed free floor and do not enter the
voxels. Everything is vectorized numpy (``np.bincount``, ``np.minimum.at``/``np.maximum.at``).

Bad data never changes the grid: non-finite points, points outside the grid and points
below the floor are counted and dropped (:class:`UpdateStats` says how many); a cloud whose
pose is not finite is rejected whole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.mapping.grid import GridSpec


@dataclass(frozen=True)
class VoxelGridParams:
    """Voxel grid settings.

    Attributes:
        resolution_m: voxel side [m] (the paper: 0.1 m).
        z_top_m: top of the grid [m]; points above it are dropped.
        floor_tol_m: |z| below this is floor [m] (must stay below the jumpable height).
        min_hits: points a voxel needs before it counts as occupied (noise rejection).
        min_floor_hits: floor returns a column needs before it counts as observed floor.
        floor_max_range_m: floor returns farther than this from the sensor are not used as
            floor evidence (range noise grows with d^2 and would push far floor returns past
            the foot of an obstacle); only applied when the sensor position is known.
    """

    resolution_m: float = 0.1
    z_top_m: float = 2.0
    floor_tol_m: float = 0.05
    min_hits: int = 2
    min_floor_hits: int = 2
    floor_max_range_m: float = 3.0

    def __post_init__(self):
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0):
            raise ParameterError(f"voxel grid: resolution_m must be > 0, got {self.resolution_m!r}")
        if not (math.isfinite(self.z_top_m) and self.z_top_m > self.resolution_m):
            raise ParameterError(f"voxel grid: z_top_m must exceed the resolution, got {self.z_top_m!r}")
        if not (0 <= self.floor_tol_m < self.resolution_m):
            raise ParameterError(f"voxel grid: floor_tol_m must be in [0, resolution_m), got {self.floor_tol_m!r}")
        if not (isinstance(self.min_hits, (int, np.integer)) and self.min_hits >= 1):
            raise ParameterError(f"voxel grid: min_hits must be an integer >= 1, got {self.min_hits!r}")
        if not (self.floor_max_range_m > 0):
            raise ParameterError(f"voxel grid: floor_max_range_m must be > 0, got {self.floor_max_range_m!r}")
        if not (isinstance(self.min_floor_hits, (int, np.integer)) and self.min_floor_hits >= 1):
            raise ParameterError(f"voxel grid: min_floor_hits must be an integer >= 1, got {self.min_floor_hits!r}")


@dataclass(frozen=True)
class UpdateStats:
    """What one update did.

    Attributes:
        n_points: points offered; n_floor, n_obstacle: accepted as floor / obstacle returns;
        n_nonfinite: NaN/inf points dropped; n_outside: points outside the grid dropped;
        rejected: why the whole cloud was rejected ("" when it was not).
    """

    n_points: int
    n_floor: int = 0
    n_obstacle: int = 0
    n_nonfinite: int = 0
    n_outside: int = 0
    rejected: str = ""

    @property
    def n_accepted(self) -> int:
        return self.n_floor + self.n_obstacle

    def message(self) -> str:
        """A one-line explanation of anything dropped or rejected ("" when all was used)."""
        if self.rejected:
            return f"cloud rejected, map unchanged: {self.rejected}"
        parts = []
        if self.n_nonfinite:
            parts.append(f"{self.n_nonfinite} NaN/inf points dropped")
        if self.n_outside:
            parts.append(f"{self.n_outside} points outside the map dropped")
        return "; ".join(parts)

    def __add__(self, other: "UpdateStats") -> "UpdateStats":
        return UpdateStats(self.n_points + other.n_points, self.n_floor + other.n_floor,
                           self.n_obstacle + other.n_obstacle, self.n_nonfinite + other.n_nonfinite,
                           self.n_outside + other.n_outside, self.rejected or other.rejected)


class VoxelGrid:
    """The voxel grid over a 2D floor grid (same cells as the 0.1 m occupancy map).

    Arrays (voxel index order z, row(y), col(x)): ``hits`` (uint32), ``zmin``/``zmax``
    (float32, +inf/-inf where empty); ``floor_hits`` (rows, cols) uint32.
    """

    _ARRAYS = ("hits", "zmin", "zmax", "floor_hits")

    def __init__(self, grid: GridSpec, params: VoxelGridParams = VoxelGridParams()):
        if abs(grid.resolution_m - params.resolution_m) > 1e-12:
            raise ParameterError(f"voxel grid: floor grid resolution {grid.resolution_m} differs from "
                                 f"voxel resolution {params.resolution_m}")
        self.grid = grid
        self.params = params
        self.nz = int(math.ceil(params.z_top_m / params.resolution_m - 1e-9))
        self.shape = (self.nz, grid.rows, grid.cols)
        n = self.nz * grid.rows * grid.cols
        self.hits = np.zeros(n, dtype=np.uint32)
        self.zmin = np.full(n, np.inf, dtype=np.float32)
        self.zmax = np.full(n, -np.inf, dtype=np.float32)
        self.floor_hits = np.zeros(grid.rows * grid.cols, dtype=np.uint32)

    @classmethod
    def covering(cls, bounds_m, params: VoxelGridParams = VoxelGridParams()) -> "VoxelGrid":
        return cls(GridSpec.covering(bounds_m, params.resolution_m), params)

    def copy(self) -> "VoxelGrid":
        out = VoxelGrid(self.grid, self.params)
        for k in self._ARRAYS:
            getattr(out, k)[:] = getattr(self, k)
        return out

    def state_equal(self, other: "VoxelGrid") -> bool:
        """Whether two grids hold exactly the same data."""
        return all(np.array_equal(getattr(self, k), getattr(other, k)) for k in self._ARRAYS)

    def integrate(self, points_m: np.ndarray, world_from_sensor: np.ndarray | None = None,
                  sensor_origin_m=None) -> UpdateStats:
        """Add a cloud. ``points_m`` is (N, 3) in the sensor frame when ``world_from_sensor``
        (4x4) is given, else in the map frame (then ``sensor_origin_m``, the sensor's position
        in the map, enables the floor range limit). Returns what was used and dropped."""
        pts = np.asarray(points_m)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ParameterError(f"a point cloud must have shape (N, 3), got {pts.shape}")
        n = pts.shape[0]
        if n == 0:
            return UpdateStats(0, rejected="empty cloud")
        if world_from_sensor is not None:
            T = np.asarray(world_from_sensor, dtype=float)
            if T.shape != (4, 4):
                raise ParameterError(f"world_from_sensor must be a 4x4 matrix, got shape {T.shape}")
            if not np.all(np.isfinite(T)):
                return UpdateStats(n, rejected="the sensor pose is not finite (NaN/inf)")
        else:
            T = None
            if sensor_origin_m is not None:
                sensor_origin_m = np.asarray(sensor_origin_m, dtype=float)
                if sensor_origin_m.shape != (3,):
                    raise ParameterError(f"sensor_origin_m must be (x, y, z), got shape {sensor_origin_m.shape}")
                if not np.all(np.isfinite(sensor_origin_m)):
                    return UpdateStats(n, rejected="the sensor position is not finite (NaN/inf)")
        if pts.dtype != np.float32 and pts.dtype != np.float64:
            pts = pts.astype(np.float64)
        dt = pts.dtype
        p = self.params
        res_inv = dt.type(1.0 / p.resolution_m)
        x0, y0 = self.grid.origin_m
        if T is not None:
            R, t = T[:3, :3].astype(dt), T[:3, 3]
            # fold the origin shift and the scale into the transform: cell coordinates directly
            cx = pts @ (R[0] * res_inv) + dt.type((t[0] - x0) * res_inv)
            cy = pts @ (R[1] * res_inv) + dt.type((t[1] - y0) * res_inv)
            z = pts @ R[2] + dt.type(t[2])
        else:
            cx = (pts[:, 0] - dt.type(x0)) * res_inv
            cy = (pts[:, 1] - dt.type(y0)) * res_inv
            z = np.ascontiguousarray(pts[:, 2])
        ncols, nrows = self.grid.cols, self.grid.rows
        with np.errstate(invalid="ignore", over="ignore"):
            return self._bin(pts, cx, cy, z, n, ncols, nrows, dt, T is not None, sensor_origin_m)

    def _bin(self, pts, cx, cy, z, n, ncols, nrows, dt, in_sensor_frame, origin) -> UpdateStats:
        p = self.params
        # closed max edges belong to the last cell (as GridSpec.cell_of)
        inxy = (cx >= 0) & (cx <= ncols) & (cy >= 0) & (cy <= nrows)
        ix = np.minimum(cx.astype(np.int32), ncols - 1)
        iy = np.minimum(cy.astype(np.int32), nrows - 1)
        tol = dt.type(p.floor_tol_m)
        floor = inxy & (z >= -tol) & (z <= tol)
        obst = inxy & (z > tol) & (z < dt.type(self.nz * p.resolution_m))
        n_floor = int(np.count_nonzero(floor))
        n_obst = int(np.count_nonzero(obst))
        if n_floor:
            fi = np.flatnonzero(floor)
            if in_sensor_frame or origin is not None:
                fp = pts[fi] if in_sensor_frame else pts[fi] - origin.astype(dt)
                near = np.einsum("ij,ij->i", fp, fp) <= dt.type(p.floor_max_range_m**2)
                fi = fi[near]
            cell = iy[fi] * ncols + ix[fi]
            self.floor_hits += np.bincount(cell, minlength=self.floor_hits.size).astype(np.uint32)
        if n_obst:
            zo = z[obst]
            iz = (zo * dt.type(1.0 / p.resolution_m)).astype(np.int32)
            np.minimum(iz, self.nz - 1, out=iz)
            lin = (iz * nrows + iy[obst]) * ncols + ix[obst]
            self.hits += np.bincount(lin, minlength=self.hits.size).astype(np.uint32)
            zo32 = zo.astype(np.float32, copy=False)
            np.minimum.at(self.zmin, lin, zo32)
            np.maximum.at(self.zmax, lin, zo32)
        n_bad = n - n_floor - n_obst
        n_nonfinite = 0
        if n_bad:
            rest = ~(floor | obst)
            n_nonfinite = int(np.count_nonzero(~np.isfinite(pts[rest]).all(axis=1)))
        return UpdateStats(n, n_floor, n_obst, n_nonfinite, n_bad - n_nonfinite)

    # ---- views ----------------------------------------------------------------------

    def occupied(self) -> np.ndarray:
        """(nz, rows, cols) bool: voxels with at least ``min_hits`` obstacle points."""
        return (self.hits >= self.params.min_hits).reshape(self.shape)

    def observed_floor(self) -> np.ndarray:
        """(rows, cols) bool: columns with at least ``min_floor_hits`` floor returns."""
        return (self.floor_hits >= self.params.min_floor_hits).reshape(self.grid.shape)

    def occupied_points(self) -> np.ndarray:
        """(M, 3) centres of the occupied voxels [m] (for figures)."""
        iz, iy, ix = np.nonzero(self.occupied())
        res = self.params.resolution_m
        return np.stack([self.grid.origin_m[0] + (ix + 0.5) * res, self.grid.origin_m[1] + (iy + 0.5) * res,
                         (iz + 0.5) * res], axis=1)
