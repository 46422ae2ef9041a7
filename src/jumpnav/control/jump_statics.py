"""Static feed-forward torques: what the joints must give to hold a planar pose still with
all four feet on the ground (for the crouch before a jump).

With both planar feet in contact the pose is statically indeterminate; the ground forces are
taken vertical (no internal horizontal push between the feet), which leaves six unknowns
(four lumped torques, two vertical forces) for the seven equations of
B u + J_F^T T_F + J_B^T T_B = G(q), whose x row then holds trivially.
"""

from __future__ import annotations

import numpy as np

from jumpnav.robot.params import RobotParams
from jumpnav.robot.planar import PlanarModel


def static_lumped_torques(params: RobotParams, q: np.ndarray,
                          model: PlanarModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(u, grf): lumped joint torques (4) [N m] and ground forces (front x, z, back x, z) [N]
    that hold planar pose ``q`` at rest, both feet on the ground, vertical forces only.

    ``model``: the PlanarModel of ``params``, if the caller keeps one (building it costs
    ~15 ms, evaluating it ~0.1 ms)."""
    model = model if model is not None else PlanarModel(params)
    q = np.asarray(q, float)
    G = np.asarray(model.G(q)).ravel()
    jf = np.asarray(model.J_front(q))
    jb = np.asarray(model.J_back(q))
    A = np.column_stack([model.B, jf[1], jb[1]])  # unknowns: u (4), T_Fz, T_Bz
    sol, *_ = np.linalg.lstsq(A, G, rcond=None)
    grf = np.array([0.0, sol[4], 0.0, sol[5]])
    return sol[:4], grf
