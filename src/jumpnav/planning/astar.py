"""A* on an 8-connected occupancy grid with an octile heuristic (paper §V-B).

Reference: Hart, Nilsson, Raphael, "A Formal Basis for the Heuristic Determination of Minimum
Cost Paths" (1968); the octile heuristic from A. Patel's grid heuristics notes.

Grid conventions (the same as the maps of :mod:`jumpnav.mapping`): a boolean array
``blocked[row, col]`` with rows along y and columns along x; a cell (r, c) covers
``[x0 + c res, x0 + (c+1) res) x [y0 + r res, y0 + (r+1) res)``. Moves go to the 8 neighbours;
an orthogonal move costs 1 cell, a diagonal one sqrt(2) cells, and a diagonal move may not cut
the corner of a blocked cell (both orthogonal neighbours it passes between must be free), so a
path never squeezes between two diagonally touching obstacle cells.

Implementation decision: pure-Python A* (heapq) expands ~2e5 nodes/s, 50-100x slower than the
C++ pyastar2d; pyastar2d itself charges a diagonal move the same as an orthogonal one (Chebyshev
metric), which is not the Euclidean-like octile cost this planner needs. So the search below is
compiled with numba (``cache=True``: compiled once per machine, then loaded from its cache), a
binary heap on preallocated arrays with lazy deletion. ``benchmarks/planning.py`` measures it
against pyastar2d on 500 x 500 grids; ``tests/planning`` checks its path costs against
``scipy.sparse.csgraph.dijkstra`` on random grids.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from jumpnav.errors import ParameterError

SQRT2 = math.sqrt(2.0)


@numba.njit(cache=True, nogil=True)
def _octile(r0: int, c0: int, r1: int, c1: int) -> float:
    dr = abs(r0 - r1)
    dc = abs(c0 - c1)
    lo = min(dr, dc)
    hi = max(dr, dc)
    return (hi - lo) + 1.4142135623730951 * lo


@numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")
def _astar_kernel(blocked: np.ndarray, start: int, goal: int):
    """A* on a grid padded with one ring of blocked cells (so no bounds checks are needed).

    ``blocked`` uint8 (H, W) C-contiguous, padded; start/goal flat indices into it. Returns
    (parent array, g cost of the goal or inf). Heap keys are f - 1e-9 g: ties in f are broken
    towards deeper nodes (fewer expansions on open ground), which changes the order only of keys
    closer than 1e-6 cells and so the cost by less than that.
    """
    h, w = blocked.shape
    n = h * w
    flat = blocked.ravel()
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int32)
    closed = np.zeros(n, dtype=np.uint8)
    cap = 4096
    heap_f = np.empty(cap)
    heap_i = np.empty(cap, dtype=np.int32)
    gr, gc = goal // w, goal % w
    off = np.array([-w, w, -1, 1, -w - 1, -w + 1, w - 1, w + 1])
    dr = np.array([-1, 1, 0, 0, -1, -1, 1, 1])
    dc = np.array([0, 0, -1, 1, -1, 1, -1, 1])
    # the two orthogonal cells a diagonal move passes between
    side_a = np.array([0, 0, 0, 0, -w, -w, w, w])
    side_b = np.array([0, 0, 0, 0, -1, 1, -1, 1])
    cost = np.array([1.0, 1.0, 1.0, 1.0, 1.4142135623730951, 1.4142135623730951,
                     1.4142135623730951, 1.4142135623730951])
    g[start] = 0.0
    heap_f[0] = _octile(start // w, start % w, gr, gc)
    heap_i[0] = start
    size = 1
    while size > 0:
        cur = heap_i[0]
        size -= 1
        if size > 0:  # pop: move the last element down from the root
            lf = heap_f[size]
            li = heap_i[size]
            k = 0
            while True:
                ch = 2 * k + 1
                if ch >= size:
                    break
                if ch + 1 < size and heap_f[ch + 1] < heap_f[ch]:
                    ch += 1
                if heap_f[ch] < lf:
                    heap_f[k] = heap_f[ch]
                    heap_i[k] = heap_i[ch]
                    k = ch
                else:
                    break
            heap_f[k] = lf
            heap_i[k] = li
        if closed[cur]:
            continue
        closed[cur] = 1
        if cur == goal:
            return parent, g[goal]
        r = cur // w
        c = cur - r * w
        gcur = g[cur]
        for m in range(8):
            nb = cur + off[m]
            if flat[nb] or closed[nb]:
                continue
            if m >= 4 and (flat[cur + side_a[m]] or flat[cur + side_b[m]]):
                continue  # no corner cutting
            ng = gcur + cost[m]
            if ng < g[nb]:
                g[nb] = ng
                parent[nb] = cur
                f = ng + _octile(r + dr[m], c + dc[m], gr, gc) - 1e-9 * ng
                if size == cap:
                    cap *= 2
                    nf = np.empty(cap)
                    ni = np.empty(cap, dtype=np.int32)
                    nf[:size] = heap_f[:size]
                    ni[:size] = heap_i[:size]
                    heap_f = nf
                    heap_i = ni
                k = size  # push: sift up
                size += 1
                while k > 0:
                    p = (k - 1) >> 1
                    if heap_f[p] > f:
                        heap_f[k] = heap_f[p]
                        heap_i[k] = heap_i[p]
                        k = p
                    else:
                        break
                heap_f[k] = f
                heap_i[k] = nb
    return parent, np.inf


@dataclass(frozen=True)
class GridPath:
    """A path on a grid: ``cells`` (K, 2) int [row, col] from start to goal; ``cost_cells`` its
    length in cell units (orthogonal step 1, diagonal sqrt 2); empty and inf when none exists."""

    cells: np.ndarray
    cost_cells: float

    @property
    def found(self) -> bool:
        return len(self.cells) > 0


def _check_cell(name: str, cell, shape) -> tuple[int, int]:
    r, c = int(cell[0]), int(cell[1])
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise ParameterError(f"{name} cell {(r, c)} is outside the grid of shape {tuple(shape)}")
    return r, c


def astar_grid(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> GridPath:
    """Shortest 8-connected path from ``start`` to ``goal`` (both (row, col)) avoiding ``blocked``.

    A blocked start or goal gives no path (empty :class:`GridPath`, cost inf).
    """
    b = np.asarray(blocked)
    if b.ndim != 2 or b.size == 0:
        raise ParameterError(f"blocked must be a non-empty 2D array, got shape {b.shape}")
    sr, sc = _check_cell("start", start, b.shape)
    gr, gc = _check_cell("goal", goal, b.shape)
    if b[sr, sc] or b[gr, gc]:
        return GridPath(np.zeros((0, 2), dtype=int), math.inf)
    b8 = np.ones((b.shape[0] + 2, b.shape[1] + 2), dtype=np.uint8)
    b8[1:-1, 1:-1] = b
    w = b8.shape[1]
    s_idx, g_idx = (sr + 1) * w + sc + 1, (gr + 1) * w + gc + 1
    parent, cost = _astar_kernel(b8, s_idx, g_idx)
    if not math.isfinite(cost):
        return GridPath(np.zeros((0, 2), dtype=int), math.inf)
    idx = [g_idx]
    while idx[-1] != s_idx:
        idx.append(int(parent[idx[-1]]))
    idx = np.array(idx[::-1])
    return GridPath(np.stack([idx // w - 1, idx % w - 1], axis=1), float(cost))


def path_cost_cells(cells: np.ndarray) -> float:
    """Length of a cell path in cell units (1 per orthogonal, sqrt 2 per diagonal step)."""
    d = np.abs(np.diff(np.asarray(cells), axis=0))
    if len(d) and (d.max() > 1):
        raise ParameterError("cell path has a step longer than one cell")
    diag = (d[:, 0] == 1) & (d[:, 1] == 1)
    return float(np.sum(np.where(diag, SQRT2, 1.0) * (d.sum(axis=1) > 0)))
