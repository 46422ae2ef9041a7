"""Gait scheduler and fall criteria."""

import numpy as np
import pytest

from jumpnav.control.fall import FallCriteria, fall_reason
from jumpnav.control.gait import Gait, standing, trot
from jumpnav.errors import ParameterError


def test_trot_moves_diagonal_pairs_half_a_cycle_apart():
    g = trot(10)
    for step in range(-3, 23):
        c = g.contact(step)
        assert c[0] == c[3] and c[1] == c[2] and c[0] != c[1]  # FL+RR, FR+RL, alternating
    table = g.table(0, 10)
    assert table.sum(axis=0).tolist() == [5, 5, 5, 5]
    assert np.all(g.table(7, 10) == np.roll(table, -7, axis=0))
    sw = g.swing_phase(5, 0.5)
    assert sw[0] == pytest.approx(0.1) and sw[1] == -1.0


def test_standing_has_every_foot_down():
    assert standing(10).table(3, 10).all()


def test_bad_gaits_are_refused():
    with pytest.raises(ParameterError, match="even"):
        trot(9)
    with pytest.raises(ParameterError, match="outside"):
        Gait("bad", 4, (0, 0, 0, 5), (2, 2, 2, 2))


def _tilt(deg):
    a = np.radians(deg)
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def test_fall_criteria():
    assert fall_reason(0.29, np.eye(3)) is None
    assert fall_reason(0.29, _tilt(59)) is None
    assert "tilted" in fall_reason(0.29, _tilt(61))
    assert "trunk at" in fall_reason(0.05, np.eye(3))
    with pytest.raises(ParameterError):
        FallCriteria(max_tilt_deg=200)
