"""Loading and validating a jump trajectory: bad files are refused before anything moves."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from jump_fixtures import standing_arrays, write_npz  # noqa: E402

from jumpnav.cli.main import main  # noqa: E402
from jumpnav.control.jump_reference import load_reference, validate_arrays  # noqa: E402
from jumpnav.errors import ParameterError  # noqa: E402
from jumpnav.robot.params import load_params  # noqa: E402


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def good(params):
    return standing_arrays(params)


def test_good_trajectory_loads(tmp_path, params, good):
    ref = load_reference(write_npz(tmp_path / "t", good), params)
    assert ref.q.shape == (81, 7)
    assert ref.phase[0] == 1 and ref.phase[-1] == 4
    durations = ref.phase_durations_s()
    assert sum(durations.values()) == pytest.approx(ref.duration_s)


def test_resample_is_linear_interpolation(params, good):
    a = dict(good)
    a["q"] = a["q"].copy()
    a["q"][:, 3] += np.linspace(0, 0.4, len(a["t"]))  # front hip ramps 0.4 rad
    ref = validate_arrays(a, params)
    r = ref.resample(0.001)
    assert r.dt_s == 0.001 and r.t[0] == 0.0 and r.t[-1] == pytest.approx(0.8)
    # a ramp stays a ramp at every 1 ms sample
    expect = a["q"][0, 3] + 0.4 * r.t / 0.8
    assert np.max(np.abs(r.q[:, 3] - expect)) < 1e-12
    assert set(np.unique(r.phase)) == {1, 2, 3, 4}


@pytest.mark.parametrize(
    "mutate, words",
    [
        (lambda a: a.pop("tau"), "missing array(s) tau"),
        (lambda a: a.__setitem__("q", a["q"][:, :6]), "array 'q' has shape (81, 6), expected (N, 7)"),
        (lambda a: a.__setitem__("qd", a["qd"][:-1]), "expected (N, 7) with N = 81"),
        (lambda a: a.__setitem__("points", a["points"][:, :5]), "array 'points'"),
        (lambda a: a["qd"].__setitem__((10, 4), np.nan), "array 'qd' holds NaN"),
        (lambda a: a["t"].__setitem__(20, a["t"][19]), "time must increase strictly"),
        (lambda a: a["tau"].__setitem__((30, 1), -70.0), "torque front_knee = -70.00 N m at sample 30"),
        (lambda a: a["phase"].__setitem__(50, 1.0), "phases must run 1, 2, 3, 4 in order"),
        (lambda a: a.__setitem__("obstacles", np.array([[0.5, 0.4, 0.0, 0.1]])), "xmin < xmax"),
    ],
)
def test_bad_trajectory_refused(params, good, mutate, words):
    a = {k: v.copy() for k, v in good.items()}
    mutate(a)
    with pytest.raises(ParameterError) as e:
        validate_arrays(a, params, source="x.npz")
    assert words in str(e.value)


def test_torque_speed_curve_is_checked(params, good):
    """A hip torque allowed at rest but not at 35 rad/s (torque-speed curve) is refused."""
    a = {k: v.copy() for k, v in good.items()}
    a["tau"][40, 0] = 30.0  # lumped hip limit at rest is 36 N m
    validate_arrays(a, params)
    a["qd"][40, 3] = 35.0
    with pytest.raises(ParameterError, match="torque-speed"):
        validate_arrays(a, params)


def test_cli_refuses_bad_file_exit_2_and_writes_nothing(tmp_path, params, good, capsys):
    a = {k: v.copy() for k, v in good.items()}
    a["q"][5, 2] = np.inf
    d = write_npz(tmp_path / "bad", a)
    before = sorted(p.name for p in d.iterdir())
    assert main(["jump", "simulate", str(d)]) == 2
    assert "holds NaN or infinite" in capsys.readouterr().err
    assert sorted(p.name for p in d.iterdir()) == before
    assert main(["jump", "robustness", str(d), "--trials", "2"]) == 2
    assert sorted(p.name for p in d.iterdir()) == before


def test_cli_missing_directory_and_not_npz(tmp_path, capsys):
    assert main(["jump", "simulate", str(tmp_path / "nope")]) == 2
    d = tmp_path / "junk"
    d.mkdir()
    (d / "trajectory.npz").write_text("not a zip")
    assert main(["jump", "simulate", str(d)]) == 2
    assert "not a readable .npz" in capsys.readouterr().err
