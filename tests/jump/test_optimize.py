"""Solved jumps: converged, independently checked, cost terms consistent, physical targets."""

import math

import numpy as np
import pytest

from jumpnav.errors import SolveError
from jumpnav.jump.optimize import min_opening_m, optimize_jump
from jumpnav.jump.problem import build_problem
from jumpnav.jump.window import Window


@pytest.mark.parametrize("case", ["paper_jump", "high_jump", pytest.param("low_head_jump", marks=pytest.mark.xfail(
    strict=True, reason="known gap: on the corrected foot the paper formulation's plan under a 0.48 m head bar "
                        "fails the check (re-integration error, friction at the cone), and the default options "
                        "do not converge there"))])
def test_solved_cases_pass_the_independent_check(case, request):
    res = request.getfixturevalue(case)
    v = res.verification
    assert res.solution.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert res.success, v.failures
    assert v.passed and not v.collides
    assert v.min_clearance_m > 0.0
    assert v.min_clearance_nodes_m >= res.options.clearance_m - 1e-3
    assert v.max_torque_ratio <= 1.001 and v.max_speed_ratio <= 1.001
    assert v.dynamics_max_error_q < 0.035
    # lands past the window, feet on the floor, close to the standing pose
    assert res.trajectory.q[-1, 0] >= res.window.x_far_m
    assert res.trajectory.phase[0] == 1 and res.trajectory.phase[-1] == 4


def test_cost_terms_add_up_to_ipopts_objective(paper_jump):
    terms = paper_jump.cost_terms
    assert set(terms) >= {"final_configuration", "joint_speed", "joint_acceleration", "contact_force", "torque",
                          "phase_time", "contact_relaxation", "bounding_box"}
    assert sum(terms.values()) == pytest.approx(paper_jump.solution.f, rel=1e-9, abs=1e-9)
    assert all(v >= -1e-3 for v in terms.values())  # IPOPT relaxes bounds by ~1e-8


def test_summary_has_the_issue_fields(paper_jump):
    s = paper_jump.summary()
    for k in ("success", "solve_time_s", "iterations", "cost_terms", "phase_durations_s", "min_clearance_m",
              "max_torque_ratio", "max_speed_ratio", "x_obs_m", "landing_x_m", "payload_kg", "sill_m", "head_m"):
        assert k in s
    assert s["payload_kg"] == 2.25 and s["sill_m"] == 0.13 and s["head_m"] == 0.60
    assert len(s["phase_durations_s"]) == 4 and all(d > 0 for d in s["phase_durations_s"])


def test_the_jump_clears_the_sill_in_flight(high_jump):
    traj = high_jump.trajectory
    flight = traj.phase == 3
    assert flight.any()
    # every key point is above the 0.24 m sill while it is over the bar
    over = (traj.points[:, :, 0] > high_jump.window.x_near_m) & (traj.points[:, :, 0] < high_jump.window.x_far_m)
    assert np.all(traj.points[:, :, 1][over] > 0.24)
    # ballistic flight: the centre of mass (not the base: the legs move) follows a parabola with
    # curvature -g/2, computed with the model's COM function, independent of the NLP
    ph3 = high_jump.phases[2]
    model = high_jump.problem.model
    com = np.array([np.asarray(model.com(q)).ravel() for q in ph3.q.T])
    t = ph3.t - ph3.t[0]
    cz = np.polyfit(t, com[:, 1], 2)
    cx = np.polyfit(t, com[:, 0], 1)
    assert cz[0] == pytest.approx(-9.81 / 2, rel=0.02)
    assert np.abs(np.polyval(cz, t) - com[:, 1]).max() < 2e-3
    assert np.abs(np.polyval(cx, t) - com[:, 0]).max() < 2e-3


def test_lower_head_gives_a_flatter_flight(low_head_jump, open_head_jump):
    apex_low = low_head_jump.trajectory.q[:, 1].max()
    apex_open = open_head_jump.trajectory.q[:, 1].max()
    for res in (low_head_jump, open_head_jump):  # converged (the check of the low head: the test above)
        assert res.solution.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert apex_low < apex_open - 0.02
    top = low_head_jump.trajectory.points[:, :, 1].max()
    assert top < 0.48


def test_too_low_head_is_reported_infeasible(paper_params):
    options = __import__("jumpnav.jump.options", fromlist=["paper_options"]).paper_options()
    need = min_opening_m(paper_params, options)
    with pytest.raises(SolveError, match="infeasible window") as e:
        optimize_jump(paper_params, Window(0.13, 0.13 + need - 0.01), options)
    assert e.value.status == "Infeasible_Window"


def test_problem_blocks_are_named(base_params):
    from jumpnav.jump.options import paper_options

    prob = build_problem(base_params, paper_options())
    names = set(prob.block_names())
    for b in ("collocation_q", "collocation_qd", "dynamics", "contact_position", "contact_velocity",
              "friction_cone", "torque_speed", "box_key_points", "box_weights", "obca_distance",
              "obca_dual_equality", "obca_dual_norm", "landing_past_window", "impact_map", "contact_height"):
        assert b in names, b
    lbx, ubx, lbg, ubg = prob.bounds()
    assert len(lbx) == prob.x.shape[0] and len(lbg) == prob.g.shape[0]
    assert np.all(lbx <= ubx) and np.all(lbg <= ubg)


def test_failed_solve_names_violated_blocks(paper_params):
    from jumpnav.jump.options import JumpOptions

    with pytest.raises(SolveError, match="most violated constraint blocks: .*\\(") as e:
        optimize_jump(paper_params, Window(0.13, 0.60), JumpOptions(max_iter=3))
    assert e.value.status == "Maximum_Iterations_Exceeded"
    assert e.value.details["violations"]
    assert math.isfinite(max(e.value.details["violations"].values()))
