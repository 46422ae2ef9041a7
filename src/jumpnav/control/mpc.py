"""Convex MPC for legged locomotion (Di Carlo, Wensing, Katz, Bledt, Kim, IROS 2018).

Sparse (non-condensed) form: the decision vector is z = [x_1 .. x_N, u_0 .. u_{N-1}]
(13 N states, then 12 N ground reaction forces), so the cost is diagonal and the constraint
matrix is sparse with a fixed pattern; only its values change between solves, which lets OSQP
keep its factorization structure and warm-start from the shifted previous solution.

Named blocks (rows of A, in this order):
    "dynamics"      x_{k+1} - Ad_k x_k - Bd_k u_k = 0   (x_0 enters the bounds)
    "friction"      |f_x| <= mu f_z, |f_y| <= mu f_z     (square pyramid, 4 rows per foot per step)
    "normal_force"  f_min c <= f_z <= f_max c            (c = 1 in stance, 0 in swing: f = 0)
Cost: sum_k (x_k - x_ref_k)^T Q (x_k - x_ref_k) + r_force |u_k|^2 (named weights in
:class:`MpcWeights`).

:meth:`ConvexMpc.build` makes a :class:`QpProblem` (inspectable, solvable by any QP solver);
:meth:`ConvexMpc.solve` solves it with OSQP through its Python API.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import osqp
import scipy.sparse as sp

from jumpnav.control.srb_model import NU, NX, SrbDynamics, rz
from jumpnav.errors import ParameterError, SolveError
from jumpnav.robot.params import GRAVITY_M_S2
from jumpnav.validation import require_nonnegative

BLOCKS = ("dynamics", "friction", "normal_force")


@dataclass(frozen=True)
class MpcWeights:
    """Diagonal state weights (per unit error squared) and the force weight [1/N^2]."""

    roll: float = 50.0
    pitch: float = 50.0
    yaw: float = 10.0
    x: float = 5.0
    y: float = 5.0
    z: float = 50.0
    omega_x: float = 1.0
    omega_y: float = 1.0
    omega_z: float = 0.5
    vx: float = 2.0
    vy: float = 2.0
    vz: float = 0.5
    r_force: float = 2e-5

    def __post_init__(self):
        require_nonnegative(self)
        if self.r_force <= 0:
            raise ParameterError(f"MpcWeights.r_force must be > 0 (keeps the QP strictly convex), got {self.r_force!r}")

    def state_diagonal(self) -> np.ndarray:
        return np.array([self.roll, self.pitch, self.yaw, self.x, self.y, self.z, self.omega_x,
                         self.omega_y, self.omega_z, self.vx, self.vy, self.vz, 0.0])


@dataclass(frozen=True)
class MpcSettings:
    """Horizon [steps], step [s], friction coefficient [-], normal force bounds [N], OSQP tolerances.

    Defaults follow Cheetah-Software's ConvexMPCLocomotion: horizon 10, about 30 ms steps,
    mu 0.4, f_max 120 N.
    """

    horizon: int = 10
    dt_s: float = 0.03
    mu: float = 0.4
    f_min_n: float = 0.0
    f_max_n: float = 120.0
    eps_abs: float = 1e-3
    eps_rel: float = 1e-3
    max_iter: int = 400
    weights: MpcWeights = field(default_factory=MpcWeights)

    def __post_init__(self):
        if not (isinstance(self.horizon, int) and 1 <= self.horizon <= 50):
            raise ParameterError(f"MpcSettings.horizon must be an integer in [1, 50], got {self.horizon!r}")
        if not (0.001 <= self.dt_s <= 0.2):
            raise ParameterError(f"MpcSettings.dt_s must be in [0.001, 0.2] s, got {self.dt_s!r}")
        if not (0.0 < self.mu <= 2.0):
            raise ParameterError(f"MpcSettings.mu must be in (0, 2], got {self.mu!r}")
        if not (0.0 <= self.f_min_n < self.f_max_n):
            raise ParameterError(f"MpcSettings needs 0 <= f_min_n < f_max_n, got {self.f_min_n!r}, {self.f_max_n!r}")
        if self.max_iter < 10:
            raise ParameterError(f"MpcSettings.max_iter must be >= 10, got {self.max_iter!r}")


@dataclass
class QpProblem:
    """min 1/2 z^T P z + q^T z  s.t.  l <= A z <= u, with the row range of each named block."""

    P: sp.csc_matrix
    q: np.ndarray
    A: sp.csc_matrix
    l: np.ndarray
    u: np.ndarray
    blocks: dict[str, slice]
    build_time_s: float = 0.0

    def violation(self, z: np.ndarray) -> dict[str, float]:
        """Largest bound violation of each named block at z."""
        r = self.A @ z
        viol = np.maximum(self.l - r, 0.0) + np.maximum(r - self.u, 0.0)
        return {name: float(np.max(viol[s], initial=0.0)) for name, s in self.blocks.items()}


@dataclass(frozen=True)
class MpcSolution:
    """Forces (horizon, 4, 3) in world axes [N], predicted states (horizon, 13), solver facts."""

    forces: np.ndarray
    states: np.ndarray
    status: str
    iterations: int
    solve_time_s: float
    build_time_s: float


class ConvexMpc:
    """The convex MPC: a fixed-pattern sparse QP rebuilt from the current state each solve."""

    def __init__(self, dynamics: SrbDynamics, settings: MpcSettings | None = None):
        self.dyn = dynamics
        self.s = settings or MpcSettings()
        n = self.s.horizon
        self.nz = NX * n + NU * n
        self._setup_pattern()
        q_diag = self.s.weights.state_diagonal()
        p_diag = np.concatenate([np.tile(2.0 * q_diag, n), np.full(NU * n, 2.0 * self.s.weights.r_force)])
        self.P = sp.diags(p_diag).tocsc()
        self._q_diag = q_diag
        self._solver: osqp.OSQP | None = None
        self._last_z: np.ndarray | None = None

    # ---- pattern ----------------------------------------------------------------------
    def _ucol(self, k: int) -> int:
        return NX * self.s.horizon + NU * k

    def _setup_pattern(self) -> None:
        n, mu = self.s.horizon, self.s.mu
        ad = np.zeros((NX, NX), dtype=bool)
        ad[np.arange(NX), np.arange(NX)] = True
        ad[0:3, 6:9] = True
        ad[3:6, 9:12] = np.eye(3, dtype=bool)
        ad[5, 12] = ad[11, 12] = True
        self._ad_i, self._ad_j = np.nonzero(ad)
        rows, cols = [], []
        # identity on x_{k+1}
        for k in range(n):
            rows.append(NX * k + np.arange(NX))
            cols.append(NX * k + np.arange(NX))
        # -Ad_k on x_k, k >= 1
        for k in range(1, n):
            rows.append(NX * k + self._ad_i)
            cols.append(NX * (k - 1) + self._ad_j)
        # -Bd_k (rows 0..11, 12 force columns) on u_k
        bi, bj = np.meshgrid(np.arange(12), np.arange(NU), indexing="ij")
        for k in range(n):
            rows.append(NX * k + bi.ravel())
            cols.append(self._ucol(k) + bj.ravel())
        n_dyn = NX * n
        # friction pyramid and normal force, per step and foot
        fr_rows, fr_cols, fr_vals = [], [], []
        nf_rows, nf_cols = [], []
        for k in range(n):
            for i in range(4):
                c = self._ucol(k) + 3 * i
                base = n_dyn + 4 * (4 * k + i)
                for r_off, (axis, sign) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
                    fr_rows += [base + r_off, base + r_off]
                    fr_cols += [c + axis, c + 2]
                    fr_vals += [sign, -mu]
                nf_rows.append(n_dyn + 16 * n + 4 * k + i)
                nf_cols.append(c + 2)
        rows += [np.array(fr_rows), np.array(nf_rows)]
        cols += [np.array(fr_cols), np.array(nf_cols)]
        self._const_vals = np.concatenate([np.array(fr_vals), np.ones(len(nf_rows))])
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        self.nc = n_dyn + 20 * n
        self.blocks = {"dynamics": slice(0, n_dyn), "friction": slice(n_dyn, n_dyn + 16 * n),
                       "normal_force": slice(n_dyn + 16 * n, self.nc)}
        ids = sp.coo_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)), shape=(self.nc, self.nz)).tocsc()
        if ids.nnz != len(rows):
            raise AssertionError("MPC constraint pattern has duplicate entries")
        self._perm = ids.data.astype(int) - 1
        self._A_indices, self._A_indptr = ids.indices.copy(), ids.indptr.copy()
        self._n_ident = NX * n

    # ---- build ------------------------------------------------------------------------
    def build(self, x0: np.ndarray, x_ref: np.ndarray, feet_rel_com: np.ndarray, contact: np.ndarray) -> QpProblem:
        """The QP for state x0 (13), reference x_ref (horizon, 13), feet relative to the COM
        [m, world axes] (4, 3), or per step (horizon, 4, 3), and contact table (horizon, 4) bool."""
        t0 = time.perf_counter()
        n, dt = self.s.horizon, self.s.dt_s
        x0 = np.asarray(x0, dtype=float)
        x_ref = np.asarray(x_ref, dtype=float)
        contact = np.asarray(contact, dtype=bool)
        feet = np.asarray(feet_rel_com, dtype=float)
        if feet.shape == (4, 3):
            feet = np.broadcast_to(feet, (n, 4, 3))
        if x0.shape != (NX,) or x_ref.shape != (n, NX) or contact.shape != (n, 4) or feet.shape != (n, 4, 3):
            raise ParameterError(f"MPC build: expected x0 ({NX},), x_ref ({n}, {NX}), feet (4, 3) or ({n}, 4, 3), "
                                 f"contact ({n}, 4); got {x0.shape}, {x_ref.shape}, {np.shape(feet_rel_com)}, {contact.shape}")
        if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(x_ref)) and np.all(np.isfinite(feet))):
            raise ParameterError("MPC build: state, reference and foot positions must be finite")
        yaws = x_ref[:, 2]
        c, s = np.cos(yaws), np.sin(yaws)
        Rz = np.zeros((n, 3, 3))
        Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1.0
        RzT = np.transpose(Rz, (0, 2, 1))
        inv_iw = Rz @ self.dyn._inv_inertia_body @ RzT                     # (n, 3, 3)
        sk = np.zeros((n, 4, 3, 3))                                          # skew(r) per step and foot
        sk[..., 0, 1], sk[..., 0, 2], sk[..., 1, 2] = -feet[..., 2], feet[..., 1], -feet[..., 0]
        sk[..., 1, 0], sk[..., 2, 0], sk[..., 2, 1] = feet[..., 2], -feet[..., 1], feet[..., 0]
        m_rot = np.einsum("kab,kibc->kiac", inv_iw, sk)                      # (n, 4, 3, 3)
        m_rpy = np.einsum("kab,kibc->kiac", RzT, m_rot)
        mass = self.dyn.body.mass_kg
        bd = np.zeros((n, 12, 4, 3))
        bd[:, 0:3] = np.transpose(m_rpy, (0, 2, 1, 3)) * (dt * dt / 2)
        bd[:, 3:6] = (np.eye(3)[:, None, :] * (dt * dt / 2 / mass))[None]
        bd[:, 6:9] = np.transpose(m_rot, (0, 2, 1, 3)) * dt
        bd[:, 9:12] = (np.eye(3)[:, None, :] * (dt / mass))[None]
        ad = np.broadcast_to(np.eye(NX), (n, NX, NX)).copy()
        ad[:, 0:3, 6:9] = RzT * dt
        ad[:, 3:6, 9:12] = np.eye(3) * dt
        ad[:, 5, 12] = -GRAVITY_M_S2 * dt * dt / 2
        ad[:, 11, 12] = -GRAVITY_M_S2 * dt
        vals = np.concatenate([np.ones(self._n_ident), -ad[1:, self._ad_i, self._ad_j].ravel(),
                               -bd.reshape(n, 12, 12).ravel(), self._const_vals])
        A = sp.csc_matrix((vals[self._perm], self._A_indices, self._A_indptr), shape=(self.nc, self.nz))
        l = np.empty(self.nc)
        u = np.empty(self.nc)
        dyn = self.blocks["dynamics"]
        l[dyn] = 0.0
        l[0:NX] = ad[0] @ x0
        u[dyn] = l[dyn]
        fr = self.blocks["friction"]
        l[fr], u[fr] = -np.inf, 0.0
        nf = self.blocks["normal_force"]
        cf = contact.ravel().astype(float)
        l[nf], u[nf] = self.s.f_min_n * cf, self.s.f_max_n * cf
        q = np.concatenate([(-2.0 * self._q_diag * x_ref).ravel(), np.zeros(NU * n)])
        return QpProblem(P=self.P, q=q, A=A, l=l, u=u, blocks=dict(self.blocks),
                         build_time_s=time.perf_counter() - t0)

    # ---- solve ------------------------------------------------------------------------
    def solve(self, qp: QpProblem) -> MpcSolution:
        """Solve with OSQP (set up once, then updated and warm-started from the shifted previous
        solution).

        Raises:
            SolveError: if OSQP finds the problem infeasible or fails; the message names the
                status and the most violated block.
        """
        t0 = time.perf_counter()
        n = self.s.horizon
        if self._solver is None:
            self._solver = osqp.OSQP()
            self._solver.setup(P=sp.triu(qp.P).tocsc(), q=qp.q, A=qp.A, l=qp.l, u=qp.u, verbose=False,
                               warm_starting=True, polishing=False, eps_abs=self.s.eps_abs,
                               eps_rel=self.s.eps_rel, max_iter=self.s.max_iter, adaptive_rho=True,
                               check_termination=10)
        else:
            self._solver.update(q=qp.q, l=qp.l, u=qp.u, Ax=qp.A.data)
            if self._last_z is not None:
                self._solver.warm_start(x=self._last_z)
        res = self._solver.solve(raise_error=False)
        status = res.info.status_val
        ok = status in (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE,
                        osqp.SolverStatus.OSQP_MAX_ITER_REACHED)
        if not ok or res.x is None or not np.all(np.isfinite(res.x)):
            self._last_z = None
            viol = qp.violation(np.nan_to_num(res.x)) if res.x is not None else {}
            worst = max(viol, key=viol.get) if viol else "n/a"
            raise SolveError(f"MPC QP failed: OSQP status {res.info.status!r}; most violated block {worst!r}")
        z = res.x
        states = z[:NX * n].reshape(n, NX)
        forces = z[NX * n:].reshape(n, 4, 3)
        # warm start for the next solve: shift by one step
        shifted = z.copy()
        shifted[:NX * (n - 1)] = z[NX:NX * n]
        shifted[NX * n:NX * n + NU * (n - 1)] = z[NX * n + NU:]
        self._last_z = shifted
        return MpcSolution(forces=forces, states=states, status=str(res.info.status), iterations=int(res.info.iter),
                           solve_time_s=time.perf_counter() - t0, build_time_s=qp.build_time_s)

    def reset(self) -> None:
        """Forget the warm start (call when the robot is placed somewhere new)."""
        self._last_z = None


def reference_trajectory(x0: np.ndarray, p_des: np.ndarray, yaw_des: float, v_world: np.ndarray, yaw_rate: float,
                         height_m: float, horizon: int, dt: float) -> np.ndarray:
    """(horizon, 13) reference: level body at ``height_m``, moving from ``p_des`` (xy) at the
    commanded world velocity and yaw rate. Rows are x_1 .. x_N."""
    k = np.arange(1, horizon + 1) * dt
    ref = np.zeros((horizon, NX))
    yaw = yaw_des + yaw_rate * k
    ref[:, 2] = yaw
    # velocity turns with the body: v_world is the command at yaw_des
    rot = np.stack([rz(a - yaw_des) for a in yaw])
    v = rot @ np.array([v_world[0], v_world[1], 0.0])
    ref[:, 9:11] = v[:, :2]
    ref[:, 3:5] = p_des[None, :2] + np.cumsum(v[:, :2], axis=0) * dt
    ref[:, 5] = height_m
    ref[:, 8] = yaw_rate
    ref[:, 12] = 1.0
    return ref
