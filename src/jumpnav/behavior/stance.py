"""The feet's placement under the trunk, checked before a jump (square stance).

A jump is planned and verified from square feet under the hips, as in the standing pose. The
walk stops on its last footholds, which are not square, and the feet do not slide back under
the trunk in the crouch; so before a take-off the navigator compares the feet with their
standing-pose places and steps in place while they are out of square (docs/navigation.md,
"Square stance before the jump").
"""

from __future__ import annotations

import mujoco
import numpy as np

from jumpnav.robot.mjcf import home_qpos
from jumpnav.robot.params import RobotParams
from jumpnav.sim.indexing import RobotIndex

SQUARE_TOL_M = 0.004
"""Before a jump the feet must stand this near their places in the standing pose, relative to
the trunk (horizontal, the mean offset removed) [m]."""
SQUARE_STEP_S = 0.6  # stepping in place (walk, zero command) to square the stance [s]
SQUARE_TRIES = 3  # at most this many square-up steps per take-off


def feet_in_trunk(data: mujoco.MjData, idx: RobotIndex) -> np.ndarray:
    """(4, 3) foot centres in the trunk frame [m], FL FR RL RR."""
    R = data.xmat[idx.trunk_body].reshape(3, 3)
    return (data.geom_xpos[idx.foot_geoms] - data.xpos[idx.trunk_body]) @ R


def home_feet_m(model: mujoco.MjModel, idx: RobotIndex, params: RobotParams) -> np.ndarray:
    """(4, 3) foot centres in the trunk frame in the standing pose [m], FL FR RL RR."""
    d = mujoco.MjData(model)
    d.qpos[idx.root_qpos_adr:idx.root_qpos_adr + 7] = home_qpos(params)[:7]
    d.qpos[idx.qpos_adr] = home_qpos(params)[7:]
    mujoco.mj_kinematics(model, d)
    return feet_in_trunk(d, idx)


def out_of_square_m(data: mujoco.MjData, idx: RobotIndex, feet_home: np.ndarray) -> float:
    """Largest horizontal distance of a foot from its standing-pose place under the trunk, the
    feet's mean offset removed [m] (0: the four feet stand as in the standing pose)."""
    dev = (feet_in_trunk(data, idx) - feet_home)[:, :2]
    return float(np.max(np.linalg.norm(dev - dev.mean(axis=0), axis=1)))
