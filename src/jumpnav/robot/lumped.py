"""Lumping the 3D Mini Cheetah into the planar (sagittal) model of paper section III.

The front (rear) planar leg stands for both front (rear) legs: masses, pitch inertias,
rotor inertias and torque limits are doubled. The abad links and every rotor that does not
turn with a planar joint are lumped into the trunk. Only what the sagittal dynamics sees
is kept: a mass, a centre of mass in the x-z plane, and the inertia about the y axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumpnav.robot.params import RobotParams, physical_inertia


@dataclass(frozen=True)
class PlanarBody:
    """A planar rigid body: mass [kg], COM (x, z) in its frame [m], I_yy about the COM [kg m^2]."""

    mass_kg: float
    com_xz_m: tuple[float, float]
    iyy_kgm2: float


def combine(parts: list[tuple[float, tuple[float, float], float]]) -> PlanarBody:
    """Composite of (mass, (x, z), I_yy about own COM) parts, by the parallel-axis theorem."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * np.asarray(p[1]) for p in parts) / m
    iyy = sum(p[2] + p[0] * float(np.sum((np.asarray(p[1]) - c) ** 2)) for p in parts)
    return PlanarBody(float(m), (float(c[0]), float(c[1])), float(iyy))


def rotor_iyy(params: RobotParams, spins_about_y: bool) -> float:
    """A rotor's own inertia about y [kg m^2] (spin or cross axis)."""
    r = params.rotor
    return r.inertia_spin_kgm2 if spins_about_y else r.inertia_cross_kgm2


@dataclass(frozen=True)
class PlanarParams:
    """Everything the planar 7-DOF model needs, derived from :class:`RobotParams`.

    Attributes:
        trunk: body + abad links + abad and hip rotors (+ payload), in the body frame.
        thigh: two hip links + two knee rotors, in the hip-joint frame (z along the leg).
        shank: two knee links, in the knee frame.
        hip_x_m: hip joint x in the body frame, front (+) and rear (-) [m].
        hip_z_m: hip joint z in the body frame [m].
        l_thigh_m, l_shank_m: hip to knee, knee to the foot-ball centre [m].
        foot_radius_m: the foot ball radius; the foot point is its centre [m].
        armature_hip, armature_knee: reflected rotor inertia of a lumped joint [kg m^2].
        tau_max_hip, tau_max_knee: lumped torque limits [N m] (twice one leg's).
    """

    trunk: PlanarBody
    thigh: PlanarBody
    shank: PlanarBody
    hip_x_m: float
    hip_z_m: float
    l_thigh_m: float
    l_shank_m: float
    foot_radius_m: float
    armature_hip: float
    armature_knee: float
    tau_max_hip: float
    tau_max_knee: float
    total_mass_kg: float

    @classmethod
    def from_robot(cls, params: RobotParams) -> "PlanarParams":
        g = params.leg
        r = params.rotor
        trunk_parts = [(params.body.mass_kg, (0.0, 0.0), params.body.inertia_kgm2[1])]
        for sx in (1.0, -1.0):
            abad_x = sx * g.abad_location_m[0]
            abad_z = g.abad_location_m[2]
            for _side in (1.0, -1.0):
                trunk_parts.append((g.abad.mass_kg, (abad_x + g.abad.com_m[0], abad_z + g.abad.com_m[2]),
                                    physical_inertia(g.abad.inertia_kgm2)[1]))
                trunk_parts.append((r.mass_kg, (sx * g.abad_rotor_location_m[0], g.abad_rotor_location_m[2]),
                                    rotor_iyy(params, spins_about_y=False)))
                trunk_parts.append((r.mass_kg, (abad_x + g.hip_rotor_location_m[0],
                                                abad_z + g.hip_rotor_location_m[2]),
                                    rotor_iyy(params, spins_about_y=True)))
        if params.payload.present:
            px, _py, pz = params.payload_center_m()
            sx, _sy, sz = params.payload.size_m
            m = params.payload.mass_kg
            trunk_parts.append((m, (px, pz), m * (sx**2 + sz**2) / 12.0))
        trunk = combine(trunk_parts)
        thigh = combine([
            (2 * g.hip.mass_kg, (g.hip.com_m[0], g.hip.com_m[2]), 2 * physical_inertia(g.hip.inertia_kgm2)[1]),
            (2 * r.mass_kg, (g.knee_rotor_location_m[0], g.knee_rotor_location_m[2]),
             2 * rotor_iyy(params, spins_about_y=True)),
        ])
        shank = combine([(2 * g.knee.mass_kg, (g.knee.com_m[0], g.knee.com_m[2]), 2 * physical_inertia(g.knee.inertia_kgm2)[1])])
        return cls(
            trunk=trunk,
            thigh=thigh,
            shank=shank,
            hip_x_m=g.abad_location_m[0] + g.hip_location_m[0],
            hip_z_m=g.abad_location_m[2] + g.hip_location_m[2],
            l_thigh_m=g.hip.length_m,
            l_shank_m=g.foot_centre_m,
            foot_radius_m=g.foot_radius_m,
            armature_hip=2 * r.reflected_inertia("hip"),
            armature_knee=2 * r.reflected_inertia("knee"),
            tau_max_hip=2 * params.torque_max("hip"),
            tau_max_knee=2 * params.torque_max("knee"),
            total_mass_kg=trunk.mass_kg + 2 * (thigh.mass_kg + shank.mass_kg),
        )
