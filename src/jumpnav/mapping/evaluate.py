"""Maps of a known world, and how well a scanned map matches them (tests, benchmarks).

The reference is exact geometry: every cell rectangle is intersected with every obstacle
solid's footprint with shapely, and each column's solids are stacked with the same rule as
:mod:`jumpnav.mapping.terrain` (a gap of ``min_room_m`` separates an overhead surface).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from jumpnav.mapping.grid import GridSpec
from jumpnav.mapping.terrain import TerrainMaps, TerrainParams
from jumpnav.world.model import Solid, World


def cell_boxes(grid: GridSpec) -> np.ndarray:
    """(rows, cols) shapely boxes of every cell."""
    res = grid.resolution_m
    X, Y = grid.centers()
    return shapely.box(X - res / 2, Y - res / 2, X + res / 2, Y + res / 2)


def solid_overlap(grid: GridSpec, solid: Solid) -> np.ndarray:
    """(rows, cols) area of each cell under the solid's footprint [m^2]."""
    return shapely.area(shapely.intersection(cell_boxes(grid), shapely.Polygon(solid.footprint())))


def centre_under(grid: GridSpec, solid: Solid) -> np.ndarray:
    """(rows, cols) bool: cells whose centre is under the solid (strictly inside its footprint)."""
    X, Y = grid.centers()
    return solid.contains_xy(X, Y, margin_m=-1e-6)


def open_crossings(maps: TerrainMaps, solid: Solid, step_m: float | None = None) -> int:
    """How many straight crossings of the solid's footprint run on FREE cells only.

    Crossings are segments across the footprint along its two axes, every half cell (strictly
    inside it); each is sampled every quarter cell and looked up in the occupancy map. An obstacle the planner
    cannot pass has none (a wall with a hole, or a box with a free lane through it, has some).
    """
    g = maps.grid
    step = step_m or g.resolution_m / 2
    c, s = np.cos(solid.yaw_rad), np.sin(solid.yaw_rad)
    ax = (np.array([c, s]), np.array([-s, c]))
    hx, hy = solid.half_size_m[0], solid.half_size_m[1]
    free = maps.free()
    n_open = 0
    for along, across, h_al, h_ac in ((ax[0], ax[1], hx, hy), (ax[1], ax[0], hy, hx)):
        for off in np.arange(-h_ac + step / 2, h_ac, step):  # lines strictly inside the footprint
            t = np.arange(-h_al, h_al + 1e-9, g.resolution_m / 4)
            pts = np.array(solid.center_m[:2]) + off * across + t[:, None] * along
            inside = g.contains(pts[:, 0], pts[:, 1])
            if not inside.all():
                continue
            r, cc = g.cell_of(pts[:, 0], pts[:, 1])
            n_open += bool(free[r, cc].all())
    return n_open


@dataclass(frozen=True)
class TruthMaps:
    """Exact per-cell height and clearance of a world ([m]; clearance inf where none)."""

    grid: GridSpec
    height: np.ndarray
    clearance: np.ndarray


def truth_maps(world: World, grid: GridSpec, params: TerrainParams = TerrainParams(),
               min_overlap_m2: float = 1e-9) -> TruthMaps:
    """Height/clearance of every cell from the world's solids (cells touching a solid by more
    than ``min_overlap_m2`` carry it)."""
    solids = world.solids()
    over = [solid_overlap(grid, s) > min_overlap_m2 for s in solids]
    height = np.zeros(grid.shape)
    clearance = np.full(grid.shape, np.inf)
    for r in range(grid.rows):
        for c in range(grid.cols):
            iv = sorted((s.z_bottom_m, s.z_top_m) for s, o in zip(solids, over) if o[r, c])
            top = 0.0
            for lo, hi in iv:
                if lo - top >= params.min_room_m:
                    clearance[r, c] = lo
                    break
                top = max(top, hi)
            height[r, c] = top
    return TruthMaps(grid, height, clearance)


def compare_to_world(maps: TerrainMaps, world: World, height_tol_m: float = 0.05,
                     phantom_margin_cells: int = 1) -> dict:
    """Scores of a scanned map against the world it was scanned in.

    * per box: cells whose centre is under it, how many are OCCUPIED / FREE / UNKNOWN, the
      largest height error on its observed cells, and its :func:`open_crossings` (thin walls
      whose cells straddle the footprint's edges are judged by these);
    * per window: its lower-bar cells (height = sill, clearance = head), post cells
      (OCCUPIED), and the opening as :meth:`TerrainMaps.opening_near` reads it at five points
      across it (height = sill, clearance = head), each with the largest error;
    * phantoms: observed cells with an obstacle (height > 0) or OCCUPIED that are farther than
      ``phantom_margin_cells`` from every solid.
    """
    grid = maps.grid
    res = grid.resolution_m
    jump = maps.params.jumpable_height_m
    known = maps.known()
    out: dict = {"boxes": [], "windows": []}
    near = np.zeros(grid.shape, dtype=bool)
    for s in world.solids():
        grown = Solid(s.name, s.center_m, (s.half_size_m[0] + phantom_margin_cells * res,
                                           s.half_size_m[1] + phantom_margin_cells * res, s.half_size_m[2]), s.yaw_rad)
        near |= solid_overlap(grid, grown) > 1e-9
    for b in world.boxes:
        (s,) = b.solids()
        under = centre_under(grid, s)
        kn = under & known
        err = np.abs(maps.cell_height[kn] - b.height_m) if kn.any() else np.array([])
        out["boxes"].append({
            "name": b.name, "height_m": b.height_m, "cells": int(under.sum()),
            "occupied": int((under & maps.occupied()).sum()), "free": int((under & maps.free()).sum()),
            "unknown": int((under & ~known).sum()), "max_height_error_m": float(err.max()) if err.size else float("nan"),
            "height_ok": bool(err.size and err.max() <= height_tol_m), "should_be_occupied": b.height_m > jump,
            "open_crossings": open_crossings(maps, s),
        })
    for w in world.windows:
        parts = {s.name.removeprefix(f"{w.name}_"): s for s in w.solids()}
        rec: dict = {"name": w.name}
        if "lower_bar" in parts:
            s = parts["lower_bar"]
            ov = solid_overlap(grid, s)
            bar = (ov >= 0.2 * min(res * res, 4 * s.half_size_m[0] * s.half_size_m[1])) & known
            # only the bar's length between the posts (cells clear of the posts)
            for post in ("post_left", "post_right"):
                bar &= ~(solid_overlap(grid, parts[post]) > 1e-9)
            hs = maps.cell_height[bar]
            cs = maps.cell_clearance[bar]
            rec["sill_cells"] = int(bar.sum())
            rec["sill_max_error_m"] = float(np.max(np.abs(hs - w.sill_m))) if hs.size else float("nan")
            rec["head_max_error_m"] = float(np.max(np.abs(cs - w.head_m))) if cs.size else float("nan")
            rec["sill_free"] = int((bar & maps.free()).sum())
        # what a jump planner reads: the opening near points across it (radius one cell)
        a = w.across()
        probe = [np.array(w.center_m) + t * a for t in np.linspace(-(w.width_m / 2 - res), w.width_m / 2 - res, 5)]
        got = [maps.opening_near(float(p[0]), float(p[1]), res) for p in probe]
        rec["opening_sill_max_error_m"] = float(max(abs(h - w.sill_m) for h, _ in got))
        rec["opening_head_max_error_m"] = float(max(abs(c - w.head_m) for _, c in got))
        posts = np.zeros(grid.shape, dtype=bool)
        for post in ("post_left", "post_right"):
            s = parts[post]
            posts |= solid_overlap(grid, s) >= 0.2 * min(res * res, 4 * s.half_size_m[0] * s.half_size_m[1])
        rec["post_cells"] = int(posts.sum())
        rec["post_occupied"] = int((posts & maps.occupied()).sum())
        out["windows"].append(rec)
    obstacle_seen = known & (np.nan_to_num(maps.cell_height) > 0)
    out["phantom_obstacle_cells"] = int((obstacle_seen & ~near).sum())
    out["phantom_occupied_cells"] = int((maps.occupied() & ~near).sum())
    out["known_cells"] = int(known.sum())
    out["cells"] = int(known.size)
    return out
