"""The foot contact of the jump NLP: ball centre pinned, or the foot ball rolling on the floor.

The planar model's foot point is the centre of the foot ball (radius r). On the floor the
ball touches at the point r below its centre; without slip that *contact point* is at rest,
so the ball rolls when the shank turns: the centre moves by -r times the shank's change of
absolute angle (counter-clockwise in the x-z plane). MuJoCo's sphere feet do exactly that.
Pinning the centre instead (``rolling_foot=False``) plans a foot that slides by r dtheta (about
1 cm over a push-off), which MuJoCo's friction resists with forces the plan does not have.

With the ball rolling, the contact point's Jacobian is the centre's with r ds/dq added to its
x row, where s is the shank angle (linear in q: minus the shank's pitch of
:func:`jumpnav.robot.leg.link_angles`), and the ground force acts at the contact point: J_c^T T. Jdot_c qd equals the
centre's because ds/dq is constant.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from jumpnav.robot.leg import JOINT_SENSE
from jumpnav.robot.planar import NQ, PlanarModel

SHANK_ANGLE_GRADIENT = {
    "front": -np.array([0.0, 0.0, 1.0, JOINT_SENSE, JOINT_SENSE, 0.0, 0.0]),
    "back": -np.array([0.0, 0.0, 1.0, 0.0, 0.0, JOINT_SENSE, JOINT_SENSE]),
}
"""d(shank angle, counter-clockwise in x-z)/dq of each planar leg [rad/rad]: minus the
gradient of the shank's pitch about +y (checked against model.points in the tests)."""


def contact_jacobian(model: PlanarModel, foot: str, q, rolling: bool):
    """2 x 7 Jacobian of the foot's contact point (rolling) or of its ball centre."""
    J = (model.J_front if foot == "front" else model.J_back)(q)
    if not rolling:
        return J
    r = model.lumped.foot_radius_m
    row = ca.DM(r * SHANK_ANGLE_GRADIENT[foot]).T
    return J + ca.vertcat(row, ca.DM.zeros(1, NQ))


def rolling_x(model: PlanarModel, foot: str, q, rolling: bool):
    """The x coordinate that is constant while the foot is on the floor: the ball centre's
    x plus r times the shank angle (rolling), or the centre's x."""
    fi = 0 if foot == "front" else 1
    x = model.feet(q)[0, fi]
    if not rolling:
        return x
    r = model.lumped.foot_radius_m
    return x + r * ca.dot(ca.DM(SHANK_ANGLE_GRADIENT[foot]), q)
