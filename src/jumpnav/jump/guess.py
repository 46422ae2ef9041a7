"""Initial guesses for the jump NLP: a ballistic guess, and continuation from a solution.

The ballistic guess: the robot crouches and pitches up on its back feet (phases 1-2), flies a
parabola whose apex sits between the sill (feet tucked above it) and the head bar (payload
below it) over the bars, and lands at rest past the window (phase 4). The legs on the ground
keep their feet where they stand (planar IK, :func:`jumpnav.robot.leg.sagittal_ik`); legs in
the air are interpolated between the stance and a tucked pose. Velocities and accelerations are the finite differences
of that path; forces share the weight among the feet in contact. The bounding box, its convex
weights gamma and the OBCA duals are computed from the guessed geometry, so the duals are
feasible for the guessed path wherever it is collision-free (H-OBCA's practice).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jumpnav.jump.geometry import rot
from jumpnav.jump.phases import FEET, PHASES
from jumpnav.jump.problem import BOX_VERTICES, LINK_POINTS, N_OBSTACLES, ROBOT_PARTS, JumpProblem
from jumpnav.jump.window import Window
from jumpnav.robot.leg import sagittal_ik
from jumpnav.robot.params import GRAVITY_M_S2
from jumpnav.robot.planar import PlanarModel

TUCK_HIP_RAD = -1.1
TUCK_KNEE_RAD = 2.3


def _smooth(s):
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3 - 2 * s)


@dataclass(frozen=True)
class _Ballistic:
    """The ballistic path of :func:`ballistic_guess`: the take-off point, the flight to the
    landing point and the phase durations; ``feet0``: the standing feet (columns front, back)."""

    model: PlanarModel
    q0: np.ndarray
    feet0: np.ndarray
    x_to: float  # base at lift-off [m]
    z_to: float
    x_land: float  # base at touchdown [m]
    t_up: float  # lift-off to apex [s]
    durations: np.ndarray  # T_1..T_4 [s]


def ballistic_guess(prob: JumpProblem, window: Window) -> np.ndarray:
    """A full initial point (primal) for ``prob`` and ``window``."""
    path = _ballistic_path(prob, window)
    x = {"T": path.durations[:, None]}
    for ph, n in zip(PHASES, prob.options.intervals):
        x.update(_phase_blocks(prob, window, ph, *_ballistic_nodes(path, ph, n)))
    return _pack(prob, x)


def _ballistic_path(prob: JumpProblem, window: Window) -> _Ballistic:
    """The apex between the sill (tucked feet above it) and the head bar (the top of the trunk
    and payload below it), the take-off and landing points, and the durations from the flight
    times (within their bounds)."""
    opt = prob.options
    model = prob.model
    q0 = prob.q_stand
    z0 = q0[1]
    top = prob.outline.top_m
    lp = model.lumped
    tuck_drop = lp.l_thigh_m * math.cos(TUCK_HIP_RAD) + lp.l_shank_m * math.cos(TUCK_HIP_RAD + TUCK_KNEE_RAD)
    margin = opt.clearance_m + opt.link_radius_m + 0.03
    z_lo = window.sill_m + abs(tuck_drop) + margin + 0.03
    z_hi = (window.head_m - top - margin) if window.has_head else z_lo + 0.2
    z_apex = max(z0 + 0.06, 0.5 * (z_lo + z_hi) if z_hi > z_lo else z_lo)
    z_apex = min(z_apex, z_lo + 0.15) if not window.has_head else z_apex
    z_to = z0 + 0.06
    t_up = math.sqrt(2 * max(z_apex - z_to, 0.01) / GRAVITY_M_S2)
    t_dn = math.sqrt(2 * max(z_apex - z0, 0.01) / GRAVITY_M_S2)
    bounds = opt.duration_bounds_s
    durations = np.array([0.25, 0.15, t_up + t_dn, 0.30])
    durations = np.clip(durations, [b[0] for b in bounds], [b[1] for b in bounds])
    return _Ballistic(model=model, q0=q0, feet0=np.asarray(model.feet(q0)), x_to=0.06, z_to=z_to,
                      x_land=max(window.x_far_m + 0.42, 0.5), t_up=t_up, durations=durations)


def _ballistic_nodes(path: _Ballistic, ph, n: int):
    """q, qd, qdd, tau, grf at the n + 1 nodes of a phase: q on the path, its finite
    differences, the weight shared among the contact feet, then inverse dynamics."""
    i = ph.number
    model = path.model
    s = np.linspace(0, 1, n + 1)
    q = np.stack([_path_q(path, i, si) for si in s], axis=1)
    dt = path.durations[i - 1] / n
    qd = np.gradient(q, dt, axis=1)
    qdd = np.gradient(qd, dt, axis=1)
    if i == 1:
        qd[:, 0] = 0
    weight = model.total_mass_kg * GRAVITY_M_S2
    grf = np.zeros((4, n + 1))
    nc = len(ph.contacts)
    for fi, foot in enumerate(FEET):
        if ph.in_contact(foot):
            grf[2 * fi + 1] = weight / nc
    tau = np.zeros((4, n + 1))
    for j in range(n + 1):
        tau[:, j], grf[:, j] = _inverse_dynamics(model, q[:, j], qd[:, j], qdd[:, j], ph, grf[:, j])
    return q, qd, qdd, tau, grf


def _path_q(path: _Ballistic, i: int, s: float) -> np.ndarray:
    """q of phase i at normalized time s in [0, 1]."""
    q0 = path.q0
    z0 = q0[1]
    q = q0.copy()
    if i == 1:  # crouch and shift slightly forward
        q[0] = 0.02 * _smooth(s)
        q[1] = z0 - 0.04 * math.sin(math.pi * s)
        q[2] = -0.15 * _smooth(s)
        _plant(path, q, 0)
        _plant(path, q, 1)
    elif i == 2:  # pitch up and extend the back leg
        q[0] = 0.02 + (path.x_to - 0.02) * s
        q[1] = z0 + (path.z_to - z0) * s
        q[2] = -0.15 - 0.1 * s
        _plant(path, q, 0)
        a = _smooth(s)
        q[3] += (TUCK_HIP_RAD - q[3]) * a
        q[4] += (TUCK_KNEE_RAD - q[4]) * a
        _plant(path, q, 1)
    elif i == 3:
        t = s * path.durations[2]
        vz = GRAVITY_M_S2 * path.t_up
        q[0] = path.x_to + (path.x_land - path.x_to) * s
        q[1] = path.z_to + vz * t - 0.5 * GRAVITY_M_S2 * t * t
        q[2] = -0.25 + 0.25 * s
        # from the lift-off pose into the tuck, held over the bars, out to the stance
        lift = _path_q(path, 2, 1.0)
        tuck = np.array([TUCK_HIP_RAD, TUCK_KNEE_RAD] * 2)
        a, b = _smooth(s / 0.3), _smooth((s - 0.6) / 0.4)
        q[3:7] = (1 - b) * ((1 - a) * lift[3:7] + a * tuck) + b * q0[3:7]
    else:
        q[0] = path.x_land
        q[1] = z0
    return q


def _plant(path: _Ballistic, q: np.ndarray, leg: int) -> None:
    """Set the hip and knee of ``leg`` (0 front, 1 back) in q so that its foot stays where it
    stands."""
    lp = path.model.lumped
    sign = 1.0 if leg == 0 else -1.0
    R = rot(q[2])
    hip = q[0:2] + R @ np.array([sign * lp.hip_x_m, lp.hip_z_m])
    x, z = R.T @ (path.feet0[:, leg] - hip)
    q[3 + 2 * leg], q[4 + 2 * leg] = sagittal_ik(lp.l_thigh_m, lp.l_shank_m, x, z)


def _phase_blocks(prob: JumpProblem, window: Window, ph, q, qd, qdd, tau, grf) -> dict[str, np.ndarray]:
    """The decision blocks of one phase from its node states, torques and forces; the
    constrained-force samples, the bounding box and the OBCA / part duals follow from them."""
    i = ph.number
    lay = prob.layout
    x = {f"q[{i}]": q, f"qd[{i}]": qd, f"qdd[{i}]": qdd, f"grf[{i}]": grf, f"tau[{i}]": tau}
    if f"constrained_grf[{i}]" in lay.blocks:  # JumpOptions.constrained_friction
        rows = [r for fi, foot in enumerate(FEET) if ph.in_contact(foot) for r in (2 * fi, 2 * fi + 1)]
        # samples: node j, then the midpoint of interval j
        x[f"constrained_qdd[{i}]"] = np.repeat(qdd[:, :-1], 2, axis=1)
        x[f"constrained_grf[{i}]"] = np.repeat(grf[rows, :-1], 2, axis=1)
    if f"part_lambda[{i}]" in lay.blocks:
        x.update(part_dual_guess(prob, window, q, i))
    elif i in (2, 3):
        x.update(geometry_guess(prob, window, q, i))
    return x


def _pack(prob: JumpProblem, x: dict) -> np.ndarray:
    xv = prob.layout.pack(x)
    lbx, ubx = prob.layout.bounds()
    return np.clip(xv, lbx, ubx)


def _resample(a: np.ndarray, n_nodes: int) -> np.ndarray:
    """Columns of ``a`` (nodes evenly spaced over a phase) linearly resampled to n_nodes."""
    s_from = np.linspace(0.0, 1.0, a.shape[1])
    s_to = np.linspace(0.0, 1.0, n_nodes)
    return np.stack([np.interp(s_to, s_from, row) for row in a])


def trajectory_guess(prob: JumpProblem, window: Window, source: JumpProblem, x_source: np.ndarray) -> np.ndarray:
    """An initial point for ``prob`` from a solution of another jump problem (other options,
    other interval counts): every phase's nodes resampled onto ``prob``'s grid, its durations
    and impulse kept, the duals rebuilt from the geometry. A continuation across problem
    structures (a paper-literal solve starting a transfer-option one)."""
    d = source.layout.unpack(x_source)
    x = {"T": d["T"]}
    if "impulse" in d and "impulse" in prob.layout.blocks:
        x["impulse"] = d["impulse"]
    if "delta" in prob.layout.blocks:
        x["delta"] = _resample(d["delta"], prob.layout.blocks["delta"][1][1])
    for ph, n in zip(PHASES, prob.options.intervals):
        i = ph.number
        arrays = [_resample(d[f"{k}[{i}]"], n + 1) for k in ("q", "qd", "qdd", "tau", "grf")]
        x.update(_phase_blocks(prob, window, ph, *arrays))
    return _pack(prob, x)


def _inverse_dynamics(model, q, qd, qdd, ph, grf0, reg=1e-3):
    """Torques and contact forces that best explain qdd (regularized least squares towards
    the weight-sharing forces grf0); the base rows make this a compromise, not exact."""
    h = np.asarray(model.D(q)) @ qdd + np.asarray(model.bias(q, qd)).ravel()
    cols = [model.B]
    idx = []
    for fi, foot in enumerate(FEET):
        if ph.in_contact(foot):
            cols.append(np.asarray((model.J_front if foot == "front" else model.J_back)(q)).T)
            idx += [2 * fi, 2 * fi + 1]
    A = np.hstack(cols)
    prior = np.concatenate([np.zeros(4), grf0[idx]])
    scale = np.concatenate([np.full(4, 1.0), np.full(len(idx), 0.1)])
    lhs = np.vstack([A, np.sqrt(reg) * np.diag(scale)])
    rhs = np.concatenate([h, np.sqrt(reg) * scale * prior])
    sol = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    grf = np.zeros(4)
    grf[idx] = sol[4:]
    for fi in range(2):  # keep the normal force non-negative
        grf[2 * fi + 1] = max(grf[2 * fi + 1], 0.0)
    return sol[:4], grf


def geometry_guess(prob: JumpProblem, window: Window, q: np.ndarray, i: int) -> dict[str, np.ndarray]:
    """Bounding box, gamma and OBCA duals consistent with configurations q (7 x n)."""
    model = prob.model
    hull = prob.outline.hull_points()
    n = q.shape[1]
    P = np.zeros((2, n))
    C = np.zeros((2, n))
    wh = np.zeros((2, n))
    gam = np.zeros((4 * prob.n_box_points, n))
    lam = np.zeros((4 * N_OBSTACLES, n))
    mu = np.zeros((4 * N_OBSTACLES, n))
    rects = window.slots()
    lo_b = hull.min(axis=0)
    hi_b = hull.max(axis=0)
    for j in range(n):
        qj = q[:, j]
        R = rot(qj[2])
        kp = np.asarray(model.points(qj)).T
        local = (kp - qj[0:2]) @ R  # body-frame key points
        lo = np.minimum(local.min(axis=0), lo_b)
        hi = np.maximum(local.max(axis=0), hi_b)
        size = np.maximum(hi - lo, 0.06) * 1.02
        c_loc = 0.5 * (lo + hi)
        P[:, j] = qj[0:2] + R @ c_loc
        C[:, j] = c_loc
        wh[:, j] = size
        ab = (local - c_loc) / size + 0.5
        for m, (a, b) in enumerate(ab):
            a, b = np.clip(a, 0, 1), np.clip(b, 0, 1)
            gam[4 * m:4 * m + 4, j] = [(1 - a) * (1 - b), a * (1 - b), a * b, (1 - a) * b]
        verts = P[:, j] + (BOX_VERTICES * size) @ R.T
        for k, r in enumerate(rects):
            A, b = r.halfspaces()
            sep = [(A[f] @ verts.T).min() - b[f] for f in range(4)]
            f = int(np.argmax(sep))
            lk = np.zeros(4)
            lk[f] = 1.0
            # G^T mu = -R^T A^T lambda; split into the positive parts of the box faces
            v = -R.T @ (A.T @ lk)
            mk = np.array([max(v[0], 0), max(v[1], 0), max(-v[0], 0), max(-v[1], 0)])
            lam[4 * k:4 * k + 4, j] = lk
            mu[4 * k:4 * k + 4, j] = mk
    return {f"box_center[{i}]": C, f"box_size[{i}]": wh, f"gamma[{i}]": gam,
            f"obca_lambda[{i}]": lam, f"obca_mu[{i}]": mu}


def part_dual_guess(prob: JumpProblem, window: Window, q: np.ndarray, i: int) -> dict[str, np.ndarray]:
    """Part-distance duals (``geometry="parts"``) for configurations q (7 x n): for each part
    and bar, the unit dual of the bar face the whole part is farthest outside of."""
    model = prob.model
    hull = prob.outline.hull_points()
    rects = window.slots()
    n = q.shape[1]
    lam = np.zeros((4 * N_OBSTACLES * len(ROBOT_PARTS), n))
    for j in range(n):
        qj = q[:, j]
        kp = np.asarray(model.points(qj)).T
        verts = {"trunk": qj[0:2] + hull @ rot(qj[2]).T, **{k: kp[list(ab)] for k, ab in LINK_POINTS.items()}}
        for m, name in enumerate(ROBOT_PARTS):
            for k, r in enumerate(rects):
                A, b = r.halfspaces()
                sep = (verts[name] @ A.T - b).min(axis=0)
                lam[4 * (N_OBSTACLES * m + k) + int(np.argmax(sep)), j] = 1.0
    return {f"part_lambda[{i}]": lam}
