"""A known world scanned with the simulated sensors (default noise) against its world file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from jumpnav.mapping.evaluate import centre_under, compare_to_world
from jumpnav.mapping.scan import scan_world
from jumpnav.perception import DepthCameraParams, TrackingCameraParams
from jumpnav.robot.params import load_params
from jumpnav.world import load_world

WORLDS = Path(__file__).resolve().parents[2] / "worlds"


@pytest.fixture(scope="module")
def window_ahead():
    w = load_world(WORLDS / "window-ahead.yaml")
    return w, scan_world(w, load_params(), seed=0)


def test_box_cells_are_marked_with_their_height(window_ahead):
    w, res = window_ahead
    maps = res.mapper.maps()
    score = compare_to_world(maps, w)
    (box,) = score["boxes"]
    assert box["free"] == 0  # no cell under the box is free
    assert box["occupied"] >= box["cells"] - 1  # (0.20 m > the 0.15 m jumpable height)
    assert box["max_height_error_m"] <= 0.05
    assert box["open_crossings"] == 0  # no free lane through it


def test_window_sill_posts_and_upper_bar_are_recovered(window_ahead):
    w, res = window_ahead
    win = w.windows[0]
    maps = res.mapper.maps()
    s = compare_to_world(maps, w)["windows"][0]
    assert s["sill_cells"] >= 10 and s["sill_free"] == s["sill_cells"]  # jumpable: free in the 2D map
    assert s["sill_max_error_m"] <= 0.05
    assert s["opening_sill_max_error_m"] <= 0.05 and s["opening_head_max_error_m"] <= 0.05
    assert s["post_occupied"] == s["post_cells"] >= 4
    h, c = maps.opening_near(*win.center_m)
    assert abs(h - win.sill_m) <= 0.05 and abs(c - win.head_m) <= 0.05


def test_no_phantom_obstacles_on_empty_floor(window_ahead):
    w, res = window_ahead
    s = compare_to_world(res.mapper.maps(), w)
    assert s["phantom_obstacle_cells"] == 0 and s["phantom_occupied_cells"] == 0
    assert s["known_cells"] > 0.6 * s["cells"]


def test_unknown_is_kept_apart_from_free(window_ahead):
    w, res = window_ahead
    maps = res.mapper.maps()
    # behind the start (the camera looks forward) nothing was observed
    r, c = maps.grid.cell_of(0.05, 1.0)
    assert maps.occupancy[r, c] == -1 and np.isnan(maps.cell_height[r, c])
    assert np.isnan(maps.height_at(0.05, 1.0))


def test_mapping_uses_the_tracking_estimate_not_the_truth():
    """With a large drift the map moves with the estimate: the box lands where the tracking
    camera believes it is, which differs from the truth."""
    w = load_world(WORLDS / "window-ahead.yaml")
    drifty = TrackingCameraParams(drift_xy_per_sqrt_m=0.15, drift_yaw_per_sqrt_m=0.0, drift_z_per_sqrt_m=0.0)
    perfect = scan_world(w, load_params(), tracking=TrackingCameraParams.perfect(),
                         camera=DepthCameraParams(noise_coeff_per_m=0.0), seed=4)
    bad = scan_world(w, load_params(), tracking=drifty, camera=DepthCameraParams(noise_coeff_per_m=0.0), seed=4)
    est = np.array(bad.estimated_path)
    true = np.array(bad.true_path)
    assert np.abs(est[:, :2] - true[:, :2]).max() > 0.1
    box = w.boxes[0].solids()[0]
    under = centre_under(perfect.mapper.grid, box)
    # the footprint is mapped (a cell on the box's far side may stay hidden from the camera's path)
    assert perfect.mapper.maps().occupied()[under].mean() >= 0.8
    assert not np.array_equal(perfect.mapper.maps().occupancy, bad.mapper.maps().occupancy)
