"""A Cheetah-Software-style playback of MIT's ``jump.dat`` on any MuJoCo Mini Cheetah.

What MIT's jump controllers do with a DataReader file, and nothing more: a crouch from the
standing pose to the file's first sample (joint PD), then, sample by sample at 1 kHz, joint PD
on each leg to the file's hip and knee angles and rates with half the file's lumped torque as
feed-forward (abad held at zero), then a hold of the last sample's joints with the landing
gains. No trunk feedback, no contact sensing. The file's joint angles go to the robot unchanged,
so a file in Cheetah-Software's convention (:mod:`jumpnav.robot.leg`) fits any robot in it.

The robot's parts are found by name (``scene.naming``), so the same playback runs on jumpnav's
model and on a model somebody else wrote (:mod:`jumpnav.sim.external_robot`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from jumpnav.control.joint_pd import joint_pd
from jumpnav.robot.mjcf import home_qpos
from jumpnav.robot.params import RobotParams
from jumpnav.sim.actuation import TorqueLimiter
from jumpnav.sim.indexing import RobotIndex
from jumpnav.sim.jump_scene import WindowScene
from jumpnav.sim.stepping import ContactKinds, Stepper

DAT_DT_S = 0.001
"""Sample period of a DataReader file [s]."""
CROUCH_STEPS = 700
"""Samples of MIT's crouch to the first pose before the jump."""
HOLD_S = 1.5
"""How long the last pose is held after the file ends [s]."""
UPRIGHT_DEG = 20.0
"""Largest roll or pitch at the end of a playback that landed upright [deg]."""


@dataclass(frozen=True)
class PlaybackGains:
    """Joint PD of the playback [N m/rad, N m s/rad] and the feed-forward scale [-]
    (MIT: Kp 10, Kd 1 in the jump, Kp 20-25, Kd 1.5-2 on landing; tau/2 per leg)."""

    kp: float = 10.0
    kd: float = 1.0
    kp_land: float = 25.0
    kd_land: float = 2.0
    ff_scale: float = 1.0


@dataclass(frozen=True)
class PlaybackResult:
    """``success``: no window contact, past the window, upright, no body part on the floor."""

    success: bool
    window_contacts: int
    body_floor_contacts: int
    cleared: bool
    upright: bool
    final_tilt_deg: float


def _leg_targets(sample: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """12 joint angles, rates and feed-forward torques (one leg's) of one 22-value sample."""
    q, qd, tau = sample[0:7], sample[7:14], sample[14:18]
    front = ((0.0, q[3], q[4]), (0.0, qd[3], qd[4]), (0.0, tau[0] / 2, tau[1] / 2))
    rear = ((0.0, q[5], q[6]), (0.0, qd[5], qd[6]), (0.0, tau[2] / 2, tau[3] / 2))
    legs = (front, front, rear, rear)  # FL FR RL RR
    return tuple(np.concatenate([leg[i] for leg in legs]) for i in range(3))


def play_dat(params: RobotParams, scene: WindowScene, dat: np.ndarray,
             gains: PlaybackGains = PlaybackGains()) -> PlaybackResult:
    """Play an (M, 22) DataReader array on the robot of ``scene`` and score it."""
    model = scene.model
    idx = RobotIndex.from_model(model, scene.naming)
    data = mujoco.MjData(model)
    q0 = home_qpos(params)
    q0[0] = float(dat[0, 0])
    data.qpos[idx.root_qpos_adr:idx.root_qpos_adr + 7] = q0[:7]
    data.qpos[idx.qpos_adr] = q0[7:]
    mujoco.mj_forward(model, data)
    stepper = Stepper(model, data, idx, TorqueLimiter(params), ContactKinds(model, idx, scene.ground_geoms,
                                                                         scene.window_geoms), dt_s=DAT_DT_S)

    def step(q_des, qd_des, ff, kp, kd):
        stepper.tick(joint_pd(data.qpos[idx.qpos_adr], data.qvel[idx.dof_adr], q_des, qd_des, kp, kd, ff))

    q_first, _, ff_first = _leg_targets(dat[0])
    for k in range(CROUCH_STEPS):
        a = (k + 1) / CROUCH_STEPS
        step((1 - a) * q0[7:] + a * q_first, np.zeros(12), a * gains.ff_scale * ff_first, gains.kp_land, gains.kd_land)
    for sample in dat:
        q_des, qd_des, ff = _leg_targets(sample)
        step(q_des, qd_des, gains.ff_scale * ff, gains.kp, gains.kd)
    q_last, _, _ = _leg_targets(dat[-1])
    for _ in range(int(HOLD_S / DAT_DT_S)):
        step(q_last, np.zeros(12), np.zeros(12), gains.kp_land, gains.kd_land)
    R = data.xmat[idx.trunk_body].reshape(3, 3)
    tilt = float(np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))
    xs = [data.xpos[model.geom_bodyid[g], 0] for g in idx.robot_geoms.tolist()]
    cleared = bool(min(xs) > scene.window_x_max_m)
    upright = tilt <= UPRIGHT_DEG
    counts = stepper.contacts
    ok = counts.obstacle == 0 and counts.body_ground == 0 and cleared and upright
    return PlaybackResult(success=ok, window_contacts=counts.obstacle, body_floor_contacts=counts.body_ground,
                          cleared=cleared, upright=upright, final_tilt_deg=tilt)
