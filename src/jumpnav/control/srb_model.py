"""Single-rigid-body model of the Mini Cheetah for the convex MPC (Di Carlo et al. 2018).

The whole robot is one rigid body: its mass is :attr:`RobotParams.total_mass_kg` (payload
included), its inertia the composite inertia of trunk, payload, links and rotors at the
standing pose about the robot's centre of mass, computed here from the same
:class:`RobotParams` as the MuJoCo model (a test compares both).

State (13): x = [roll, pitch, yaw, p (3, COM in world), omega (3, world), v (3, COM velocity
in world), 1]; input (12): ground reaction forces on the four feet in world axes
(FL, FR, RL, RR). The linearization of the paper: small roll and pitch, so
d(rpy)/dt = Rz(yaw)^T omega and the world inertia is Rz(yaw) I_body Rz(yaw)^T; the
omega x I omega term is dropped. The model is discretized exactly for a constant input over
a step (A^3 = 0 and A^2 B = 0 for this model, so the series stops):
    Ad = I + A dt + A^2 dt^2 / 2,   Bd = (I dt + A dt^2 / 2) B.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.robot.leg import link_angles
from jumpnav.robot.params import GRAVITY_M_S2, LEGS, RobotParams, inertia_matrix, leg_signs, mirror_inertia_y, physical_inertia

NX = 13
NU = 12
# state slices
RPY, POS, OMEGA, VEL, GRAV = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), 12


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class RigidBody:
    """Mass [kg], COM offset from the trunk origin in the body frame [m], inertia about the
    COM in body axes [kg m^2]."""

    mass_kg: float
    com_offset_m: np.ndarray
    inertia_kgm2: np.ndarray


def _parts(params: RobotParams):
    """(mass, position in body frame, 3x3 inertia in body axes, fixed to the trunk?) of every part
    at the stance. Trunk, payload, abad links and the abad and hip rotors move with the trunk;
    thighs, shanks and knee rotors swing with the legs."""
    g, r = params.leg, params.rotor
    yield params.body.mass_kg, np.zeros(3), inertia_matrix(physical_inertia(params.body.inertia_kgm2)), True
    if params.payload.present:
        p = params.payload
        sx, sy, sz = p.size_m
        m = p.mass_kg
        yield m, np.array(params.payload_center_m()), np.diag([m * (sy**2 + sz**2) / 12, m * (sx**2 + sz**2) / 12,
                                                              m * (sx**2 + sy**2) / 12]), True
    a1, a2 = link_angles(0.0, params.stance.hip_rad, params.stance.knee_rad)  # thigh, shank pitch about +y
    for leg in LEGS:
        sxl, syl = leg_signs(leg)
        mirror = np.array([1.0, syl, 1.0])

        def six(link):
            t = link.inertia_kgm2 if syl > 0 else mirror_inertia_y(link.inertia_kgm2)
            return inertia_matrix(physical_inertia(t))

        abad = np.array(g.abad_location_m) * [sxl, syl, 1.0]
        hip = abad + np.array(g.hip_location_m) * mirror
        knee = hip + _ry(a1) @ np.array([0.0, 0.0, -g.hip.length_m])
        yield g.abad.mass_kg, abad + np.array(g.abad.com_m) * mirror, six(g.abad), True
        yield g.hip.mass_kg, hip + _ry(a1) @ (np.array(g.hip.com_m) * mirror), _ry(a1) @ six(g.hip) @ _ry(a1).T, False
        yield g.knee.mass_kg, knee + _ry(a2) @ (np.array(g.knee.com_m) * mirror), _ry(a2) @ six(g.knee) @ _ry(a2).T, False
        cross, spin = r.inertia_cross_kgm2, r.inertia_spin_kgm2
        yield r.mass_kg, np.array(g.abad_rotor_location_m) * [sxl, syl, 1.0], np.diag([spin, cross, cross]), True
        yield r.mass_kg, abad + np.array(g.hip_rotor_location_m) * mirror, np.diag([cross, spin, cross]), True
        yield r.mass_kg, hip + _ry(a1) @ (np.array(g.knee_rotor_location_m) * mirror), np.diag([cross, spin, cross]), False


INERTIA_MODELS = ("trunk", "composite")


def rigid_body(params: RobotParams, inertia_model: str = "trunk") -> RigidBody:
    """The robot as one rigid body at the standing pose: total mass and whole-robot COM.

    ``inertia_model``: "composite" counts every part (the legs as if welded at the stance);
    "trunk" (default) only the parts that turn with the trunk. Legs in stance are held by the
    ground and legs in swing by compliant PD loops, so the trunk turns with much less than
    the composite inertia (about half in pitch and yaw); an MPC that assumes the composite value
    over-corrects and oscillates at its own rate when its attitude weights are high.
    """
    if inertia_model not in INERTIA_MODELS:
        raise ParameterError(f"unknown inertia model {inertia_model!r}; choose from {', '.join(INERTIA_MODELS)}")
    parts = list(_parts(params))
    m = sum(p[0] for p in parts)
    c = sum(p[0] * p[1] for p in parts) / m
    inertia = np.zeros((3, 3))
    for mi, pi, ii, fixed in parts:
        if inertia_model == "trunk" and not fixed:
            continue
        d = pi - c
        inertia += ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return RigidBody(mass_kg=float(m), com_offset_m=c, inertia_kgm2=inertia)


class SrbDynamics:
    """Continuous and discrete matrices of the single-rigid-body model."""

    def __init__(self, body: RigidBody):
        self.body = body
        self._inv_inertia_body = np.linalg.inv(body.inertia_kgm2)

    def continuous(self, yaw: float, feet_rel_com: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A 13x13, B 13x12) for a yaw [rad] and foot positions relative to the COM (4x3, world) [m]."""
        Rz = rz(yaw)
        A = np.zeros((NX, NX))
        A[RPY, OMEGA] = Rz.T
        A[POS, VEL] = np.eye(3)
        A[11, GRAV] = -GRAVITY_M_S2
        inv_iw = Rz @ self._inv_inertia_body @ Rz.T
        B = np.zeros((NX, NU))
        for i in range(4):
            B[OMEGA, 3 * i:3 * i + 3] = inv_iw @ skew(feet_rel_com[i])
            B[VEL, 3 * i:3 * i + 3] = np.eye(3) / self.body.mass_kg
        return A, B

    def discrete(self, yaw: float, feet_rel_com: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order-hold (Ad, Bd) over a step of dt [s]."""
        A, B = self.continuous(yaw, feet_rel_com)
        A2 = A @ A
        Ad = np.eye(NX) + A * dt + A2 * (dt * dt / 2)
        Bd = (np.eye(NX) * dt + A * (dt * dt / 2)) @ B
        return Ad, Bd
