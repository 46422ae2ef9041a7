"""Planning benchmarks: A* against pyastar2d (C++) on 500 x 500 grids, and the local planner's
OSQP solve time. Writes benchmarks/results/planning.md.

Both planners get the same grids and the same start/goal; pyastar2d is run with diagonal moves
(it charges a diagonal step like an orthogonal one, so its path lengths differ slightly from the
octile-optimal ones; the work per expanded node is comparable). Run: python -m benchmarks.planning
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pyastar2d
from scipy import ndimage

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


def time_it(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def bench_astar(size=500, n=8, repeats=5):
    astar_grid(np.zeros((8, 8), bool), (0, 0), (7, 7))  # load the compiled kernel
    rows = []
    for name, b in random_grids(n, size, seed=1):
        w = np.where(b, np.inf, 1.0).astype(np.float32)
        s, g = (0, 0), (size - 1, size - 1)
        ours = astar_grid(b, s, g)
        ref = pyastar2d.astar_path(w, s, g, allow_diagonal=True)
        if not ours.found or ref is None:
            continue
        t_ours = time_it(lambda: astar_grid(b, s, g), repeats)
        t_ref = time_it(lambda: pyastar2d.astar_path(w, s, g, allow_diagonal=True), repeats)
        rows.append((name, b.mean(), ours.cost_cells, len(ref), t_ours, t_ref))
    # open grid (best case for both) and worst case (goal unreachable: the whole grid is searched)
    b = np.zeros((size, size), bool)
    w = np.ones((size, size), np.float32)
    rows.append(("open", 0.0, astar_grid(b, (0, 0), (size - 1, size - 1)).cost_cells, size,
                 time_it(lambda: astar_grid(b, (0, 0), (size - 1, size - 1)), repeats),
                 time_it(lambda: pyastar2d.astar_path(w, (0, 0), (size - 1, size - 1), allow_diagonal=True), repeats)))
    b = np.zeros((size, size), bool)
    b[:, size - 10] = True
    w = np.where(b, np.inf, 1.0).astype(np.float32)
    rows.append(("unreachable", b.mean(), math.inf, 0,
                 time_it(lambda: astar_grid(b, (0, 0), (size - 1, size - 1)), repeats),
                 time_it(lambda: pyastar2d.astar_path(w, (0, 0), (size - 1, size - 1), allow_diagonal=True), repeats)))
    return rows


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


def main() -> None:
    rows = bench_astar()
    med, p95, mx = bench_local()
    ratios = [r[4] / r[5] for r in rows]
    lines = [
        "# Planning benchmarks",
        "",
        "Machine: this 2-core box, one process. `python -m benchmarks.planning`.",
        "",
        "## A* on 500 x 500 grids vs pyastar2d (C++), same grid, start and goal",
        "",
        "jumpnav's A* is 8-connected with octile costs (diagonal sqrt 2, no corner cutting), compiled",
        "with numba; pyastar2d (allow_diagonal) charges a diagonal like an orthogonal step.",
        "Times are medians of 5 runs; ratio = jumpnav / pyastar2d (target <= 2).",
        "",
        "| grid | occupied | jumpnav cost [cells] | pyastar2d path cells | jumpnav [ms] | pyastar2d [ms] | ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for (name, occ, cost, nref, to, tr), ratio in zip(rows, ratios):
        lines.append(f"| {name} | {occ:.0%} | {cost:.1f} | {nref} | {to * 1e3:.2f} | {tr * 1e3:.2f} | {ratio:.2f} |")
    lines += ["", f"Median ratio over {len(rows)} grids: **{np.median(ratios):.2f}**, worst {max(ratios):.2f}.", "",
              "## Local planner (30-node collocation QP, OSQP, warm-started)", "",
              f"400 receding-horizon solves while a double integrator follows random waypoints: median "
              f"**{med:.3f} ms**, 95th percentile {p95:.3f} ms, max {mx:.3f} ms (target: median <= 1 ms).", ""]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
