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
