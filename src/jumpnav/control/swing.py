"""Swing legs: Raibert-style footholds, swing trajectories and the Cartesian leg PD.

Foothold (as Cheetah-Software's ConvexMPCLocomotion): the hip's predicted position at
touchdown plus half a stance of travel at the body velocity, a velocity-error feedback term
and a centripetal term,

    p_f = p_hip(t_td) + v T_stance / 2 + k_v (v - v_cmd) + (z / 2g) (v x omega_cmd),

clamped to ``max_offset_m`` from the hip. The trajectory is a cubic Bezier in x, y from
liftoff to the foothold and two Bezier halves in z up to ``apex_m`` and back down.
The leg follows it with a Cartesian PD in the leg (body) frame: tau = J^T (Kp e + Kd e_dot).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.validation import require_positive
from jumpnav.robot.params import GRAVITY_M_S2


@dataclass(frozen=True)
class SwingSettings:
    """Swing apex height [m], Raibert gains, foothold clamp [m], Cartesian PD gains [N/m, N s/m],
    touchdown shaping (depth below the ground [m], share of the swing for the horizontal motion)."""

    apex_m: float = 0.07
    touchdown_depth_m: float = 0.01
    xy_fraction: float = 0.85
    xy_fraction_fast: float = 0.95
    slow_speed_m_s: float = 1.0
    fast_speed_m_s: float = 2.0
    k_velocity: float = 0.03
    max_offset_m: float = 0.25
    kp_xy: float = 1000.0
    kp_z: float = 1000.0
    kd: float = 15.0

    def __post_init__(self):
        require_positive(self, ("apex_m", "max_offset_m", "kp_xy", "kp_z", "kd"))
        if not (0.0 <= self.touchdown_depth_m < 0.05):
            raise ParameterError(f"SwingSettings.touchdown_depth_m must be in [0, 0.05) m, got {self.touchdown_depth_m!r}")
        for name in ("xy_fraction", "xy_fraction_fast"):
            v = getattr(self, name)
            if not (0.5 <= v <= 1.0):
                raise ParameterError(f"SwingSettings.{name} must be in [0.5, 1], got {v!r}")
        if not (0.0 <= self.slow_speed_m_s < self.fast_speed_m_s):
            raise ParameterError("SwingSettings needs 0 <= slow_speed_m_s < fast_speed_m_s, got "
                                 f"{self.slow_speed_m_s!r}, {self.fast_speed_m_s!r}")
        if not np.isfinite(self.k_velocity) or self.k_velocity < 0:
            raise ParameterError(f"SwingSettings.k_velocity must be finite and >= 0, got {self.k_velocity!r}")

    def xy_fraction_at(self, speed_m_s: float) -> float:
        """Share of the swing used for the horizontal motion at a body speed [m/s]: xy_fraction
        up to slow_speed_m_s, rising linearly to xy_fraction_fast at fast_speed_m_s (a fast foot
        needs the whole swing to get ahead; a slow one lands better straight down)."""
        a = (speed_m_s - self.slow_speed_m_s) / (self.fast_speed_m_s - self.slow_speed_m_s)
        a = min(1.0, max(0.0, a))
        return self.xy_fraction + a * (self.xy_fraction_fast - self.xy_fraction)

    def kp(self) -> np.ndarray:
        return np.array([self.kp_xy, self.kp_xy, self.kp_z])


def bezier(s: float) -> tuple[float, float]:
    """Cubic ease from 0 to 1 with zero end slopes: (value, d/ds)."""
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s)


def _swing_floats(p0, pf, apex_m: float, s: float, duration_s: float, xy_fraction: float, depth_m: float):
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
    sx = min(1.0, s / xy_fraction)
    b, db = bezier(sx)
    dxy = db / (duration_s * xy_fraction) if sx < 1.0 else 0.0
    dx, dy = pf[0] - p0[0], pf[1] - p0[1]
    top = max(p0[2], pf[2]) + apex_m
    if s < 0.5:
        bz, dbz = bezier(2.0 * s)
        z_from, z_to = p0[2], top
    else:
        bz, dbz = bezier(2.0 * s - 1.0)
        z_from, z_to = top, pf[2] - depth_m
    return ((p0[0] + dx * b, p0[1] + dy * b, z_from + (z_to - z_from) * bz),
            (dx * dxy, dy * dxy, (z_to - z_from) * dbz * 2.0 / duration_s))


def swing_point(p0: np.ndarray, pf: np.ndarray, apex_m: float, s: float, duration_s: float,
                xy_fraction: float = 1.0, depth_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity (world) at swing phase s in [0, 1] of a swing of duration_s [s].

    The horizontal motion is done by ``xy_fraction`` of the swing (the foot then comes straight
    down), and the vertical profile rises ``apex_m`` above the higher end point and ends
    ``depth_m`` below ``pf``, so that a lagging foot still lands on time and without
    horizontal speed.
    """
    p, v = _swing_floats(np.asarray(p0, dtype=float).tolist(), np.asarray(pf, dtype=float).tolist(), apex_m,
                         float(s), duration_s, xy_fraction, depth_m)
    return np.array(p), np.array(v)


def raibert_foothold(hip_td_world: np.ndarray, v_world: np.ndarray, v_cmd_world: np.ndarray, yaw_rate_cmd: float,
                     stance_s: float, height_m: float, ground_z_m: float, settings: SwingSettings) -> np.ndarray:
    """Foothold in world coordinates [m] for a hip predicted at ``hip_td_world`` at touchdown."""
    off = v_world[:2] * stance_s / 2 + settings.k_velocity * (v_world[:2] - v_cmd_world[:2])
    cent = (height_m / (2 * GRAVITY_M_S2)) * np.array([v_world[1] * yaw_rate_cmd, -v_world[0] * yaw_rate_cmd])
    off = off + cent
    n = np.linalg.norm(off)
    if n > settings.max_offset_m:
        off *= settings.max_offset_m / n
    return np.array([hip_td_world[0] + off[0], hip_td_world[1] + off[1], ground_z_m])


def cartesian_pd(jac: np.ndarray, p: np.ndarray, v: np.ndarray, p_des: np.ndarray, v_des: np.ndarray,
                 kp: np.ndarray, kd: float, f_ff: np.ndarray | None = None) -> np.ndarray:
    """Joint torques tau = J^T (f_ff + Kp (p_des - p) + Kd (v_des - v)) in the leg frame."""
    f = kp * (p_des - p) + kd * (v_des - v)
    if f_ff is not None:
        f = f + f_ff
    return jac.T @ f


def swing_points(p0: np.ndarray, pf: np.ndarray, apex_m: float, s: np.ndarray, duration_s: float,
                 xy_fraction: float = 1.0, depth_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """:func:`swing_point` for several feet at once: p0, pf (n, 3), s (n,) -> positions, velocities (n, 3)."""
    out = [_swing_floats(a, b, apex_m, si, duration_s, xy_fraction, depth_m)
           for a, b, si in zip(np.asarray(p0).tolist(), np.asarray(pf).tolist(), np.asarray(s, dtype=float).tolist())]
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


def raibert_footholds(hip_td_world: np.ndarray, v_world: np.ndarray, v_cmd_world: np.ndarray, yaw_rate_cmd: float,
                      stance_s: float, height_m: float, ground_z_m: float, settings: SwingSettings) -> np.ndarray:
    """:func:`raibert_foothold` for several hips (n, 3) sharing the body velocity -> (n, 3)."""
    off = v_world[:2] * stance_s / 2 + settings.k_velocity * (v_world[:2] - v_cmd_world[:2])
    off = off + (height_m / (2 * GRAVITY_M_S2)) * np.array([v_world[1] * yaw_rate_cmd, -v_world[0] * yaw_rate_cmd])
    n = np.linalg.norm(off)
    if n > settings.max_offset_m:
        off = off * (settings.max_offset_m / n)
    out = hip_td_world.copy()
    out[:, :2] += off
    out[:, 2] = ground_z_m
    return out
