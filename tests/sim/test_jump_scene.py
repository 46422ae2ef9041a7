"""The window scene and the jump runner's bookkeeping (contacts, perturbations, stand still)."""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from jump_fixtures import standing_arrays  # noqa: E402

from jumpnav.control.jump_reference import validate_arrays  # noqa: E402
from jumpnav.errors import ParameterError  # noqa: E402
from jumpnav.robot.mjcf import WORLD_CONAFFINITY, WORLD_CONTYPE  # noqa: E402
from jumpnav.robot.params import load_params  # noqa: E402
from jumpnav.sim.indexing import RobotIndex  # noqa: E402
from jumpnav.sim.jump_scene import build_window_scene  # noqa: E402
from jumpnav.runs.jump_sim import JumpPerturbation, JumpSimConfig, simulate_jump  # noqa: E402

BARS = np.array([[0.5, 0.55, 0.0, 0.13], [0.5, 0.55, 0.60, 2.0]])


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_window_geoms_collide_with_the_robot(params):
    sc = build_window_scene(params, BARS, window_width_m=0.6)
    m = sc.model
    names = sorted(m.geom(g).name for g in sc.window_geoms)
    assert names == ["window_bar_0", "window_bar_1", "window_post_left", "window_post_right"]
    idx = RobotIndex.from_model(m)
    for g in sc.window_geoms:
        assert m.geom_contype[g] == WORLD_CONTYPE and m.geom_conaffinity[g] == WORLD_CONAFFINITY
        # the robot's geoms can touch it: contype & conaffinity overlap in one direction
        r = idx.robot_geoms[0]
        assert (m.geom_contype[r] & m.geom_conaffinity[g]) or (m.geom_contype[g] & m.geom_conaffinity[r])
    bar = m.geom("window_bar_0")
    np.testing.assert_allclose(bar.size, [0.025, 0.3, 0.065])
    np.testing.assert_allclose(m.geom("window_bar_1").size[2] * 2, 0.4)  # capped height
    # posts beside the opening, outside its width, as tall as the top bar
    post = m.geom("window_post_left")
    assert post.pos[1] - post.size[1] == pytest.approx(0.3)
    assert sc.window_x_max_m == pytest.approx(0.55)


def test_scene_bad_input(params):
    with pytest.raises(ParameterError, match="narrower than the robot"):
        build_window_scene(params, BARS, window_width_m=0.1)
    with pytest.raises(ParameterError, match=r"\(K, 4\)"):
        build_window_scene(params, BARS[:, :3])
    with pytest.raises(ParameterError, match="ground_dz_m"):
        build_window_scene(params, BARS, ground_dz_m=0.5)


def test_friction_cone_is_coulombs_unless_asked(params):
    """Every scene has the elliptic (Coulomb) cone; "pyramidal" is MuJoCo's own, for studies. A
    block pressed with 100 N and pushed 0.45 x forward and 0.1 x sideways (|f_t| 0.46 of the
    normal force) holds on friction 0.5 with the elliptic cone and slides on the pyramid,
    which bounds |f_x| + |f_y| (0.55) by 0.5."""
    assert build_window_scene(params, BARS).model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert (build_window_scene(params, BARS, friction_cone="pyramidal").model.opt.cone
            == mujoco.mjtCone.mjCONE_PYRAMIDAL)
    with pytest.raises(ParameterError, match="friction_cone"):
        build_window_scene(params, BARS, friction_cone="square")
    with pytest.raises(ParameterError, match="friction_cone"):
        JumpSimConfig(friction_cone="round")
    slid = {}
    for cone in ("elliptic", "pyramidal"):
        m = build_window_scene(params, BARS, friction_cone=cone).model
        # a lone block on the floor with the scene's time step and floor stiffness
        spec = mujoco.MjSpec.from_string(f"""<mujoco><option timestep="{m.opt.timestep}" cone="{cone}"/>
            <worldbody><geom name="floor" type="plane" size="2 2 0.1" friction="0.5 0.005 0.0001"
            solref="{m.geom_solref[m.geom('floor').id][0]} 1"/><body pos="0 0 0.05"><freejoint/>
            <geom type="box" size="0.03 0.03 0.03" mass="1" friction="0.5 0.005 0.0001"/></body>
            </worldbody></mujoco>""")
        mb = spec.compile()
        d = mujoco.MjData(mb)
        for _ in range(1000):
            mujoco.mj_step(mb, d)
        x0 = d.qpos[:2].copy()
        push = 100.0 - 9.81
        for _ in range(2000):
            d.xfrc_applied[1, :3] = [0.45 * 100.0, 0.10 * 100.0, -push]
            mujoco.mj_step(mb, d)
        slid[cone] = float(np.linalg.norm(d.qpos[:2] - x0))
    # elliptic: MuJoCo's soft friction creeps (~8 mm in the second); pyramidal: ~2 m
    assert slid["elliptic"] < 0.02 and slid["pyramidal"] > 0.5, slid


@pytest.mark.parametrize("dz", [0.03, -0.03])
def test_ground_step(params, dz):
    sc = build_window_scene(params, BARS, ground_dz_m=dz)
    m, d = sc.model, mujoco.MjData(sc.model)
    mujoco.mj_forward(m, d)
    # a ray straight down beyond the window meets the landing ground at dz, before it at 0
    geomid = np.zeros(1, dtype=np.int32)
    far = mujoco.mj_ray(m, d, np.array([1.2, 0.0, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geomid)
    near = mujoco.mj_ray(m, d, np.array([-0.3, 0.0, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geomid)
    assert 1.0 - far == pytest.approx(dz, abs=1e-9)
    assert 1.0 - near == pytest.approx(0.0, abs=1e-9)


def test_standing_reference_keeps_the_robot_still(params):
    """A physically consistent reference (standing, with its static torques) is tracked on
    the 3D robot: joints within a few mrad... and no window contact with the window far away."""
    ref = validate_arrays(standing_arrays(params, bars=((1.5, 1.55, 0, 0.1), (1.5, 1.55, 0.6, 1.0))), params)
    res, log, _ = simulate_jump(params, ref, config=JumpSimConfig(stand_s=0.1, after_s=0.2))
    assert res.window_contacts == 0 and res.body_ground_contacts == 0
    assert res.landed_upright and not res.cleared and res.failures == ("not_cleared",)
    assert max(abs(v) for v in res.max_base_error.values()) < 0.02
    assert res.liftoff_s is None
    # symmetric: left and right legs move alike
    names = list(res.max_joint_error_rad)
    for a, b in (("FL_knee", "FR_knee"), ("RL_hip", "RR_hip")):
        np.testing.assert_allclose(log.q[:, names.index(a)], log.q[:, names.index(b)], atol=1e-6)


def test_window_contact_is_counted(params):
    """The lower bar placed under the front feet: the robot stands on it and it is counted."""
    from jumpnav.robot.planar import PlanarModel

    planar = PlanarModel(params)
    x_foot = float(planar.feet(planar.standing_q())[0, 0])  # front foot x of the standing robot
    bars = ((x_foot - 0.06, x_foot + 0.06, -0.05, 0.005), (x_foot - 0.06, x_foot + 0.06, 0.9, 1.2))
    ref = validate_arrays(standing_arrays(params, bars=bars), params)
    res, _, _ = simulate_jump(params, ref, config=JumpSimConfig(stand_s=0.05, after_s=0.05))
    assert res.window_contacts > 100
    assert "window_contact" in res.failures and not res.success
    assert res.min_bar_clearance_m <= 0.0


def test_perturbation_is_applied_and_validated(params):
    with pytest.raises(ParameterError, match="latency_s"):
        JumpPerturbation(latency_s=0.5)
    with pytest.raises(ParameterError, match="friction"):
        JumpPerturbation(friction=0.0)
    ref = validate_arrays(standing_arrays(params), params)
    cfg = JumpSimConfig(stand_s=0.05, after_s=0.05)
    _, nominal, _ = simulate_jump(params, ref, config=cfg)
    _, heavy, _ = simulate_jump(params, ref, perturbation=JumpPerturbation(body_mass_scale=1.5, strength=0.2),
                                config=cfg)
    knee = 2  # FL_knee
    # a heavier trunk needs more knee torque to stand; the weak motors give at most 20 %
    assert np.mean(np.abs(heavy.tau[-200:, knee])) > np.mean(np.abs(nominal.tau[-200:, knee])) + 0.3
    assert np.max(np.abs(heavy.tau[:, knee])) <= 0.2 * 28.0 + 1e-9
