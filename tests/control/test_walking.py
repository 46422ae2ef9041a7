"""The walking controller in MuJoCo (3D robot, torque limits every step): tracking, standing,
catching a moving robot, stopping at a yaw, standing up, falls, bad commands."""

import math
import warnings

import mujoco
import numpy as np
import pytest

from jumpnav.runs.walk_sim import constant_command, lay_down, make_scene, simulate_walk
from jumpnav.control.walking import CommandClippedWarning, VelocityCommand, WalkingController
from jumpnav.rotations import rpy_from_rotation
from jumpnav.errors import ParameterError
from jumpnav.robot.params import load_params
from jumpnav.sim.actuation import TorqueLimiter


@pytest.fixture(scope="module")
def params():
    return load_params()


class Loop:
    """The caller's 1 kHz MuJoCo loop, as the navigation would write it."""

    def __init__(self, params, model, data):
        self.model, self.data = model, data
        self.ctrl = WalkingController(params, model)
        self.limiter = TorqueLimiter(params)
        self.t = 0.0
        self.ctrl.reset(data, self.t)

    def run(self, seconds, cmd=VelocityCommand()):
        idx = self.ctrl.idx
        for _ in range(int(round(seconds * 1000))):
            tau = self.ctrl.compute(self.data, self.t, cmd)
            self.data.ctrl[idx.actuator_id] = self.limiter.clamp(tau, self.data.qvel[idx.dof_adr])
            mujoco.mj_step(self.model, self.data, nstep=2)
            self.t += 0.001
            assert self.ctrl.fall is None, f"fell: {self.ctrl.fall}"

    def pose(self):
        i = self.ctrl.idx
        return self.data.qpos[i.root_qpos_adr:i.root_qpos_adr + 3].copy(), rpy_from_rotation(
            self.data.xmat[i.trunk_body].reshape(3, 3))


def test_tracks_half_a_metre_per_second(params):
    log = simulate_walk(params, constant_command(VelocityCommand(0.5, 0.0, 0.0)), 5.0, stand_first_s=0.3)
    assert log.fall is None
    err = log.rms_errors(after_s=1.0)
    assert err["vx_rms_error"] <= 0.05, err
    assert err["vy_rms_error"] <= 0.05 and err["yaw_rate_rms_error"] <= 0.1, err
    assert log.position[-1, 0] - log.position[0, 0] == pytest.approx(0.5 * 5.0, abs=0.25)
    assert log.solve_failures == 0 and log.sim_warnings == 0


def test_stands_three_seconds_without_drift(params):
    model, data = make_scene(params)
    loop = Loop(params, model, data)
    p0, r0 = loop.pose()
    loop.run(3.0)
    p1, r1 = loop.pose()
    assert np.linalg.norm(p1[:2] - p0[:2]) < 0.01
    assert abs(p1[2] - params.standing_height_m()) < 0.01
    assert np.max(np.abs(np.degrees(r1 - r0))) < 1.0
    assert loop.ctrl.standing_still()


def test_catches_a_moving_perturbed_robot_in_stand_mode(params):
    """What the jump controller hands back after landing: roughly standing, still moving."""
    model, data = make_scene(params)
    data.qvel[0:3] = [0.4, -0.2, -0.3]
    data.qvel[3:6] = [0.8, -0.6, 0.5]
    data.qpos[7:19] += np.random.default_rng(0).normal(0.0, 0.08, 12)
    mujoco.mj_forward(model, data)
    loop = Loop(params, model, data)
    assert loop.ctrl.mode == "stand"
    loop.run(2.0)
    _, rpy = loop.pose()
    assert loop.ctrl.standing_still()
    assert np.max(np.abs(np.degrees(rpy[:2]))) < 2.0


def test_stops_at_a_commanded_yaw_and_stays(params):
    model, data = make_scene(params)
    loop = Loop(params, model, data)
    loop.ctrl.set_mode("walk")
    loop.run(1.5, VelocityCommand(0.4, 0.0, 0.4))
    loop.ctrl.set_mode("stand", yaw=1.0)
    for _ in range(60):
        loop.run(0.1)
        if loop.ctrl.standing_still():
            break
    assert loop.ctrl.mode == "stand" and loop.ctrl.standing_still()
    p0, r0 = loop.pose()
    assert abs(math.degrees(r0[2] - 1.0)) < 2.0
    loop.run(2.0)
    p1, r1 = loop.pose()
    assert np.linalg.norm(p1 - p0) < 0.02
    assert np.max(np.abs(np.degrees(r1 - r0))) < 2.0


def test_stands_up_from_lying(params):
    model, data = make_scene(params)
    lay_down(model, data, params)
    loop = Loop(params, model, data)
    assert loop.ctrl.mode == "standup"
    loop.run(2.5)
    p, rpy = loop.pose()
    assert loop.ctrl.mode == "stand"
    assert abs(p[2] - params.standing_height_m()) < 0.015
    assert np.max(np.abs(np.degrees(rpy[:2]))) < 2.0


def _push(force_n, t0=1.0, dur=0.15):
    return lambda t: np.array([0.0, force_n, 0.0, 0.0, 0.0, 0.0]) if t0 <= t < t0 + dur else np.zeros(6)


def test_hard_push_is_detected_as_a_fall(params):
    log = simulate_walk(params, constant_command(VelocityCommand(0.3, 0.0, 0.0)), 2.5, push=_push(700.0))
    assert log.fall is not None
    assert log.fall_time_s > 1.0


def test_light_push_is_not_a_fall(params):
    log = simulate_walk(params, constant_command(VelocityCommand(0.3, 0.0, 0.0)), 2.5, push=_push(30.0))
    assert log.fall is None


def test_bad_commands(params):
    with pytest.raises(ParameterError, match="finite"):
        VelocityCommand(float("nan"), 0.0, 0.0)
    with pytest.raises(ParameterError, match="finite"):
        VelocityCommand(0.0, float("inf"), 0.0)
    model, data = make_scene(params)
    ctrl = WalkingController(params, model)
    with pytest.raises(ParameterError, match="reset"):
        ctrl.compute(data, 0.0, VelocityCommand())
    ctrl.reset(data)
    with pytest.raises(ParameterError, match="modes are"):
        ctrl.set_mode("run")
    with pytest.raises(ParameterError, match="VelocityCommand"):
        ctrl.compute(data, 0.0, (0.5, 0.0, 0.0))
    ctrl.set_mode("walk")
    with pytest.warns(CommandClippedWarning, match="vx 9 clipped"):
        fast = VelocityCommand(9.0, 0.0, 0.0)
        tau = ctrl.compute(data, 0.001, fast)
    assert np.all(np.isfinite(tau))
    # clipped to the limit, not below it (the torques of the first tick do not yet show the command)
    assert ctrl.s.limits.clip(fast)[0] == VelocityCommand(ctrl.s.limits.vx_forward_m_s, 0.0, 0.0) == \
        VelocityCommand(2.0, 0.0, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ctrl.compute(data, 0.1, VelocityCommand(0.3, 0.0, 0.0))  # within limits: no warning
