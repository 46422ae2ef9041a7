"""The knee convention against two sources jumpnav did not write.

1. MIT Cheetah-Software's ``computeLegJacobianAndPosition`` (LegController.cpp), its formula
   written out below (the knee's small y offset ``kneeLinkY_offset`` left out, as jumpnav's
   parameters have none).
2. pybullet_data's Mini Cheetah URDF (hip and knee axes (0, -1, 0)), loaded in MuJoCo and
   driven with the same joint angles.

Both put the knee **behind** the hip at the standing pose (q_hip -0.8, q_knee +1.6).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from independent_model import URDF_JOINT_MAP, URDF_LEG, urdf_kinematic_model
from jumpnav.robot.leg import FourLegs, all_legs, foot_in_leg_frame
from jumpnav.robot.mjcf import build_scene_model, home_qpos
from jumpnav.robot.params import LEGS, load_params
from jumpnav.robot.planar import PlanarModel
from jumpnav.sim.indexing import RobotIndex, joint_names


def cheetah_software_foot(q, side, l_abad, l_hip, l_knee):
    """computeLegJacobianAndPosition's p: foot relative to the abad joint, body axes."""
    s1, s2 = np.sin(q[0]), np.sin(q[1])
    c1, c2 = np.cos(q[0]), np.cos(q[1])
    s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
    return np.array([
        l_knee * s23 + l_hip * s2,
        l_abad * side * c1 + l_knee * (s1 * c23) + l_hip * c2 * s1,
        l_abad * side * s1 - l_knee * (c1 * c23) - l_hip * c1 * c2,
    ])


@pytest.fixture(scope="module")
def params():
    return load_params()


def _random_legs(rng, n):
    """n random (abad, hip, knee) around the standing pose, within the joint ranges."""
    return np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-1.8, 0.6, n), rng.uniform(0.4, 2.6, n)])


def test_knee_behind_hip_at_standing_pose_in_planar_model_and_mjcf(params):
    planar = PlanarModel(params)
    pts = np.asarray(planar.points(planar.standing_q()))  # columns: F hip, knee, foot, B hip, knee, foot
    for hip, knee, foot in ((0, 1, 2), (3, 4, 5)):
        assert pts[0, knee] < pts[0, hip] - 0.1
        assert abs(pts[0, foot] - pts[0, hip]) < 0.03
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(params)
    mujoco.mj_kinematics(model, data)
    for leg in LEGS:
        hip = data.site(f"{leg}_hip_site").xpos
        knee = data.site(f"{leg}_knee_site").xpos
        assert knee[0] < hip[0] - 0.1, leg
        assert knee[2] < hip[2]


def test_3d_legs_match_the_cheetah_software_formula(params):
    rng = np.random.default_rng(14)
    legs = all_legs(params)
    four = FourLegs(params)
    g = params.leg
    for q in _random_legs(rng, 50):
        qs = np.tile(q, (4, 1))
        p_four, _ = four.kinematics(qs)
        for i, leg in enumerate(LEGS):
            side = 1.0 if leg[1] == "L" else -1.0
            want = cheetah_software_foot(q, side, g.hip_location_m[1], g.hip.length_m, g.foot_centre_m)
            np.testing.assert_allclose(foot_in_leg_frame(legs[leg], q), want, atol=1e-12)
            np.testing.assert_allclose(p_four[i] - legs[leg].abad_m, want, atol=1e-12)


def test_planar_legs_match_the_cheetah_software_formula(params):
    rng = np.random.default_rng(15)
    planar = PlanarModel(params)
    g = params.leg
    for qf, qb in zip(_random_legs(rng, 20), _random_legs(rng, 20)):
        q = np.array([0.1, 0.3, 0.0, qf[1], qf[2], qb[1], qb[2]])
        pts = np.asarray(planar.points(q))
        for (hip, foot), qleg in (((0, 2), qf), ((3, 5), qb)):
            want = cheetah_software_foot((0.0, qleg[1], qleg[2]), 1.0, 0.0, g.hip.length_m, g.foot_centre_m)
            np.testing.assert_allclose(pts[:, foot] - pts[:, hip], want[[0, 2]], atol=1e-12)


def _pose(model, data, qpos_adr, q12):
    data.qpos[:] = 0.0
    data.qpos[2] = 0.5
    data.qpos[3] = 1.0
    data.qpos[qpos_adr] = q12
    mujoco.mj_kinematics(model, data)


def test_foot_ball_is_the_urdf_toe_and_reaches_mits_contact_point(params):
    """The foot ball's centre and radius are the URDF's toe (centre below the knee, sphere
    radius), and centre + radius is the knee link length of MIT's kinematics (knee to contact)."""
    urdf = urdf_kinematic_model()
    for s in URDF_LEG.values():
        toe = urdf.body(f"toe_{s}")
        assert urdf.body_parentid[toe.id] == urdf.body(f"shank_{s}").id
        np.testing.assert_allclose(urdf.body_pos[toe.id], [0.0, 0.0, -params.leg.foot_centre_m], atol=1e-9)
        spheres = [g for g in range(urdf.ngeom) if urdf.geom_bodyid[g] == toe.id
                   and urdf.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE]
        assert spheres, s
        assert urdf.geom_size[spheres[0], 0] == pytest.approx(params.leg.foot_radius_m, abs=1e-9)
    assert params.leg.foot_centre_m + params.leg.foot_radius_m == pytest.approx(params.leg.knee.length_m)


def test_models_put_knees_and_feet_where_the_independent_urdf_does(params):
    """For the same random joint angles on all four legs, jumpnav's MJCF and 3D kinematics put
    the knees and the foot-ball centres where pybullet_data's URDF puts its knees and toes."""
    urdf = urdf_kinematic_model()
    ours = build_scene_model(params)
    idx = RobotIndex.from_model(ours)
    u_adr = np.array([urdf.jnt_qposadr[urdf.joint(URDF_JOINT_MAP[n]).id] for n in joint_names()])
    du, do = mujoco.MjData(urdf), mujoco.MjData(ours)
    legs = all_legs(params)
    rng = np.random.default_rng(16)
    for _ in range(20):
        q = _random_legs(rng, 4)
        _pose(urdf, du, u_adr, q.ravel())
        _pose(ours, do, idx.qpos_adr, q.ravel())
        for i, leg in enumerate(LEGS):
            s = URDF_LEG[leg]
            knee_u = du.body(f"shank_{s}").xpos
            toe_u = du.body(f"toe_{s}").xpos
            knee_o = do.site(f"{leg}_knee_site").xpos
            foot_o = do.site(f"{leg}_foot_site").xpos
            np.testing.assert_allclose(knee_o, knee_u, atol=1e-6, err_msg=leg)
            np.testing.assert_allclose(foot_o, toe_u, atol=1e-6, err_msg=leg)
            # jumpnav's kinematics (body frame, trunk at (0, 0, 0.5), level) agree too
            foot_k = np.array([0.0, 0.0, 0.5]) + legs[leg].abad_m + foot_in_leg_frame(legs[leg], q[i])
            np.testing.assert_allclose(foot_k, foot_o, atol=1e-9, err_msg=leg)


def test_exported_jump_dat_stands_with_knees_behind_hips_on_the_urdf(params, tmp_path):
    """The standing pose written to MIT's jump.dat, read back and posed on the independent
    URDF: knees behind the hips, feet under them."""
    from jump_fixtures import standing_arrays
    from jumpnav.jump.trajectory import Trajectory, read_dat, write_dat

    a = standing_arrays(params)
    traj = Trajectory(**{k: a[k] for k in ("t", "q", "qd", "tau", "grf", "phase", "points", "obstacles")})
    q7 = read_dat(write_dat(traj, tmp_path / "jump.dat"))[0, :7]
    urdf = urdf_kinematic_model()
    data = mujoco.MjData(urdf)
    per_leg = {leg: (0.0, q7[3], q7[4]) if leg[0] == "F" else (0.0, q7[5], q7[6]) for leg in LEGS}
    q12 = np.concatenate([per_leg[leg] for leg in LEGS])
    _pose(urdf, data, np.array([urdf.jnt_qposadr[urdf.joint(URDF_JOINT_MAP[n]).id] for n in joint_names()]), q12)
    for leg in LEGS:
        s = URDF_LEG[leg]
        hip, knee, toe = (data.body(f"{b}_{s}").xpos for b in ("thigh", "shank", "toe"))
        assert knee[0] < hip[0] - 0.1, leg
        assert abs(toe[0] - hip[0]) < 0.04, leg
