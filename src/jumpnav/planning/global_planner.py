"""Global planner (paper §V-B): A* on the 0.1 m occupancy grid with a 0.4 m inflation of the
occupied cells, replanned as the map grows, and the waypoint 0.3 m ahead of the robot.

Inputs are plain arrays (rows along y, columns along x, cell (0, 0) has its lower-left corner at
``origin``; world <-> cell conversions through :class:`jumpnav.mapping.grid.GridSpec`):

* ``occupied``: cells the robot can neither walk nor jump over (tall obstacles, and obstacles for
  which no verified jump exists, see :mod:`jumpnav.behavior.jump_library`); unknown cells are
  passed as free (an optimistic planner that replans as the map fills in).
* ``jumpable``: cells of low obstacles that a verified jump clears (a window's sill).

Inflation: every cell whose centre is closer than ``inflation_m`` (0.4 m) to an occupied cell
(its centre distance less half a cell) is blocked, as in
the paper. One exception, needed because a 0.70 m window between two posts would otherwise be
closed by the 0.4 m inflation of its posts: within ``inflation_m`` of a jumpable cell, only the
inner ``near_jump_radius_m`` (0.2 m, about the robot's half width) around occupied cells is
blocked. The robot crosses there only by a jump, which runs on a straight line through the
middle of the opening, perpendicular to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from jumpnav.errors import ParameterError
from jumpnav.mapping.grid import GridSpec
from jumpnav.planning.astar import astar_grid
from jumpnav.validation import require_positive


@dataclass(frozen=True)
class GlobalPlannerConfig:
    """resolution_m: grid cell size [m]; inflation_m: blocked band around occupied cells [m];
    near_jump_radius_m: the band kept next to a jumpable obstacle [m]; lookahead_m: distance of
    the waypoint ahead of the robot along the path [m]."""

    resolution_m: float = 0.1
    inflation_m: float = 0.4
    near_jump_radius_m: float = 0.2
    lookahead_m: float = 0.3

    def __post_init__(self):
        require_positive(self, ("resolution_m", "inflation_m", "near_jump_radius_m", "lookahead_m"))
        if self.near_jump_radius_m > self.inflation_m:
            raise ParameterError("GlobalPlannerConfig.near_jump_radius_m must be <= inflation_m")


def inflate(occupied: np.ndarray, jumpable: np.ndarray | None, cfg: GlobalPlannerConfig) -> np.ndarray:
    """Blocked cells for A*: occupied cells and their inflation band (see the module docstring)."""
    occ = np.asarray(occupied, dtype=bool)
    if not occ.any():
        return occ.copy()
    # distance [m] from each cell centre to the nearest occupied cell (centre distance less half
    # a cell: the distance to that cell's near edge along an axis)
    d_occ = (ndimage.distance_transform_edt(~occ) - 0.5) * cfg.resolution_m
    blocked = d_occ < cfg.inflation_m - 1e-9
    if jumpable is not None and np.any(jumpable):
        d_jump = ndimage.distance_transform_edt(~np.asarray(jumpable, dtype=bool)) * cfg.resolution_m
        near = d_jump <= cfg.inflation_m + 1e-9
        blocked &= ~(near & (d_occ >= cfg.near_jump_radius_m - 1e-9))
    return blocked | occ


@dataclass(frozen=True)
class GlobalPath:
    """A planned path: ``xy`` (K, 2) world points [m] from the robot to the goal (empty when no
    path exists), ``length_m``, and ``reason`` when it failed."""

    xy: np.ndarray
    length_m: float
    reason: str = ""

    @property
    def found(self) -> bool:
        return len(self.xy) > 0


class GlobalPlanner:
    """A* on an occupancy grid; :meth:`plan` from the robot's position to the goal."""

    def __init__(self, cfg: GlobalPlannerConfig | None = None):
        self.cfg = cfg or GlobalPlannerConfig()

    def plan(self, occupied: np.ndarray, jumpable: np.ndarray | None, origin, start_xy, goal_xy) -> GlobalPath:
        """Plan from ``start_xy`` to ``goal_xy`` [m]. A start inside the inflation band (the robot
        walked close to an obstacle) starts from the nearest unblocked cell; so does a goal."""
        occ = np.asarray(occupied, dtype=bool)
        blocked = inflate(occ, jumpable, self.cfg)
        grid = GridSpec((float(origin[0]), float(origin[1])), self.cfg.resolution_m, occ.shape)
        s = tuple(int(v) for v in grid.world_to_cell(start_xy[0], start_xy[1]))
        g = tuple(int(v) for v in grid.world_to_cell(goal_xy[0], goal_xy[1]))
        for name, cell in (("start", s), ("goal", g)):
            if not grid.contains_cell(*cell):
                return GlobalPath(np.zeros((0, 2)), math.inf, f"{name} {cell} outside the map")
        if occ[g]:
            return GlobalPath(np.zeros((0, 2)), math.inf, "goal lies in an occupied cell")
        free = ~blocked
        if not free.any():
            return GlobalPath(np.zeros((0, 2)), math.inf, "every cell is blocked")
        s2 = _nearest_free(free, s)
        g2 = _nearest_free(free, g)
        gp = astar_grid(blocked, s2, g2)
        if not gp.found:
            return GlobalPath(np.zeros((0, 2)), math.inf, "no path: every passage is blocked or too high to jump")
        xy = np.stack(grid.cell_to_world(gp.cells[:, 0], gp.cells[:, 1]), axis=1)
        xy = np.vstack([np.asarray(start_xy, float)[None, :2], xy[1:-1] if len(xy) > 2 else np.zeros((0, 2)),
                        np.asarray(goal_xy, float)[None, :2]])
        return GlobalPath(xy, float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))))


def _nearest_free(free: np.ndarray, cell: tuple[int, int]) -> tuple[int, int]:
    if free[cell]:
        return cell
    rr, cc = np.nonzero(free)
    k = int(np.argmin((rr - cell[0]) ** 2 + (cc - cell[1]) ** 2))
    return int(rr[k]), int(cc[k])


def waypoint_ahead(path_xy: np.ndarray, robot_xy, lookahead_m: float) -> tuple[np.ndarray, float]:
    """The point ``lookahead_m`` further along the path than the path point closest to the
    robot, and its arc length from the path's start. The goal when the path ends sooner."""
    p = np.asarray(path_xy, dtype=float)
    if len(p) == 0:
        raise ParameterError("waypoint_ahead: empty path")
    if len(p) == 1:
        return p[0].copy(), 0.0
    a, b = p[:-1], p[1:]
    ab = b - a
    seg_len = np.linalg.norm(ab, axis=1)
    t = np.clip(np.einsum("ij,ij->i", np.asarray(robot_xy, float)[:2] - a, ab) / np.maximum(seg_len**2, 1e-12), 0, 1)
    proj = a + t[:, None] * ab
    k = int(np.argmin(np.linalg.norm(proj - np.asarray(robot_xy, float)[:2], axis=1)))
    s_cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    s_target = s_cum[k] + t[k] * seg_len[k] + lookahead_m
    return point_at_arclength(p, s_target), float(min(s_target, s_cum[-1]))


def point_at_arclength(path_xy: np.ndarray, s: float) -> np.ndarray:
    p = np.asarray(path_xy, dtype=float)
    seg_len = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s_cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    if s >= s_cum[-1]:
        return p[-1].copy()
    if s <= 0:
        return p[0].copy()
    k = int(np.searchsorted(s_cum, s, side="right") - 1)
    u = (s - s_cum[k]) / max(seg_len[k], 1e-12)
    return p[k] + u * (p[k + 1] - p[k])
