import math

import numpy as np
import pytest

from jumpnav.errors import ParameterError
from jumpnav.jump.options import JumpOptions, options_from_dict
from jumpnav.jump.window import Window


def test_rectangles_of_a_window():
    w = Window(0.13, 0.60, depth_m=0.05, distance_m=0.45)
    lower, upper = w.rectangles()
    assert (lower.xmin, lower.xmax, lower.zmin, lower.zmax) == (0.45, 0.5, 0.0, 0.13)
    assert upper.zmin == 0.60 and upper.zmax > 0.60
    A, b = lower.halfspaces()
    inside = np.array([0.47, 0.05])
    outside = np.array([0.47, 0.2])
    assert np.all(A @ inside <= b) and not np.all(A @ outside <= b)
    np.testing.assert_array_equal(w.obstacles_array(), [[0.45, 0.5, 0.0, 0.13], [0.45, 0.5, 0.60, upper.zmax]])
    assert Window(0.0, math.inf).obstacles_array().shape == (0, 4)  # no bar, no row


def test_missing_bars_become_far_slots():
    w = Window(0.0, math.inf)
    assert w.rectangles() == []
    lo, up = w.slots()
    assert lo.xmax < -10 and up.xmax < -10


@pytest.mark.parametrize("kw, word", [
    (dict(sill_m=-0.1, head_m=0.6), "sill"),
    (dict(sill_m=float("nan"), head_m=0.6), "sill"),
    (dict(sill_m=0.13, head_m=0.13), "above the sill"),
    (dict(sill_m=0.3, head_m=0.2), "above the sill"),
    (dict(sill_m=0.13, head_m=float("nan")), "head"),
    (dict(sill_m=0.13, head_m=0.6, depth_m=0.0), "depth"),
    (dict(sill_m=0.13, head_m=0.6, depth_m=float("inf")), "depth"),
    (dict(sill_m=0.13, head_m=0.6, distance_m=-1.0), "distance"),
])
def test_bad_windows_are_rejected(kw, word):
    with pytest.raises(ParameterError, match=word):
        Window(**kw)


def test_unknown_option_lists_the_valid_ones():
    with pytest.raises(ParameterError, match="unknown jump option.*valid:.*clearance_m"):
        options_from_dict({"clearence": 0.02})
    with pytest.raises(ParameterError, match="unknown cost weight"):
        options_from_dict({"weights": {"torq": 1.0}})
    assert options_from_dict({"clearance_m": 0.03}).clearance_m == 0.03


@pytest.mark.parametrize("kw", [dict(intervals=(8, 8, 8)), dict(mu_landing=-0.1), dict(clearance_m=float("nan")),
                                dict(obca_norm="l1"), dict(touchdown="bounce"), dict(grf_z_min_n=500.0)])
def test_bad_options_are_rejected(kw):
    with pytest.raises(ParameterError):
        JumpOptions(**kw)
