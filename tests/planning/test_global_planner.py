"""Inflation, the window exception, and the waypoint ahead on the path."""

import numpy as np
import pytest

from jumpnav.planning.global_planner import GlobalPlanner, GlobalPlannerConfig, inflate, waypoint_ahead

ORIGIN = (0.0, 0.0)


def wall_with_window(h=60, w=80, wall_col=40, gap=(27, 34)):
    """A wall along y at x = 4 m, with a 0.7 m gap whose floor is a sill (jumpable)."""
    occ = np.zeros((h, w), bool)
    jump = np.zeros((h, w), bool)
    occ[:, wall_col] = True
    occ[gap[0]:gap[1], wall_col] = False
    jump[gap[0]:gap[1], wall_col] = True
    return occ, jump


def test_inflation_radius():
    occ = np.zeros((21, 21), bool)
    occ[10, 10] = True
    b = inflate(occ, None, GlobalPlannerConfig())
    assert b[10, 14] and not b[10, 15]       # edge 0.35 m blocked, 0.45 m free
    assert b[13, 13] and not b[14, 13]       # edge 0.37 m blocked, 0.45 m free


def test_window_closed_without_jumpable_cells_open_with_them():
    occ, jump = wall_with_window()
    gp = GlobalPlanner()
    assert not gp.plan(occ, None, ORIGIN, (1.0, 3.0), (7.0, 3.0)).found
    p = gp.plan(occ, jump, ORIGIN, (1.0, 3.0), (7.0, 3.0))
    assert p.found
    crossing = p.xy[np.argmin(np.abs(p.xy[:, 0] - 4.05))]
    assert 2.7 <= crossing[1] <= 3.4
    assert p.length_m == pytest.approx(6.0, abs=0.3)


def test_goal_in_obstacle_and_outside():
    occ = np.zeros((30, 30), bool)
    occ[20:25, 20:25] = True
    gp = GlobalPlanner()
    assert "occupied" in gp.plan(occ, None, ORIGIN, (0.5, 0.5), (2.25, 2.25)).reason
    assert "outside" in gp.plan(occ, None, ORIGIN, (0.5, 0.5), (3.5, 1.0)).reason


def test_start_inside_inflation_still_plans():
    occ = np.zeros((30, 30), bool)
    occ[:, 15] = True
    occ[:5, 15] = False
    p = GlobalPlanner().plan(occ, None, ORIGIN, (1.35, 2.0), (1.0, 2.8))
    assert p.found


def test_waypoint_ahead():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    wp, s = waypoint_ahead(path, (0.2, 0.1), 0.3)
    np.testing.assert_allclose(wp, [0.5, 0.0])
    wp, _ = waypoint_ahead(path, (0.9, 0.0), 0.3)
    np.testing.assert_allclose(wp, [1.0, 0.2], atol=1e-12)
    wp, _ = waypoint_ahead(path, (1.0, 0.95), 0.3)
    np.testing.assert_allclose(wp, [1.0, 1.0])
