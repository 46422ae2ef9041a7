"""Occupancy, height and clearance from hand-made voxel columns; the 2.5D tiles.

The voxel grid keeps z to 1 cm, rounded outwards, hence the 0.011 m tolerances.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from jumpnav.errors import ParameterError
from jumpnav.mapping import Cell, TerrainParams, VoxelGrid, terrain_maps
from jumpnav.mapping.terrain import _block_reduce

BOUNDS = (0.0, 0.0, 1.0, 1.0)


def column(x, y, z0, z1, n=30, floor=True):
    """Points filling a column from z0 to z1, each seen twice (min_hits), and floor returns."""
    z = np.repeat(np.linspace(z0, z1, n), 2)
    n = z.size
    pts = np.stack([np.full(n, x), np.full(n, y), z], axis=1)
    if floor:
        pts = np.vstack([pts, [[x, y, 0.0]] * 5])
    return pts


def maps_of(*clouds, params=TerrainParams()):
    vg = VoxelGrid.covering(BOUNDS)
    for c in clouds:
        vg.integrate(c)
    return terrain_maps(vg, params)


def cell(m, x, y):
    r, c = m.grid.cell_of(x, y)
    return int(r), int(c)


def test_floor_box_table_window_and_unknown():
    m = maps_of(
        np.array([[0.05, 0.05, 0.0]] * 5),                    # bare floor
        column(0.25, 0.05, 0.06, 0.40),                       # a 0.4 m box
        column(0.45, 0.05, 0.06, 0.12),                       # a low (jumpable) step
        column(0.65, 0.05, 0.80, 0.85),                       # a table top with room under it
        column(0.85, 0.05, 0.06, 0.13), column(0.85, 0.05, 0.60, 0.70, floor=False),  # a window
        column(0.05, 0.25, 0.06, 0.13), column(0.05, 0.25, 0.30, 0.70, floor=False),  # gap too small
    )
    get = lambda x, y: (m.occupancy[cell(m, x, y)], m.cell_height[cell(m, x, y)], m.cell_clearance[cell(m, x, y)])
    occ, h, c = get(0.05, 0.05)
    assert occ == Cell.FREE and h == 0.0 and np.isinf(c)
    occ, h, c = get(0.25, 0.05)
    assert occ == Cell.OCCUPIED and h == pytest.approx(0.40, abs=0.011) and np.isinf(c)
    occ, h, _ = get(0.45, 0.05)
    assert occ == Cell.FREE and h == pytest.approx(0.12, abs=0.011)
    occ, h, c = get(0.65, 0.05)
    assert occ == Cell.FREE and h == 0.0 and c == pytest.approx(0.80, abs=0.011)
    occ, h, c = get(0.85, 0.05)
    assert occ == Cell.FREE and h == pytest.approx(0.13, abs=0.011) and c == pytest.approx(0.60, abs=0.011)
    occ, h, c = get(0.05, 0.25)
    assert occ == Cell.OCCUPIED and h == pytest.approx(0.70, abs=0.011) and np.isinf(c)
    occ, h, c = get(0.95, 0.95)
    assert occ == Cell.UNKNOWN and np.isnan(h) and np.isnan(c)


def test_jumpable_height_and_room_are_parameters():
    cloud = [column(0.25, 0.05, 0.06, 0.20), column(0.65, 0.05, 0.06, 0.13),
             column(0.65, 0.05, 0.50, 0.60, floor=False)]
    low = maps_of(*cloud, params=TerrainParams(jumpable_height_m=0.10, min_room_m=0.30))
    high = maps_of(*cloud, params=TerrainParams(jumpable_height_m=0.25, min_room_m=0.40))
    assert low.occupancy[cell(low, 0.25, 0.05)] == Cell.OCCUPIED
    assert high.occupancy[cell(high, 0.25, 0.05)] == Cell.FREE
    # 0.37 m of room: an opening for min_room 0.30, part of the obstacle for min_room 0.40
    assert low.cell_clearance[cell(low, 0.65, 0.05)] == pytest.approx(0.50, abs=0.011)
    assert high.cell_height[cell(high, 0.65, 0.05)] == pytest.approx(0.60, abs=0.011)
    assert high.occupancy[cell(high, 0.65, 0.05)] == Cell.OCCUPIED


def test_a_surface_over_unseen_floor_is_not_taken_as_room():
    m = maps_of(column(0.45, 0.45, 0.80, 0.85, floor=False),                      # floor never seen
                column(0.65, 0.45, 0.06, 0.08, n=1, floor=False),                 # 2 returns near the floor...
                column(0.65, 0.45, 0.60, 0.70, floor=False))                       # ...and a surface above
    for x in (0.45, 0.65):
        r, c = cell(m, x, 0.45)
        assert m.occupancy[r, c] == Cell.UNKNOWN  # neither free (room not known) nor a tall obstacle
    with_floor = maps_of(column(0.45, 0.45, 0.80, 0.85, floor=True))
    assert with_floor.occupancy[cell(with_floor, 0.45, 0.45)] == Cell.FREE


def test_tiles_take_the_max_height_and_min_clearance():
    m = maps_of(column(0.05, 0.05, 0.06, 0.30), np.array([[0.15, 0.05, 0.0]] * 5), np.array([[0.05, 0.15, 0.0]] * 5),
                column(0.35, 0.05, 0.06, 0.13), column(0.35, 0.05, 0.55, 0.6, floor=False),
                column(0.25, 0.15, 0.06, 0.10), column(0.25, 0.15, 0.70, 0.8, floor=False))
    assert m.tiles.resolution_m == pytest.approx(0.2) and m.height.shape == (5, 5)
    assert m.height[0, 0] == pytest.approx(0.30, abs=0.011) and np.isinf(m.clearance[0, 0])
    assert m.height[0, 1] == pytest.approx(0.13, abs=0.011) and m.clearance[0, 1] == pytest.approx(0.55, abs=0.011)
    assert np.isnan(m.height[4, 4]) and np.isnan(m.clearance[4, 4])
    assert m.height_at(0.3, 0.1) == pytest.approx(0.13, abs=0.011)
    h, c = m.opening_near(0.3, 0.1, radius_m=0.1)
    assert h == pytest.approx(0.13, abs=0.011) and c == pytest.approx(0.55, abs=0.011)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(arrays(np.float64, st.tuples(st.integers(1, 9), st.integers(1, 9)),
              elements=st.one_of(st.just(np.nan), st.just(np.inf), st.floats(0, 2))), st.integers(1, 4))
def test_block_reduce_matches_a_loop(a, f):
    for how, fn in (("max", np.nanmax), ("min", np.nanmin)):
        got = _block_reduce(a, f, how)
        for r in range(got.shape[0]):
            for c in range(got.shape[1]):
                block = a[r * f:(r + 1) * f, c * f:(c + 1) * f]
                want = np.nan if np.all(np.isnan(block)) else fn(block)
                assert (np.isnan(want) and np.isnan(got[r, c])) or want == got[r, c]


@pytest.mark.parametrize("kw", [dict(jumpable_height_m=-0.1), dict(min_room_m=0.0), dict(tile_factor=0)])
def test_bad_terrain_params(kw):
    with pytest.raises(ParameterError):
        TerrainParams(**kw)
