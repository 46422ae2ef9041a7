"""From the voxel grid to the maps the planners use (paper Sec. V-A, plus overhead clearance).

Per floor cell (0.1 m) the occupied voxels of its column are read from the floor up. The
obstacle stack grows while the next occupied voxel starts less than ``min_room_m`` above the
stack's top; the first gap of at least ``min_room_m`` ends it. Then:

* ``height`` (z_obs): the top of the stack [m] (0 for bare floor);
* ``clearance``: the underside of the first surface above that gap [m] (``inf`` if there is
  none up to the top of the grid), e.g. a window's upper bar over its lower bar;
* occupancy: OCCUPIED where the height exceeds ``jumpable_height_m``, FREE otherwise, UNKNOWN
  where the column was not observed well enough. So a surface high above the floor with room
  under it is not an obstacle.

Evidence rules (against range noise and pose drift, which scatter a few returns past the foot
of a face): a column's floor counts as seen with ``min_floor_hits`` floor returns that are at
least as many as its stray obstacle returns (those in voxels below ``min_hits``); over an
unseen floor a low obstacle needs ``min_low_obstacle_hits`` returns, and a gap above an
obstacle is trusted as room only with ``min_stack_hits`` returns under it (otherwise the
column is UNKNOWN rather than guessed).

The 2.5D map (0.2 m tiles) takes, per tile, the maximum height and the minimum clearance of
its observed cells (NaN where none was observed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.mapping.grid import GridSpec
from jumpnav.mapping.voxel_grid import VoxelGrid


class Cell(IntEnum):
    """Occupancy values of the 2D map."""

    UNKNOWN = -1
    FREE = 0
    OCCUPIED = 1


@dataclass(frozen=True)
class TerrainParams:
    """How obstacles are classified.

    Attributes:
        jumpable_height_m: the highest obstacle the robot can jump over [m] (the paper's robot:
            0.13 m); taller stacks are OCCUPIED. The navigation passes its own value.
        min_room_m: a gap at least this high above an obstacle separates it from a surface
            over it (room for the robot to pass under or jump through) [m].
        tile_factor: 2.5D tiles are tile_factor x tile_factor cells (0.2 m for 0.1 m cells).
        min_low_obstacle_hits: a column whose floor was not seen and whose obstacle is low
            (jumpable) needs this many obstacle returns to be FREE; with fewer it stays UNKNOWN
            (a few stray returns at the foot of a box face are not a low obstacle).
        min_stack_hits: over an unseen floor, an obstacle needs this many returns before a gap
            above it is trusted as room (else the surface above is part of the obstacle).
    """

    jumpable_height_m: float = 0.15
    min_room_m: float = 0.30
    tile_factor: int = 2
    min_low_obstacle_hits: int = 10
    min_stack_hits: int = 5

    def __post_init__(self):
        if not (math.isfinite(self.jumpable_height_m) and self.jumpable_height_m >= 0):
            raise ParameterError(f"terrain: jumpable_height_m must be >= 0, got {self.jumpable_height_m!r}")
        if not (math.isfinite(self.min_room_m) and self.min_room_m > 0):
            raise ParameterError(f"terrain: min_room_m must be > 0, got {self.min_room_m!r}")
        if not (isinstance(self.tile_factor, (int, np.integer)) and self.tile_factor >= 1):
            raise ParameterError(f"terrain: tile_factor must be an integer >= 1, got {self.tile_factor!r}")


@dataclass(frozen=True)
class TerrainMaps:
    """The maps of one moment.

    Attributes:
        grid: the 0.1 m cell grid; occupancy: (rows, cols) int8 of :class:`Cell` values;
        cell_height, cell_clearance: (rows, cols) per cell [m] (NaN unknown; clearance inf
            where nothing is overhead);
        tiles: the 0.2 m tile grid; height, clearance: (tile rows, tile cols) [m], same rules;
        params: the classification used.
    """

    grid: GridSpec
    occupancy: np.ndarray
    cell_height: np.ndarray
    cell_clearance: np.ndarray
    tiles: GridSpec
    height: np.ndarray
    clearance: np.ndarray
    params: TerrainParams

    def known(self) -> np.ndarray:
        return self.occupancy != Cell.UNKNOWN

    def free(self) -> np.ndarray:
        return self.occupancy == Cell.FREE

    def occupied(self) -> np.ndarray:
        return self.occupancy == Cell.OCCUPIED

    def height_at(self, x: float, y: float) -> float:
        """z_obs of the 2.5D tile containing (x, y) [m] (NaN if unknown)."""
        r, c = self.tiles.cell_of(x, y)
        return float(self.height[r, c])

    def opening_near(self, x: float, y: float, radius_m: float = 0.1) -> tuple[float, float]:
        """(highest obstacle, lowest clearance) over the observed cells within ``radius_m`` of
        (x, y) [m] -- what a jump through a thin window frame at (x, y) must clear. NaN if none
        of those cells was observed."""
        X, Y = self.grid.centers()
        near = ((X - x) ** 2 + (Y - y) ** 2 <= radius_m**2) & self.known()
        if not near.any():
            return float("nan"), float("nan")
        return float(np.nanmax(self.cell_height[near])), float(np.nanmin(self.cell_clearance[near]))

    def clearance_at(self, x: float, y: float) -> float:
        """Overhead clearance of the 2.5D tile containing (x, y) [m] (NaN unknown, inf none)."""
        r, c = self.tiles.cell_of(x, y)
        return float(self.clearance[r, c])


def column_stacks(occupied: np.ndarray, zmin: np.ndarray, zmax: np.ndarray, min_room_m: float,
                  floor_seen: np.ndarray | None = None, hits: np.ndarray | None = None,
                  min_stack_hits: int = 1):
    """Height of the ground stack and clearance above it for every column.

    Args:
        occupied, zmin, zmax: (nz, rows, cols) voxel occupancy and z range of their points.
        min_room_m: a gap at least this high separates an overhead surface from the stack.
        floor_seen: (rows, cols) columns whose floor was observed: where neither the floor nor
            a grounded obstacle was seen, room under a surface is not assumed (the surface
            then counts as part of the stack, conservatively).
        hits, min_stack_hits: (nz, rows, cols) returns per voxel; over an unseen floor, a stack
            needs ``min_stack_hits`` returns before a gap above it is trusted as room.
    Returns:
        (height, clearance, grounded, doubtful): (rows, cols) arrays; grounded says whether the
        column has an obstacle on the floor (height > 0); doubtful marks columns where a gap of
        room was not trusted (so the height includes the surface above it).
    """
    shape2 = occupied.shape[1:]
    seen = np.ones(shape2, dtype=bool) if floor_seen is None else floor_seen.astype(bool)
    top = np.zeros(shape2, dtype=np.float64)
    clearance = np.full(shape2, np.inf)
    done = np.zeros(shape2, dtype=bool)
    stack_hits = np.zeros(shape2, dtype=np.int64)
    doubtful = np.zeros(shape2, dtype=bool)
    for k in range(occupied.shape[0]):
        active = occupied[k] & ~done
        if not active.any():
            continue
        lo = zmin[k].astype(np.float64)
        trusted = seen | ((top > 0) & (stack_hits >= min_stack_hits))
        room = active & (lo - top >= min_room_m)
        doubtful |= room & ~trusted
        sep = room & trusted
        clearance[sep] = lo[sep]
        done |= sep
        grow = active & ~sep
        top[grow] = np.maximum(top[grow], zmax[k][grow])
        if hits is not None:
            stack_hits[grow] += hits[k][grow]
    return top, clearance, top > 0, doubtful


def _block_reduce(a: np.ndarray, f: int, how: str) -> np.ndarray:
    """Reduce (rows, cols) by f x f blocks with nanmax/nanmin (NaN where a block is all NaN)."""
    rows, cols = a.shape
    R, C = math.ceil(rows / f), math.ceil(cols / f)
    pad = np.full((R * f, C * f), np.nan)
    pad[:rows, :cols] = a
    blocks = pad.reshape(R, f, C, f).transpose(0, 2, 1, 3).reshape(R, C, f * f)
    allnan = np.all(np.isnan(blocks), axis=2)
    filled = np.where(np.isnan(blocks), -np.inf if how == "max" else np.inf, blocks)
    out = filled.max(axis=2) if how == "max" else filled.min(axis=2)
    out[allnan] = np.nan
    return out


def terrain_maps(voxels: VoxelGrid, params: TerrainParams = TerrainParams()) -> TerrainMaps:
    """The occupancy map, per-cell heights/clearances and the 2.5D tiles of a voxel grid."""
    occ = voxels.occupied()
    zmin = voxels.zmin.reshape(voxels.shape)
    zmax = voxels.zmax.reshape(voxels.shape)
    hits = voxels.hits.reshape(voxels.shape)
    # floor evidence must outweigh the stray returns (too few to occupy a voxel) above it
    weak_hits = np.where(occ, 0, hits).sum(axis=0)
    floor_seen = voxels.observed_floor() & (voxels.floor_hits.reshape(voxels.grid.shape) >= weak_hits)
    height, clearance, grounded, doubtful = column_stacks(occ, zmin, zmax, params.min_room_m, floor_seen=floor_seen,
                                                hits=hits, min_stack_hits=params.min_stack_hits)
    column_hits = hits.sum(axis=0)
    low = grounded & (height <= params.jumpable_height_m)
    known = floor_seen | (grounded & ~(low & (column_hits < params.min_low_obstacle_hits)) & ~doubtful)
    occupancy = np.full(voxels.grid.shape, Cell.UNKNOWN, dtype=np.int8)
    occupancy[known] = Cell.FREE
    occupancy[known & (height > params.jumpable_height_m)] = Cell.OCCUPIED
    cell_h = np.where(known, height, np.nan)
    cell_c = np.where(known, clearance, np.nan)
    f = params.tile_factor
    tiles = voxels.grid.coarsened(f)
    return TerrainMaps(grid=voxels.grid, occupancy=occupancy, cell_height=cell_h, cell_clearance=cell_c,
                       tiles=tiles, height=_block_reduce(cell_h, f, "max"), clearance=_block_reduce(cell_c, f, "min"),
                       params=params)
