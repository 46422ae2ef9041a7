"""Building the jump NLP of paper section IV (built here, solved in :mod:`jumpnav.jump.solve`).

Decision variables, per phase i (1..4) and node j = 0..N_i (named blocks ``q[i]``, ``qd[i]``,
``qdd[i]``, ``tau[i]``, ``grf[i]``): the planar state, its acceleration (implicit dynamics),
the lumped torques and the ground forces; the phase durations ``T`` (bounded); the phase-2
contact relaxation ``delta``; per node of phases 2 and 3 (take-off and flight, where the
bars are within reach) the bounding box (``box_center[i]``, ``box_size[i]``: w, h;
``gamma[i]``: convex weights of the key points, eq. 15) and the OBCA duals (``obca_lambda[i]``,
``obca_mu[i]``, eq. 17) for each of the two bars. In phases 1 and 4 (feet on the floor) the
robot is kept entirely before / past the window by half-planes (``before_window``,
``past_window``), which is what a box far from the bars reduces to.

Constraints (named blocks, see :meth:`JumpProblem.block_names`):
  collocation_q / collocation_qd (eq. 10b, trapezoidal), dynamics (eq. 4, implicit in qdd),
  the contact constraint of eq. (5) in one of two forms (``JumpOptions.contact_model``):
  contact_position + contact_velocity (default: every contact foot stays at its pinned point
  -- with ``rolling_foot`` the contact point of the rolling foot ball, see
  :mod:`jumpnav.jump.contact` --
  at zero velocity, at every node: the integrated form of J qdd + Jdot qd = 0, which does not
  drift; the trapezoidal rule of q gets a velocity correction J^T g along the contact normals,
  ``contact_correction[i]``, as in Posa, Kuindersma, Tedrake, ICRA 2016, so that the two are
  consistent)
  or contact_acceleration (J qdd + Jdot qd = 0 at the nodes, the paper's literal form),
  phase_continuity and torque_continuity (q, qd, tau continuous across phase boundaries),
  contact_height (phase 2: -delta <= z_C <= 0), touchdown_position and touchdown_velocity
  (both feet on the floor, at rest at the first landing node), the touchdown itself
  (``JumpOptions.touchdown``): "impact" (default; impact_map D (qd+ - qd-) = J^T Lambda with the
  impulse Lambda in the landing friction cone, impact_friction, impact_magnitude) or "soft"
  (qd continuous: the feet arrive at zero velocity), floor_clearance, friction_cone,
  torque_speed (the motors' torque-speed curve on the lumped torques, scaled by
  1 - torque_margin like the torque bounds), trunk_height (min_trunk_height_m), box_key_points and
  box_weights (eq. 15-16), obca_distance, obca_dual_equality, obca_dual_norm (eq. 17),
  landing_past_window (eq. 18). With ``JumpOptions.geometry="parts"`` the box, its OBCA and the
  half-planes are replaced by part_distance and part_dual_norm (the trunk and each leg link
  kept from each bar in every phase, duals ``part_lambda[i]``). Joint angles and speeds, torques, force bounds and durations
  are variable bounds; so are the lift-off and touchdown conditions on the forces (the leaving
  foot's force is zero at the end of phases 1 and 2; with a soft touchdown both forces start
  at zero).

The window is an NLP parameter (11 numbers: the two bar rectangles, x_obs, the window's near
and far faces; :func:`window_parameters`), so one built
problem serves every window: that is what makes warm starts from a neighbour cheap.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from jumpnav.jump.contact import contact_jacobian, rolling_x
from jumpnav.jump.geometry import BodyOutline
from jumpnav.jump.options import JumpOptions
from jumpnav.jump.phases import FEET, PHASES
from jumpnav.jump.window import Window
from jumpnav.robot.params import RobotParams
from jumpnav.robot.planar import NQ, NU, PlanarModel

N_OBSTACLES = 2
BOX_FACES = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
"""G of the bounding box B = {y : G y <= g(w, h)}, faces +x, +z, -x, -z; also A of a bar."""
BOX_VERTICES = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
"""Vertices V_j of the box in units of (w, h), counter-clockwise."""


def _rot_sx(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, s), ca.horzcat(-s, c))


def _fill(v, rows: int, cols: int) -> np.ndarray:
    a = np.asarray(v, float)
    if a.ndim == 1 and a.size == rows:
        a = a[:, None]
    return np.broadcast_to(a, (rows, cols)).ravel(order="F")


@dataclass
class VariableLayout:
    """Named blocks of the decision vector with their bounds (no hand-aligned lists)."""

    blocks: dict[str, tuple[int, tuple[int, int]]] = field(default_factory=dict)
    syms: list = field(default_factory=list)
    lb: list = field(default_factory=list)
    ub: list = field(default_factory=list)
    size: int = 0

    def add(self, name: str, rows: int, cols: int, lb=-np.inf, ub=np.inf):
        s = ca.SX.sym(name, rows, cols)
        self.blocks[name] = (self.size, (rows, cols))
        self.syms.append(ca.vec(s))
        self.lb.append(_fill(lb, rows, cols))
        self.ub.append(_fill(ub, rows, cols))
        self.size += rows * cols
        return s

    def vector(self):
        return ca.vertcat(*self.syms)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.lb), np.concatenate(self.ub)

    def unpack(self, x) -> dict[str, np.ndarray]:
        x = np.asarray(x, float).ravel()
        return {k: x[o:o + r * c].reshape((r, c), order="F") for k, (o, (r, c)) in self.blocks.items()}

    def pack(self, values: dict[str, np.ndarray], base: np.ndarray | None = None) -> np.ndarray:
        x = np.zeros(self.size) if base is None else np.array(base, float)
        for k, v in values.items():
            o, (r, c) = self.blocks[k]
            x[o:o + r * c] = np.broadcast_to(np.asarray(v, float), (r, c)).ravel(order="F")
        return x


@dataclass
class ConstraintSet:
    """Named constraint blocks lb <= g <= ub."""

    names: list[str] = field(default_factory=list)
    exprs: list = field(default_factory=list)
    lb: list = field(default_factory=list)
    ub: list = field(default_factory=list)
    slices: dict[str, list[slice]] = field(default_factory=dict)
    size: int = 0

    def add(self, name: str, expr, lb=0.0, ub=0.0) -> None:
        expr = ca.vec(expr)
        n = expr.shape[0]
        if n == 0:
            return
        self.exprs.append(expr)
        self.lb.append(np.broadcast_to(np.asarray(lb, float).ravel(), (n,)).copy())
        self.ub.append(np.broadcast_to(np.asarray(ub, float).ravel(), (n,)).copy())
        self.slices.setdefault(name, []).append(slice(self.size, self.size + n))
        self.size += n

    def vector(self):
        return ca.vertcat(*self.exprs)

    def bounds(self):
        return np.concatenate(self.lb), np.concatenate(self.ub)


@dataclass
class JumpProblem:
    """The built NLP: symbolic x, p, f, g, named cost terms and constraint blocks, bounds."""

    params: RobotParams
    options: JumpOptions
    model: PlanarModel
    layout: VariableLayout
    constraints: ConstraintSet
    x: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    cost_terms: dict[str, ca.SX]
    q_stand: np.ndarray
    outline: BodyOutline
    n_box_points: int
    cost_function: ca.Function = None
    solvers: dict = field(default_factory=dict)

    def block_names(self) -> list[str]:
        return list(self.constraints.slices)

    def nlp(self) -> dict:
        return {"x": self.x, "p": self.p, "f": self.f, "g": self.g}

    def bounds(self):
        lbx, ubx = self.layout.bounds()
        lbg, ubg = self.constraints.bounds()
        return lbx, ubx, lbg, ubg

    def evaluate_costs(self, x: np.ndarray, p: np.ndarray) -> dict[str, float]:
        """Every named cost term at (x, p)."""
        vals = self.cost_function(x, p)
        return {k: float(v) for k, v in zip(self.cost_terms, vals)}


def window_parameters(window: Window) -> np.ndarray:
    """The NLP parameter vector of a window: the two bar rectangles, x_obs, the near and far
    faces of the window."""
    lower, upper = window.slots()
    return np.concatenate([lower.as_row(), upper.as_row(), [window.x_far_m, window.x_near_m, window.x_far_m]])


def build_problem(params: RobotParams, options: JumpOptions | None = None) -> JumpProblem:
    """Build the jump NLP for a robot (payload included) and options; see the module docstring."""
    opt = options or JumpOptions()
    w = opt.weights
    model = PlanarModel(params)
    lp = model.lumped
    q_stand = model.standing_q()
    foot_stand = np.asarray(model.feet(q_stand))
    outline = BodyOutline.from_params(params)
    hull = outline.hull_points()
    lim = params.limits
    L = VariableLayout()
    C = ConstraintSet()
    cost: dict[str, ca.SX] = {k: ca.SX(0) for k in
                              ("final_configuration", "joint_speed", "joint_acceleration", "acceleration_smoothness", "force_smoothness",
                               "contact_force", "torque", "phase_time", "contact_relaxation",
                               "bounding_box", "regularization")}
    p = ca.SX.sym("window", 4 * N_OBSTACLES + 3)
    rects = [p[4 * k:4 * k + 4] for k in range(N_OBSTACLES)]  # xmin, xmax, zmin, zmax
    x_obs = p[4 * N_OBSTACLES]
    x_near = p[4 * N_OBSTACLES + 1]
    x_far = p[4 * N_OBSTACLES + 2]

    big = 1e3
    q_lb = np.array([-1.0, 0.05, -1.3, lim.hip_range_rad[0], lim.knee_range_rad[0], lim.hip_range_rad[0], lim.knee_range_rad[0]])
    q_ub = np.array([3.0, 1.5, 1.3, lim.hip_range_rad[1], lim.knee_range_rad[1], lim.hip_range_rad[1], lim.knee_range_rad[1]])
    vh, vk = lim.hip_speed_max_rad_s, lim.knee_speed_max_rad_s
    qd_lb = np.array([-10, -10, -30, -vh, -vk, -vh, -vk], float)
    qd_ub = -qd_lb
    # torque_margin: the plan keeps a fraction of every torque limit for the feedback
    tscale = 1.0 - opt.torque_margin
    tau_max = tscale * np.array([lp.tau_max_hip, lp.tau_max_knee, lp.tau_max_hip, lp.tau_max_knee])
    # Torque-speed curve, lumped (two motors per planar joint): |tau| <= k (V -/+ c qd).
    line = np.array([params.torque_speed_line(j) for j in ("hip", "knee", "hip", "knee")])
    k_ts = tscale * 2.0 * line[:, 0]
    c_ts = line[:, 1]
    V = params.actuator.battery_voltage_v

    dur_lb = np.array([b[0] for b in opt.duration_bounds_s])
    dur_ub = np.array([b[1] for b in opt.duration_bounds_s])
    T = L.add("T", 4, 1, dur_lb, dur_ub)
    n2 = opt.intervals[1] + 1
    delta = L.add("delta", 1, n2, 0.0, opt.delta_max_m)

    radius = lp.foot_radius_m
    roll = opt.rolling_foot
    d_safe = opt.clearance_m + opt.link_radius_m
    # per bar (lower = sill, upper = head): the feet and shanks pass the sill with d_min_feet
    d_bars = (max(opt.d_min_feet_m, opt.clearance_m) + opt.link_radius_m, d_safe)
    d_floor_side = max(opt.d_min_feet_m, opt.clearance_m) + opt.link_radius_m
    trunk_bottom = BodyOutline.from_params(params).body_corners[[0, 3]]
    prev = None
    for ph, n in zip(PHASES, opt.intervals):
        i = ph.number
        nn = n + 1
        qlb = np.tile(q_lb[:, None], (1, nn))
        qub = np.tile(q_ub[:, None], (1, nn))
        qdlb = np.tile(qd_lb[:, None], (1, nn))
        qdub = np.tile(qd_ub[:, None], (1, nn))
        if i == 1:  # eq. (10d): standing at rest
            qlb[:, 0] = qub[:, 0] = q_stand
            qdlb[:, 0] = qdub[:, 0] = 0.0
        if ph.takeoff:  # pitch_takeoff_max_rad: no deep bow or rear-up on the ground
            qlb[2, 1:] = np.maximum(qlb[2, 1:], -opt.pitch_takeoff_max_rad)
            qub[2, 1:] = np.minimum(qub[2, 1:], opt.pitch_takeoff_max_rad)
        if i == 4:
            # pitch_touchdown_max_rad: touch down and stay nearly level
            qlb[2, :] = np.maximum(qlb[2, :], -opt.pitch_touchdown_max_rad)
            qub[2, :] = np.minimum(qub[2, :], opt.pitch_touchdown_max_rad)
            if opt.land_at_rest:  # the stand controller takes over a robot at rest
                qdlb[:, -1] = qdub[:, -1] = 0.0
        q = L.add(f"q[{i}]", NQ, nn, qlb, qub)
        qd = L.add(f"qd[{i}]", NQ, nn, qdlb, qdub)
        qdd = L.add(f"qdd[{i}]", NQ, nn, -big, big)
        tau = L.add(f"tau[{i}]", NU, nn, -tau_max[:, None], tau_max[:, None])
        glb = np.zeros((4, nn))
        gub = np.zeros((4, nn))
        for fi, foot in enumerate(FEET):
            if ph.in_contact(foot):
                glb[2 * fi] = -big
                gub[2 * fi] = big
                glb[2 * fi + 1] = opt.grf_z_min_n
                gub[2 * fi + 1] = opt.grf_z_max_n
        if ph.takeoff and opt.stance_force_min_n > 0:
            # no unloaded foot "in contact" before its lift-off interval (MuJoCo would hop)
            for fi, foot in enumerate(FEET):
                if ph.in_contact(foot):
                    glb[2 * fi + 1, :-2] = np.maximum(glb[2 * fi + 1, :-2], opt.stance_force_min_n)
        # lift-off when the force of the leaving foot reaches zero; touchdown at zero force
        if i == 1:
            glb[0:2, -1] = gub[0:2, -1] = 0.0
        elif i == 2:
            glb[2:4, -1] = gub[2:4, -1] = 0.0
        elif i == 4 and opt.touchdown == "soft":
            glb[:, 0] = gub[:, 0] = 0.0
        grf = L.add(f"grf[{i}]", 4, nn, glb, gub)
        dt = T[i - 1] / n
        mu = opt.mu[i - 1]
        # qdd alternating from node to node is invisible to the trapezoidal rule; penalize it
        cost["acceleration_smoothness"] += w.qdd_smoothness * ca.sumsqr(qdd[:, 1:] - qdd[:, :-1])
        # forces and torques alternating from node to node: invisible to the check, not to MuJoCo
        cost["force_smoothness"] += w.grf_smoothness * ca.sumsqr(grf[:, 1:] - grf[:, :-1]) \
            + w.tau_smoothness * ca.sumsqr(tau[:, 1:] - tau[:, :-1])

        # eq. (10b): trapezoidal collocation on q and qd
        defect_q = q[:, 1:] - q[:, :-1] - dt / 2 * (qd[:, 1:] + qd[:, :-1])
        if opt.contact_model == "position" and ph.contacts:
            # Posa et al. (2016): a velocity correction along the contact normals, J(q_k+1)^T g_k,
            # makes position and velocity constraints at every node consistent with the rule.
            nc = 2 * len(ph.contacts)
            corr = L.add(f"contact_correction[{i}]", nc, n, -1.0, 1.0)
            cols = []
            for j in range(n):
                qn = q[:, j + 1]
                Jc = ca.vertcat(*[contact_jacobian(model, f, qn, roll) for f in ph.contacts])
                cols.append(Jc.T @ corr[:, j])
            defect_q = defect_q - ca.horzcat(*cols)
        C.add("collocation_q", defect_q)
        C.add("collocation_qd", qd[:, 1:] - qd[:, :-1] - dt / 2 * (qdd[:, 1:] + qdd[:, :-1]))
        if opt.constrained_friction and ph.takeoff:
            _add_constrained_friction(L, C, model, ph, i, n, dt, q, qd, qdd, tau, mu, roll)
        if prev is not None:
            if i == 4 and opt.touchdown == "impact":
                # inelastic impact map: D (qd+ - qd-) = J^T Lambda, J qd+ = 0 (touchdown_velocity)
                imp = L.add("impulse", 4, 1, [-np.inf, 0.0, -np.inf, 0.0], np.inf)
                q0 = q[:, 0]
                Jt = ca.horzcat(contact_jacobian(model, "front", q0, roll).T, contact_jacobian(model, "back", q0, roll).T)
                C.add("phase_continuity", q[:, 0] - prev[0][:, -1])
                C.add("impact_map", model.D(q0) @ (qd[:, 0] - prev[1][:, -1]) - Jt @ imp)
                mu_l = opt.mu_landing
                C.add("impact_friction", ca.vertcat(imp[0] - mu_l * imp[1], -imp[0] - mu_l * imp[1],
                                                    imp[2] - mu_l * imp[3], -imp[2] - mu_l * imp[3]),
                      -np.inf, 0.0)
                C.add("impact_magnitude", imp[1] + imp[3], 0.0, opt.impulse_max_ns)
            else:
                C.add("phase_continuity", ca.vertcat(q[:, 0] - prev[0][:, -1], qd[:, 0] - prev[1][:, -1]))
            C.add("torque_continuity", tau[:, 0] - prev[2][:, -1])
        for j in range(nn):
            qj, qdj, qddj, uj, Tj = q[:, j], qd[:, j], qdd[:, j], tau[:, j], grf[:, j]
            JF, JB = contact_jacobian(model, "front", qj, roll), contact_jacobian(model, "back", qj, roll)
            rhs = model.B @ uj + JF.T @ Tj[0:2] + JB.T @ Tj[2:4]
            C.add("dynamics", model.D(qj) @ qddj + model.bias(qj, qdj) - rhs)
            feet = model.feet(qj)
            pts = model.points(qj)
            for fi, foot in enumerate(FEET):
                J = JF if foot == "front" else JB
                if ph.in_contact(foot):
                    if opt.contact_model == "acceleration":
                        jdqd = (model.Jdot_qd_front if foot == "front" else model.Jdot_qd_back)(qj, qdj)
                        C.add("contact_acceleration", J @ qddj + jdqd)
                    elif j > 0:  # node 0 is pinned already (initial state, continuity, touchdown)
                        C.add("contact_velocity", J @ qdj)
                        # x: the ball centre (or, rolling, centre + r * shank angle) stays put
                        xc = rolling_x(model, foot, qj, roll)
                        if i == 1:
                            C.add("contact_position", ca.vertcat(xc - rolling_x(model, foot, q_stand, roll),
                                                                 feet[1, fi] - foot_stand[1, fi]))
                        elif i == 2:
                            C.add("contact_position", xc - rolling_x(model, foot, q_stand, roll))
                        else:
                            C.add("contact_position", ca.vertcat(xc - rolling_x(model, foot, q[:, 0], roll),
                                                                 feet[1, fi] - radius))
                    tx, tz = Tj[2 * fi], Tj[2 * fi + 1]
                    C.add("friction_cone", ca.vertcat(tx - mu * tz, -tx - mu * tz), -np.inf, 0.0)
                elif not (i == 3 and j in (0, n)) and not (i == 2 and j == 0):
                    # swing_clearance_m: a free foot leaves the floor at once (no scuffing)
                    C.add("floor_clearance", feet[1, fi] - radius, opt.swing_clearance_m, np.inf)
            knee_min = max(opt.link_radius_m, opt.min_knee_height_m if ph.takeoff else
                           opt.landing_knee_height_m if i == 4 else 0.0)
            C.add("floor_clearance", ca.vertcat(pts[1, 1], pts[1, 4]) - knee_min, 0.0, np.inf)
            if opt.min_trunk_height_m > 0:  # no crouch that brings the trunk near the floor
                Rj = _rot_sx(qj[2])
                zb = ca.vertcat(*[(qj[0:2] + Rj @ ca.DM(cn))[1] for cn in trunk_bottom])
                C.add("trunk_height", zb - opt.min_trunk_height_m, 0.0, np.inf)
            if i == 2 and (j > 0 or opt.contact_model == "acceleration"):
                # contact position relaxation -delta <= z_C <= 0 (back foot)
                zc = feet[1, 1] - radius
                C.add("contact_height", ca.vertcat(zc, zc + delta[j]), [-np.inf, 0.0], [0.0, np.inf])
                cost["contact_relaxation"] += w.delta * delta[j]
            C.add("torque_speed", ca.vertcat(uj - k_ts * (V - c_ts * qdj[3:7]),
                                             uj - k_ts * (-V - c_ts * qdj[3:7])),
                  np.concatenate([np.full(4, -np.inf), np.zeros(4)]),
                  np.concatenate([np.zeros(4), np.full(4, np.inf)]))
            cost["joint_speed"] += w.qd * ca.sumsqr(qdj)
            cost["joint_acceleration"] += w.qdd * ca.sumsqr(qddj)
            cost["contact_force"] += w.grf * ca.sumsqr(Tj)
            cost["torque"] += w.tau * ca.sumsqr(uj)
        if i == 4:  # touchdown: both feet on the floor, at rest after the impact (or before: soft)
            q0, qd0 = q[:, 0], qd[:, 0]
            f0 = model.feet(q0)
            C.add("touchdown_position", f0[1, :].T - radius)
            C.add("touchdown_velocity", ca.vertcat(contact_jacobian(model, "front", q0, roll) @ qd0,
                                                   contact_jacobian(model, "back", q0, roll) @ qd0))
        if opt.geometry == "parts":
            _add_part_distance(L, C, model, q, i, nn, hull, rects, d_bars, opt.link_radius_m)
        elif i in (2, 3):
            _add_bounding_box_and_obca(L, C, cost, model, q, i, nn, hull, rects, d_bars, opt)
        else:
            _add_half_plane(C, model, q, nn, hull, x_near, x_far, d_floor_side, before=(i == 1))
        prev = (q, qd, tau)

    # eq. (11): final configuration and phase times; eq. (18): land past the window
    qN = prev[0][:, -1]
    dq = qN[1:] - q_stand[1:]
    cost["final_configuration"] = w.final_q * ca.sumsqr(dq)
    cost["phase_time"] = w.time_phase1 * T[0] + w.time_phase2 * T[1]
    C.add("landing_past_window", qN[0] - x_obs, 0.0, np.inf)

    x = L.vector()
    g = C.vector()
    f = sum(cost.values())
    prob = JumpProblem(params=params, options=opt, model=model, layout=L, constraints=C, x=x, p=p, f=f, g=g,
                       cost_terms=cost, q_stand=q_stand, outline=outline, n_box_points=6)
    prob.cost_function = ca.Function("costs", [x, p], list(cost.values()))
    return prob


def _robot_points(model, qj, hull):
    """The six key points (eq. 14) and the trunk/payload corners (world, SX), as columns."""
    R = _rot_sx(qj[2])
    kp = [model.points(qj)[:, m] for m in range(6)]
    corners = [qj[0:2] + R @ ca.DM(h) for h in hull]
    return kp, corners


def _add_half_plane(C, model, q, nn, hull, x_near, x_far, d_safe, before: bool):
    """Phases on the floor: every key point and body corner stays on the robot's side of the
    window (before its near face in phase 1, past its far face in phase 4), by d_safe."""
    for j in range(nn):
        kp, corners = _robot_points(model, q[:, j], hull)
        xs = ca.vertcat(*[p[0] for p in kp + corners])
        if before:
            C.add("before_window", x_near - d_safe - xs, 0.0, np.inf)
        else:
            C.add("past_window", xs - x_far - d_safe, 0.0, np.inf)


ROBOT_PARTS = ("trunk", "front_thigh", "front_shank", "back_thigh", "back_shank")
"""The convex parts of ``geometry="parts"``: the trunk with its payload (the hull of their
corners) and the four links (segments between the key points, buffered by the link radius)."""
LINK_POINTS = {"front_thigh": (0, 1), "front_shank": (1, 2), "back_thigh": (3, 4), "back_shank": (4, 5)}


def _add_part_distance(L, C, model, q, i, nn, hull, rects, d_bars, link_radius_m):
    """``geometry="parts"``: each convex part of the robot (:data:`ROBOT_PARTS`) keeps the
    distance ``d_bars[k]`` (less the link radius for the trunk, whose corners are its surface)
    from bar k, at every node of every phase. Dual form of the distance between a polytope P
    (vertices v) and a bar {y : A y <= b}: dist >= d iff there is lambda >= 0 with
    ||A^T lambda|| <= 1 and lambda^T (A v - b) >= d at every vertex v (the bound is affine
    in v, so the vertices bound the whole part). ``part_lambda[i]``: 4 duals per part and bar.

    Unlike one bounding box of the whole robot (paper eq. 13-17), this lets a tucked leg pass
    over the sill while the trunk is still before it, and the feet stay on the floor next to
    it: the push-off and the landing may be nearer the window."""
    lam = L.add(f"part_lambda[{i}]", 4 * N_OBSTACLES * len(ROBOT_PARTS), nn, 0.0, np.inf)
    G = ca.DM(BOX_FACES)
    for j in range(nn):
        kp, corners = _robot_points(model, q[:, j], hull)
        verts = {"trunk": corners, **{name: [kp[a], kp[b]] for name, (a, b) in LINK_POINTS.items()}}
        for m, name in enumerate(ROBOT_PARTS):
            for k, r in enumerate(rects):
                o = 4 * (N_OBSTACLES * m + k)
                lk = lam[o:o + 4, j]
                b = ca.vertcat(r[1], r[3], -r[0], -r[2])
                d = d_bars[k] - (link_radius_m if name == "trunk" else 0.0)
                C.add("part_distance", ca.vertcat(*[ca.dot(G @ v - b, lk) for v in verts[name]]), d, np.inf)
                C.add("part_dual_norm", ca.sumsqr(G.T @ lk), 0.0, 1.0)


def _add_constrained_friction(L, C, model, ph, i, n, dt, q, qd, qdd, tau, mu, roll):
    """JumpOptions.constrained_friction: the contact-constrained dynamics at every node but the
    last and at every interval midpoint of a take-off phase, and the friction cone on its forces.

    At a node the state and torques are the node's; at a midpoint the state is the trapezoidal
    rule's (q cubic, Hermite with the nodes' qd; qd quadratic, qdd linear), the torques
    halfway. Variables qdd (7) and the contact feet's forces (2 each) per sample satisfy
    D qdd + C qd + G = B u + J^T T and J qdd + Jdot qd = 0, the constrained dynamics of the
    check's re-integration, so T is the force the feet must give for the plan's torques. The
    nodes' own forces need not be it: with contact positions pinned (Posa et al.) the node
    accelerations are free of the contact constraint, and the forces differ by up to ~10 N."""
    nc = 2 * len(ph.contacts)
    qdd_c = L.add(f"constrained_qdd[{i}]", NQ, 2 * n, -1e3, 1e3)
    grf_c = L.add(f"constrained_grf[{i}]", nc, 2 * n, -1e3, 1e3)
    for j in range(n):
        samples = ((q[:, j], qd[:, j], tau[:, j]),
                   ((q[:, j] + q[:, j + 1]) / 2 + dt / 8 * (qd[:, j] - qd[:, j + 1]),
                    (qd[:, j] + qd[:, j + 1]) / 2 + dt / 8 * (qdd[:, j] - qdd[:, j + 1]),
                    (tau[:, j] + tau[:, j + 1]) / 2))
        for s, (qs, qds, us) in enumerate(samples):
            c = 2 * j + s
            rhs = model.B @ us
            acc = []
            for k, foot in enumerate(ph.contacts):
                J = contact_jacobian(model, foot, qs, roll)
                rhs = rhs + J.T @ grf_c[2 * k:2 * k + 2, c]
                jdqd = (model.Jdot_qd_front if foot == "front" else model.Jdot_qd_back)(qs, qds)
                acc.append(J @ qdd_c[:, c] + jdqd)
            C.add("constrained_dynamics", model.D(qs) @ qdd_c[:, c] + model.bias(qs, qds) - rhs)
            C.add("constrained_contact", ca.vertcat(*acc))
            for k in range(len(ph.contacts)):
                tx, tz = grf_c[2 * k, c], grf_c[2 * k + 1, c]
                C.add("constrained_friction", ca.vertcat(tx - mu * tz, -tx - mu * tz, -tz), -np.inf, 0.0)


def _add_bounding_box_and_obca(L, C, cost, model, q, i, nn, hull, rects, d_bars, opt):
    """Bounding box E(t_k) = R(pitch) B(w, h) + P of the key points (eq. 14-16) and its
    OBCA distance to each bar (eq. 17), at every node of the phase; ``d_bars``: the distance
    kept from each bar (lower, upper) [m].

    The box turns with the body (R = R(pitch)), so its centre is kept in the body frame,
    P = base + R c; the trunk and payload corners, rigid in that frame, are kept inside by
    linear bounds on c, w, h (``box_body``); the six key points by convex weights gamma.
    """
    c = L.add(f"box_center[{i}]", 2, nn, -1.0, 1.0)
    wh = L.add(f"box_size[{i}]", 2, nn, 0.05, 2.0)
    gam = L.add(f"gamma[{i}]", 6 * 4, nn, 0.0, 1.0)
    lam = L.add(f"obca_lambda[{i}]", 4 * N_OBSTACLES, nn, 0.0, np.inf)
    mu = L.add(f"obca_mu[{i}]", 4 * N_OBSTACLES, nn, 0.0, np.inf)
    G = ca.DM(BOX_FACES)
    hx = np.asarray(hull)
    for j in range(nn):
        qj = q[:, j]
        R = _rot_sx(qj[2])
        kp, corners = _robot_points(model, qj, hull)
        cj, wj, hj = c[:, j], wh[0, j], wh[1, j]
        Pj = qj[0:2] + R @ cj
        if opt.box_center == "mean":
            C.add("box_center_mean", Pj - sum(kp) / len(kp))
        verts = [Pj + R @ ca.vertcat(v[0] * wj, v[1] * hj) for v in BOX_VERTICES]
        g_box = ca.vertcat(wj / 2, hj / 2, wj / 2, hj / 2)
        for m, pm in enumerate(kp):
            gm = gam[4 * m:4 * m + 4, j]
            C.add("box_key_points", pm - sum(verts[v] * gm[v] for v in range(4)))
            C.add("box_weights", ca.sum1(gm) - 1.0)
        C.add("box_body", ca.vertcat(cj[0] + wj / 2 - hx[:, 0].max(), hx[:, 0].min() - (cj[0] - wj / 2),
                                     cj[1] + hj / 2 - hx[:, 1].max(), hx[:, 1].min() - (cj[1] - hj / 2)),
              0.0, np.inf)
        cost["bounding_box"] += opt.weights.box * (wj**2 + hj**2)
        if opt.weights.regularization > 0:
            cost["regularization"] += opt.weights.regularization * (
                ca.sumsqr(gam[:, j] - 0.25) + ca.sumsqr(lam[:, j]) + ca.sumsqr(mu[:, j]))
        for k, r in enumerate(rects):
            lk = lam[4 * k:4 * k + 4, j]
            mk = mu[4 * k:4 * k + 4, j]
            b = ca.vertcat(r[1], r[3], -r[0], -r[2])
            C.add("obca_distance", -ca.dot(g_box, mk) + ca.dot(G @ Pj - b, lk), d_bars[k], np.inf)
            C.add("obca_dual_equality", G.T @ mk + R.T @ (G.T @ lk))
            nrm = ca.sumsqr(G.T @ lk)
            if opt.obca_norm == "signed":
                C.add("obca_dual_norm", nrm, 1.0, 1.0)
            else:
                C.add("obca_dual_norm", nrm, 0.0, 1.0)
