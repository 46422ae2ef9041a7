"""OnlineMapper in a physics loop: rates kept, maps from the estimate, the robot standing under
its torque limits while it looks at a window."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from jumpnav.mapping.online import OnlineMapper
from jumpnav.perception import TrackingCameraParams
from jumpnav.robot.params import load_params
from jumpnav.sim.actuation import TorqueLimiter
from jumpnav.sim.indexing import RobotIndex
from jumpnav.world import build_world_model, load_world, world_params

WORLDS = Path(__file__).resolve().parents[2] / "worlds"


def test_standing_robot_maps_the_window_ahead():
    w = load_world(WORLDS / "window-ahead.yaml")
    params = world_params(w, load_params())
    m = build_world_model(w, load_params())
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    idx = RobotIndex.from_model(m)
    lim = TorqueLimiter(params)
    q_ref = idx.joint_pos(d).copy()
    om = OnlineMapper(m, w.bounds_m, tracking=TrackingCameraParams.perfect(), seed=0)
    frames = 0
    for _ in range(int(0.5 / m.opt.timestep)):  # 0.5 s, PD on the joints around the home pose
        tau = 60.0 * (q_ref - idx.joint_pos(d)) - 1.5 * idx.joint_vel(d)
        idx.set_torques(d, lim.clamp(tau, idx.joint_vel(d)))
        mujoco.mj_step(m, d)
        frames += om.update(d) is not None
    assert d.xpos[m.body("trunk").id][2] > 0.8 * params.standing_height_m()  # it stood
    assert frames == 8  # 15 Hz over 0.5 s: t = 0, 1/15, ..., 7/15
    est = om.state_estimate()
    assert d.time - 1 / 200 <= om.pose.time_s <= d.time  # the tracking camera runs at 200 Hz
    np.testing.assert_allclose(est[:3], d.xpos[m.body("trunk").id], atol=0.01)  # (perfect, standing)
    maps = om.maps()
    win = w.windows[0]
    h, c = maps.opening_near(*win.center_m)
    assert abs(h - win.sill_m) <= 0.05  # the sill, 1.3 m ahead, is seen from standing
    assert maps.free()[maps.grid.cell_of(1.5, 1.0)]  # the floor in front of it is free
