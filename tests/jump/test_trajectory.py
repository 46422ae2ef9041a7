import math
from dataclasses import fields

import numpy as np
import pytest

from jumpnav.errors import ParameterError
from jumpnav.jump.trajectory import (DAT_COLUMNS, Trajectory, load_npz, read_csv, read_dat, save_npz, write_csv,
                                     write_dat)


def test_npz_round_trip(paper_jump, tmp_path):
    p = save_npz(paper_jump.trajectory, tmp_path / "trajectory.npz")
    back = load_npz(p)
    for k, v in paper_jump.trajectory.arrays().items():
        np.testing.assert_array_equal(getattr(back, k), v)
    with np.load(p) as f:
        assert f["q"].shape[1] == 7 and f["tau"].shape[1] == 4 and f["points"].shape[1:] == (6, 2)
        assert set(np.unique(f["phase"])) == {1, 2, 3, 4}


def test_dat_round_trip_equals_npz_at_1ms(paper_jump, tmp_path):
    traj = paper_jump.trajectory
    p = write_dat(traj, tmp_path / "jump.dat")
    raw = read_dat(p)
    assert raw.dtype == np.dtype("<f4") and raw.shape[1] == 22
    assert p.stat().st_size == raw.size * 4
    n = int(math.floor(traj.duration_s / 0.001 + 1e-9)) + 1
    assert raw.shape[0] == n
    t = 0.001 * np.arange(n)
    k = 123  # an arbitrary sample, interpolated by hand from the npz arrays
    for col, (arr, j) in enumerate([(traj.q, j) for j in range(7)] + [(traj.qd, j) for j in range(7)]
                                   + [(traj.tau, j) for j in range(4)]):
        assert raw[k, col] == pytest.approx(np.interp(t[k], traj.t, arr[:, j]), rel=1e-5, abs=1e-5)
    csv = read_csv(write_csv(traj, tmp_path / "jump.csv"))
    assert list(csv)[2:] == list(DAT_COLUMNS)
    np.testing.assert_allclose(csv["q_z"], raw[:, 1], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(csv["t"], t, atol=1e-4)


def test_feet_on_the_floor_at_start_in_mit_convention(paper_jump, paper_params, tmp_path):
    """Foot height from the first .dat sample with Cheetah-Software's leg formula (hip frame):
    foot x = l_hip sin q_hip + l_knee sin(q_hip + q_knee), foot z = -(l_hip cos q_hip +
    l_knee cos(q_hip + q_knee)), rotated by the pitch, with l_knee to the foot ball's centre
    (one ball radius above the floor)."""
    row = read_dat(write_dat(paper_jump.trajectory, tmp_path / "jump.dat"))[0].astype(float)
    x, z, pitch = row[0:3]
    l1, l2 = paper_params.leg.hip.length_m, paper_params.leg.foot_centre_m
    hip_x = paper_params.leg.abad_location_m[0]
    for sign, (qh, qk) in ((1.0, row[3:5]), (-1.0, row[5:7])):
        fx = l1 * math.sin(qh) + l2 * math.sin(qh + qk) + sign * hip_x
        fz = -(l1 * math.cos(qh) + l2 * math.cos(qh + qk))
        world_z = z - math.sin(pitch) * fx + math.cos(pitch) * fz
        assert world_z - paper_params.leg.foot_radius_m == pytest.approx(0.0, abs=1e-5)
    assert np.all(row[7:14] == 0.0)  # at rest
    assert row[3] == pytest.approx(paper_params.stance.hip_rad) and row[4] == pytest.approx(paper_params.stance.knee_rad)


def test_trajectory_validates_shapes():
    n = 3
    good = dict(t=np.arange(n) * 0.1, q=np.zeros((n, 7)), qd=np.zeros((n, 7)), tau=np.zeros((n, 4)),
                grf=np.zeros((n, 4)), phase=np.ones(n), points=np.zeros((n, 6, 2)), obstacles=np.zeros((0, 4)))
    Trajectory(**good)
    with pytest.raises(ParameterError, match="q must have shape"):
        Trajectory(**{**good, "q": np.zeros((n, 6))})
    with pytest.raises(ParameterError, match="strictly increasing"):
        Trajectory(**{**good, "t": np.zeros(n)})
    with pytest.raises(ParameterError, match="non-finite"):
        Trajectory(**{**good, "tau": np.full((n, 4), np.nan)})


def test_dat_of_wrong_size_is_rejected(tmp_path):
    p = tmp_path / "bad.dat"
    np.zeros(23, dtype="<f4").tofile(p)
    with pytest.raises(ParameterError, match="22"):
        read_dat(p)


def _ramp_trajectory(t0_s=0.0, n=9, step_s=0.1):
    """A hand-made trajectory whose arrays are linear in time (so interpolation is exact),
    phases 1, 1, 2, 2, 3, 3, 4, 4, 4 (with n = 9), starting at ``t0_s``."""
    t = t0_s + step_s * np.arange(n)
    s = np.arange(n, dtype=float)
    col = lambda m, a: np.outer(s, a * (1.0 + np.arange(m)))
    return Trajectory(t=t, q=col(7, 0.01), qd=col(7, 0.1), tau=col(4, 1.0), grf=col(4, 10.0),
                      phase=np.minimum(4, 1 + np.arange(n) // 2), points=col(12, 0.001).reshape(n, 6, 2),
                      obstacles=np.array([[0.5, 0.55, 0.0, 0.1]]), source="ramp.npz")


@pytest.mark.parametrize("t0_s", [0.0, 2.5])
def test_resample_is_a_uniform_trajectory_from_zero(t0_s):
    traj = _ramp_trajectory(t0_s)
    r = traj.resample(0.01)
    assert isinstance(r, Trajectory) and r.source == "ramp.npz"
    assert r.t[0] == 0.0 and len(r.t) == 81 and r.t[-1] == pytest.approx(0.8)
    assert r.dt_s == pytest.approx(0.01)
    t_rel = traj.t - traj.t[0]
    for k in ("q", "qd", "tau", "grf"):  # linear arrays stay linear, forces included (no zeroing)
        a = getattr(traj, k)
        np.testing.assert_allclose(getattr(r, k), np.interp(r.t, t_rel, a[:, 1])[:, None] / a[1, 1] * a[1], atol=1e-9)
    np.testing.assert_allclose(r.points[40], 0.5 * (traj.points[3] + traj.points[5]), atol=1e-12)
    np.testing.assert_array_equal(r.obstacles, traj.obstacles)
    # a grid point takes the phase of the node interval it lies in
    np.testing.assert_array_equal(r.phase[[0, 19, 21, 39, 41, 59, 61, 80]], [1, 1, 2, 2, 3, 3, 4, 4])
    # a phase starts on the grid at the first grid point at or after its node (within one step)
    assert 0.0 <= r.phase_start_s(4) - traj.phase_start_s(4) <= 0.01 + 1e-12


def test_phase_timing():
    traj = _ramp_trajectory(t0_s=1.0)
    assert [traj.phase_start_s(p) for p in (1, 2, 3, 4)] == pytest.approx([0.0, 0.2, 0.4, 0.6])
    assert traj.phase_durations_s() == pytest.approx({"all_feet": 0.2, "rear_feet": 0.2, "flight": 0.2,
                                                      "landing": 0.2})
    assert sum(traj.phase_durations_s().values()) == pytest.approx(traj.duration_s)
    no_flight = Trajectory(**{**traj.arrays(), "phase": np.array([1, 1, 2, 2, 2, 2, 4, 4, 4])}, source="x.npz")
    with pytest.raises(ParameterError, match="x.npz: trajectory has no phase 3 .flight."):
        no_flight.phase_start_s(3)


def test_dt_s_needs_a_uniform_grid_and_resample_a_positive_step():
    traj = _ramp_trajectory()
    uneven = Trajectory(**{**traj.arrays(), "t": traj.t ** 1.5})
    with pytest.raises(ParameterError, match="not evenly spaced"):
        uneven.dt_s
    for bad in (0.0, -0.001, float("nan")):
        with pytest.raises(ParameterError, match="positive time"):
            traj.resample(bad)


def test_sample_zeroes_the_force_of_a_foot_out_of_contact():
    """What the exported files get (unlike resample): no force on a foot in the air."""
    traj = _ramp_trajectory()
    s = traj.sample(np.array([0.05, 0.25, 0.45, 0.65]))  # phases 1, 2, 3, 4
    assert np.all(s["grf"][0] != 0) and np.all(s["grf"][3] != 0)
    assert np.all(s["grf"][1, :2] == 0) and np.all(s["grf"][1, 2:] != 0)  # rear feet only
    assert np.all(s["grf"][2] == 0)


def test_source_is_not_part_of_equality():
    traj = _ramp_trajectory()
    other = Trajectory(**traj.arrays(), source="elsewhere")
    assert [f.name for f in fields(Trajectory) if not f.compare] == ["source"]
    assert Trajectory(**traj.arrays()).source == "" and other.source == "elsewhere"
