"""Joint-space PD with feed-forward torque, tau = tau_ff + Kp (q_des - q) + Kd (qd_des - qd).

The building block of the jump controller (paper eq. 18) and of standing still.
"""

from __future__ import annotations

import numpy as np

STAND_KP, STAND_KD = 60.0, 2.0
"""Joint PD of every joint-space stand (before a jump, the jump's final hold, a held pose)
[N m/rad, N m s/rad]."""


def joint_pd(q, qd, q_des, qd_des, kp, kd, tau_ff=0.0) -> np.ndarray:
    """Per-joint PD torque [N m]; every argument broadcasts over the 12 joints."""
    return tau_ff + kp * (q_des - q) + kd * (qd_des - qd)
