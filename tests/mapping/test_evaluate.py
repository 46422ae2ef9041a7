"""The reference maps and the scores used by the mapping tests and benchmark can fail."""

from __future__ import annotations

import numpy as np

from jumpnav.mapping import Cell, GridSpec, TerrainParams
from jumpnav.mapping.evaluate import open_crossings, truth_maps
from jumpnav.mapping.terrain import TerrainMaps
from jumpnav.world import world_from_dict


def _world():
    return world_from_dict({"bounds": [0, 0, 3, 2], "start": [0.5, 1, 0], "goal": [2.5, 1],
                            "obstacles": [{"box": {"center": [1.5, 1.0], "size": [0.1, 2.0, 1.0]}},
                                          {"window": {"center": [2.3, 1.0], "yaw": 0.0, "width": 0.6, "sill": 0.1,
                                                      "head": 0.5, "depth": 0.1}}]})


def _maps(occ: np.ndarray, grid: GridSpec) -> TerrainMaps:
    z = np.zeros(grid.shape)
    tiles = grid.coarsened(2)
    t = np.zeros(tiles.shape)
    return TerrainMaps(grid, occ, z, z, tiles, t, t, TerrainParams())


def test_open_crossings_find_a_hole_in_a_thin_wall():
    w = _world()
    wall = w.boxes[0].solids()[0]  # x 1.45..1.55: its cells straddle the footprint's edges
    grid = GridSpec.covering(w.bounds_m, 0.1)
    occ = np.full(grid.shape, Cell.FREE, dtype=np.int8)
    occ[:, 14] = Cell.OCCUPIED  # the face cells, 1.4..1.5
    assert open_crossings(_maps(occ, grid), wall) == 0
    occ[9, 14] = Cell.FREE      # one cell of the face missing: a hole
    assert open_crossings(_maps(occ, grid), wall) > 0
    occ[9, 14] = Cell.UNKNOWN   # not seen is not free
    assert open_crossings(_maps(occ, grid), wall) == 0


def test_truth_maps_stack_the_window():
    w = _world()
    t = truth_maps(w, GridSpec.covering(w.bounds_m, 0.1))
    r, c = t.grid.cell_of(2.25, 1.0)
    assert t.height[r, c] == 0.1 and t.clearance[r, c] == 0.5
    r, c = t.grid.cell_of(1.5, 0.55)
    assert t.height[r, c] == 1.0 and np.isinf(t.clearance[r, c])
    r, c = t.grid.cell_of(0.55, 0.55)
    assert t.height[r, c] == 0.0
