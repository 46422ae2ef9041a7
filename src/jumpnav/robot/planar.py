"""The planar 7-DOF Mini Cheetah of paper section III, as CasADi functions.

    q = [x, z, pitch, front hip, front knee, back hip, back knee]
    D(q) qdd + C(q, qd) qd + G(q) = B u + J_F(q)^T T_F + J_B(q)^T T_B

Conventions: the body frame is x forward, z up; pitch is a rotation about +y, so nose-down is
positive. The legs follow MIT Cheetah-Software's joint convention as defined once in
:mod:`jumpnav.robot.leg`: a leg hangs straight down at q_hip = q_knee = 0, hip and knee turn
about -y, and a link at pitch a (:func:`jumpnav.robot.leg.link_angles`) points along
(-l sin a, -l cos a). At the standing pose (q_hip = -0.8, q_knee = 1.6 rad) the knees sit
behind the hips::

        nose (+x) ->        pitch > 0: nose down
     +-----------------+
     B  back hip       F  front hip          z
      \\                \\   q_hip < 0 swings   ^
       o knee           o  the foot back      |
      /                /                      +--> x
     *  foot           *                    (left side, y out of the page)

The foot point is the centre of the foot ball; on flat ground it sits foot_radius above z = 0.
All functions accept numpy arrays (and return numpy) or CasADi symbols (and return symbols).
Reference for the dynamics: Westervelt et al., "Feedback Control of Dynamic Bipedal Robot
Locomotion" (Lagrangian form), as in the paper's eq. (4)-(5).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from jumpnav.robot.leg import link_angles
from jumpnav.robot.lumped import PlanarParams
from jumpnav.robot.params import GRAVITY_M_S2, RobotParams

Q_NAMES = ("x", "z", "pitch", "front_hip", "front_knee", "back_hip", "back_knee")
"""Names of the 7 planar coordinates, in order."""
U_NAMES = ("front_hip", "front_knee", "back_hip", "back_knee")
"""Names of the 4 lumped joint torques, in order."""
GRF_NAMES = ("front_x", "front_z", "back_x", "back_z")
"""Names of the 4 ground-force components, in order."""
POINT_NAMES = ("front_hip", "front_knee", "front_foot", "back_hip", "back_knee", "back_foot")
"""Names of the six key points of the bounding box (paper eq. 14), in order."""
NQ = 7
NU = 4


def _rot(a):
    """Rotation about +y of a planar (x, z) vector, as a function of the angle."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, s), ca.horzcat(-s, c))


@dataclass(frozen=True)
class _LegIndex:
    hip: int
    knee: int
    sign: float  # +1 front, -1 back


_FRONT = _LegIndex(3, 4, 1.0)
_BACK = _LegIndex(5, 6, -1.0)


class PlanarModel:
    """Planar dynamics, kinematics and key points built from :class:`RobotParams`.

    Attributes (CasADi functions):
        D(q) -> 7x7 mass matrix (rotor armature included);
        Cqd(q, qd) -> 7 Coriolis and centrifugal forces C(q, qd) qd;
        G(q) -> 7 gravity forces;
        bias(q, qd) -> Cqd + G (MuJoCo's qfrc_bias);
        J_front(q), J_back(q) -> 2x7 foot Jacobians;
        Jdot_qd_front(q, qd), Jdot_qd_back(q, qd) -> 2, the terms Jdot qd;
        feet(q) -> 2x2 foot points (columns front, back);
        points(q) -> 2x6 key points (columns in POINT_NAMES order);
        energy(q, qd) -> (kinetic, potential) [J];
        com(q) -> 2 centre of mass (x, z).
    """

    def __init__(self, params: RobotParams):
        self.params = params
        self.lumped = PlanarParams.from_robot(params)
        self.B = np.vstack([np.zeros((3, NU)), np.eye(NU)])
        self._build()

    # ---- construction -----------------------------------------------------------
    def _leg_frames(self, q, leg: _LegIndex):
        lp = self.lumped
        base = q[0:2]
        th = q[2]
        hip = base + _rot(th) @ ca.vertcat(leg.sign * lp.hip_x_m, lp.hip_z_m)
        a1, a2 = link_angles(th, q[leg.hip], q[leg.knee])
        knee = hip + _rot(a1) @ ca.vertcat(0, -lp.l_thigh_m)
        foot = knee + _rot(a2) @ ca.vertcat(0, -lp.l_shank_m)
        thigh_com = hip + _rot(a1) @ ca.vertcat(*lp.thigh.com_xz_m)
        shank_com = knee + _rot(a2) @ ca.vertcat(*lp.shank.com_xz_m)
        return hip, knee, foot, thigh_com, shank_com, a1, a2

    def _build(self) -> None:
        lp = self.lumped
        q = ca.SX.sym("q", NQ)
        qd = ca.SX.sym("qd", NQ)
        th = q[2]
        trunk_com = q[0:2] + _rot(th) @ ca.vertcat(*lp.trunk.com_xz_m)
        bodies = [(lp.trunk, trunk_com, th)]
        pts = []
        feet = []
        for leg in (_FRONT, _BACK):
            hip, knee, foot, tc, sc, a1, a2 = self._leg_frames(q, leg)
            bodies += [(lp.thigh, tc, a1), (lp.shank, sc, a2)]
            pts += [hip, knee, foot]
            feet.append(foot)
        kin = 0
        pot = 0
        mass = 0
        com = ca.vertcat(0, 0)
        for body, c, ang in bodies:
            v = ca.jtimes(c, q, qd)
            w = ca.jtimes(ang, q, qd)
            kin += 0.5 * body.mass_kg * ca.dot(v, v) + 0.5 * body.iyy_kgm2 * w**2
            pot += body.mass_kg * GRAVITY_M_S2 * c[1]
            mass += body.mass_kg
            com += body.mass_kg * c
        for leg in (_FRONT, _BACK):
            kin += 0.5 * lp.armature_hip * qd[leg.hip] ** 2 + 0.5 * lp.armature_knee * qd[leg.knee] ** 2
        D = ca.hessian(kin, qd)[0]
        dT_dq = ca.gradient(kin, q)
        Cqd = ca.jtimes(D @ qd, q, qd) - dT_dq
        G = ca.gradient(pot, q)
        self.D = ca.Function("D", [q], [D], ["q"], ["D"])
        self.Cqd = ca.Function("Cqd", [q, qd], [Cqd], ["q", "qd"], ["Cqd"])
        self.G = ca.Function("G", [q], [G], ["q"], ["G"])
        self.bias = ca.Function("bias", [q, qd], [Cqd + G], ["q", "qd"], ["bias"])
        jac = {}
        for name, foot in (("front", feet[0]), ("back", feet[1])):
            J = ca.jacobian(foot, q)
            jac[name] = ca.Function(f"J_{name}", [q], [J], ["q"], ["J"])
            jdqd = ca.jtimes(J @ qd, q, qd)
            setattr(self, f"Jdot_qd_{name}", ca.Function(f"Jdot_qd_{name}", [q, qd], [jdqd], ["q", "qd"], ["Jdot_qd"]))
        self.J_front = jac["front"]
        self.J_back = jac["back"]
        self.feet = ca.Function("feet", [q], [ca.horzcat(*feet)], ["q"], ["feet"])
        self.points = ca.Function("points", [q], [ca.horzcat(*pts)], ["q"], ["points"])
        self.energy = ca.Function("energy", [q, qd], [kin, pot], ["q", "qd"], ["kinetic", "potential"])
        self.com = ca.Function("com", [q], [com / mass], ["q"], ["com"])
        self.total_mass_kg = float(mass)

    # ---- numeric helpers ----------------------------------------------------------
    def standing_q(self, x: float = 0.0) -> np.ndarray:
        """The standing pose at rest: level body, stance angles, feet on the floor."""
        st = self.params.stance
        q = np.array([x, 0.0, 0.0, st.hip_rad, st.knee_rad, st.hip_rad, st.knee_rad])
        q[1] = self.lumped.foot_radius_m - float(self.feet(q)[1, 0])
        return q

    def forward_dynamics(self, q, qd, u, grf=None) -> np.ndarray:
        """qdd from D qdd = B u + J^T T - C qd - G (no contact constraint), numpy in and out."""
        q = np.asarray(q, float)
        qd = np.asarray(qd, float)
        rhs = self.B @ np.asarray(u, float) - np.asarray(self.bias(q, qd)).ravel()
        if grf is not None:
            grf = np.asarray(grf, float)
            rhs += np.asarray(self.J_front(q)).T @ grf[0:2] + np.asarray(self.J_back(q)).T @ grf[2:4]
        return np.linalg.solve(np.asarray(self.D(q)), rhs)

    def contact_dynamics(self, q, qd, u, feet=("front", "back")):
        """(qdd, grf) with the named feet held on the ground (J qdd + Jdot qd = 0).

        Returns the accelerations and the 4 ground-force components (zero for free feet).
        """
        q = np.asarray(q, float)
        qd = np.asarray(qd, float)
        Js = [np.asarray(getattr(self, f"J_{f}")(q)) for f in feet]
        jd = [np.asarray(getattr(self, f"Jdot_qd_{f}")(q, qd)).ravel() for f in feet]
        D = np.asarray(self.D(q))
        h = self.B @ np.asarray(u, float) - np.asarray(self.bias(q, qd)).ravel()
        if not Js:
            return np.linalg.solve(D, h), np.zeros(4)
        J = np.vstack(Js)
        k = J.shape[0]
        kkt = np.block([[D, -J.T], [J, np.zeros((k, k))]])
        sol = np.linalg.solve(kkt, np.concatenate([h, -np.concatenate(jd)]))
        grf = np.zeros(4)
        for i, f in enumerate(feet):
            off = 0 if f == "front" else 2
            grf[off:off + 2] = sol[NQ + 2 * i: NQ + 2 * i + 2]
        return sol[:NQ], grf
