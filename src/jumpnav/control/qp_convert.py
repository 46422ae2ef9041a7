"""Conversion of the MPC's OSQP-form QP (l <= A z <= u) to Clarabel's conic form, so the same
problem can be solved by a second solver (tests and benchmarks)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from jumpnav.control.mpc import QpProblem


def to_clarabel(qp: QpProblem):
    """(P upper-triangular, q, A, b, cones) with A z + s = b, s in the zero cone for equality rows
    and in the nonnegative cone for the finite sides of the inequality rows."""
    import clarabel

    eq = np.isclose(qp.l, qp.u) & np.isfinite(qp.l)
    up = ~eq & np.isfinite(qp.u)
    lo = ~eq & np.isfinite(qp.l)
    A = qp.A.tocsr()
    blocks = [A[eq], A[up], -A[lo]]
    b = np.concatenate([qp.u[eq], qp.u[up], -qp.l[lo]])
    A_c = sp.vstack(blocks).tocsc()
    cones = [clarabel.ZeroConeT(int(eq.sum())), clarabel.NonnegativeConeT(int(up.sum() + lo.sum()))]
    return sp.triu(qp.P).tocsc(), qp.q, A_c, b, cones


def condense(qp: QpProblem, horizon: int, nx: int = 13, nu: int = 12) -> tuple[QpProblem, np.ndarray, np.ndarray]:
    """The condensed form of the sparse MPC QP: states eliminated through the dynamics,
    X = Sx x0 + Su U, leaving the 12 N forces as the only variables (dense Hessian).

    Returns (QP in U, Sx @ x0 + offset, Su) so that states = Sx x0 + Su U. The dynamics blocks are
    read back from the sparse constraint matrix (rows -Ad_k, -Bd_k), so both forms are the same
    problem; a test checks that their solutions agree.
    """
    n = horizon
    A = qp.A.tocsr()
    nxs = nx * n
    dyn = qp.blocks["dynamics"]
    Ad = [None] + [-A[nx * k:nx * (k + 1), nx * (k - 1):nx * k].toarray() for k in range(1, n)]
    Bd = [-A[nx * k:nx * (k + 1), nxs + nu * k:nxs + nu * (k + 1)].toarray() for k in range(n)]
    b0 = qp.l[dyn][:nx]  # Ad_0 x0
    free = np.zeros(nxs)                         # states with U = 0
    Su = np.zeros((nxs, nu * n))
    x = b0.copy()
    free[:nx] = x
    for k in range(1, n):
        x = Ad[k] @ x
        free[nx * k:nx * (k + 1)] = x
    for j in range(n):                           # column block j: response to u_j
        blk = Bd[j]
        Su[nx * j:nx * (j + 1), nu * j:nu * (j + 1)] = blk
        for k in range(j + 1, n):
            blk = Ad[k] @ blk
            Su[nx * k:nx * (k + 1), nu * j:nu * (j + 1)] = blk
    Px = qp.P[:nxs, :nxs].toarray()
    Pu = qp.P[nxs:, nxs:].toarray()
    qx, qu = qp.q[:nxs], qp.q[nxs:]
    H = Su.T @ Px @ Su + Pu
    g = Su.T @ (Px @ free + qx) + qu
    ineq = np.r_[qp.blocks["friction"].start:qp.blocks["normal_force"].stop]
    A_u = A[ineq][:, nxs:]
    cqp = QpProblem(P=sp.csc_matrix(H), q=g, A=sp.csc_matrix(A_u), l=qp.l[ineq], u=qp.u[ineq],
                    blocks={"friction": slice(0, 16 * n), "normal_force": slice(16 * n, 20 * n)})
    return cqp, free, Su
