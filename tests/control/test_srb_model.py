"""Single-rigid-body parameters against MuJoCo's compiled model of the same RobotParams."""

import mujoco
import numpy as np
import pytest

from jumpnav.control.srb_model import rigid_body
from jumpnav.errors import ParameterError
from jumpnav.robot.mjcf import build_scene_model
from jumpnav.robot.params import load_params


@pytest.mark.parametrize("payload", [0.0, 2.25])
def test_mass_com_and_composite_inertia_match_mujoco(payload):
    params = load_params()
    if payload:
        params = params.with_payload(payload)
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    trunk = model.body("trunk").id
    body = rigid_body(params, "composite")
    assert abs(body.mass_kg - model.body_subtreemass[trunk]) < 1e-9
    assert abs(body.mass_kg - params.total_mass_kg) < 1e-9
    com_mj = data.subtree_com[trunk] - data.xpos[trunk]
    np.testing.assert_allclose(body.com_offset_m, com_mj, atol=1e-9)
    # composite inertia about the COM from MuJoCo's bodies (inertia in principal frames)
    inertia = np.zeros((3, 3))
    for b in range(1, model.nbody):
        R = data.ximat[b].reshape(3, 3)
        d = data.xipos[b] - data.subtree_com[trunk]
        m = model.body_mass[b]
        inertia += R @ np.diag(model.body_inertia[b]) @ R.T + m * (d @ d * np.eye(3) - np.outer(d, d))
    np.testing.assert_allclose(body.inertia_kgm2, inertia, atol=1e-9)


def test_trunk_inertia_is_smaller_and_payload_adds_to_it():
    params = load_params()
    trunk = rigid_body(params)
    comp = rigid_body(params, "composite")
    assert np.all(np.diag(trunk.inertia_kgm2) < np.diag(comp.inertia_kgm2))
    heavy = rigid_body(params.with_payload(2.25))
    assert heavy.mass_kg == pytest.approx(trunk.mass_kg + 2.25)
    assert np.all(np.diag(heavy.inertia_kgm2) > np.diag(trunk.inertia_kgm2))
    assert heavy.com_offset_m[2] > trunk.com_offset_m[2]


def test_unknown_inertia_model():
    with pytest.raises(ParameterError, match="composite"):
        rigid_body(load_params(), "welded")
