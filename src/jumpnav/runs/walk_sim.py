"""Run the walking controller in MuJoCo and log what happened (the physics behind ``jumpnav walk``).

The loop is the one a caller of :class:`~jumpnav.control.walking.WalkingController` writes:
``tau = ctrl.compute(data, t, cmd)``, then one :meth:`jumpnav.sim.stepping.Stepper.tick` (the
torque limits, two 0.5 ms physics steps at 1 kHz control). Measured velocities are the trunk's, in its
heading frame; a fall ends the run and is reported.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import mujoco
import numpy as np

from jumpnav.control.fall import fall_reason
from jumpnav.control.walking import VelocityCommand, WalkingController, WalkingSettings
from jumpnav.rotations import rpy_from_rotation
from jumpnav.errors import ParameterError
from jumpnav.robot.mjcf import build_scene_model
from jumpnav.robot.params import LEGS, RobotParams
from jumpnav.sim.actuation import TorqueLimiter
from jumpnav.sim.stepping import CONTROL_DT_S, Stepper

CONTROL_HZ = 1.0 / CONTROL_DT_S
"""Default leg-control rate [Hz]; 500 Hz also works."""
SLIP_SPEED_M_S = 0.25    # a stance foot on the floor moving faster than this is slipping
SLIP_MIN_S = 0.005       # for at least 5 ms

CommandFn = Callable[[float], VelocityCommand]
_STAND_COMMAND = VelocityCommand()


@dataclass
class WalkLog:
    """Per-tick log (one row per control tick) of a walking run and its summary facts."""

    t: np.ndarray
    cmd: np.ndarray            # (n, 3) commanded vx, vy, yaw rate (after clipping)
    measured: np.ndarray       # (n, 3) measured vx, vy (heading frame), yaw rate
    position: np.ndarray       # (n, 3) trunk origin [m]
    rpy: np.ndarray            # (n, 3) [rad]
    mode: list[str]
    fall: str | None
    fall_time_s: float | None
    foot_slips: int
    sim_time_s: float
    wall_time_s: float
    cpu_time_s: float
    solve_times_s: list[float] = field(default_factory=list)
    build_times_s: list[float] = field(default_factory=list)
    solve_failures: int = 0
    sim_warnings: int = 0

    def rms_errors(self, after_s: float = 1.0) -> dict[str, float]:
        """RMS of measured - commanded over t >= after_s (the steady part)."""
        m = self.t >= after_s
        if not np.any(m):
            raise ParameterError(f"run of {self.sim_time_s:g} s has no samples after {after_s:g} s")
        e = self.measured[m] - self.cmd[m]
        r = np.sqrt(np.mean(e * e, axis=0))
        return {"vx_rms_error": float(r[0]), "vy_rms_error": float(r[1]), "yaw_rate_rms_error": float(r[2])}


def constant_command(cmd: VelocityCommand) -> CommandFn:
    return lambda t: cmd


def random_commands(seed: int, period_s: float = 2.0, vx_max: float = 0.8, vy_max: float = 0.3,
                    yaw_rate_max: float = 1.5, duration_s: float = 60.0) -> CommandFn:
    """Uniform random commands changing every period_s, drawn from a seeded generator."""
    rng = np.random.default_rng(seed)
    n = int(np.ceil(duration_s / period_s)) + 1
    table = np.column_stack([rng.uniform(-vx_max, vx_max, n), rng.uniform(-vy_max, vy_max, n),
                             rng.uniform(-yaw_rate_max, yaw_rate_max, n)])

    cmds = [VelocityCommand(*row) for row in table.tolist()]

    def fn(t: float) -> VelocityCommand:
        return cmds[min(int(t // period_s), n - 1)]
    return fn


def make_scene(params: RobotParams) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return model, data


def lay_down(model: mujoco.MjModel, data: mujoco.MjData, params: RobotParams) -> None:
    """Put the robot lying on the floor: legs folded, dropped with limp joints, settled 1 s."""
    from jumpnav.sim.indexing import RobotIndex
    idx = RobotIndex.from_model(model)
    data.qpos[idx.root_qpos_adr + 2] = 0.12
    data.qpos[idx.qpos_adr] = np.tile([0.0, -1.3, 2.7], 4)
    data.qvel[:] = 0.0
    data.ctrl[:] = 0.0
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=int(1.0 / model.opt.timestep))
    data.time = 0.0


def simulate_walk(params: RobotParams, command: CommandFn, duration_s: float, *, start: str = "stand",
                  stand_first_s: float = 0.0, settings: WalkingSettings | None = None,
                  push: Callable[[float], np.ndarray] | None = None, stop_on_fall: bool = True,
                  frame_cb: Callable[[mujoco.MjModel, mujoco.MjData, float], None] | None = None,
                  control_hz: float = CONTROL_HZ) -> WalkLog:
    """Walk for duration_s [s] under command(t) (after stand_first_s of standing).

    ``start``: "stand" (home keyframe) or "lying" (stand up first). ``push(t)`` returns a 6-vector
    applied to the trunk as xfrc_applied (force, torque in world), for disturbance tests.
    """
    if control_hz not in (500.0, 1000.0):
        raise ParameterError(f"control_hz must be 500 or 1000, got {control_hz!r}")
    dt = 1.0 / control_hz
    if start not in ("stand", "lying"):
        raise ParameterError(f"start must be 'stand' or 'lying', got {start!r}")
    if not (np.isfinite(duration_s) and duration_s > 0):
        raise ParameterError(f"duration must be finite and > 0 s, got {duration_s!r}")
    model, data = make_scene(params)
    if start == "lying":
        lay_down(model, data, params)
    ctrl = WalkingController(params, model, settings)
    ctrl.reset(data, 0.0)
    idx = ctrl.idx
    stepper = Stepper(model, data, idx, TorqueLimiter(params), dt_s=dt)
    n = int(round((duration_s + stand_first_s) / dt))
    slip_ticks_min = max(1, round(SLIP_MIN_S / dt))
    slip_step2 = (SLIP_SPEED_M_S * dt) ** 2          # squared foot travel per tick at the slip speed
    floor_z = params.leg.foot_radius_m + 0.003       # foot-ball centre this low: on the floor
    foot_sites = [model.site(f"{leg}_foot_site").id for leg in LEGS]
    t_log, cmd_log, meas, pos, rpys, modes = [], [], [], [], [], []
    slip_ticks = np.zeros(4, dtype=int)
    slips = 0
    prev_feet = data.site_xpos[foot_sites].copy()
    fall, fall_t = None, None
    last_cmd, last_arr = None, None
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    for k in range(n):
        t = k * dt
        walking = t >= stand_first_s
        cmd = command(t - stand_first_s) if walking else _STAND_COMMAND
        if walking and ctrl.requested_mode != "walk" and ctrl.mode != "standup":
            ctrl.set_mode("walk")
        tau = ctrl.compute(data, t, cmd)
        if push is not None:
            data.xfrc_applied[idx.trunk_body] = push(t)
        stepper.tick(tau)
        if frame_cb is not None:
            frame_cb(model, data, t)
        R = data.xmat[idx.trunk_body].reshape(3, 3)
        rpy = rpy_from_rotation(R)
        v = data.qvel[idx.root_dof_adr:idx.root_dof_adr + 3]
        c, s = math.cos(rpy[2]), math.sin(rpy[2])
        yaw_rate = float(R[2] @ data.qvel[idx.root_dof_adr + 3:idx.root_dof_adr + 6])
        feet = data.site_xpos[foot_sites]
        d = feet[:, :2] - prev_feet[:, :2]
        prev_feet = feet
        sl = (feet[:, 2] < floor_z) & ((d * d).sum(axis=1) > slip_step2) & ctrl.stance_feet
        slip_ticks = np.where(sl, slip_ticks + 1, 0)
        slips += int(np.count_nonzero(slip_ticks == slip_ticks_min))
        if walking:
            t_log.append(t - stand_first_s)
            if cmd is not last_cmd:
                last_cmd, last_arr = cmd, ctrl.s.limits.clip(cmd)[0].as_array()
            cmd_log.append(last_arr)
            meas.append([c * v[0] + s * v[1], -s * v[0] + c * v[1], yaw_rate])
        pos.append(data.qpos[idx.root_qpos_adr:idx.root_qpos_adr + 3].copy())
        rpys.append(rpy)
        modes.append(ctrl.mode)
        if fall is None and ctrl.mode != "standup":
            fall = fall_reason(float(data.qpos[idx.root_qpos_adr + 2]), R, ctrl.s.fall)
            if fall is not None:
                fall_t = t
                if stop_on_fall:
                    break
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    return WalkLog(t=np.array(t_log), cmd=np.array(cmd_log).reshape(-1, 3), measured=np.array(meas).reshape(-1, 3),
                   position=np.array(pos), rpy=np.array(rpys), mode=modes, fall=fall, fall_time_s=fall_t,
                   foot_slips=slips, sim_time_s=float(data.time), wall_time_s=wall, cpu_time_s=cpu,
                   solve_times_s=list(ctrl.solve_times_s), build_times_s=list(ctrl.build_times_s),
                   solve_failures=ctrl.solve_failures, sim_warnings=int(sum(w.number for w in data.warning)))
