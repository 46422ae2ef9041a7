"""Planning benchmarks: A* against two peers on 500 x 500 grids, and the local planner's OSQP
solve time. Writes benchmarks/results/planning.md.

The peers get the same grids, start and goal, in the same run:

* scikit-image's ``graph.MCP_Geometric`` (Dijkstra in C with exact octile costs: diagonal
  sqrt 2). It lets a diagonal move cut the corner of a blocked cell, so it is compared with
  jumpnav's A* run with ``corner_cutting=True`` (the same graph): their costs must be equal, and
  the benchmark stops if they are not. Its time includes building the ``MCP_Geometric`` object,
  the search and the traceback, which is what one query costs.
* pyastar2d (A* in C++, ``allow_diagonal``): it charges a diagonal step like an orthogonal one,
  so its path lengths are not octile-optimal; the work per expanded cell is comparable.

jumpnav's A* is timed as navigation runs it (no corner cutting) and with corner cutting. The
planners run in turn in each round (so a load spike on this shared machine hits all of them);
times are medians over the rounds. Run: python -m benchmarks.planning
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyastar2d
from scipy import ndimage
from skimage.graph import MCP_Geometric

from jumpnav.planning.astar import astar_grid
from jumpnav.planning.local_planner import LocalPlanner

OUT = Path(__file__).parent / "results" / "planning.md"


def random_grids(n: int, size: int, seed: int):
    """Grids of random rectangular obstacles (the kind of map navigation sees) and a maze-like one."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        b = np.zeros((size, size), bool)
        for _ in range(rng.integers(40, 160)):
            r, c = rng.integers(0, size, 2)
            h, w = rng.integers(3, 60, 2)
            b[r:r + h, c:c + w] = True
        b = ndimage.binary_dilation(b, iterations=2) if k % 2 else b
        b[:5, :5] = False
        b[-5:, -5:] = False
        yield f"rects{k}", b


def mcp_query(costs: np.ndarray, start, goal) -> float:
    """One MCP_Geometric query: build, search until the goal, trace the path back; its cost."""
    mcp = MCP_Geometric(costs)
    cum, _ = mcp.find_costs([start], [goal], find_all_ends=False)
    cost = float(cum[goal])
    if math.isfinite(cost):
        mcp.traceback(goal)
    return cost


@dataclass
class AstarRow:
    """One grid: the costs each planner found and its median time [s]."""

    name: str
    occupied: float
    cost: float  # jumpnav, no corner cutting [cells]
    cost_cut: float  # jumpnav with corner cutting [cells]
    cost_mcp: float  # MCP_Geometric [cells]
    pyastar_cells: int  # cells on pyastar2d's path
    t: dict


def bench_grid(name: str, b: np.ndarray, rounds: int) -> AstarRow:
    size = b.shape[0]
    s, g = (0, 0), (size - 1, size - 1)
    weights = np.where(b, np.inf, 1.0).astype(np.float32)
    costs = np.where(b, np.inf, 1.0)
    runs = {
        "jumpnav": lambda: astar_grid(b, s, g),
        "jumpnav_cut": lambda: astar_grid(b, s, g, corner_cutting=True),
        "pyastar2d": lambda: pyastar2d.astar_path(weights, s, g, allow_diagonal=True),
        "mcp": lambda: mcp_query(costs, s, g),
    }
    ours, cut, cost_mcp = runs["jumpnav"](), runs["jumpnav_cut"](), runs["mcp"]()
    ref = runs["pyastar2d"]()
    if not (cut.cost_cells == cost_mcp or abs(cut.cost_cells - cost_mcp) < 1e-6):
        raise RuntimeError(f"{name}: jumpnav (corner cutting) cost {cut.cost_cells} != MCP_Geometric {cost_mcp}")
    times = {k: [] for k in runs}
    for _ in range(rounds):
        for k, fn in runs.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return AstarRow(name, float(b.mean()), ours.cost_cells, cut.cost_cells, cost_mcp,
                    0 if ref is None else len(ref), {k: float(np.median(v)) for k, v in times.items()})


def bench_astar(size=500, n=8, rounds=7) -> list[AstarRow]:
    astar_grid(np.zeros((8, 8), bool), (0, 0), (7, 7))  # load the compiled kernel
    grids = [(name, b) for name, b in random_grids(n, size, seed=1)
             if astar_grid(b, (0, 0), (size - 1, size - 1)).found]
    # open grid (best case) and worst case (goal unreachable: the whole left part is searched)
    grids.append(("open", np.zeros((size, size), bool)))
    wall = np.zeros((size, size), bool)
    wall[:, size - 10] = True
    grids.append(("unreachable", wall))
    return [bench_grid(name, b, rounds) for name, b in grids]


def bench_local(n=400):
    lp = LocalPlanner()
    rng = np.random.default_rng(0)
    pose, vb = np.zeros(3), np.zeros(3)
    ts = []
    wp = np.array([2.0, 1.0])
    for k in range(n):
        if k % 60 == 0:
            wp = rng.uniform(-3, 3, 2)
        pl = lp.solve(pose, vb, wp, math.atan2(*(wp - pose[:2])[::-1]))
        ts.append(pl.solve_time_s)
        vb = np.array([pl.vx_mps, pl.vy_mps, pl.yaw_rate_rps])
        c, s = math.cos(pose[2]), math.sin(pose[2])
        pose = pose + 0.05 * np.array([c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2]])
    ts = np.array(ts) * 1e3
    return float(np.median(ts)), float(np.percentile(ts, 95)), float(ts.max())


def astar_lines(rows: list[AstarRow], size: int = 500) -> list[str]:
    r_py = [r.t["jumpnav"] / r.t["pyastar2d"] for r in rows]
    r_mcp = [r.t["jumpnav_cut"] / r.t["mcp"] for r in rows]
    r_mcp_nav = [r.t["jumpnav"] / r.t["mcp"] for r in rows]
    lines = [
        f"## A* on {size} x {size} grids vs MCP_Geometric (C, exact octile) and pyastar2d (C++)",
        "",
        f"Same grid, start (0, 0) and goal ({size - 1}, {size - 1}) for every planner, in the same run. jumpnav's A* is",
        "8-connected with octile costs (diagonal sqrt 2), compiled with numba; *jumpnav* is the planner",
        "as navigation runs it (no corner cutting), *jumpnav cut* the same search with corner cutting,",
        "which is MCP_Geometric's graph: its cost equals MCP_Geometric's on every grid (the benchmark",
        "checks it). pyastar2d (allow_diagonal) charges a diagonal like an orthogonal step, so its",
        "paths are not octile-optimal. MCP_Geometric's time includes building it and the traceback.",
        "The planners run in turn in each of 7 rounds; times are medians. Targets: jumpnav <= 2x",
        "pyastar2d, jumpnav cut <= 1x MCP_Geometric.",
        "",
        "| grid | occupied | jumpnav cost [cells] | jumpnav cut cost | MCP_Geometric cost | pyastar2d path cells "
        "| jumpnav [ms] | jumpnav cut [ms] | pyastar2d [ms] | MCP_Geometric [ms] | jumpnav / pyastar2d "
        "| jumpnav cut / MCP |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r, a, b in zip(rows, r_py, r_mcp):
        t = {k: v * 1e3 for k, v in r.t.items()}
        lines.append(f"| {r.name} | {r.occupied:.0%} | {r.cost:.3f} | {r.cost_cut:.3f} | {r.cost_mcp:.3f} "
                     f"| {r.pyastar_cells} | {t['jumpnav']:.2f} | {t['jumpnav_cut']:.2f} | {t['pyastar2d']:.2f} "
                     f"| {t['mcp']:.2f} | {a:.2f} | {b:.3f} |")
    lines += ["", f"Over {len(rows)} grids: jumpnav / pyastar2d median **{np.median(r_py):.2f}**, worst "
              f"{max(r_py):.2f}; jumpnav cut / MCP_Geometric median **{np.median(r_mcp):.3f}**, worst "
              f"{max(r_mcp):.3f} (jumpnav without corner cutting / MCP_Geometric: worst {max(r_mcp_nav):.3f}).", ""]
    return lines


def main() -> None:
    rows = bench_astar()
    med, p95, mx = bench_local()
    lines = ["# Planning benchmarks", "", "Machine: this 2-core box, one process. `python -m benchmarks.planning`.", ""]
    lines += astar_lines(rows)
    lines += ["## Local planner (30-node collocation QP, OSQP, warm-started)", "",
              f"400 receding-horizon solves while a double integrator follows random waypoints: median "
              f"**{med:.3f} ms**, 95th percentile {p95:.3f} ms, max {mx:.3f} ms (target: median <= 1 ms).", ""]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
