"""World <-> cell index conversions, edges included (property tests)."""

from __future__ import annotations

import math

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
