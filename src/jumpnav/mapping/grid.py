"""Regular 2D grids on the floor: world <-> cell index conversions.

A :class:`GridSpec` covers the rectangle [x0, x0 + ncols*res] x [y0, y0 + nrows*res]. Cell
(row, col) holds the points with ``col = floor((x - x0) / res)``, ``row = floor((y - y0) / res)``
(rows along y, columns along x, like ``heights.npz`` and map_server's origin). The max edges
belong to the last row/column, so every point of the closed rectangle has a cell.

This module is the one place of that arithmetic: the maps, the voxel grid, the planners and the
navigation's maps convert through a :class:`GridSpec`. :meth:`GridSpec.to_cell_units` is the
affine map itself (continuous cell coordinates, in the dtype of its input, so the voxel grid can
bin float32 clouds with it); :meth:`~GridSpec.world_to_cell` and :meth:`~GridSpec.cell_to_world`
convert without checks (an index outside the grid says the point is outside);
:meth:`~GridSpec.cell_of` and :meth:`~GridSpec.center_of` are the checked forms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jumpnav.errors import ParameterError


@dataclass(frozen=True)
class GridSpec:
    """A 2D grid.

    Attributes:
        origin_m: (x, y) of the lower-left corner of cell (0, 0) [m].
        resolution_m: cell side [m] (> 0).
        shape: (rows along y, columns along x), each >= 1.
    """

    origin_m: tuple[float, float]
    resolution_m: float
    shape: tuple[int, int]

    def __post_init__(self):
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0):
            raise ParameterError(f"grid: resolution_m must be > 0, got {self.resolution_m!r}")
        if len(self.shape) != 2 or min(self.shape) < 1:
            raise ParameterError(f"grid: shape must be (rows >= 1, cols >= 1), got {self.shape!r}")
        if not all(math.isfinite(v) for v in self.origin_m):
            raise ParameterError(f"grid: origin_m must be finite, got {self.origin_m!r}")

    @classmethod
    def covering(cls, bounds_m, resolution_m: float) -> "GridSpec":
        """The grid with its origin at (xmin, ymin) covering the bounds (xmin, ymin, xmax, ymax)."""
        xmin, ymin, xmax, ymax = (float(v) for v in bounds_m)
        if not (xmax > xmin and ymax > ymin):
            raise ParameterError(f"grid: bounds must have xmax > xmin, ymax > ymin, got {list(bounds_m)}")
        ncols = max(1, math.ceil((xmax - xmin) / resolution_m - 1e-9))
        nrows = max(1, math.ceil((ymax - ymin) / resolution_m - 1e-9))
        return cls((xmin, ymin), float(resolution_m), (nrows, ncols))

    @property
    def rows(self) -> int:
        return int(self.shape[0])

    @property
    def cols(self) -> int:
        return int(self.shape[1])

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) covered by the grid."""
        x0, y0 = self.origin_m
        return (x0, y0, x0 + self.cols * self.resolution_m, y0 + self.rows * self.resolution_m)

    def to_cell_units(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Continuous cell coordinates (u along x, v along y) of points: cell (row, col) holds
        ``col <= u < col + 1``, ``row <= v < row + 1``. Float32 input stays float32."""
        x, y = np.asarray(x), np.asarray(y)
        dt = np.result_type(x.dtype, y.dtype, np.float32)
        inv = dt.type(1.0 / self.resolution_m)
        return (x - dt.type(self.origin_m[0])) * inv, (y - dt.type(self.origin_m[1])) * inv

    def contains(self, x, y) -> np.ndarray:
        """Whether points lie in the closed rectangle of the grid (NaN is outside)."""
        xmin, ymin, xmax, ymax = self.extent_m
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)

    def contains_cell(self, row, col) -> np.ndarray:
        """Whether cell indices lie in the grid."""
        row, col = np.asarray(row), np.asarray(col)
        return (row >= 0) & (row < self.rows) & (col >= 0) & (col < self.cols)

    def world_to_cell(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) int arrays of points, unchecked: the max edges belong to the last row and
        column; a point outside the grid gets an index outside it (clipped to -1 or rows/cols + 1;
        NaN gives -1)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        u, v = self.to_cell_units(x, y)
        # far and non-finite points are clipped to one cell outside (no integer overflow)
        col = np.floor(np.clip(np.nan_to_num(u, nan=-1.0), -1.0, self.cols + 1.0)).astype(np.int64)
        row = np.floor(np.clip(np.nan_to_num(v, nan=-1.0), -1.0, self.rows + 1.0)).astype(np.int64)
        _, _, xmax, ymax = self.extent_m
        col = np.where((col >= self.cols) & (x <= xmax), self.cols - 1, col)
        row = np.where((row >= self.rows) & (y <= ymax), self.rows - 1, row)
        return row, col

    def cell_to_world(self, row, col) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) of cell centres, unchecked (indices outside the grid extend it)."""
        res = self.resolution_m
        row, col = np.asarray(row, dtype=float), np.asarray(col, dtype=float)
        return self.origin_m[0] + (col + 0.5) * res, self.origin_m[1] + (row + 0.5) * res

    def cell_of(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of points; raises ParameterError if any point is outside the grid."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        inside = self.contains(x, y)
        if not np.all(inside):
            bad = np.flatnonzero(~np.atleast_1d(inside))[0]
            bx, by = np.atleast_1d(np.broadcast_to(x, inside.shape))[bad], np.atleast_1d(np.broadcast_to(y, inside.shape))[bad]
            raise ParameterError(f"point ({bx:g}, {by:g}) is outside the grid {list(self.extent_m)}")
        return self.world_to_cell(x, y)

    def center_of(self, row, col) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) of cell centres; raises ParameterError for indices outside the grid."""
        if not np.all(self.contains_cell(row, col)):
            raise ParameterError(f"cell index outside the grid of shape {self.shape}")
        return self.cell_to_world(row, col)

    def centers(self) -> tuple[np.ndarray, np.ndarray]:
        """(X, Y) arrays of shape ``shape`` with every cell centre."""
        xs, _ = self.cell_to_world(0, np.arange(self.cols))
        _, ys = self.cell_to_world(np.arange(self.rows), 0)
        return np.meshgrid(xs, ys)

    def padded(self, cells: int) -> "GridSpec":
        """The grid grown by ``cells`` cells on every side: this grid's cell (r, c) is its
        (r + cells, c + cells)."""
        if cells < 0:
            raise ParameterError(f"grid: padding must be >= 0 cells, got {cells!r}")
        res = self.resolution_m
        return GridSpec((self.origin_m[0] - cells * res, self.origin_m[1] - cells * res), res,
                        (self.rows + 2 * cells, self.cols + 2 * cells))

    def coarsened(self, factor: int) -> "GridSpec":
        """The grid of factor x factor blocks (same origin; a partial last block counts)."""
        if factor < 1:
            raise ParameterError(f"grid: coarsening factor must be >= 1, got {factor!r}")
        return GridSpec(self.origin_m, self.resolution_m * factor,
                        (math.ceil(self.rows / factor), math.ceil(self.cols / factor)))
