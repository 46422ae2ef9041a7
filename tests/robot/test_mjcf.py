"""The 3D MuJoCo model: consistency with the planar model, naming, stepping without warnings."""

import mujoco
import numpy as np
import pytest

from jumpnav.robot.mjcf import build_scene_model, home_qpos, scene_mjcf, to_xml
from jumpnav.robot.params import JOINTS, LEGS, load_params
from jumpnav.robot.planar import PlanarModel
from jumpnav.sim.actuation import TorqueLimiter
from jumpnav.sim.indexing import RobotIndex, joint_names
from jumpnav.runs.stand import simulate_stand


@pytest.fixture(scope="module", params=[0.0, 2.25], ids=["bare", "payload"])
def setup(request):
    params = load_params()
    if request.param:
        params = params.with_payload(request.param)
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return params, model, data


def test_masses_match_params_and_planar(setup):
    params, model, _ = setup
    planar = PlanarModel(params)
    assert np.sum(model.body_mass) == pytest.approx(params.total_mass_kg, abs=1e-9)
    assert planar.total_mass_kg == pytest.approx(params.total_mass_kg, abs=1e-9)


def test_lumped_pitch_inertia_matches_3d(setup):
    params, model, data = setup
    planar = PlanarModel(params)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    idx = RobotIndex.from_model(model)
    r = idx.root_dof_adr
    D = np.asarray(planar.D(planar.standing_q()))
    # free joint: dofs 0..2 linear (world), 3..5 angular (body frame); pitch = body y
    assert M[r + 4, r + 4] == pytest.approx(D[2, 2], rel=1e-9)
    assert M[r, r] == pytest.approx(D[0, 0], rel=1e-9)
    # the lumped joint inertias: front hip of the planar model = FL hip + FR hip in 3D
    fl, fr = model.joint("FL_hip").dofadr[0], model.joint("FR_hip").dofadr[0]
    assert M[fl, fl] + M[fr, fr] == pytest.approx(D[3, 3], rel=1e-9)
    assert M[r + 4, fl] + M[r + 4, fr] == pytest.approx(D[2, 3], rel=1e-9)


def test_standing_height_matches_planar(setup):
    params, model, data = setup
    planar = PlanarModel(params)
    trunk = model.body("trunk").id
    assert data.xpos[trunk][2] == pytest.approx(planar.standing_q()[1], abs=1e-12)
    for leg in LEGS:
        foot = data.geom_xpos[model.geom(f"{leg}_foot").id]
        assert foot[2] == pytest.approx(params.leg.foot_radius_m, abs=1e-12)


def test_actuators_by_name_drive_their_joints(setup):
    params, model, data = setup
    idx = RobotIndex.from_model(model)
    assert [model.actuator(a).name for a in idx.actuator_id] == joint_names()
    for k, name in enumerate(joint_names()):
        d = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, d, 0)
        tau = np.zeros(12)
        tau[k] = 1.0
        idx.set_torques(d, tau)
        mujoco.mj_forward(model, d)
        nz = np.flatnonzero(np.abs(d.qfrc_actuator) > 1e-12)
        assert list(nz) == [model.joint(name).dofadr[0]]
        j = model.joint(name)
        assert idx.qpos_adr[k] == j.qposadr[0]


def test_ctrl_range_is_the_torque_limit(setup):
    params, model, _ = setup
    for leg in LEGS:
        for j in JOINTS:
            lo, hi = model.actuator(f"{leg}_{j}").ctrlrange
            assert hi == pytest.approx(params.torque_max(j)) and lo == pytest.approx(-params.torque_max(j))


def test_torque_limiter_applies_speed_curve():
    params = load_params()
    lim = TorqueLimiter(params)
    qd = np.zeros(12)
    qd[1] = 35.0  # FL hip fast forward
    out = lim.clamp(np.full(12, 100.0), qd)
    lo, hi = params.torque_limits_at_speed("hip", 35.0)
    assert out[1] == pytest.approx(hi)
    assert out[0] == pytest.approx(18.0) and out[2] == pytest.approx(params.torque_max("knee"))
    weak = TorqueLimiter(params, strength=0.9).clamp(np.full(12, 100.0), np.zeros(12))
    assert weak[2] == pytest.approx(0.9 * params.torque_max("knee"))


def test_home_keyframe_and_export_roundtrip(setup, tmp_path):
    params, model, _ = setup
    np.testing.assert_allclose(model.key("home").qpos, home_qpos(params))
    path = tmp_path / "scene.xml"
    path.write_text(to_xml(scene_mjcf(params)))
    again = mujoco.MjModel.from_xml_path(str(path))
    assert again.nbody == model.nbody and np.sum(again.body_mass) == pytest.approx(np.sum(model.body_mass))
    if params.payload.present:
        assert model.geom("payload").size[0] == pytest.approx(params.payload.size_m[0] / 2)


def test_steps_two_seconds_with_noisy_torques_without_warnings(setup):
    params, _, _ = setup
    res = simulate_stand(params, duration_s=2.0, torque_noise_nm=2.0, seed=3)
    assert res.warnings == 0
    assert res.max_tilt_deg < 20.0
    assert 0.15 < res.final_height_m < 0.35


def test_stand_holds_height():
    res = simulate_stand(load_params(), duration_s=1.0)
    assert res.final_height_m == pytest.approx(load_params().standing_height_m(), abs=0.03)
    assert res.max_tilt_deg < 2.0
