"""Planar model evaluation speed: CasADi D(q) and C qd + G against MuJoCo's planar twin.

Peer: MuJoCo computing the same quantities (mj_forward + mj_fullM) on the planar twin, in the
same run. Run: python -m benchmarks.robot_model
"""

from __future__ import annotations

import mujoco
import numpy as np

from benchmarks.common import time_calls, write_result
from jumpnav.robot.mjcf import build_planar_twin
from jumpnav.robot.params import load_params
from jumpnav.robot.planar import PlanarModel


def main() -> None:
    params = load_params().with_payload(2.25)
    planar = PlanarModel(params)
    twin = build_planar_twin(params)
    data = mujoco.MjData(twin)
    rng = np.random.default_rng(0)
    q = planar.standing_q() + rng.normal(0, 0.1, 7)
    qd = rng.normal(0, 2, 7)
    M = np.zeros((7, 7))

    def ours():
        planar.D(q)
        planar.bias(q, qd)

    def peer():
        data.qpos[:] = q
        data.qvel[:] = qd
        mujoco.mj_forward(twin, data)
        mujoco.mj_fullM(twin, data, M)

    n = 2000
    t_ours = np.median(time_calls(ours, n))
    t_peer = np.median(time_calls(peer, n))
    body = f"""
| quantity | jumpnav planar (CasADi, numeric call) | MuJoCo planar twin | ratio (ours / MuJoCo) |
|---|---|---|---|
| D(q) and C(q, qd) qd + G(q), median of {n} | {t_ours * 1e6:.1f} µs | {t_peer * 1e6:.1f} µs | {t_ours / t_peer:.2f} |

The CasADi functions are meant for symbolic use inside the jump optimization, where their cost
is paid once when the NLP is built; the numeric call is measured here for scale. Both compute the
same numbers to 1e-8 relative (tests/robot/test_planar_vs_mujoco.py).
"""
    write_result("robot_model", "Robot model", body)


if __name__ == "__main__":
    main()
