"""The planar 7-DOF model against MuJoCo's planar twin and against finite differences."""

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jumpnav.robot.mjcf import build_planar_twin
from jumpnav.robot.params import load_params
from jumpnav.robot.planar import NQ, POINT_NAMES, PlanarModel

N_STATES = 100


@pytest.fixture(scope="module", params=[0.0, 2.25], ids=["bare", "payload"])
def pair(request):
    params = load_params()
    if request.param:
        params = params.with_payload(request.param)
    return PlanarModel(params), build_planar_twin(params)


def random_states(rng, n):
    q = np.column_stack([
        rng.uniform(-1, 1, n), rng.uniform(0.1, 0.6, n), rng.uniform(-0.8, 0.8, n),
        rng.uniform(-2.0, 1.0, n), rng.uniform(0.4, 2.6, n), rng.uniform(-2.0, 1.0, n), rng.uniform(0.4, 2.6, n),
    ])
    qd = rng.normal(0, 3.0, (n, NQ))
    return q, qd


def test_twin_joint_order_matches_planar_q(pair):
    _, twin = pair
    names = [twin.joint(i).name for i in range(twin.njnt)]
    assert names == ["x", "z", "pitch", "front_hip", "front_knee", "back_hip", "back_knee"]


def test_mass_matrix_and_bias_match_mujoco(pair):
    model, twin = pair
    data = mujoco.MjData(twin)
    rng = np.random.default_rng(0)
    qs, qds = random_states(rng, N_STATES)
    M = np.zeros((NQ, NQ))
    worst_d = worst_b = 0.0
    for q, qd in zip(qs, qds):
        data.qpos[:] = q
        data.qvel[:] = qd
        mujoco.mj_forward(twin, data)
        mujoco.mj_fullM(twin, data, M)
        D = np.asarray(model.D(q))
        b = np.asarray(model.bias(q, qd)).ravel()
        worst_d = max(worst_d, np.max(np.abs(D - M)) / np.max(np.abs(M)))
        worst_b = max(worst_b, np.max(np.abs(b - data.qfrc_bias)) / np.max(np.abs(data.qfrc_bias)))
    assert worst_d < 1e-8
    assert worst_b < 1e-8


def test_key_points_match_mujoco_sites(pair):
    model, twin = pair
    data = mujoco.MjData(twin)
    rng = np.random.default_rng(1)
    qs, _ = random_states(rng, 20)
    for q in qs:
        data.qpos[:] = q
        mujoco.mj_kinematics(twin, data)
        pts = np.asarray(model.points(q))
        for i, name in enumerate(POINT_NAMES):
            site = data.site_xpos[twin.site(f"{name}_site").id]
            np.testing.assert_allclose(pts[:, i], site[[0, 2]], atol=1e-12)


def test_foot_jacobians_against_finite_differences(pair):
    model, _ = pair
    rng = np.random.default_rng(2)
    qs, qds = random_states(rng, 20)
    h = 1e-6
    for q, qd in zip(qs, qds):
        for foot, J, Jdqd in (("front", model.J_front, model.Jdot_qd_front), ("back", model.J_back, model.Jdot_qd_back)):
            col = 0 if foot == "front" else 1
            fd = np.column_stack([
                (np.asarray(model.feet(q + h * e))[:, col] - np.asarray(model.feet(q - h * e))[:, col]) / (2 * h)
                for e in np.eye(NQ)
            ])
            Jq = np.asarray(J(q))
            # central differences: truncation ~ h^2 |f'''| and rounding ~ eps |f| / h
            tol = 1e-6 * max(1.0, np.max(np.abs(Jq)))
            np.testing.assert_allclose(Jq, fd, atol=tol)
            # Jdot qd = d/dt (J qd) along qd: difference J along the motion
            fd_jd = (np.asarray(J(q + h * qd)) - np.asarray(J(q - h * qd))) / (2 * h) @ qd
            np.testing.assert_allclose(np.asarray(Jdqd(q, qd)).ravel(), fd_jd, atol=1e-5 * max(1.0, np.max(np.abs(fd_jd))))


def test_energy_conserved_in_free_flight(pair):
    model, _ = pair
    q0 = model.standing_q()
    q0[1] += 0.3
    qd0 = np.array([0.5, 1.0, 2.0, -3.0, 4.0, 2.0, -1.0])

    def f(_t, x):
        q, qd = x[:NQ], x[NQ:]
        return np.concatenate([qd, model.forward_dynamics(q, qd, np.zeros(4))])

    sol = solve_ivp(f, (0.0, 0.5), np.concatenate([q0, qd0]), rtol=1e-10, atol=1e-12, dense_output=False)
    energies = [sum(float(e) for e in model.energy(x[:NQ], x[NQ:])) for x in sol.y.T]
    assert sol.success
    assert np.max(np.abs(np.array(energies) - energies[0])) < 1e-6 * abs(energies[0])
    # and it is not trivially constant: kinetic energy does change
    kin = [float(model.energy(x[:NQ], x[NQ:])[0]) for x in sol.y.T]
    assert np.ptp(kin) > 0.1


def test_symbolic_use_gives_the_numeric_mass_matrix():
    """The NLP calls the model on CasADi symbols: the expression it gets evaluates to the numeric
    mass matrix (which test_mass_matrix_and_bias_match_mujoco checks against MuJoCo)."""
    import casadi as ca

    model = PlanarModel(load_params())
    q = ca.MX.sym("q", NQ)
    expr = model.D(q)
    assert isinstance(expr, ca.MX)
    D_of = ca.Function("D_of", [q], [expr])
    for qv in random_states(np.random.default_rng(4), 5)[0]:
        np.testing.assert_allclose(np.asarray(D_of(qv)), np.asarray(model.D(qv)), rtol=1e-12, atol=1e-12)


def test_standing_pose_is_on_the_floor_and_statically_held():
    model = PlanarModel(load_params())
    q = model.standing_q()
    feet = np.asarray(model.feet(q))
    np.testing.assert_allclose(feet[1], [model.lumped.foot_radius_m] * 2, atol=1e-12)
    # gravity must be carried by the ground: vertical forces sum to the weight
    qdd, grf = model.contact_dynamics(q, np.zeros(NQ), _static_torques(model, q))
    assert grf[1] + grf[3] == pytest.approx(model.total_mass_kg * 9.81, rel=1e-6)
    np.testing.assert_allclose(qdd, 0, atol=1e-6)


def _static_torques(model, q):
    """Joint torques holding the standing pose with vertical ground forces only (least squares)."""
    G = np.asarray(model.G(q)).ravel()
    JF, JB = np.asarray(model.J_front(q)), np.asarray(model.J_back(q))
    A = np.hstack([model.B, JF.T[:, 1:2], JB.T[:, 1:2]])  # u (4), Fz front, Fz back
    sol, *_ = np.linalg.lstsq(A, G, rcond=None)
    assert np.allclose(A @ sol, G, atol=1e-9)
    return sol[:4]
