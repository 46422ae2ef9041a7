"""The parts geometry and the take-off constraints of transfer_options(): geometry="parts" (trunk
and each link keep the margin from each bar), the friction cone, swing_clearance_m,
stance_force_min_n, min_knee_height_m."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box

from jumpnav.errors import ParameterError
from jumpnav.jump.geometry import BodyOutline
from jumpnav.jump.options import JumpOptions
from jumpnav.jump.phases import PHASES
from jumpnav.jump.problem import build_problem
from jumpnav.jump.verify import robot_shapes


@pytest.mark.parametrize("kw", [dict(geometry="boxes"), dict(swing_clearance_m=-0.01),
                                dict(stance_force_min_n=float("nan")), dict(continuation="yes"),
                                dict(min_knee_height_m=-0.1)])
def test_bad_parts_options_are_rejected(kw):
    with pytest.raises(ParameterError):
        JumpOptions(**kw)


def test_parts_problem_has_part_distances_and_no_box(base_params):
    prob = build_problem(base_params, JumpOptions(intervals=(3, 3, 3, 3), geometry="parts"))
    names = prob.block_names()
    assert "part_distance" in names and "part_dual_norm" in names
    assert "obca_distance" not in names and "before_window" not in names and "past_window" not in names
    assert all(f"part_lambda[{i}]" in prob.layout.blocks for i in range(1, 5))
    assert not any(k.startswith("box_size") for k in prob.layout.blocks)


def test_transfer_plan_passes_the_check_with_friction_margin(transfer_jump):
    r = transfer_jump
    assert r.success, r.verification.failures
    mu = r.options.mu_takeoff
    tr = r.trajectory
    for ph in (1, 2):
        m = tr.phase == ph
        for fi, foot in enumerate(("front", "back")):
            if PHASES[ph - 1].in_contact(foot):
                fx, fz = tr.grf[m, 2 * fi], tr.grf[m, 2 * fi + 1]
                assert np.all(np.abs(fx) <= mu * fz + 1e-3)
    assert r.verification.max_friction_ratio <= 1.0 + 1e-3


def test_transfer_plan_keeps_the_margins_from_the_bars(transfer_jump, paper_params):
    """Independent of the NLP: shapely distance of every part to each bar at the nodes."""
    r = transfer_jump
    o = r.options
    outline = BodyOutline.from_params(paper_params)
    bars = [box(b[0], b[2], b[1], b[3]) for b in r.trajectory.obstacles]
    model = r.problem.model
    for q in r.trajectory.q:
        shapes = robot_shapes(model, outline, q, o.link_radius_m)
        assert min(s.distance(bars[0]) for s in shapes.values()) >= o.d_min_feet_m - 1e-3
        assert min(s.distance(bars[1]) for s in shapes.values()) >= o.clearance_m - 1e-3


def test_transfer_plan_lifts_the_feet_and_loads_the_stance(transfer_jump):
    r = transfer_jump
    o = r.options
    ph2, ph3 = r.phases[1], r.phases[2]
    model = r.problem.model
    rad = model.lumped.foot_radius_m
    front_z = [float(np.asarray(model.feet(ph2.q[:, j]))[1, 0]) - rad for j in range(1, ph2.q.shape[1])]
    assert min(front_z) >= o.swing_clearance_m - 1e-4
    feet_z = np.array([np.asarray(model.feet(ph3.q[:, j]))[1] - rad for j in range(1, ph3.q.shape[1] - 1)])
    assert feet_z.min() >= o.swing_clearance_m - 1e-4
    assert r.phases[0].grf[[1, 3], :-2].min() >= o.stance_force_min_n - 1e-4
    assert ph2.grf[3, :-2].min() >= o.stance_force_min_n - 1e-4


def test_parts_geometry_lands_nearer_than_the_box(transfer_jump, paper_jump):
    """The point of geometry="parts": the one box must clear the sill for the whole flight,
    the parts only where they are over it, so the touchdown is nearer the window."""
    def td_x(res):
        return float(res.trajectory.q[np.nonzero(res.trajectory.phase == 4)[0][0], 0])
    assert paper_jump.options.geometry == "box"
    assert td_x(transfer_jump) < td_x(paper_jump)


def test_transfer_plan_keeps_the_knees_up(transfer_jump):
    """min_knee_height_m in the take-off: the knees point backward, and a plan free to crouch
    puts them (and MuJoCo's thighs) on the floor."""
    r = transfer_jump
    tr = r.trajectory
    m = tr.phase <= 2
    assert tr.points[m][:, [1, 4], 1].min() >= r.options.min_knee_height_m - 1e-4
    assert np.abs(tr.q[m, 2]).max() <= r.options.pitch_takeoff_max_rad + 1e-6
