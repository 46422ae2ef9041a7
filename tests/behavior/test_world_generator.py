"""Generated benchmark worlds: seeded, valid, and window-only worlds closed except for the window."""

import numpy as np

from jumpnav.behavior.nav_maps import TALL, classify, truth_maps
from jumpnav.behavior.world_generator import generate_world, is_window_only
from jumpnav.planning.global_planner import GlobalPlanner


def test_seeded_and_valid():
    a, b = generate_world(3), generate_world(3)
    assert a == b
    assert generate_world(4) != a
    assert len(a.windows) == 1


def test_window_only_worlds_have_no_walking_path_but_open_ones_do():
    gp = GlobalPlanner()
    for seed in range(6):
        for window_only in (True, False):
            w = generate_world(seed, window_only=window_only)
            assert is_window_only(w) == window_only
            m = truth_maps(w)
            cls = classify(m)
            occ = np.pad(cls != 0, 1, constant_values=True)  # walking only: low obstacles blocked too
            origin = (w.bounds_m[0] - 0.1, w.bounds_m[1] - 0.1)
            walk = gp.plan(occ, None, origin, w.start[:2], w.goal_m)
            assert walk.found != window_only, (seed, window_only)
            jump = gp.plan(np.pad(cls == TALL, 1, constant_values=True), np.pad(cls == 1, 1), origin,
                           w.start[:2], w.goal_m)
            assert jump.found, (seed, window_only)
