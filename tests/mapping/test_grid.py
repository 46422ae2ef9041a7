"""World <-> cell index conversions, edges included (property tests)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jumpnav.errors import ParameterError
from jumpnav.mapping.grid import GridSpec

grids = st.builds(
    lambda x0, y0, res, rows, cols: GridSpec((x0, y0), res, (rows, cols)),
    st.floats(-50, 50), st.floats(-50, 50), st.sampled_from([0.05, 0.1, 0.2, 0.25, 0.3]),
    st.integers(1, 80), st.integers(1, 80))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(grids, st.floats(0, 1), st.floats(0, 1))
def test_point_to_cell_to_centre_is_within_half_a_cell(g, u, v):
    xmin, ymin, xmax, ymax = g.extent_m
    x, y = xmin + u * (xmax - xmin), ymin + v * (ymax - ymin)
    r, c = g.cell_of(x, y)
    assert 0 <= r < g.rows and 0 <= c < g.cols
    cx, cy = g.center_of(r, c)
    h = g.resolution_m / 2 * (1 + 1e-9) + 1e-9
    assert abs(cx - x) <= h and abs(cy - y) <= h


@settings(max_examples=200, deadline=None, derandomize=True)
@given(grids, st.data())
def test_cell_to_centre_to_cell_is_identity(g, data):
    r = data.draw(st.integers(0, g.rows - 1))
    c = data.draw(st.integers(0, g.cols - 1))
    x, y = g.center_of(r, c)
    assert tuple(int(v) for v in g.cell_of(x, y)) == (r, c)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(grids)
def test_edges_belong_to_the_first_and_last_cells(g):
    xmin, ymin, xmax, ymax = g.extent_m
    assert tuple(map(int, g.cell_of(xmin, ymin))) == (0, 0)
    assert tuple(map(int, g.cell_of(xmax, ymax))) == (g.rows - 1, g.cols - 1)
    assert tuple(map(int, g.cell_of(xmin, ymax))) == (g.rows - 1, 0)
    eps = 1e-6 * max(1.0, abs(xmax), abs(ymax))
    for x, y in ((xmin - eps, ymin), (xmax + eps, ymin), (xmin, ymax + eps), (xmin, ymin - eps), (math.nan, ymin)):
        assert not bool(g.contains(x, y))
        with pytest.raises(ParameterError, match="outside the grid"):
            g.cell_of(x, y)


def test_centre_of_rejects_indices_outside():
    g = GridSpec((0.0, 0.0), 0.1, (3, 4))
    for r, c in ((-1, 0), (0, -1), (3, 0), (0, 4)):
        with pytest.raises(ParameterError):
            g.center_of(r, c)


def test_covering_and_coarsening():
    g = GridSpec.covering((0.0, 0.0, 10.0, 6.0), 0.1)
    assert g.shape == (60, 100) and g.extent_m == pytest.approx((0, 0, 10, 6))
    t = g.coarsened(2)
    assert t.shape == (30, 50) and t.resolution_m == pytest.approx(0.2)
    odd = GridSpec.covering((0.0, 0.0, 0.35, 0.25), 0.1)
    assert odd.shape == (3, 4) and odd.coarsened(2).shape == (2, 2)
    X, Y = g.centers()
    assert X[0, 0] == pytest.approx(0.05) and Y[-1, 0] == pytest.approx(5.95) and X.shape == g.shape


@pytest.mark.parametrize("kw", [dict(origin_m=(0, 0), resolution_m=0.0, shape=(2, 2)),
                                dict(origin_m=(0, 0), resolution_m=0.1, shape=(0, 2)),
                                dict(origin_m=(math.inf, 0), resolution_m=0.1, shape=(2, 2))])
def test_bad_grids_are_rejected(kw):
    with pytest.raises(ParameterError):
        GridSpec(**kw)


# ---- the unchecked conversions every module uses: world_to_cell, cell_to_world, contains_cell --


@settings(max_examples=200, deadline=None, derandomize=True)
@given(grids, st.data())
def test_world_to_cell_round_trips_and_agrees_with_the_checked_form(g, data):
    r = data.draw(st.integers(0, g.rows - 1))
    c = data.draw(st.integers(0, g.cols - 1))
    x, y = g.cell_to_world(r, c)
    assert tuple(int(v) for v in g.world_to_cell(x, y)) == (r, c)
    # any point of the closed rectangle: the same cell as cell_of, and its centre within half a cell
    xmin, ymin, xmax, ymax = g.extent_m
    u, v = data.draw(st.floats(0, 1)), data.draw(st.floats(0, 1))
    px, py = xmin + u * (xmax - xmin), ymin + v * (ymax - ymin)
    rr, cc = g.world_to_cell(px, py)
    assert (int(rr), int(cc)) == tuple(int(k) for k in g.cell_of(px, py))
    assert bool(g.contains_cell(rr, cc))


def test_cells_of_a_grid_with_a_negative_origin():
    g = GridSpec((-2.0, -1.0), 0.5, (4, 6))  # x in [-2, 1], y in [-1, 1]
    assert g.extent_m == pytest.approx((-2.0, -1.0, 1.0, 1.0))
    # floor, not truncation towards zero: -0.1 lies in the cell [-0.5, 0)
    r, c = g.world_to_cell(np.array([-2.0, -0.1, 0.0, -1.99, 1.0]), np.array([-1.0, -0.1, 0.0, 0.99, 1.0]))
    assert r.tolist() == [0, 1, 2, 3, 3] and c.tolist() == [0, 3, 4, 0, 5]
    x, y = g.cell_to_world(np.array([0, 3]), np.array([0, 5]))
    assert x.tolist() == pytest.approx([-1.75, 0.75]) and y.tolist() == pytest.approx([-0.75, 0.75])


def test_points_outside_get_indices_outside_and_the_max_edges_belong_inside():
    g = GridSpec((0.0, 0.0), 0.1, (3, 4))  # x in [0, 0.4], y in [0, 0.3]
    xs = np.array([0.4, 0.4 + 1e-9, -1e-9, 0.05, 0.05, np.nan, np.inf, -np.inf, 1e300])
    ys = np.array([0.3, 0.15, 0.15, 0.3 + 1e-9, -5.0, 0.1, 0.1, 0.1, 0.1])
    r, c = g.world_to_cell(xs, ys)
    assert (int(r[0]), int(c[0])) == (2, 3)  # the far corner is the last cell
    inside = g.contains_cell(r, c)
    assert inside.tolist() == [True] + [False] * 8
    assert inside.tolist() == g.contains(xs, ys).tolist()
    assert c[1] == 4 and c[2] == -1 and r[3] == 3 and r[4] == -1  # one cell beyond, on the side it left
    assert c[5] == -1 and c[6] == 5 and c[7] == -1 and c[8] == 5  # non-finite and far: clipped, no overflow


def test_contains_cell_edges():
    g = GridSpec((0.0, 0.0), 0.1, (3, 4))
    rows = np.array([0, 2, -1, 3, 0, 0])
    cols = np.array([0, 3, 0, 0, -1, 4])
    assert g.contains_cell(rows, cols).tolist() == [True, True, False, False, False, False]


def test_cell_units_keep_float32_and_match_world_to_cell():
    g = GridSpec((-1.0, 0.5), 0.1, (10, 20))
    x32 = np.array([-0.95, 0.05], dtype=np.float32)
    u, v = g.to_cell_units(x32, np.array([0.55, 1.45], dtype=np.float32))
    assert u.dtype == np.float32 and v.dtype == np.float32
    assert np.floor(u).astype(int).tolist() == g.world_to_cell(x32.astype(float), [0.55, 1.45])[1].tolist()


def test_the_voxel_grid_bins_a_point_in_the_cell_gridspec_names():
    from jumpnav.mapping.voxel_grid import VoxelGrid

    rng = np.random.default_rng(0)
    vg = VoxelGrid.covering((-1.3, -0.7, 2.1, 1.9))
    pts = np.column_stack([rng.uniform(-1.3, 2.1, 200), rng.uniform(-0.7, 1.9, 200), np.full(200, 0.5)])
    for p in pts:
        v = VoxelGrid(vg.grid, vg.params)
        v.integrate(p[None, :])
        _, rr, cc = np.nonzero(v.hits.reshape(v.shape))
        assert (int(rr[0]), int(cc[0])) == tuple(int(k) for k in vg.grid.world_to_cell(p[0], p[1]))


def test_nav_maps_and_the_planner_convert_through_the_same_grid():
    from jumpnav.behavior.nav_maps import NavMaps
    from jumpnav.planning.global_planner import GlobalPlanner

    maps = NavMaps(np.zeros((20, 30)), np.full((20, 30), np.inf), 0.1, (-1.0, -0.5))
    assert maps.grid == GridSpec((-1.0, -0.5), 0.1, (20, 30))
    assert maps.cell_of(-0.95, -0.45) == (0, 0) and maps.cell_of(-1.01, 0.0) == (5, -1)
    assert maps.centers(np.array([[0, 0], [19, 29]])) == pytest.approx(np.array([[-0.95, -0.45], [1.95, 1.45]]))
    gp = GlobalPlanner().plan(np.zeros((20, 30), bool), None, maps.origin_m, (-0.95, -0.45), (1.95, 1.45))
    assert gp.found and gp.xy[0] == pytest.approx([-0.95, -0.45]) and gp.xy[-1] == pytest.approx([1.95, 1.45])
    out = GlobalPlanner().plan(np.zeros((20, 30), bool), None, maps.origin_m, (-1.05, 0.0), (1.0, 1.0))
    assert not out.found and out.reason == "start (5, -1) outside the map"


@settings(max_examples=100, deadline=None, derandomize=True)
@given(grids, st.integers(0, 3), st.floats(0, 1), st.floats(0, 1))
def test_a_padded_grid_shifts_every_cell_by_the_padding(g, k, u, v):
    p = g.padded(k)
    assert p.shape == (g.rows + 2 * k, g.cols + 2 * k)
    xmin, ymin, xmax, ymax = g.extent_m
    x, y = xmin + u * (xmax - xmin), ymin + v * (ymax - ymin)
    r, c = g.world_to_cell(x, y)
    # away from the cell edges (where one rounding can move a point across) the cell moves by k
    ux, vy = g.to_cell_units(x, y)
    if min(ux % 1, 1 - ux % 1, vy % 1, 1 - vy % 1) > 1e-6 and x < xmax and y < ymax:
        assert tuple(int(q) for q in p.world_to_cell(x, y)) == (int(r) + k, int(c) + k)
    assert p.cell_to_world(int(r) + k, int(c) + k) == pytest.approx(g.cell_to_world(r, c))
    with pytest.raises(ParameterError):
        g.padded(-1)
