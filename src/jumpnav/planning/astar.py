"""A* on an 8-connected occupancy grid with an octile heuristic (paper §V-B).

Reference: Hart, Nilsson, Raphael, "A Formal Basis for the Heuristic Determination of Minimum
Cost Paths" (1968); the octile heuristic from A. Patel's grid heuristics notes; the d-ary heap
from D. B. Johnson, "Priority queues with update and finding minimum spanning trees" (1975).

Grid conventions (the same as the maps of :mod:`jumpnav.mapping`): a boolean array
``blocked[row, col]`` with rows along y and columns along x; a cell (r, c) covers
``[x0 + c res, x0 + (c+1) res) x [y0 + r res, y0 + (r+1) res)``. Moves go to the 8 neighbours;
an orthogonal move costs 1 cell, a diagonal one sqrt(2) cells. By default a diagonal move may not
cut the corner of a blocked cell (both orthogonal neighbours it passes between must be free), so a
path never squeezes between two diagonally touching obstacle cells. ``corner_cutting=True``
allows any diagonal move between two free cells: the graph of scikit-image's ``MCP_Geometric``,
which ``tests/planning`` and ``benchmarks/planning.py`` use as the exact octile reference.

Implementation: the search is compiled with numba (``cache=True``: compiled once per machine,
then loaded from its cache). Its data layout:

* one byte of state per cell of the grid padded with a ring of blocked cells (bits: blocked,
  opened, closed), so a neighbour needs no bounds check and one load tells whether it can be
  entered; the cost-so-far and parent arrays are left uninitialised and read only for cells whose
  "opened" bit is set, so a short search touches only the memory it uses;
* the open list is a 4-ary min-heap of (key, cell) pairs stored side by side, with lazy deletion
  (an improved cell is pushed again; its stale entry is skipped when popped as closed). Four
  children share one or two cache lines and the heap is half as deep as a binary one.

Heap keys are f - 1e-9 g: ties in f are broken towards deeper nodes (fewer expansions on open
ground), which changes the order only of keys closer than 1e-6 cells and so the cost by less than
that. The heuristic is consistent, so each cell is expanded once, with its optimal cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from jumpnav.errors import ParameterError

SQRT2 = math.sqrt(2.0)

_BLOCKED = 1  # state bits of a cell
_OPENED = 2  # its cost-so-far and parent are set
_CLOSED = 4  # expanded, its cost is final
_SQRT2_M1 = SQRT2 - 1.0


@numba.njit(cache=True, nogil=True, inline="always")
def _octile(r0: int, c0: int, r1: int, c1: int) -> float:
    """Octile distance between two cells [cells]: the longer axis plus (sqrt 2 - 1) the shorter."""
    dr = abs(r0 - r1)
    dc = abs(c0 - c1)
    if dr > dc:
        return dr + _SQRT2_M1 * dc
    return dc + _SQRT2_M1 * dr


@numba.njit(cache=True, nogil=True, inline="always", boundscheck=False)
def _heap_push(heap: np.ndarray, size: int, key: float, cell: int):
    """Insert (key, cell) into the 4-ary heap ``heap[:size]`` (rows (key, cell)); grows it when
    full. Returns the heap (a new array after growing) and the new size."""
    if size == heap.shape[0]:
        grown = np.empty((2 * size, 2))
        grown[:size] = heap[:size]
        heap = grown
    k = size
    while k > 0:
        p = (k - 1) >> 2
        if heap[p, 0] > key:
            heap[k, 0] = heap[p, 0]
            heap[k, 1] = heap[p, 1]
            k = p
        else:
            break
    heap[k, 0] = key
    heap[k, 1] = cell
    return heap, size + 1


@numba.njit(cache=True, nogil=True, inline="always", boundscheck=False)
def _heap_pop(heap: np.ndarray, size: int) -> int:
    """Remove the root of the 4-ary heap ``heap[:size]`` (read it before); returns the new size."""
    size -= 1
    last_key = heap[size, 0]
    last_cell = heap[size, 1]
    k = 0
    while True:
        ch = 4 * k + 1
        if ch >= size:
            break
        best = ch
        best_key = heap[ch, 0]
        for j in range(ch + 1, min(ch + 4, size)):
            if heap[j, 0] < best_key:
                best = j
                best_key = heap[j, 0]
        if best_key >= last_key:
            break
        heap[k, 0] = best_key
        heap[k, 1] = heap[best, 1]
        k = best
    heap[k, 0] = last_key
    heap[k, 1] = last_cell
    return size


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _padded_state(blocked: np.ndarray) -> np.ndarray:
    """Flat state bytes of ``blocked`` (H, W) surrounded by one ring of blocked cells."""
    h, w0 = blocked.shape
    w = w0 + 2
    n = (h + 2) * w
    state = np.empty(n, dtype=np.uint8)
    state[:w] = _BLOCKED
    state[n - w:] = _BLOCKED
    for r in range(h):
        base = (r + 1) * w
        state[base] = _BLOCKED
        state[base + w - 1] = _BLOCKED
        for c in range(w0):
            state[base + 1 + c] = _BLOCKED if blocked[r, c] else 0
    return state


@numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")
def _astar_kernel(blocked: np.ndarray, sr: int, sc: int, gr: int, gc: int, corner_cutting: bool):
    """A* from cell (sr, sc) to (gr, gc) of ``blocked`` (H, W) bool, C-contiguous; both free.

    Returns (cells (K, 2) int64 [row, col] from start to goal, cost [cells]); (empty, inf) when
    the goal cannot be reached.
    """
    w = blocked.shape[1] + 2
    state = _padded_state(blocked)
    n = state.shape[0]
    g = np.empty(n)
    parent = np.empty(n, dtype=np.int32)
    heap = np.empty((4096, 2))
    start = (sr + 1) * w + sc + 1
    goal = (gr + 1) * w + gc + 1
    gr1, gc1 = gr + 1, gc + 1  # the goal in padded coordinates
    # the 8 moves: flat offset, row and column step, the two cells a diagonal passes between
    off = (-w, w, -1, 1, -w - 1, -w + 1, w - 1, w + 1)
    dr = (-1, 1, 0, 0, -1, -1, 1, 1)
    dc = (0, 0, -1, 1, -1, 1, -1, 1)
    side_a = (0, 0, 0, 0, -w, -w, w, w)
    side_b = (0, 0, 0, 0, -1, 1, -1, 1)
    g[start] = 0.0
    parent[start] = start
    state[start] |= _OPENED
    heap[0, 0] = 0.0
    heap[0, 1] = start
    size = 1
    while size > 0:
        cur = int(heap[0, 1])
        size = _heap_pop(heap, size)
        s_cur = state[cur]
        if s_cur & _CLOSED:
            continue  # a stale entry of a cell reached again more cheaply
        state[cur] = s_cur | _CLOSED
        if cur == goal:
            break
        r = cur // w
        c = cur - r * w
        g_cur = g[cur]
        for m in numba.literal_unroll((0, 1, 2, 3, 4, 5, 6, 7)):
            nb = cur + off[m]
            s_nb = state[nb]
            if s_nb & (_BLOCKED | _CLOSED):
                continue
            if m >= 4:
                if not corner_cutting and (state[cur + side_a[m]] | state[cur + side_b[m]]) & _BLOCKED:
                    continue
                g_nb = g_cur + 1.4142135623730951
            else:
                g_nb = g_cur + 1.0
            if s_nb & _OPENED:
                if g_nb >= g[nb]:
                    continue
            else:
                state[nb] = s_nb | _OPENED
            g[nb] = g_nb
            parent[nb] = cur
            key = g_nb + _octile(r + dr[m], c + dc[m], gr1, gc1) - 1e-9 * g_nb
            heap, size = _heap_push(heap, size, key, nb)
    if not state[goal] & _CLOSED:
        return np.zeros((0, 2), dtype=np.int64), np.inf
    count = 1
    i = goal
    while i != start:
        i = parent[i]
        count += 1
    cells = np.empty((count, 2), dtype=np.int64)
    i = goal
    for k in range(count - 1, -1, -1):
        row = i // w
        cells[k, 0] = row - 1
        cells[k, 1] = i - row * w - 1
        i = parent[i]
    return cells, g[goal]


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


def astar_grid(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int], *,
               corner_cutting: bool = False) -> GridPath:
    """Shortest 8-connected path from ``start`` to ``goal`` (both (row, col)) avoiding ``blocked``.

    ``corner_cutting`` allows a diagonal move past a blocked orthogonal neighbour (see the module
    docstring; navigation keeps the default, False). A blocked start or goal gives no path (empty
    :class:`GridPath`, cost inf).
    """
    b = np.asarray(blocked)
    if b.ndim != 2 or b.size == 0:
        raise ParameterError(f"blocked must be a non-empty 2D array, got shape {b.shape}")
    sr, sc = _check_cell("start", start, b.shape)
    gr, gc = _check_cell("goal", goal, b.shape)
    if b[sr, sc] or b[gr, gc]:
        return GridPath(np.zeros((0, 2), dtype=int), math.inf)
    cells, cost = _astar_kernel(np.ascontiguousarray(b, dtype=bool), sr, sc, gr, gc, bool(corner_cutting))
    return GridPath(cells, float(cost))


def path_cost_cells(cells: np.ndarray) -> float:
    """Length of a cell path in cell units (1 per orthogonal, sqrt 2 per diagonal step)."""
    d = np.abs(np.diff(np.asarray(cells), axis=0))
    if len(d) and (d.max() > 1):
        raise ParameterError("cell path has a step longer than one cell")
    diag = (d[:, 0] == 1) & (d[:, 1] == 1)
    return float(np.sum(np.where(diag, SQRT2, 1.0) * (d.sum(axis=1) > 0)))
