"""Convex MPC: exact discretization, static balance, friction cone and normal-force limits,
and the OSQP solution against Clarabel on the same QP."""

import numpy as np
import pytest
import scipy.linalg

from jumpnav.control.gait import standing, trot
from jumpnav.control.mpc import ConvexMpc, MpcSettings, reference_trajectory
from jumpnav.control.srb_model import NX, SrbDynamics, rigid_body
from jumpnav.errors import ParameterError
from jumpnav.robot.params import GRAVITY_M_S2, load_params

FEET = np.array([[0.19, 0.11, -0.29], [0.19, -0.11, -0.29], [-0.19, 0.11, -0.29], [-0.19, -0.11, -0.29]])


@pytest.fixture(scope="module")
def dyn():
    return SrbDynamics(rigid_body(load_params()))


def _state(z=0.29, v=(0.0, 0.0, 0.0), yaw=0.0):
    x0 = np.zeros(NX)
    x0[2], x0[5], x0[9:12], x0[12] = yaw, z, v, 1.0
    return x0


def test_discretization_is_exact_zero_order_hold(dyn):
    A, B = dyn.continuous(0.7, FEET)
    dt = 0.03
    M = np.zeros((NX + 12, NX + 12))
    M[:NX, :NX], M[:NX, NX:] = A, B
    E = scipy.linalg.expm(M * dt)
    Ad, Bd = dyn.discrete(0.7, FEET, dt)
    np.testing.assert_allclose(Ad, E[:NX, :NX], atol=1e-12)
    np.testing.assert_allclose(Bd, E[:NX, NX:], atol=1e-12)


def test_mpc_constraint_matrix_matches_srb_discretization(dyn):
    """The sparse QP's dynamics rows equal -Ad, -Bd of SrbDynamics.discrete (fast vs obvious)."""
    mpc = ConvexMpc(dyn, MpcSettings(horizon=3))
    ref = reference_trajectory(_state(), np.zeros(3), 0.4, np.array([0.3, 0.1, 0]), 0.5, 0.29, 3, 0.03)
    qp = mpc.build(_state(yaw=0.4), ref, FEET, np.ones((3, 4), dtype=bool))
    A = qp.A.toarray()
    for k in range(3):
        Ad, Bd = dyn.discrete(ref[k, 2], FEET, 0.03)
        rows = slice(NX * k, NX * (k + 1))
        np.testing.assert_allclose(A[rows, NX * 3 + 12 * k:NX * 3 + 12 * (k + 1)], -Bd, atol=1e-12)
        if k > 0:
            np.testing.assert_allclose(A[rows, NX * (k - 1):NX * k], -Ad, atol=1e-12)
    np.testing.assert_allclose(qp.l[:NX], dyn.discrete(ref[0, 2], FEET, 0.03)[0] @ _state(yaw=0.4), atol=1e-12)


def test_standing_balance_carries_the_weight(dyn):
    mpc = ConvexMpc(dyn)
    s = mpc.s
    x0 = _state()
    ref = reference_trajectory(x0, np.zeros(3), 0.0, np.zeros(3), 0.0, 0.29, s.horizon, s.dt_s)
    sol = mpc.solve(mpc.build(x0, ref, FEET, standing(10).table(0, s.horizon)))
    weight = dyn.body.mass_kg * GRAVITY_M_S2
    assert abs(sol.forces[0, :, 2].sum() - weight) < 0.02 * weight
    assert np.all(np.abs(sol.forces[0, :, :2]) < 1.0)


@pytest.mark.parametrize("v_ref", [0.0, 1.5, -2.0])
def test_forces_respect_friction_cone_and_limits(dyn, v_ref):
    """With a reference far from the state the horizontal forces push against the cone."""
    s = MpcSettings(mu=0.4, f_min_n=2.0, f_max_n=60.0)
    mpc = ConvexMpc(dyn, s)
    x0 = _state(v=(-v_ref, 0.3, 0.0))
    ref = reference_trajectory(x0, np.zeros(3), 0.0, np.array([v_ref, -0.3, 0.0]), 1.0, 0.29, s.horizon, s.dt_s)
    table = trot(10).table(3, s.horizon)
    built = mpc.build(x0, ref, FEET, table)
    sol = mpc.solve(built)
    f = sol.forces
    z = np.concatenate([sol.states.ravel(), f.ravel()])
    # OSQP's primal residual bound (unscaled termination): eps_abs + eps_rel * max(|A z|, |z|)
    tol = s.eps_abs + s.eps_rel * max(np.max(np.abs(built.A @ z)), np.max(np.abs(z))) + 1e-9
    stance = table.astype(bool)
    assert np.all(np.abs(f[~stance]) < tol), "swing feet must carry no force"
    fz = f[..., 2][stance]
    assert np.all(fz >= s.f_min_n - tol) and np.all(fz <= s.f_max_n + tol)
    for axis in (0, 1):
        assert np.all(np.abs(f[..., axis][stance]) <= s.mu * fz + tol)
    if v_ref != 0.0:
        ratio = np.max(np.abs(f[..., 0][stance]) / fz)
        assert ratio > 0.9 * s.mu, f"cone not exercised (max |fx|/fz {ratio:.2f})"


def test_osqp_matches_clarabel_on_the_same_qp(dyn):
    clarabel = pytest.importorskip("clarabel")
    mpc = ConvexMpc(dyn, MpcSettings(eps_abs=1e-6, eps_rel=1e-6, max_iter=4000))
    s = mpc.s
    x0 = _state(v=(0.2, 0.0, 0.0))
    ref = reference_trajectory(x0, np.zeros(3), 0.0, np.array([0.8, 0.0, 0.0]), 0.3, 0.29, s.horizon, s.dt_s)
    qp = mpc.build(x0, ref, FEET, trot(10).table(0, s.horizon))
    sol = mpc.solve(qp)
    from jumpnav.control.qp_convert import to_clarabel
    P, q, A, b, cones = to_clarabel(qp)
    res = clarabel.DefaultSolver(P, q, A, b, cones, clarabel.DefaultSettings()).solve()
    assert str(res.status) == "Solved"
    z_osqp = np.concatenate([sol.states.ravel(), sol.forces.ravel()])
    z_cl = np.array(res.x)
    obj = lambda z: 0.5 * z @ (qp.P @ z) + qp.q @ z
    assert abs(obj(z_osqp) - obj(z_cl)) <= 1e-4 * abs(obj(z_cl)) + 1e-6
    np.testing.assert_allclose(sol.forces.ravel(), z_cl[NX * s.horizon:], atol=0.05)


def test_bad_inputs_are_refused(dyn):
    mpc = ConvexMpc(dyn)
    with pytest.raises(ParameterError, match="expected"):
        mpc.build(np.zeros(12), np.zeros((10, NX)), FEET, np.ones((10, 4), dtype=bool))
    x0 = _state()
    x0[3] = np.nan
    with pytest.raises(ParameterError, match="finite"):
        mpc.build(x0, np.zeros((10, NX)), FEET, np.ones((10, 4), dtype=bool))
    with pytest.raises(ParameterError, match="mu"):
        MpcSettings(mu=-1.0)
    with pytest.raises(ParameterError, match="f_min"):
        MpcSettings(f_min_n=50.0, f_max_n=10.0)


def test_condensed_form_gives_the_same_forces(dyn):
    """The condensed QP (states eliminated) against the sparse one: same optimum."""
    import osqp

    from jumpnav.control.qp_convert import condense
    mpc = ConvexMpc(dyn, MpcSettings(eps_abs=1e-7, eps_rel=1e-7, max_iter=20000))
    s = mpc.s
    x0 = _state(v=(0.2, 0.0, 0.0))
    ref = reference_trajectory(x0, np.zeros(3), 0.0, np.array([0.6, 0.1, 0.0]), 0.4, 0.29, s.horizon, s.dt_s)
    qp = mpc.build(x0, ref, FEET, trot(10).table(2, s.horizon))
    sol = mpc.solve(qp)
    cqp, free, Su = condense(qp, s.horizon)
    solver = osqp.OSQP()
    solver.setup(P=sp_triu(cqp.P), q=cqp.q, A=cqp.A, l=cqp.l, u=cqp.u, verbose=False, eps_abs=1e-7, eps_rel=1e-7,
                 max_iter=20000, polishing=True)
    res = solver.solve(raise_error=False)
    np.testing.assert_allclose(res.x, sol.forces.ravel(), atol=1e-2)
    np.testing.assert_allclose(free + Su @ res.x, sol.states.ravel(), atol=1e-4)


def sp_triu(m):
    import scipy.sparse as sp
    return sp.triu(m).tocsc()
