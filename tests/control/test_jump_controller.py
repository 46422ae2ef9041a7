"""The jump controller's arithmetic: eq. 18, the leg mapping, the gain schedule, the crouch."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from jump_fixtures import standing_arrays  # noqa: E402

from jumpnav.control.jump_controller import JumpController, planar_to_legs  # noqa: E402
from jumpnav.control.jump_gains import JumpGains, PhaseGains  # noqa: E402
from jumpnav.control.jump_reference import validate_arrays  # noqa: E402
from jumpnav.errors import ParameterError  # noqa: E402
from jumpnav.robot.params import load_params  # noqa: E402
from jumpnav.sim.indexing import joint_names  # noqa: E402

NAMES = joint_names()


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def ref(params):
    a = standing_arrays(params)
    n = len(a["t"])
    a["q"][:, 3] += np.linspace(0.0, 0.3, n)  # front hip ramps, back knee ramps
    a["q"][:, 6] += np.linspace(0.0, -0.2, n)
    a["tau"][:, 0] = np.linspace(-10.0, 10.0, n)
    return validate_arrays(a, params)


def test_planar_to_legs_by_name():
    m = planar_to_legs(np.array([[1.0, 2.0, 3.0, 4.0]]), scale=0.5)[0]
    want = {"hip": {"F": 0.5, "R": 1.5}, "knee": {"F": 1.0, "R": 2.0}}
    for name, v in zip(NAMES, m):
        leg, joint = name.split("_")
        assert v == (0.0 if joint == "abad" else want[joint][leg[0]]), name


def test_eq18_each_leg_half_the_lumped_torque(params, ref):
    g = JumpGains(pd_delay_s=0.0)
    c = JumpController(params, ref, g)
    q_stand = planar_to_legs(ref.q[:1, 3:])[0]
    c.reset(None, 10.0, q_stand=q_stand)
    t = 10.0 + c.jump_start_s + 0.2  # phase 1 or 2
    q_des, qd_des, ff, kp, kd = c.desired(t)
    k = int(round(0.2 / 0.001))
    assert ff[NAMES.index("FL_hip")] == pytest.approx(0.5 * ref.resample(0.001).tau[k, 0])
    assert ff[NAMES.index("FR_hip")] == ff[NAMES.index("FL_hip")]
    q = q_des + 0.01
    qd = qd_des - 0.5
    tau = c.compute_from_state(q, qd, t)
    np.testing.assert_allclose(tau, ff + kp * (q_des - q) + kd * (qd_des - qd))
    assert kp[NAMES.index("RL_knee")] == g.phase(int(c.ref.phase[k])).kp_knee
    assert kp[NAMES.index("FL_abad")] == g.abad_kp and q_des[NAMES.index("FL_abad")] == 0.0


def test_landing_gains_interpolated_and_ff_scaled(params, ref):
    g = JumpGains(landing_start=PhaseGains(10, 1, 12, 1), landing_end=PhaseGains(30, 3, 36, 3), landing_ff_scale=0.4, pd_delay_s=0.0,
                  landing_mode="plan")
    c = JumpController(params, ref, g)
    c.reset(None, 0.0, q_stand=planar_to_legs(ref.q[:1, 3:])[0])
    r = c.ref
    t_land, t_end = ref.phase_start_s(4), r.duration_s
    hip = NAMES.index("RR_hip")
    _, _, ff0, kp0, kd0 = c.desired(c.jump_start_s + t_land)
    _, _, ffm, kpm, _ = c.desired(c.jump_start_s + 0.5 * (t_land + t_end))
    _, _, ff1, kp1, kd1 = c.desired(c.jump_start_s + t_end)
    assert kp0[hip] == pytest.approx(10, abs=0.3) and kp1[hip] == pytest.approx(30)
    assert kpm[hip] == pytest.approx(20, abs=0.3)
    assert kd1[NAMES.index("RR_knee")] == pytest.approx(3)
    k = int(round(t_land / r.dt_s))
    assert ff0[NAMES.index("FL_hip")] == pytest.approx(0.4 * 0.5 * r.tau[k, 0])
    assert c.phase_at(c.jump_start_s + t_land + 0.01) == "landing"


def test_absorb_landing_moves_to_the_stand_pose(params, ref):
    g = JumpGains(landing_start=PhaseGains(10, 1, 12, 1), landing_end=PhaseGains(30, 3, 36, 3), landing_ff_scale=0.4,
                  landing_mode="absorb", landing_s=0.3, pd_delay_s=0.0)
    c = JumpController(params, ref, g)
    stand = planar_to_legs(np.array([[-0.7, 1.4, -0.7, 1.4]]))[0]
    c.reset(None, 0.0, q_stand=stand)
    r = c.ref
    k = int(np.flatnonzero(r.phase == 4)[0])  # the first 1 ms sample of the landing phase
    t_td = c.jump_start_s + k * r.dt_s
    q0, _, ff0, kp0, _ = c.desired(t_td)
    q1, qd1, ff1, kp1, _ = c.desired(t_td + 0.3)
    np.testing.assert_allclose(q0, planar_to_legs(r.q[k:k + 1, 3:])[0])  # the planned touchdown pose
    np.testing.assert_allclose(ff0[NAMES.index("FL_hip")], 0.4 * 0.5 * r.tau[k, 0])
    np.testing.assert_allclose(q1, stand, atol=1e-4)
    np.testing.assert_allclose(ff1, c._static_ff, atol=0.02)
    assert kp0[NAMES.index("RR_knee")] == pytest.approx(12) and kp1[NAMES.index("RR_knee")] == pytest.approx(36, abs=0.1)
    assert c.phase_at(t_td + 0.29) == "landing" and c.phase_at(t_td + 0.31) == "stand"


def test_crouch_starts_at_stand_pose_and_ends_at_first_pose(params, ref):
    c = JumpController(params, ref, JumpGains(crouch_s=0.4, settle_s=0.1, pd_delay_s=0.0))
    stand = planar_to_legs(np.array([[-0.7, 1.4, -0.7, 1.4]]))[0]
    c.reset(None, 1.0, q_stand=stand)
    q_a, *_ = c.desired(1.0)
    np.testing.assert_allclose(q_a, stand)
    q_b, qd_b, *_ = c.desired(1.0 + c.jump_start_s)
    np.testing.assert_allclose(q_b, planar_to_legs(ref.q[:1, 3:])[0])
    steps = np.diff(np.array([c.desired(1.0 + 0.001 * k)[0] for k in range(700)]), axis=0)
    assert np.max(np.abs(steps)) < 0.005  # smooth: under 5 mrad per ms
    assert c.phase_at(1.2) == "crouch" and c.phase_at(1.0 + c.jump_start_s) == "all_feet"
    # after the trajectory the stand returns to the starting pose and holds it
    q_end, qd_end, ff_end, *_ = c.desired(1.0 + c.duration_s + 5.0)
    np.testing.assert_allclose(q_end, stand)
    assert np.all(qd_end == 0)
    np.testing.assert_allclose(ff_end, c._static_ff)  # the standing pose's static torques
    c.compute_from_state(stand, np.zeros(12), 1.0 + c.duration_s)
    assert c.done and c.phase == "stand"


def test_bad_inputs(params, ref):
    c = JumpController(params, ref)
    with pytest.raises(ParameterError, match="reset"):
        c.compute_from_state(np.zeros(12), np.zeros(12), 0.0)
    with pytest.raises(ParameterError, match="12 finite"):
        c.reset(None, 0.0, q_stand=np.zeros(11))
    with pytest.raises(ParameterError, match="PhaseGains.kp_hip"):
        PhaseGains(-1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match="landing_ff_scale"):
        JumpGains(landing_ff_scale=float("nan"))
    with pytest.raises(ParameterError, match="must be a Trajectory"):
        JumpController(params, {"t": 1})


def test_friction_compensation_follows_the_desired_speed(params):
    a = standing_arrays(params)
    a["qd"][:, 4] = np.linspace(-5.0, 5.0, len(a["t"]))  # front knee speed sweeps through 0
    ref = validate_arrays(a, params)
    on = JumpController(params, ref, JumpGains(friction_compensation=True))
    off = JumpController(params, ref, JumpGains(friction_compensation=False))
    stand = planar_to_legs(ref.q[:1, 3:])[0]
    for c in (on, off):
        c.reset(None, 0.0, q_stand=stand)
    knee = NAMES.index("FR_knee")
    for t_rel, sign in ((0.05, -1.0), (0.55, 1.0)):  # phases 1 and 3 (the landing is replaced)
        t = on.jump_start_s + t_rel
        q_des, qd_des, ff_on, _, _ = on.desired(t)
        ff_off = off.desired(t)[2]
        extra = ff_on[knee] - ff_off[knee]
        fric = params.actuator.joint_dry_friction_nm
        assert np.sign(extra) == sign and fric * 0.99 < abs(extra) < fric + 0.1
        assert ff_on[NAMES.index("FR_hip")] == ff_off[NAMES.index("FR_hip")]  # the hip does not move


def test_height_feedback_is_minus_jacobian_transpose_of_the_rear_foot_force(params, ref):
    """The rear-feet height feedback equals -J^T f with MuJoCo's own foot-site Jacobian: joint
    torques that make each rear foot push the trunk up with f_z / 2 (world vertical)."""
    import mujoco

    from jumpnav.robot.mjcf import build_scene_model, home_qpos

    model = build_scene_model(params)
    data = mujoco.MjData(model)
    qpos = home_qpos(params)
    pitch = 0.3
    qpos[3:7] = [np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0]  # nose down by 0.3 rad (+y)
    qpos[7:] += np.tile([0.0, 0.2, -0.3], 4)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    c = JumpController(params, ref, JumpGains())
    c.bind(model)
    q = data.qpos[c._qpos_adr]
    fz = 50.0
    tau = c._rear_feet_torques(q, pitch, fz)
    for leg in ("RL", "RR"):
        jac = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jac, None, model.site(f"{leg}_foot_site").id)
        dofs = [model.jnt_dofadr[model.joint(f"{leg}_{j}").id] for j in ("hip", "knee")]
        want = -jac[:, dofs].T @ np.array([0.0, 0.0, fz / 2])
        got = tau[[NAMES.index(f"{leg}_hip"), NAMES.index(f"{leg}_knee")]]
        np.testing.assert_allclose(got, want, atol=1e-9)
    front = [NAMES.index(f"{leg}_{j}") for leg in ("FL", "FR") for j in ("abad", "hip", "knee")]
    assert np.all(tau[front] == 0)


def test_height_feedback_only_in_the_rear_feet_phase(params, ref):
    g = JumpGains(pitch_kp=0.0, pitch_kd=0.0, height_kp=100.0, height_kd=10.0)
    c = JumpController(params, ref, g)
    c.reset(None, 0.0, q_stand=planar_to_legs(ref.q[:1, 3:])[0])
    r = c.ref
    q = planar_to_legs(ref.q[:1, 3:])[0]
    for phase, active in ((1, False), (2, True), (3, False)):
        k = int(np.flatnonzero(r.phase == phase)[len(np.flatnonzero(r.phase == phase)) // 2])
        t = c.jump_start_s + k * r.dt_s
        plain = c.compute_from_state(q, np.zeros(12), t, 0.0, 0.0)
        low = c.compute_from_state(q, np.zeros(12), t, 0.0, 0.0, r.q[k, 1] - 0.02, r.qd[k, 1])
        assert np.any(plain != low) == active, phase


def test_gain_and_landing_settings_are_checked():
    with pytest.raises(ParameterError, match="landing_mode must be one of balance"):
        JumpGains(landing_mode="bounce")
    with pytest.raises(ParameterError, match="touchdown_after"):
        JumpGains(touchdown_after=1.2)
    with pytest.raises(ParameterError, match="height_kd"):
        JumpGains(height_kd=-1.0)


def test_abad_feedforward_is_minus_jacobian_transpose_of_the_planned_force(params):
    """JumpGains.abad_feedforward: in the take-off each abad gets -J^T f of its foot's half of
    the planned lumped force (world x, z, no sideways part), J from MuJoCo's own foot site at
    the planned pose; nothing elsewhere, and nothing with the option off."""
    import mujoco

    from jumpnav.robot.mjcf import build_scene_model, home_qpos

    a = standing_arrays(params)
    n = len(a["t"])
    a["q"][:, 2] = np.linspace(0.0, 0.4, n)  # the trunk pitches nose down
    a["q"][:, 3] += np.linspace(0.0, -0.3, n)
    a["grf"][:, 0] = np.linspace(-20.0, 10.0, n)  # front x
    a["grf"][:, 2] = np.linspace(15.0, -5.0, n)  # back x
    ref = validate_arrays(a, params)
    on = JumpController(params, ref, JumpGains(abad_feedforward=True))
    off = JumpController(params, ref, JumpGains(abad_feedforward=False))
    r = on.ref
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    abad = [NAMES.index(f"{leg}_abad") for leg in ("FL", "FR", "RL", "RR")]
    for phase in (1, 2):
        k = int(np.flatnonzero(r.phase == phase)[len(np.flatnonzero(r.phase == phase)) // 2])
        extra = on._jump_ff[k] - off._jump_ff[k]
        assert np.all(np.delete(extra, abad) == 0)
        qpos = home_qpos(params)
        p = r.q[k, 2]
        qpos[3:7] = [np.cos(p / 2), 0.0, np.sin(p / 2), 0.0]
        qpos[7:] = planar_to_legs(r.q[k:k + 1, 3:])[0]
        data.qpos[:] = qpos
        mujoco.mj_forward(model, data)
        for leg in ("FL", "FR", "RL", "RR"):
            c = 0 if leg[0] == "F" else 2
            f = np.array([0.5 * r.grf[k, c], 0.0, 0.5 * r.grf[k, c + 1]])
            jac = np.zeros((3, model.nv))
            mujoco.mj_jacSite(model, data, jac, None, model.site(f"{leg}_foot_site").id)
            want = -jac[:, model.jnt_dofadr[model.joint(f"{leg}_abad").id]] @ f
            assert extra[NAMES.index(f"{leg}_abad")] == pytest.approx(want, abs=1e-9), (phase, leg)
        assert abs(extra[abad[0]]) > 0.5 and extra[abad[0]] == pytest.approx(-extra[abad[1]])
    k3 = int(np.flatnonzero(r.phase == 3)[0])
    assert np.all(on._jump_ff[k3:] == off._jump_ff[k3:])


def test_pd_reference_is_pd_delay_behind_the_feed_forward(params, ref):
    """JumpGains.pd_delay_s: the PD terms compare the state with the timeline d steps before
    the feed-forward's sample; with d = 0 both are the same sample."""
    q_stand = planar_to_legs(ref.q[:1, 3:])[0]
    c0 = JumpController(params, ref, JumpGains(pd_delay_s=0.0))
    c3 = JumpController(params, ref, JumpGains(pd_delay_s=0.003))
    assert (c0.pd_delay_steps, c3.pd_delay_steps) == (0, 3)
    for c in (c0, c3):
        c.reset(None, 0.0, q_stand=q_stand)
    t = c0.jump_start_s + 0.5  # in the push-off, the reference moving fast
    q_a, qd_a, ff_a, kp, kd = c0.desired(t)
    q_b, qd_b, ff_b, _, _ = c3.desired(t)
    q_late, qd_late, _, _, _ = c0.desired(t - 0.003)
    np.testing.assert_array_equal(ff_a, ff_b)
    np.testing.assert_array_equal(q_b, q_late)
    np.testing.assert_array_equal(qd_b, qd_late)
    assert np.max(np.abs(q_b - q_a)) > 1e-3  # the delay is visible
    q, qd = q_a + 0.01, qd_a - 0.2
    np.testing.assert_allclose(c3.compute_from_state(q, qd, t), ff_b + kp * (q_b - q) + kd * (qd_b - qd))
