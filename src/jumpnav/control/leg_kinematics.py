"""3D leg kinematics of the Mini Cheetah in Cheetah-Software's convention.

Each leg has an abad joint about body x at ``abad_location`` (x and y mirrored per leg), a hip
joint about y offset ``hip_location`` (y mirrored) in the abad frame, and a knee joint about y
``l_hip`` below the hip. The foot point is the foot-ball centre, ``l_knee`` below the knee. With
all joints at zero the leg hangs straight down. In the hip frame (x forward, z up):

    foot x = -(l_hip sin q_hip + l_knee sin(q_hip + q_knee))
    foot z = -(l_hip cos q_hip + l_knee cos(q_hip + q_knee))

and the abad rotation Rx(q_abad) turns [0, ±l_abad, 0] + [foot x, 0, foot z] into the abad frame.
Positions are in the body frame, relative to the body origin (:func:`foot_position`) or to the
abad joint (:func:`foot_in_leg_frame`). Tests check both against MuJoCo's sites and
``mj_jacSite``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.robot.params import LEGS, RobotParams, leg_signs


@dataclass(frozen=True)
class LegGeometry3D:
    """Lengths [m] and the abad joint location [m] of one leg, side sign included.

    Attributes:
        leg: leg name (FL, FR, RL, RR).
        abad_m: abad joint in the body frame [m].
        abad_link_m: signed y offset of the hip joint from the abad joint [m] (+ left).
        hip_link_m: hip-to-knee length [m].
        knee_link_m: knee-to-foot-centre length [m].
    """

    leg: str
    abad_m: tuple[float, float, float]
    abad_link_m: float
    hip_link_m: float
    knee_link_m: float

    @classmethod
    def from_params(cls, params: RobotParams, leg: str) -> "LegGeometry3D":
        sx, sy = leg_signs(leg)
        g = params.leg
        ax, ay, az = g.abad_location_m
        hx, hy, hz = g.hip_location_m
        if abs(hx) > 0 or abs(hz) > 0:
            raise ParameterError(f"leg.hip_location_m must lie on the abad link's y axis, got {g.hip_location_m}")
        return cls(leg=leg, abad_m=(sx * ax, sy * ay, az), abad_link_m=sy * hy,
                   hip_link_m=g.hip.length_m, knee_link_m=g.knee.length_m)


def all_legs(params: RobotParams) -> dict[str, LegGeometry3D]:
    """Geometry of the four legs by name."""
    return {leg: LegGeometry3D.from_params(params, leg) for leg in LEGS}


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def foot_in_leg_frame(geo: LegGeometry3D, q: np.ndarray) -> np.ndarray:
    """Foot centre relative to the abad joint, in body axes [m], for q = (abad, hip, knee)."""
    q0, q1, q2 = q
    l1, l2 = geo.hip_link_m, geo.knee_link_m
    x = -(l1 * np.sin(q1) + l2 * np.sin(q1 + q2))
    z = -(l1 * np.cos(q1) + l2 * np.cos(q1 + q2))
    return _rx(q0) @ np.array([x, geo.abad_link_m, z])


def foot_position(geo: LegGeometry3D, q: np.ndarray) -> np.ndarray:
    """Foot centre in the body frame [m]."""
    return np.asarray(geo.abad_m) + foot_in_leg_frame(geo, q)


def foot_jacobian(geo: LegGeometry3D, q: np.ndarray) -> np.ndarray:
    """3x3 Jacobian d(foot position in body axes)/d(abad, hip, knee) [m/rad]."""
    q0, q1, q2 = q
    l1, l2 = geo.hip_link_m, geo.knee_link_m
    s1, c1 = np.sin(q1), np.cos(q1)
    s12, c12 = np.sin(q1 + q2), np.cos(q1 + q2)
    x = -(l1 * s1 + l2 * s12)
    z = -(l1 * c1 + l2 * c12)
    c0, s0 = np.cos(q0), np.sin(q0)
    y = geo.abad_link_m
    # d/dq0 of Rx(q0) [x, y, z]
    d0 = np.array([0.0, -s0 * y - c0 * z, c0 * y - s0 * z])
    # hip and knee move the foot in the abad frame's xz plane, then Rx(q0)
    dx1, dz1 = -(l1 * c1 + l2 * c12), (l1 * s1 + l2 * s12)
    dx2, dz2 = -l2 * c12, l2 * s12
    d1 = np.array([dx1, -s0 * dz1, c0 * dz1])
    d2 = np.array([dx2, -s0 * dz2, c0 * dz2])
    return np.column_stack([d0, d1, d2])


def inverse_kinematics(geo: LegGeometry3D, p_leg: np.ndarray) -> np.ndarray:
    """Joint angles (abad, hip, knee) putting the foot at ``p_leg`` (relative to the abad
    joint, body axes) with the knee bent backwards (q_knee > 0), as the Mini Cheetah stands.

    Raises:
        ParameterError: if the point is out of reach.
    """
    px, py, pz = np.asarray(p_leg, dtype=float)
    y = geo.abad_link_m
    r2 = py * py + pz * pz
    if r2 < y * y:
        raise ParameterError(f"foot point {p_leg} is inside the abad offset circle of leg {geo.leg}")
    # abad: rotate so that the leg plane's z' = -sqrt(r2 - y^2)
    zp = -np.sqrt(r2 - y * y)
    q0 = np.arctan2(pz, py) - np.arctan2(zp, y)
    q0 = (q0 + np.pi) % (2 * np.pi) - np.pi
    l1, l2 = geo.hip_link_m, geo.knee_link_m
    d2 = px * px + zp * zp
    c2 = (d2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if c2 > 1.0 + 1e-9 or c2 < -1.0 - 1e-9:
        raise ParameterError(f"foot point {p_leg} is out of reach of leg {geo.leg} "
                             f"(distance {np.sqrt(d2):.3f} m in the leg plane, reach {l1 + l2:.3f} m)")
    q2 = np.arccos(np.clip(c2, -1.0, 1.0))
    # foot = -(l1 s1 + l2 s12), -(l1 c1 + l2 c12): angle of (-x, -z) is q1 + atan2(l2 s2, l1 + l2 c2)
    q1 = np.arctan2(-px, -zp) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return np.array([q0, q1, q2])


class FourLegs:
    """Vectorized forward kinematics of the four legs (FL, FR, RL, RR) at once, for the 1 kHz loop.

    Same formulas as :func:`foot_position` and :func:`foot_jacobian`; a test checks they agree.
    """

    def __init__(self, params: RobotParams):
        legs = [LegGeometry3D.from_params(params, leg) for leg in LEGS]
        self.abad_m = np.array([g.abad_m for g in legs])            # (4, 3)
        self.abad_link_m = np.array([g.abad_link_m for g in legs])  # (4,)
        self.l1 = legs[0].hip_link_m
        self.l2 = legs[0].knee_link_m
        self._abad = self.abad_m.tolist()
        self._ylink = self.abad_link_m.tolist()

    def kinematics(self, q: np.ndarray, qd: np.ndarray | None = None):
        """Foot positions in the body frame (4, 3) [m] and Jacobians (4, 3, 3) for q (4, 3);
        with joint speeds ``qd`` (4, 3) also the foot velocities J qd (4, 3) [m/s].

        Plain floats in a loop: for four legs this is faster than numpy's per-call overhead.
        """
        l1, l2 = self.l1, self.l2
        sin, cos = math.sin, math.cos
        P, J, V = [], [], []
        qd_rows = qd.tolist() if qd is not None else ((0.0, 0.0, 0.0),) * len(self._abad)
        for (q0, q1, q2), (u0, u1, u2), (ax, ay, az), y in zip(q.tolist(), qd_rows, self._abad, self._ylink):
            q12 = q1 + q2
            s1, c1, s12, c12, s0, c0 = sin(q1), cos(q1), sin(q12), cos(q12), sin(q0), cos(q0)
            dz1 = l1 * s1 + l2 * s12
            dz2 = l2 * s12
            x = -dz1
            z = -(l1 * c1 + l2 * c12)
            P.append((ax + x, ay + c0 * y - s0 * z, az + s0 * y + c0 * z))
            j00, j01, j02 = 0.0, z, -l2 * c12
            j10, j11, j12 = -s0 * y - c0 * z, -s0 * dz1, -s0 * dz2
            j20, j21, j22 = c0 * y - s0 * z, c0 * dz1, c0 * dz2
            J.append(((j00, j01, j02), (j10, j11, j12), (j20, j21, j22)))
            V.append((j01 * u1 + j02 * u2, j10 * u0 + j11 * u1 + j12 * u2, j20 * u0 + j21 * u1 + j22 * u2))
        if qd is None:
            return np.array(P), np.array(J)
        return np.array(P), np.array(J), np.array(V)
