"""Standing in MuJoCo with a joint PD at the home pose: the simplest physics check of the robot."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from jumpnav.control.joint_pd import STAND_KD, STAND_KP, joint_pd
from jumpnav.robot.mjcf import build_scene_model, home_qpos
from jumpnav.robot.params import RobotParams
from jumpnav.sim.actuation import TorqueLimiter
from jumpnav.sim.indexing import RobotIndex
from jumpnav.sim.stepping import CONTROL_DT_S, Stepper


@dataclass(frozen=True)
class StandResult:
    duration_s: float
    final_height_m: float
    max_tilt_deg: float
    max_torque_nm: float
    warnings: int


def simulate_stand(params: RobotParams, duration_s: float = 2.0, kp: float = STAND_KP, kd: float = STAND_KD,
                   torque_noise_nm: float = 0.0, seed: int = 0) -> StandResult:
    """Hold the home pose with a joint PD (optionally with noisy torques) and report."""
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    idx = RobotIndex.from_model(model)
    stepper = Stepper(model, data, idx, TorqueLimiter(params))
    q_des = home_qpos(params)[7:]
    rng = np.random.default_rng(seed)
    max_tilt = 0.0
    max_tau = 0.0
    for _ in range(round(duration_s / CONTROL_DT_S)):
        q, qd = idx.joint_pos(data), idx.joint_vel(data)
        tau = joint_pd(q, qd, q_des, 0.0, kp, kd) + rng.normal(0.0, torque_noise_nm, 12) * (torque_noise_nm > 0)
        tau = stepper.tick(tau)
        zaxis = data.xmat[idx.trunk_body].reshape(3, 3)[:, 2]
        max_tilt = max(max_tilt, float(np.degrees(np.arccos(np.clip(zaxis[2], -1, 1)))))
        max_tau = max(max_tau, float(np.max(np.abs(tau))))
    return StandResult(
        duration_s=duration_s,
        final_height_m=float(data.qpos[idx.root_qpos_adr + 2]),
        max_tilt_deg=max_tilt,
        max_torque_nm=max_tau,
        warnings=int(sum(w.number for w in data.warning)),
    )
