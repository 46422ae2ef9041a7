"""Parameter file: published figures, limits, and errors on bad files."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from jumpnav.errors import ParameterError
from jumpnav.robot.params import (
    default_params_path,
    inertia_matrix,
    load_params,
    physical_inertia,
)


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_total_mass_matches_cheetah_software(params):
    # 8.912 kg: 8.252 kg of links and body + 12 rotors of 0.055 kg.
    assert params.total_mass_kg == pytest.approx(8.912, rel=0.01)
    assert params.body.mass_kg + 4 * params.leg_mass_kg == pytest.approx(8.252, abs=1e-9)


def test_torque_limits(params):
    assert params.torque_max("abad") == pytest.approx(18.0)
    assert params.torque_max("hip") == pytest.approx(18.0)
    assert params.torque_max("knee") == pytest.approx(27.99)


@pytest.mark.parametrize("joint,full,zero", [("hip", 28.5, 40.0), ("knee", 18.3, 25.7)])
def test_torque_speed_curve(params, joint, full, zero):
    assert params.speed_at_full_torque(joint) == pytest.approx(full, abs=0.1)
    assert params.speed_at_zero_torque(joint) == pytest.approx(zero, abs=0.1)
    tau = params.torque_max(joint)
    w_full, w_zero = params.speed_at_full_torque(joint), params.speed_at_zero_torque(joint)
    lo, hi = params.torque_limits_at_speed(joint, np.array([0.0, w_full - 0.5, (w_full + w_zero) / 2, w_zero, -w_zero]))
    assert hi[0] == pytest.approx(tau) and hi[1] == pytest.approx(tau)
    assert hi[2] == pytest.approx(tau / 2, rel=0.02)  # linear fall-off
    assert abs(hi[3]) < 1e-9
    # braking (torque against the motion) is limited only by the static limit
    assert hi[4] == pytest.approx(tau)
    assert abs(lo[4]) < 1e-9  # ... while motoring backwards at the zero-torque speed gives nothing
    assert lo[0] == pytest.approx(-tau) and lo[3] == pytest.approx(-tau)


def test_payload_adds_exactly_its_mass(params):
    heavy = params.with_payload(2.25)
    assert heavy.total_mass_kg - params.total_mass_kg == pytest.approx(2.25, abs=1e-12)
    assert params.payload.mass_kg == 0.0  # the original is unchanged (frozen)


def test_payload_too_heavy_to_stand(params):
    with pytest.raises(ParameterError, match="more than the robot can stand with"):
        params.with_payload(500.0)
    with pytest.raises(ParameterError, match="payload.mass_kg"):
        params.with_payload(-1.0)
    with pytest.raises(ParameterError, match="payload.mass_kg"):
        params.with_payload(float("nan"))


def test_physical_inertia_fixes_only_inconsistent_tensors(params):
    hip = physical_inertia(params.leg.hip.inertia_kgm2)
    w = np.linalg.eigvalsh(inertia_matrix(hip))
    assert w[0] + w[1] >= w[2] - 1e-15
    assert np.max(np.abs(np.array(hip) - params.leg.hip.inertia_kgm2)) < 2e-4
    abad = params.leg.abad.inertia_kgm2
    assert physical_inertia(abad) == pytest.approx(abad)


# ---- bad files ------------------------------------------------------------------

def _write_variant(tmp_path: Path, pattern: str, repl: str) -> Path:
    text = default_params_path().read_text()
    new, n = re.subn(pattern, repl, text, count=1, flags=re.MULTILINE)
    assert n == 1, f"pattern {pattern!r} not found in the parameter file"
    out = tmp_path / "robot.toml"
    out.write_text(new)
    return out


@pytest.mark.parametrize(
    "pattern,repl,expect",
    [
        (r"^mass_kg = 3\.3$", "", r"\[body\] missing key\(s\): mass_kg"),
        (r"^mass_kg = 3\.3$", "mass_kg = 3.3\nmass_g = 3300", r"\[body\] unknown key\(s\): mass_g"),
        (r"^mass_kg = 3\.3$", "mass_kg = -3.3", r"body\.mass_kg must be positive"),
        (r"^mass_kg = 3\.3$", "mass_kg = nan", r"body\.mass_kg must be finite"),
        (r"^mass_kg = 0\.634$", "mass_kg = inf", r"leg\.hip\.mass_kg must be finite"),
        (r"^length_m = 0\.209$", "length_m = 0.0", r"leg\.hip\.length_m must be positive"),
        (r"^length_m = 0\.195 ", "length_m = 0 ", r"leg\.knee\.length_m must be positive"),
        (r"^gear_ratio_knee = 9\.33$", 'gear_ratio_knee = "nine"', r"rotor\.gear_ratio_knee must be a number"),
        (r"^\[stance\]\nhip_rad = -0\.8$", "[stance]\nhip_rad = -3.0", r"stance\.hip_rad must lie in"),
    ],
)
def test_bad_file_names_field_and_file(tmp_path, pattern, repl, expect):
    path = _write_variant(tmp_path, pattern, repl)
    with pytest.raises(ParameterError, match=expect) as e:
        load_params(path)
    assert str(path) in str(e.value)


def test_missing_table_and_file(tmp_path):
    path = _write_variant(tmp_path, r"^\[rotor\]$", "[rotors]")
    with pytest.raises(ParameterError, match=str(path)):
        load_params(path)
    with pytest.raises(ParameterError, match="not found"):
        load_params(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[body\nmass_kg = ")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_params(bad)


def test_standing_height_from_convention(params):
    # foot z = -(l1 cos q1 + l2 cos(q1 + q2)) with q = (-0.8, 1.6): both links at 0.8 rad
    expected = (0.209 + 0.18) * math.cos(0.8) + params.leg.foot_radius_m  # ball centre 0.18 m below the knee
    assert params.standing_height_m() == pytest.approx(expected, abs=1e-12)
