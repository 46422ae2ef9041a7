"""A voxel grid at 0.1 m, updated incrementally with point clouds in the map frame.

Each voxel keeps a histogram of the z of the points that fell into it, in ``z_quantum_m``
(1 cm) bins, from which its hit count and the lowest and highest z among its points follow
(so heights are not quantized to the 0.1 m voxel, only to 1 cm, rounded outwards: zmin down,
zmax up). Points within ``floor_tol_m`` of z = 0 are floor returns: they mark their column as
observed floor and do not enter the voxels. Everything is whole-array numpy: one
``np.bincount`` per update (``np.add.at`` for small clouds), points that belong to no voxel
sent to a dump slot instead of being gathered out (boolean gathers cost more than arithmetic).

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
        z_quantum_m: bin size of the per-voxel z histogram [m]; must divide resolution_m.
        max_range_m: returns farther than this (horizontally) from the sensor are not used at
            all, floor returns included: at 4 m the D435's range noise (~6 cm) scatters returns
            into the cells in front of an obstacle; only applied when the sensor position is
            known.
        floor_max_range_m: floor returns farther than this from the sensor are not used as
            floor evidence (range noise grows with d^2 and would push far floor returns past
            the foot of an obstacle); only applied when the sensor position is known.
    """

    resolution_m: float = 0.1
    z_top_m: float = 2.0
    floor_tol_m: float = 0.05
    min_hits: int = 3
    min_floor_hits: int = 3
    z_quantum_m: float = 0.01
    max_range_m: float = 3.5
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
        if not (0 < self.z_quantum_m <= self.resolution_m
                and abs(self.resolution_m / self.z_quantum_m - round(self.resolution_m / self.z_quantum_m)) < 1e-6):
            raise ParameterError(f"voxel grid: z_quantum_m must divide resolution_m, got {self.z_quantum_m!r}")
        if not (self.max_range_m > 0):
            raise ParameterError(f"voxel grid: max_range_m must be > 0, got {self.max_range_m!r}")
        if not (self.floor_max_range_m > 0):
            raise ParameterError(f"voxel grid: floor_max_range_m must be > 0, got {self.floor_max_range_m!r}")
        if not (isinstance(self.min_floor_hits, (int, np.integer)) and self.min_floor_hits >= 1):
            raise ParameterError(f"voxel grid: min_floor_hits must be an integer >= 1, got {self.min_floor_hits!r}")


@dataclass(frozen=True)
class UpdateStats:
    """What one update did.

    Attributes:
        n_points: points offered; n_floor, n_obstacle: accepted as floor / obstacle returns;
        n_nonfinite: NaN/inf points dropped; n_outside: points outside the grid (its x-y
        rectangle, below the floor or above ``z_top_m``) dropped;
        n_beyond_range: returns beyond ``max_range_m`` from the sensor;
        n_floor_beyond_range: floor returns within ``max_range_m`` but beyond
        ``floor_max_range_m`` (both limits apply only when the sensor position is known);
        rejected: why the whole cloud was rejected ("" when it was not).
    """

    n_points: int
    n_floor: int = 0
    n_obstacle: int = 0
    n_nonfinite: int = 0
    n_outside: int = 0
    rejected: str = ""
    n_beyond_range: int = 0
    n_floor_beyond_range: int = 0

    @property
    def n_accepted(self) -> int:
        return self.n_floor + self.n_obstacle

    @property
    def n_far(self) -> int:
        """Returns dropped by either range limit."""
        return self.n_beyond_range + self.n_floor_beyond_range

    def message(self) -> str:
        """A one-line explanation of bad data dropped or rejected ("" when there was none).

        Range-limit drops are not bad data and appear in every cloud of a real sensor; they are
        counted (see :meth:`drop_report`) rather than logged per cloud."""
        if self.rejected:
            return f"cloud rejected, map unchanged: {self.rejected}"
        parts = []
        if self.n_nonfinite:
            parts.append(f"{self.n_nonfinite} NaN/inf points dropped")
        if self.n_outside:
            parts.append(f"{self.n_outside} points outside the map dropped")
        return "; ".join(parts)

    def drops(self) -> dict[str, int]:
        """Points not used, by the reason: each range limit, outside the map, NaN/inf."""
        return {"beyond_max_range": self.n_beyond_range, "floor_beyond_floor_range": self.n_floor_beyond_range,
                "outside_map": self.n_outside, "nonfinite": self.n_nonfinite}

    def __add__(self, other: "UpdateStats") -> "UpdateStats":
        return UpdateStats(self.n_points + other.n_points, self.n_floor + other.n_floor,
                           self.n_obstacle + other.n_obstacle, self.n_nonfinite + other.n_nonfinite,
                           self.n_outside + other.n_outside, self.rejected or other.rejected,
                           self.n_beyond_range + other.n_beyond_range,
                           self.n_floor_beyond_range + other.n_floor_beyond_range)


CHUNK_POINTS = 1 << 18
"""Clouds larger than this are binned in chunks of this many points."""


class VoxelGrid:
    """The voxel grid over a 2D floor grid (same cells as the 0.1 m occupancy map).

    State: ``zhist`` (z bins of ``z_quantum_m``, rows, cols) flattened, uint32; ``floor_hits``
    (rows * cols) uint32. Views (voxel index order z, row(y), col(x), flattened): ``hits``
    (uint32), ``zmin``/``zmax`` (float32 [m], +inf/-inf where empty).
    """

    _ARRAYS = ("zhist", "floor_hits")

    def __init__(self, grid: GridSpec, params: VoxelGridParams = VoxelGridParams()):
        if abs(grid.resolution_m - params.resolution_m) > 1e-12:
            raise ParameterError(f"voxel grid: floor grid resolution {grid.resolution_m} differs from "
                                 f"voxel resolution {params.resolution_m}")
        self.grid = grid
        self.params = params
        self.nz = int(math.ceil(params.z_top_m / params.resolution_m - 1e-9))
        self.shape = (self.nz, grid.rows, grid.cols)
        self.n_sub = int(round(params.resolution_m / params.z_quantum_m))
        self.nzq = self.nz * self.n_sub
        nb = self.nzq * grid.rows * grid.cols
        # one extra dump slot at the end for points that belong to no voxel
        self._zhist = np.zeros(nb + 1, dtype=np.uint32)
        self.zhist = self._zhist[:nb]
        self._floor = np.zeros(grid.rows * grid.cols + 1, dtype=np.uint32)
        self.floor_hits = self._floor[:-1]
        self._views = None
        self._ones = np.ones(0, dtype=np.uint32)

    @classmethod
    def covering(cls, bounds_m, params: VoxelGridParams = VoxelGridParams()) -> "VoxelGrid":
        return cls(GridSpec.covering(bounds_m, params.resolution_m), params)

    def copy(self) -> "VoxelGrid":
        out = VoxelGrid(self.grid, self.params)
        for k in self._ARRAYS:
            getattr(out, k)[:] = getattr(self, k)
        out._views = None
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
        self._origin_cells = self._cells_of(T[:3, 3]) if T is not None else None
        if pts.dtype != np.float32 and pts.dtype != np.float64:
            pts = pts.astype(np.float64)
        if n <= CHUNK_POINTS:
            return self._integrate_chunk(pts, T, sensor_origin_m)
        # big clouds in chunks, so that the temporaries stay in the cache
        total = UpdateStats(0)
        for i in range(0, n, CHUNK_POINTS):
            total = total + self._integrate_chunk(pts[i:i + CHUNK_POINTS], T, sensor_origin_m)
        return total

    def _integrate_chunk(self, pts, T, sensor_origin_m) -> UpdateStats:
        n = pts.shape[0]
        dt = pts.dtype
        p = self.params
        if T is not None:
            R, t = T[:3, :3].astype(dt), T[:3, 3]
            # fold GridSpec.to_cell_units (a shift and a scale) into the transform: cell
            # coordinates directly
            res_inv = dt.type(1.0 / p.resolution_m)
            u0, v0 = self.grid.to_cell_units(float(t[0]), float(t[1]))
            cx = pts @ (R[0] * res_inv) + dt.type(u0)
            cy = pts @ (R[1] * res_inv) + dt.type(v0)
            z = pts @ R[2] + dt.type(t[2])
        else:
            cx, cy = self.grid.to_cell_units(pts[:, 0], pts[:, 1])
            z = np.ascontiguousarray(pts[:, 2])
        ncols, nrows = self.grid.cols, self.grid.rows
        with np.errstate(invalid="ignore", over="ignore"):
            return self._bin(pts, cx, cy, z, n, ncols, nrows, dt, T is not None, sensor_origin_m)

    def _add(self, target: np.ndarray, index: np.ndarray) -> None:
        """target[index] += 1 for every entry (repeats counted). ``np.add.at`` with intp
        indices and a uint32 value array takes numpy's fast path (~200 M/s); a bincount would
        allocate the whole target on every call."""
        if self._ones.size < index.size:
            self._ones = np.ones(index.size, dtype=np.uint32)
        np.add.at(target, index, self._ones[: index.size])

    def _cells_of(self, xyz) -> tuple[float, float, float]:
        """(u, v) cell coordinates of a point and its z [m]."""
        u, v = self.grid.to_cell_units(float(xyz[0]), float(xyz[1]))
        return float(u), float(v), float(xyz[2])

    def _bin(self, pts, cx, cy, z, n, ncols, nrows, dt, in_sensor_frame, origin) -> UpdateStats:
        # Every array op below runs over the whole cloud (no boolean gathers, which cost far more
        # than arithmetic): points that do not belong to a voxel go to a dump slot at the end.
        p = self.params
        # closed max edges belong to the last cell (as GridSpec.world_to_cell), here in cell units
        inxy = cx >= 0
        inxy &= cx <= ncols
        inxy &= cy >= 0
        inxy &= cy <= nrows
        ix = cx.astype(np.intp)
        np.minimum(ix, ncols - 1, out=ix)
        iy = cy.astype(np.intp)
        np.minimum(iy, nrows - 1, out=iy)
        cell = iy
        cell *= ncols
        cell += ix
        tol = dt.type(p.floor_tol_m)
        floor = np.abs(z) <= tol
        obst = z > tol
        obst &= z < dt.type(self.nz * p.resolution_m)
        n_range = n_floor_range = 0
        if in_sensor_frame or origin is not None:
            # The range limits come before the map's extent: a far return outside the map counts
            # as dropped by the range limit, so "outside the map" is what a larger map would keep.
            # Ranges from the horizontal distance (cheap in cell units; exact for floor returns).
            ox, oy, oz = self._origin_cells if in_sensor_frame else self._cells_of(origin)
            dx, dy = cx - dt.type(ox), cy - dt.type(oy)
            d2 = dx * dx
            d2 += dy * dy
            res2 = p.resolution_m**2
            near = d2 <= dt.type(p.max_range_m**2 / res2)
            n_cand = int(np.count_nonzero(floor | obst))
            floor &= near
            obst &= near
            n_floor_near = int(np.count_nonzero(floor))
            n_range = n_cand - n_floor_near - int(np.count_nonzero(obst))
            floor &= d2 <= dt.type(max(p.floor_max_range_m**2 - oz**2, 0.0) / res2)
            n_floor_range = n_floor_near - int(np.count_nonzero(floor))
        floor &= inxy
        obst &= inxy
        n_floor = int(np.count_nonzero(floor))
        n_obst = int(np.count_nonzero(obst))
        if n_floor:
            fcell = np.where(floor, cell, self.floor_hits.size)
            self._add(self._floor, fcell)
        if n_obst:
            izq = (z * dt.type(1.0 / p.z_quantum_m)).astype(np.intp)
            np.clip(izq, 0, self.nzq - 1, out=izq)
            izq *= nrows * ncols
            izq += cell
            self._add(self._zhist, np.where(obst, izq, self.zhist.size))
            self._views = None
        n_bad = n - n_floor - n_obst - n_range - n_floor_range
        n_nonfinite = 0
        if n_bad and not np.isfinite(pts.sum(dtype=np.float64)):  # one cheap pass decides it mostly
            n_nonfinite = n - int(np.count_nonzero(np.isfinite(cx) & np.isfinite(cy) & np.isfinite(z)))
        return UpdateStats(n, n_floor, n_obst, n_nonfinite, n_bad - n_nonfinite, n_beyond_range=n_range,
                           n_floor_beyond_range=n_floor_range)

    # ---- views ----------------------------------------------------------------------

    def _compute_views(self):
        if self._views is None:
            rc = self.grid.rows * self.grid.cols
            h = self.zhist.reshape(self.nz, self.n_sub, rc)
            hits = h.sum(axis=1, dtype=np.uint32).reshape(-1)
            nonempty = h > 0
            first = np.argmax(nonempty, axis=1)
            last = self.n_sub - 1 - np.argmax(nonempty[:, ::-1, :], axis=1)
            base = (np.arange(self.nz) * self.n_sub)[:, None]
            q = np.float32(self.params.z_quantum_m)
            zmin = ((base + first) * q).astype(np.float32).reshape(-1)
            zmax = ((base + last + 1) * q).astype(np.float32).reshape(-1)
            empty = hits == 0
            zmin[empty], zmax[empty] = np.inf, -np.inf
            self._views = (hits, zmin, zmax)
        return self._views

    @property
    def hits(self) -> np.ndarray:
        """(nz * rows * cols) points per voxel."""
        return self._compute_views()[0]

    @property
    def zmin(self) -> np.ndarray:
        """(nz * rows * cols) lowest point z per voxel, rounded down to z_quantum_m [m]."""
        return self._compute_views()[1]

    @property
    def zmax(self) -> np.ndarray:
        """(nz * rows * cols) highest point z per voxel, rounded up to z_quantum_m [m]."""
        return self._compute_views()[2]

    def occupied(self) -> np.ndarray:
        """(nz, rows, cols) bool: voxels with at least ``min_hits`` obstacle points."""
        return (self.hits >= self.params.min_hits).reshape(self.shape)

    def observed_floor(self) -> np.ndarray:
        """(rows, cols) bool: columns with at least ``min_floor_hits`` floor returns."""
        return (self.floor_hits >= self.params.min_floor_hits).reshape(self.grid.shape)

    def occupied_points(self) -> np.ndarray:
        """(M, 3) centres of the occupied voxels [m] (for figures)."""
        iz, iy, ix = np.nonzero(self.occupied())
        x, y = self.grid.cell_to_world(iy, ix)
        return np.stack([x, y, (iz + 0.5) * self.params.resolution_m], axis=1)
