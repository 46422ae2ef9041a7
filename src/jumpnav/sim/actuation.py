"""Torque limits of the Mini Cheetah's actuators, applied every simulation step.

MuJoCo's ``ctrlrange`` clamps at the static joint torque limit (18 / 18 / 28 N m). The
torque-speed curve (back-EMF against the battery, see
:meth:`jumpnav.robot.params.RobotParams.torque_limits_at_speed`) depends on the joint speed,
so it is applied here, vectorized over the 12 joints, before torques are written to ``ctrl``.
"""

from __future__ import annotations

import numpy as np

from jumpnav.robot.params import JOINTS, LEGS, RobotParams


class TorqueLimiter:
    """Clamps 12 joint torques (FL abad .. RR knee) to what the motors can give at a speed."""

    def __init__(self, params: RobotParams, strength: float = 1.0):
        """``strength`` scales the motor torque (1.0 nominal), for robustness trials."""
        line = np.array([params.torque_speed_line(j) for _leg in LEGS for j in JOINTS])
        self.tau_max = strength * np.array([params.torque_max(j) for _leg in LEGS for j in JOINTS])
        self._k = strength * line[:, 0]
        self._bemf = line[:, 1]
        self._v = params.actuator.battery_voltage_v
        # k (+-V - bemf qd) = +-kV - (k bemf) qd, with the products formed once
        self._kv = self._k * self._v
        self._kb = self._k * self._bemf
        self._neg_tau_max = -self.tau_max

    def limits(self, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) available torques [N m] at joint speeds qd [rad/s]."""
        e = self._kb * qd
        hi = np.minimum(self.tau_max, self._kv - e)
        lo = np.maximum(self._neg_tau_max, -self._kv - e)
        return lo, hi

    def clamp(self, tau: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torques the motors actually deliver for commanded ``tau`` at speeds ``qd``."""
        lo, hi = self.limits(qd)
        return np.minimum(np.maximum(tau, lo), hi)
