"""Leg kinematics against MuJoCo's sites and mj_jacSite on the 3D robot."""

import mujoco
import numpy as np
import pytest

from jumpnav.robot.leg import all_legs, foot_jacobian, foot_position, inverse_kinematics
from jumpnav.errors import ParameterError
from jumpnav.robot.mjcf import build_scene_model
from jumpnav.robot.params import LEGS, load_params
from jumpnav.sim.indexing import RobotIndex


@pytest.fixture(scope="module")
def setup():
    params = load_params()
    model = build_scene_model(params)
    return params, model, RobotIndex.from_model(model)


def _random_state(model, idx, rng):
    data = mujoco.MjData(model)
    data.qpos[idx.root_qpos_adr:idx.root_qpos_adr + 3] = rng.normal(0, 0.3, 3)
    quat = rng.normal(size=4)
    data.qpos[idx.root_qpos_adr + 3:idx.root_qpos_adr + 7] = quat / np.linalg.norm(quat)
    data.qpos[idx.qpos_adr] = rng.uniform(-1.0, 1.0, 12) + np.tile([0.0, -0.8, 1.6], 4)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return data


def test_foot_position_and_jacobian_match_mujoco(setup):
    params, model, idx = setup
    legs = all_legs(params)
    rng = np.random.default_rng(3)
    for _ in range(5):
        data = _random_state(model, idx, rng)
        R = data.xmat[idx.trunk_body].reshape(3, 3)
        p_body = data.xpos[idx.trunk_body]
        q = data.qpos[idx.qpos_adr].reshape(4, 3)
        for i, leg in enumerate(LEGS):
            site = model.site(f"{leg}_foot_site").id
            p_ours = p_body + R @ foot_position(legs[leg], q[i])
            np.testing.assert_allclose(p_ours, data.site_xpos[site], atol=1e-9)
            jacp = np.zeros((3, model.nv))
            mujoco.mj_jacSite(model, data, jacp, None, site)
            j_mj = R.T @ jacp[:, idx.dof_adr[3 * i:3 * i + 3]]
            np.testing.assert_allclose(foot_jacobian(legs[leg], q[i]), j_mj, atol=1e-9)


def test_jacobian_matches_finite_differences(setup):
    params, _, _ = setup
    geo = all_legs(params)["RR"]
    q = np.array([0.2, -0.7, 1.4])
    h = 1e-6
    fd = np.column_stack([(foot_position(geo, q + h * e) - foot_position(geo, q - h * e)) / (2 * h) for e in np.eye(3)])
    # central difference error ~ h^2 * |third derivative| (lengths ~0.2 m)
    np.testing.assert_allclose(foot_jacobian(geo, q), fd, atol=1e-8)


def test_inverse_kinematics_round_trip(setup):
    params, _, _ = setup
    rng = np.random.default_rng(0)
    for leg, geo in all_legs(params).items():
        for _ in range(20):
            q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1.5, 0.5), rng.uniform(0.4, 2.4)])
            p = foot_position(geo, q) - np.asarray(geo.abad_m)
            np.testing.assert_allclose(inverse_kinematics(geo, p), q, atol=1e-9)


def test_inverse_kinematics_out_of_reach(setup):
    params, _, _ = setup
    geo = all_legs(params)["FL"]
    with pytest.raises(ParameterError, match="out of reach"):
        inverse_kinematics(geo, np.array([0.0, 0.06, -0.6]))


def test_vectorized_kinematics_matches_single_leg(setup):
    from jumpnav.robot.leg import FourLegs
    params, _, _ = setup
    legs = all_legs(params)
    four = FourLegs(params)
    rng = np.random.default_rng(5)
    q = rng.uniform(-1, 1, (4, 3)) + [0.0, -0.8, 1.6]
    p, J = four.kinematics(q)
    for i, leg in enumerate(LEGS):
        np.testing.assert_allclose(p[i], foot_position(legs[leg], q[i]), atol=1e-12)
        np.testing.assert_allclose(J[i], foot_jacobian(legs[leg], q[i]), atol=1e-12)
