"""A* against scipy's Dijkstra on random seeded grids, and the planner's edge cases."""

import math

import numpy as np
import pytest
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

from jumpnav.errors import ParameterError
from jumpnav.planning.astar import SQRT2, astar_grid, path_cost_cells


def grid_graph(blocked: np.ndarray) -> sparse.csr_matrix:
    """The same graph A* searches: 8-connected, diagonal sqrt 2, no corner cutting."""
    h, w = blocked.shape
    rows, cols, vals = [], [], []
    for r in range(h):
        for c in range(w):
            if blocked[r, c]:
                continue
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)):
                nr, nc = r + dr, c + dc
                if not (0 <= nr < h and 0 <= nc < w) or blocked[nr, nc]:
                    continue
                if dr and dc and (blocked[r, nc] or blocked[nr, c]):
                    continue
                rows.append(r * w + c)
                cols.append(nr * w + nc)
                vals.append(SQRT2 if dr and dc else 1.0)
    return sparse.csr_matrix((vals, (rows, cols)), shape=(h * w, h * w))


@pytest.mark.parametrize("seed", range(12))
def test_astar_cost_equals_dijkstra(seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(5, 40, size=2)
    blocked = rng.random((h, w)) < rng.uniform(0.1, 0.4)
    free = np.argwhere(~blocked)
    s, g = free[rng.choice(len(free), 2, replace=False)]
    dist = dijkstra(grid_graph(blocked), indices=s[0] * w + s[1])[g[0] * w + g[1]]
    p = astar_grid(blocked, tuple(s), tuple(g))
    if math.isinf(dist):
        assert not p.found and math.isinf(p.cost_cells)
        return
    assert p.found
    assert p.cost_cells == pytest.approx(dist, abs=1e-6)
    # the returned cells are a valid path of that cost
    assert tuple(p.cells[0]) == tuple(s) and tuple(p.cells[-1]) == tuple(g)
    assert not blocked[p.cells[:, 0], p.cells[:, 1]].any()
    assert path_cost_cells(p.cells) == pytest.approx(dist, abs=1e-6)


def test_open_grid_octile_distance():
    p = astar_grid(np.zeros((50, 80), bool), (0, 0), (49, 79))
    assert p.cost_cells == pytest.approx(30 + 49 * SQRT2)


def test_no_corner_cutting():
    b = np.zeros((2, 2), bool)
    b[0, 1] = b[1, 0] = True
    assert not astar_grid(b, (0, 0), (1, 1)).found


def test_blocked_goal_and_start_on_the_last_cell():
    b = np.zeros((10, 10), bool)
    b[9, 9] = True
    assert not astar_grid(b, (0, 0), (9, 9)).found
    p = astar_grid(b, (9, 0), (0, 9))
    assert p.found and tuple(p.cells[0]) == (9, 0)
    assert astar_grid(b, (3, 3), (3, 3)).cost_cells == 0.0


def test_outside_the_grid_is_an_error():
    with pytest.raises(ParameterError, match="outside"):
        astar_grid(np.zeros((5, 5), bool), (0, 0), (5, 0))
    with pytest.raises(ParameterError, match="outside"):
        astar_grid(np.zeros((5, 5), bool), (-1, 0), (1, 1))


def mcp_geometric_cost(blocked: np.ndarray, s, g) -> float:
    """The exact octile optimum by scikit-image's MCP_Geometric (Dijkstra, diagonals may cut
    corners, inf-cost cells impassable); inf when the goal is unreachable."""
    graph = pytest.importorskip("skimage.graph")
    mcp = graph.MCP_Geometric(np.where(blocked, np.inf, 1.0))
    costs, _ = mcp.find_costs([tuple(s)], [tuple(g)], find_all_ends=False)
    return float(costs[tuple(g)])


@pytest.mark.parametrize("seed", range(12))
def test_astar_cost_equals_mcp_geometric(seed):
    """With corner cutting (MCP_Geometric's graph) the cost is MCP's; without it, never less."""
    rng = np.random.default_rng(100 + seed)
    h, w = rng.integers(5, 60, size=2)
    blocked = rng.random((h, w)) < rng.uniform(0.05, 0.4)
    free = np.argwhere(~blocked)
    s, g = free[rng.choice(len(free), 2, replace=False)]
    ref = mcp_geometric_cost(blocked, s, g)
    cut = astar_grid(blocked, tuple(s), tuple(g), corner_cutting=True)
    no_cut = astar_grid(blocked, tuple(s), tuple(g))
    if math.isinf(ref):
        assert not cut.found and not no_cut.found
        return
    assert cut.found
    assert cut.cost_cells == pytest.approx(ref, abs=1e-6)
    assert path_cost_cells(cut.cells) == pytest.approx(ref, abs=1e-6)
    assert not blocked[cut.cells[:, 0], cut.cells[:, 1]].any()
    assert (not no_cut.found) or no_cut.cost_cells >= ref - 1e-9


def test_corner_cutting_passes_between_diagonal_blocks():
    b = np.zeros((2, 2), bool)
    b[0, 1] = b[1, 0] = True
    p = astar_grid(b, (0, 0), (1, 1), corner_cutting=True)
    assert p.cost_cells == pytest.approx(SQRT2)
    assert p.cost_cells == pytest.approx(mcp_geometric_cost(b, (0, 0), (1, 1)))
