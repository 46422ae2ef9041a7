"""Swing trajectories: end points, continuity, velocity = d(position)/dt, vectorized = scalar."""

import numpy as np

from jumpnav.control.swing import SwingSettings, raibert_foothold, raibert_footholds, swing_point, swing_points


def test_swing_trajectory_ends_and_apex():
    p0, pf = np.array([0.0, 0.1, 0.015]), np.array([0.12, 0.1, 0.015])
    a, _ = swing_point(p0, pf, 0.07, 0.0, 0.15)
    b, vb = swing_point(p0, pf, 0.07, 1.0, 0.15)
    m, _ = swing_point(p0, pf, 0.07, 0.5, 0.15)
    np.testing.assert_allclose(a, p0)
    np.testing.assert_allclose(b, pf)
    np.testing.assert_allclose(vb, 0.0, atol=1e-12)
    assert abs(m[2] - (0.015 + 0.07)) < 1e-12


def test_swing_velocity_is_derivative_and_vectorized_agrees():
    rng = np.random.default_rng(1)
    p0 = rng.normal(0, 0.1, (4, 3))
    pf = rng.normal(0, 0.1, (4, 3))
    T, h = 0.15, 1e-6
    for s in (0.1, 0.3, 0.49, 0.7, 0.84, 0.95):
        P, V = swing_points(p0, pf, 0.06, np.full(4, s), T, 0.85, 0.01)
        Pp, _ = swing_points(p0, pf, 0.06, np.full(4, s + h), T, 0.85, 0.01)
        Pm, _ = swing_points(p0, pf, 0.06, np.full(4, s - h), T, 0.85, 0.01)
        np.testing.assert_allclose(V, (Pp - Pm) / (2 * h) / T, atol=1e-5)
        for i in range(4):
            p, v = swing_point(p0[i], pf[i], 0.06, s, T, 0.85, 0.01)
            np.testing.assert_allclose(P[i], p, atol=1e-12)
            np.testing.assert_allclose(V[i], v, atol=1e-12)


def test_raibert_foothold_leads_the_hip_and_is_clamped():
    st = SwingSettings()
    hips = np.array([[0.2, 0.1, 0.3], [-0.2, -0.1, 0.3]])
    v = np.array([0.5, 0.0, 0.0])
    f = raibert_footholds(hips, v, v, 0.0, 0.15, 0.29, 0.015, st)
    np.testing.assert_allclose(f[:, 0] - hips[:, 0], 0.5 * 0.15 / 2)
    np.testing.assert_allclose(f[0], raibert_foothold(hips[0], v, v, 0.0, 0.15, 0.29, 0.015, st))
    fast = raibert_footholds(hips, np.array([9.0, 0, 0]), np.zeros(3), 0.0, 0.15, 0.29, 0.015, st)
    assert np.all(np.abs(fast[:, 0] - hips[:, 0]) <= st.max_offset_m + 1e-12)


def test_xy_fraction_grows_with_speed_and_bad_settings_are_refused():
    import pytest

    from jumpnav.errors import ParameterError
    st = SwingSettings()
    assert st.xy_fraction_at(0.0) == st.xy_fraction
    assert st.xy_fraction_at(5.0) == st.xy_fraction_fast
    mid = st.xy_fraction_at(0.5 * (st.slow_speed_m_s + st.fast_speed_m_s))
    assert mid == pytest.approx(0.5 * (st.xy_fraction + st.xy_fraction_fast))
    with pytest.raises(ParameterError, match="xy_fraction_fast"):
        SwingSettings(xy_fraction_fast=1.2)
    with pytest.raises(ParameterError, match="slow_speed"):
        SwingSettings(slow_speed_m_s=3.0)
