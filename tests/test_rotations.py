"""jumpnav.rotations against scipy's Rotation (an implementation jumpnav did not write)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from jumpnav.rotations import (pitch_from_quat, roll_pitch_from_quats, rotation_rpy, rpy_from_rotation, wrap_angle,
                               yaw_from_quat)


@pytest.fixture(scope="module")
def angles():
    rng = np.random.default_rng(3)
    return np.column_stack([rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)])


def test_rotation_matrices_match_scipy_zyx(angles):
    for roll, pitch, yaw in angles:
        want = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
        np.testing.assert_allclose(rotation_rpy(roll, pitch, yaw), want, atol=1e-12)
        np.testing.assert_allclose(rpy_from_rotation(want), [roll, pitch, yaw], atol=1e-9)


def test_quaternion_angles_match_scipy(angles):
    quats = []
    for roll, pitch, yaw in angles:
        x, y, z, w = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat()
        quats.append((w, x, y, z))
        assert yaw_from_quat((w, x, y, z)) == pytest.approx(yaw, abs=1e-9)
        assert pitch_from_quat((w, x, y, z)) == pytest.approx(pitch, abs=1e-9)
    roll, pitch = roll_pitch_from_quats(np.array(quats))
    np.testing.assert_allclose(roll, angles[:, 0], atol=1e-9)
    np.testing.assert_allclose(pitch, angles[:, 1], atol=1e-9)


def test_wrap_angle_scalar_and_array():
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    # a float for a float (the value 7 - 2 pi), an array for an array
    w = wrap_angle(7.0)
    assert type(w) is float and w == pytest.approx(7.0 - 2 * math.pi, abs=1e-15)
    assert type(wrap_angle(np.array([7.0]))) is np.ndarray
    np.testing.assert_allclose(wrap_angle(np.array([0.0, 2 * math.pi + 0.1, -math.pi - 0.1])),
                               [0.0, 0.1, math.pi - 0.1], atol=1e-12)
