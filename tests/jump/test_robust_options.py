"""The transfer options of the jump NLP (torque margin, rolling foot, landing at rest, pitch at
touchdown, sill clearance, trunk height): validated, in the problem, and the rolling contact
geometry checked against the model's own points."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from jumpnav.errors import ParameterError
from jumpnav.jump.contact import SHANK_ANGLE_GRADIENT, contact_jacobian, rolling_x
from jumpnav.jump.options import JumpOptions
from jumpnav.jump.verify import contact_point_jacobians
from jumpnav.robot.planar import PlanarModel


@pytest.mark.parametrize("kw", [dict(torque_margin=0.6), dict(torque_margin=-0.1), dict(d_min_feet_m=-0.01),
                                dict(pitch_touchdown_max_rad=0.0), dict(land_at_rest="yes"),
                                dict(rolling_foot=1), dict(min_trunk_height_m=float("nan"))])
def test_bad_transfer_options_are_rejected(kw):
    with pytest.raises(ParameterError):
        JumpOptions(**kw)


def test_shank_angle_gradient_matches_the_model_points(base_params):
    model = PlanarModel(base_params)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = model.standing_q() + rng.normal(0, 0.2, 7)
        for foot, (k, f) in (("front", (1, 2)), ("back", (4, 5))):
            def angle(qq):
                p = np.asarray(model.points(qq))
                d = p[:, f] - p[:, k]
                return np.arctan2(d[1], d[0])
            g = [(angle(q + 1e-6 * e) - angle(q - 1e-6 * e)) / 2e-6 for e in np.eye(7)]
            np.testing.assert_allclose(g, SHANK_ANGLE_GRADIENT[foot], atol=1e-6)


def test_rolling_contact_point_is_at_rest_when_the_ball_rolls(base_params):
    """Roll the back foot ball along the floor by turning the shank: the NLP's rolling x is
    constant, its Jacobian agrees with the independent check's, and it differs from the
    centre's by r on the shank-angle columns."""
    model = PlanarModel(base_params)
    r = model.lumped.foot_radius_m
    q = model.standing_q()
    Jn = np.asarray(contact_jacobian(model, "back", q, True))
    Jv = contact_point_jacobians(model, q, ("back",), True)[0]
    np.testing.assert_allclose(Jn, Jv, atol=1e-6)
    Jc = np.asarray(model.J_back(q))
    np.testing.assert_allclose((Jn - Jc)[0], r * SHANK_ANGLE_GRADIENT["back"], atol=1e-12)
    # a motion with zero contact-point velocity keeps rolling_x constant
    null = np.linalg.svd(Jn)[2][-1]
    x0 = float(rolling_x(model, "back", ca.DM(q), True))
    x1 = float(rolling_x(model, "back", ca.DM(q + 1e-5 * null), True))
    assert abs(x1 - x0) < 1e-9
    # ... while the ball centre moves by r times the shank's turn
    dtheta = 1e-5 * float(SHANK_ANGLE_GRADIENT["back"] @ null)
    dxc = float(model.feet(q + 1e-5 * null)[0, 1] - model.feet(q)[0, 1])
    assert dxc == pytest.approx(-r * dtheta, rel=1e-3, abs=1e-12)


def test_presets_the_default_and_the_paper():
    from jumpnav.jump.options import PAPER_CHANGES, PRESETS, ParameterError, paper_options, preset_options

    assert next(iter(PRESETS)) == "robust" and preset_options("robust") == JumpOptions()
    base = JumpOptions()
    assert base.torque_margin > 0 and base.geometry == "parts" and base.rolling_foot and base.continuation
    paper = paper_options()
    assert paper.torque_margin == 0.0 and paper.min_trunk_height_m == 0.0 and paper.geometry == "box"
    assert all(getattr(paper, k) == v for k, v in PAPER_CHANGES.items())
    assert paper_options(clearance_m=0.05).clearance_m == 0.05
    assert all(p.description for p in PRESETS.values())
    with pytest.raises(ParameterError, match="presets: robust, paper, box"):
        preset_options("transfer")


def test_problem_has_the_transfer_blocks_and_bounds(base_params):
    from jumpnav.jump.problem import build_problem

    opt = JumpOptions(intervals=(3, 3, 3, 3), torque_margin=0.2, pitch_touchdown_max_rad=0.1, land_at_rest=True,
                      min_trunk_height_m=0.1)
    prob = build_problem(base_params, opt)
    assert "trunk_height" in prob.block_names()
    lbx, ubx = prob.layout.bounds()
    d = prob.layout.unpack(ubx)
    lp = prob.model.lumped
    assert d["tau[2]"][0].max() == pytest.approx(0.8 * lp.tau_max_hip)
    assert d["q[4]"][2].max() == pytest.approx(0.1)
    assert np.all(d["qd[4]"][:, -1] == 0.0) and np.all(prob.layout.unpack(lbx)["qd[4]"][:, -1] == 0.0)
