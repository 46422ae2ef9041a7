"""The MuJoCo scene of a world: named geoms where the world file says, robot at the start."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from jumpnav.robot.mjcf import WORLD_CONAFFINITY, WORLD_CONTYPE
from jumpnav.robot.params import load_params
from jumpnav.world import build_world_model, load_world, obstacle_geom_ids, obstacle_geom_names, world_from_dict

WORLDS = Path(__file__).resolve().parents[2] / "worlds"


@pytest.fixture(scope="module")
def rotated():
    return world_from_dict({
        "bounds": [0, 0, 5, 4], "start": [1.0, 2.0, 0.7], "goal": [4, 2],
        "obstacles": [{"box": {"center": [3.0, 1.0], "size": [0.4, 1.0, 0.5], "yaw": 0.5}},
                      {"window": {"center": [2.5, 2.5], "yaw": 1.0, "width": 0.6, "sill": 0.1, "head": 0.5,
                                  "depth": 0.05}}]}, "rotated.yaml")


def test_scene_geoms_match_the_world_solids(rotated):
    m = build_world_model(rotated, load_params())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    ids = obstacle_geom_ids(m, rotated)
    for gid, s in zip(ids, rotated.solids()):
        assert m.geom_contype[gid] == WORLD_CONTYPE and m.geom_conaffinity[gid] == WORLD_CONAFFINITY
        np.testing.assert_allclose(d.geom_xpos[gid], s.center_m, atol=1e-9)
        np.testing.assert_allclose(m.geom_size[gid], s.half_size_m, atol=1e-9)
        R = d.geom_xmat[gid].reshape(3, 3)
        assert math.atan2(R[1, 0], R[0, 0]) == pytest.approx(s.yaw_rad)
    assert len(ids) == len(obstacle_geom_names(rotated)) == 1 + 5


def test_ray_through_the_window_opening_passes_and_bars_block(rotated):
    """Cast rays with MuJoCo along the direction of travel: through the opening's centre
    nothing is hit near the window; at sill/2 and at the upper bar the window is hit."""
    m = build_world_model(rotated, load_params())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    win = rotated.windows[0]
    fwd = np.array([math.cos(win.yaw_rad), math.sin(win.yaw_rad), 0.0])
    names = set(n for n in obstacle_geom_names(rotated) if n.startswith("window_0"))
    geomid = np.zeros(1, np.int32)
    for z, should_hit in ((0.05, True), (0.3, False), (0.55, True)):
        p = np.array([*win.center_m, z]) - 0.5 * fwd
        dist = mujoco.mj_ray(m, d, p, fwd, None, 1, -1, geomid)
        hit = dist >= 0 and dist < 1.0 and mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, geomid[0]) in names
        assert hit == should_hit, (z, dist)


def test_robot_starts_at_start_pose_and_stands_still():
    w = load_world(WORLDS / "window-ahead.yaml")
    m = build_world_model(w, load_params())
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    x, y, yaw = w.start
    trunk = m.body("trunk").id
    np.testing.assert_allclose(d.xpos[trunk][:2], [x, y], atol=1e-9)
    R = d.xmat[trunk].reshape(3, 3)
    assert math.atan2(R[1, 0], R[0, 0]) == pytest.approx(yaw)
    # no robot geom starts inside an obstacle
    ids = set(obstacle_geom_ids(m, w).tolist())
    for i in range(d.ncon):
        assert d.contact[i].geom1 not in ids and d.contact[i].geom2 not in ids
