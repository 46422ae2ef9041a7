"""The local planner respects its limits and reaches a reachable waypoint."""

import math

import numpy as np
import pytest

from jumpnav.errors import ParameterError
from jumpnav.planning.local_planner import LocalPlanner, LocalPlannerConfig


def rollout(lp, pose, wp, yaw_des, steps=300, dt=0.05):
    vb = np.zeros(3)
    plans = []
    for _ in range(steps):
        pl = lp.solve(pose, vb, wp, yaw_des)
        plans.append(pl)
        vb = np.array([pl.vx_mps, pl.vy_mps, pl.yaw_rate_rps])
        c, s = math.cos(pose[2]), math.sin(pose[2])
        pose = pose + dt * np.array([c * vb[0] - s * vb[1], s * vb[0] + c * vb[1], vb[2]])
    return pose, plans


@pytest.mark.parametrize("wp,yaw", [((2.0, 1.0), math.atan2(1, 2)), ((-0.5, 0.8), 2.0), ((0.0, -1.5), -1.57)])
def test_reaches_a_reachable_waypoint_within_limits(wp, yaw):
    cfg = LocalPlannerConfig()
    lp = LocalPlanner(cfg)
    pose, plans = rollout(lp, np.array([0.0, 0.0, 0.3]), np.array(wp), yaw)
    assert np.linalg.norm(pose[:2] - wp) < 0.03
    assert abs((pose[2] - yaw + math.pi) % (2 * math.pi) - math.pi) < 0.03
    tol = 1e-9  # commands are clipped exactly
    for pl in plans:
        assert -cfg.vx_backward_max_mps - tol <= pl.vx_mps <= cfg.vx_forward_max_mps + tol
        assert abs(pl.vy_mps) <= cfg.vy_max_mps + tol
        assert abs(pl.yaw_rate_rps) <= cfg.yaw_rate_max_rps + tol
        # every node of the plan, within OSQP's tolerance (eps 1e-3): speed and acceleration
        # limits in the frame of the plan's start
        tol = 5e-3
        c, s = math.cos(pl.p[0, 2]), math.sin(pl.p[0, 2])
        vb = np.column_stack([c * pl.v[:, 0] + s * pl.v[:, 1], -s * pl.v[:, 0] + c * pl.v[:, 1], pl.v[:, 2]])
        assert np.all(vb[1:, 0] <= cfg.vx_forward_max_mps + tol) and np.all(vb[1:, 0] >= -cfg.vx_backward_max_mps - tol)
        assert np.all(np.abs(vb[1:, 1]) <= cfg.vy_max_mps + tol)
        acc = np.diff(vb, axis=0) / (pl.t[1] - pl.t[0])
        assert np.all(np.abs(acc[:, :2]) <= cfg.accel_max_mps2 + 0.15)
        assert np.all(np.abs(acc[:, 2]) <= cfg.yaw_accel_max_rps2 + 0.15)
        assert np.all(np.abs(pl.v[1:, 2]) <= cfg.yaw_rate_max_rps + tol)
        tol = 1e-9


def test_far_waypoint_runs_at_the_forward_limit():
    """(The solve time is a benchmark figure: benchmarks/planning.py, median against its 1 ms target.)"""
    cfg = LocalPlannerConfig()
    lp = LocalPlanner(cfg)
    pose, plans = rollout(lp, np.zeros(3), np.array([20.0, 0.0]), 0.0, steps=80)
    assert plans[-1].vx_mps == pytest.approx(cfg.vx_forward_max_mps, abs=0.01)


def test_plan_shape_and_collocation():
    lp = LocalPlanner()
    pl = lp.solve(np.zeros(3), np.zeros(3), np.array([1.0, 0.0]), 0.0)
    assert pl.p.shape == (30, 3) and pl.t[-1] == pytest.approx(1.0)
    h = pl.t[1]
    np.testing.assert_allclose(np.diff(pl.p, axis=0), h / 2 * (pl.v[1:] + pl.v[:-1]), atol=1e-3)


def test_bad_input():
    lp = LocalPlanner()
    with pytest.raises(ParameterError):
        lp.solve(np.array([0.0, np.nan, 0.0]), np.zeros(3), np.zeros(2), 0.0)
    with pytest.raises(ParameterError):
        LocalPlannerConfig(nodes=2)
    with pytest.raises(ParameterError):
        LocalPlannerConfig(accel_max_mps2=-1.0)
