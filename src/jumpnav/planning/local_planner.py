"""Local planner for walking (paper §V-D): collocation on a double integrator, solved by OSQP.

State per node k = 0..N-1: position p_k = (x, y, yaw) and rate v_k; input a_k (accelerations).
Trapezoidal collocation over ``horizon_s`` with N nodes (paper: 30 nodes over 1 s):

    p_{k+1} = p_k + h/2 (v_k + v_{k+1}),    v_{k+1} = v_k + h/2 (a_k + a_{k+1}),   h = T/(N-1)

Cost (named terms, see :attr:`LocalPlanner.cost_weights`): ``terminal_position`` |p_xy,N - wp|^2,
``terminal_yaw`` (yaw_N - yaw_des)^2, ``accel`` sum |a_k|^2 h, ``velocity`` sum |v_k|^2 h (small
regularizers that make the solution unique and smooth).

The QP is written in the body frame of the robot's current pose (start at the origin, yaw 0), so
its matrices never change: it is built and factorized once, and each solve only updates the
initial velocity, the waypoint (in the cost's linear term) and warm-starts from the previous
solution. Constraints: initial state p_0 = 0, v_0 = the measured body rates; the walking speed
limits -vx_back <= vx <= vx_fwd, |vy| <= vy_max, |yaw rate| <= w_max at every node after the
first, in the frame of the start (the body frame turns by at most w_max x 1 s within the
horizon, and only the command at node 1, where it has turned by 0.03 rad, is used);
accelerations |a| <= a_max.

The output for the walking controller is the planned rate one planning period ahead (default:
node 1), in the body frame: vx, vy [m/s], yaw rate [rad/s]. In closed loop the initial rate is
the previous command (which the walking controller tracks), not the measured one: feeding the
measured velocity back would make each command little more than the current velocity.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import osqp
from scipy import sparse

from jumpnav.errors import ParameterError, SolveError
from jumpnav.rotations import wrap_angle
from jumpnav.validation import require_positive


@dataclass(frozen=True)
class LocalPlannerConfig:
    """nodes: collocation nodes; horizon_s [s]; vx_forward_max_mps / vx_backward_max_mps /
    vy_max_mps [m/s] body-frame speed limits; yaw_rate_max_rps [rad/s]; accel_max_mps2 [m/s^2];
    yaw_accel_max_rps2 [rad/s^2]; w_*: cost weights."""

    nodes: int = 30
    horizon_s: float = 1.0
    vx_forward_max_mps: float = 0.5
    vx_backward_max_mps: float = 0.3
    vy_max_mps: float = 0.25
    yaw_rate_max_rps: float = 1.0
    accel_max_mps2: float = 1.5
    yaw_accel_max_rps2: float = 3.0
    w_terminal_position: float = 10.0
    w_terminal_yaw: float = 3.0
    w_accel: float = 1.0
    w_velocity: float = 0.5

    def __post_init__(self):
        if not (isinstance(self.nodes, int) and self.nodes >= 3):
            raise ParameterError(f"LocalPlannerConfig.nodes must be an int >= 3, got {self.nodes!r}")
        require_positive(self, [k for k in self.__dict__ if k != "nodes"])


@dataclass(frozen=True)
class LocalPlan:
    """Commands and the planned trajectory. ``vx_mps``, ``vy_mps``: body-frame speed command;
    ``yaw_rate_rps``; ``p`` (N, 3) and ``v`` (N, 3) planned world positions/rates; ``t`` (N,);
    ``solve_time_s``; ``status`` (OSQP's)."""

    vx_mps: float
    vy_mps: float
    yaw_rate_rps: float
    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    solve_time_s: float
    status: str


class LocalPlanner:
    """The QP, built once (:meth:`__init__`), re-solved by :meth:`solve` with new data."""

    def __init__(self, cfg: LocalPlannerConfig | None = None):
        self.cfg = c = cfg or LocalPlannerConfig()
        n = c.nodes
        self.h = c.horizon_s / (n - 1)
        self.cost_weights = {"terminal_position": c.w_terminal_position, "terminal_yaw": c.w_terminal_yaw,
                             "accel": c.w_accel, "velocity": c.w_velocity}
        # variable layout: z = [p (n*3), v (n*3), a (n*3)]
        self.nz = 9 * n
        self._ip = lambda k, j: 3 * k + j
        self._iv = lambda k, j: 3 * n + 3 * k + j
        self._ia = lambda k, j: 6 * n + 3 * k + j
        self._build()
        self.iterations = 0

    # -- building -------------------------------------------------------------------------
    def _build(self) -> None:
        c, n, h = self.cfg, self.cfg.nodes, self.h
        rows, cols, vals = [], [], []
        lo, hi = [], []
        r = 0

        def add(entries, lb, ub):
            nonlocal r
            for col, val in entries:
                rows.append(r)
                cols.append(col)
                vals.append(val)
            lo.append(lb)
            hi.append(ub)
            r += 1

        # initial state (6 rows), bounds updated per solve
        self._row_init = r
        for j in range(3):
            add([(self._ip(0, j), 1.0)], 0.0, 0.0)
        for j in range(3):
            add([(self._iv(0, j), 1.0)], 0.0, 0.0)
        # dynamics (trapezoidal collocation)
        for k in range(n - 1):
            for j in range(3):
                add([(self._ip(k + 1, j), 1.0), (self._ip(k, j), -1.0),
                     (self._iv(k, j), -h / 2), (self._iv(k + 1, j), -h / 2)], 0.0, 0.0)
                add([(self._iv(k + 1, j), 1.0), (self._iv(k, j), -1.0),
                     (self._ia(k, j), -h / 2), (self._ia(k + 1, j), -h / 2)], 0.0, 0.0)
        # speed limits in the body frame at the start, nodes 1..n-1
        for k in range(1, n):
            add([(self._iv(k, 0), 1.0)], -c.vx_backward_max_mps, c.vx_forward_max_mps)
            add([(self._iv(k, 1), 1.0)], -c.vy_max_mps, c.vy_max_mps)
            add([(self._iv(k, 2), 1.0)], -c.yaw_rate_max_rps, c.yaw_rate_max_rps)
        # acceleration bounds
        for k in range(n):
            for j in range(3):
                amax = c.yaw_accel_max_rps2 if j == 2 else c.accel_max_mps2
                add([(self._ia(k, j), 1.0)], -amax, amax)
        # CSC data order of our triplets (explicit zeros kept), to update the values later
        order = sparse.csc_matrix((np.arange(1, len(vals) + 1, dtype=float), (rows, cols)), shape=(r, self.nz))
        self._csc_pos = order.data.astype(int) - 1
        A = order.copy()
        A.data = np.array(vals)[self._csc_pos]
        self._l = np.array(lo)
        self._u = np.array(hi)
        # cost: P (upper triangular) and q
        w = self.cost_weights
        pdiag = np.zeros(self.nz)
        for k in range(n):
            wk = h * (0.5 if k in (0, n - 1) else 1.0)
            for j in range(3):
                pdiag[self._ia(k, j)] += 2 * w["accel"] * wk
                pdiag[self._iv(k, j)] += 2 * w["velocity"] * wk
        pdiag[self._ip(n - 1, 0)] += 2 * w["terminal_position"]
        pdiag[self._ip(n - 1, 1)] += 2 * w["terminal_position"]
        pdiag[self._ip(n - 1, 2)] += 2 * w["terminal_yaw"]
        self._P = sparse.triu(sparse.diags(pdiag), format="csc")
        self._q = np.zeros(self.nz)
        self._solver = osqp.OSQP()
        self._solver.setup(self._P, self._q, A, self._l, self._u, warm_starting=True, verbose=False,
                           eps_abs=1e-3, eps_rel=1e-3, polishing=False, max_iter=4000)

    # -- solving --------------------------------------------------------------------------
    def clip_velocity(self, v_body: np.ndarray) -> np.ndarray:
        c = self.cfg
        return np.array([np.clip(v_body[0], -c.vx_backward_max_mps, c.vx_forward_max_mps),
                         np.clip(v_body[1], -c.vy_max_mps, c.vy_max_mps),
                         np.clip(v_body[2], -c.yaw_rate_max_rps, c.yaw_rate_max_rps)])

    def solve(self, pose, rate_body, waypoint_xy, yaw_des, command_at_s: float | None = None) -> LocalPlan:
        """pose = (x, y, yaw) [m, rad] world; rate_body = (vx, vy, yaw rate) body frame, the
        initial rates (in closed loop: the previous command, which the walking controller
        tracks); waypoint_xy [m]; yaw_des [rad]; command_at_s: the command is the plan's rate
        this long after the start (default: node 1), e.g. the replanning period.
        Raises :class:`SolveError` when OSQP fails."""
        n = self.cfg.nodes
        pose = np.asarray(pose, dtype=float)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise ParameterError(f"pose must be 3 finite numbers (x, y, yaw), got {pose}")
        wp = np.asarray(waypoint_xy, dtype=float)
        if wp.shape != (2,) or not np.all(np.isfinite(wp)) or not math.isfinite(yaw_des):
            raise ParameterError(f"waypoint must be 2 finite numbers and yaw_des finite, got {wp}, {yaw_des}")
        v0 = self.clip_velocity(np.asarray(rate_body, dtype=float))
        # the QP lives in the body frame at the current pose: start at the origin, yaw 0
        cy, sy = math.cos(pose[2]), math.sin(pose[2])
        d = wp - pose[:2]
        wp_b = np.array([cy * d[0] + sy * d[1], -sy * d[0] + cy * d[1]])
        yaw_goal = float(wrap_angle(yaw_des - pose[2]))
        r0 = self._row_init
        self._l[r0:r0 + 3] = 0.0
        self._u[r0:r0 + 3] = 0.0
        self._l[r0 + 3:r0 + 6] = v0
        self._u[r0 + 3:r0 + 6] = v0
        w = self.cost_weights
        self._q[:] = 0.0
        self._q[self._ip(n - 1, 0)] = -2 * w["terminal_position"] * wp_b[0]
        self._q[self._ip(n - 1, 1)] = -2 * w["terminal_position"] * wp_b[1]
        self._q[self._ip(n - 1, 2)] = -2 * w["terminal_yaw"] * yaw_goal
        t0 = time.perf_counter()
        self._solver.update(q=self._q, l=self._l, u=self._u)
        res = self._solver.solve(raise_error=False)
        dt = time.perf_counter() - t0
        status = res.info.status
        if res.x is None or not np.all(np.isfinite(res.x)) or status not in ("solved", "solved inaccurate"):
            raise SolveError(f"local planner QP failed: {status}", status=str(status))
        z = res.x
        Pb = z[: 3 * n].reshape(n, 3)
        Vb = z[3 * n: 6 * n].reshape(n, 3)
        tc = self.h if command_at_s is None else float(np.clip(command_at_s, 0.0, self.cfg.horizon_s))
        tt = np.arange(n) * self.h
        cmd = self.clip_velocity(np.array([np.interp(tc, tt, Vb[:, j]) for j in range(3)]))
        # the plan back in the world frame
        P = np.column_stack([pose[0] + cy * Pb[:, 0] - sy * Pb[:, 1], pose[1] + sy * Pb[:, 0] + cy * Pb[:, 1],
                             pose[2] + Pb[:, 2]])
        V = np.column_stack([cy * Vb[:, 0] - sy * Vb[:, 1], sy * Vb[:, 0] + cy * Vb[:, 1], Vb[:, 2]])
        self.iterations = int(res.info.iter)
        return LocalPlan(float(cmd[0]), float(cmd[1]), float(cmd[2]), np.arange(n) * self.h, P, V, dt, str(status))

    def reset(self) -> None:
        """Forget the warm start (after a jump, the previous plan means nothing)."""
        self._solver.warm_start(x=np.zeros(self.nz), y=np.zeros(len(self._l)))
