"""Measuring the next low obstacle on the path from the map (and the sensed points)."""

import math

import numpy as np
import pytest

from jumpnav.behavior.nav_maps import LOW, TALL, NavMaps, classify, truth_maps, window_cells
from jumpnav.behavior.obstacles import obstacle_ahead, refine_with_points
from jumpnav.world import world_from_dict


def window_world(yaw=0.0, x=2.05):
    return world_from_dict({"bounds": [0, 0, 4, 3], "start": [0.5, 1.5, 0.0], "goal": [3.5, 1.5], "obstacles": [
        {"window": {"center": [x, 1.5], "yaw": yaw, "width": 0.7, "sill": 0.13, "head": 0.6, "depth": 0.05}}]})


@pytest.mark.parametrize("yaw", [0.0, math.radians(20)])
def test_window_measured_from_the_map(yaw):
    m = truth_maps(window_world(yaw))
    cls = classify(m)
    assert (cls == LOW).any() and (cls == TALL).any()       # sill low, posts tall
    assert window_cells(m, cls).sum() == (cls == LOW).sum()  # every sill cell has the bar above it
    path = np.array([[0.5, 1.5], [3.5, 1.5]])
    ob, cells = obstacle_ahead(path, cls, m, 3.0)
    assert ob is not None
    assert ob.sill_m == pytest.approx(0.13) and ob.clearance_m == pytest.approx(0.60)
    assert abs(math.atan2(ob.normal[1], ob.normal[0]) - yaw) < math.radians(8)
    assert np.linalg.norm(ob.center_xy - [2.05, 1.5]) < 0.1
    assert 0.05 <= ob.depth_m <= 0.3
    assert ob.distance_m == pytest.approx(1.5, abs=0.15)


def test_nothing_ahead_and_out_of_range():
    m = truth_maps(window_world())
    cls = classify(m)
    assert obstacle_ahead(np.array([[0.5, 0.5], [3.5, 0.5]]), cls, m, 3.0) == (None, None)
    assert obstacle_ahead(np.array([[0.5, 1.5], [3.5, 1.5]]), cls, m, 1.0) == (None, None)


def test_points_locate_the_bar_inside_its_cells():
    m = truth_maps(window_world(x=2.0))   # the bar straddles two cell columns
    cls = classify(m)
    ob, cells = obstacle_ahead(np.array([[0.5, 1.5], [3.5, 1.5]]), cls, m, 3.0)
    assert ob.depth_m > 0.1
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(1.975, 2.025, 400), rng.uniform(1.2, 1.8, 400), rng.uniform(0.07, 0.13, 400)])
    r = refine_with_points(ob, pts)
    assert r.depth_m == pytest.approx(0.047, abs=0.005)
    assert r.center_xy[0] == pytest.approx(2.0, abs=0.005)
    assert refine_with_points(ob, pts[:5]) is ob        # too few points: unchanged


def test_box_side_seen_from_below_is_tall():
    h = np.zeros((5, 5))
    h[2, 1] = 0.3           # the low part of a box's side, nothing seen above it
    h[2, 2] = 0.8
    m = NavMaps(h, np.full((5, 5), np.inf), 0.1, (0.0, 0.0))
    cls = classify(m)
    assert cls[2, 1] == TALL and cls[2, 2] == TALL
    h2 = h.copy()
    h2[2, 2] = 0.0          # alone, it is a low obstacle
    assert classify(NavMaps(h2, np.full((5, 5), np.inf), 0.1, (0.0, 0.0)))[2, 1] == LOW


def scanned_window_ahead(noisy: bool):
    """The window-ahead world scanned along its start-goal line by the simulated cameras (default
    noise and drift, or none), as the navigation sees it: its maps and its buffer of low points."""
    from pathlib import Path

    from jumpnav.behavior.nav_maps import PointBuffer, from_terrain
    from jumpnav.mapping.scan import scan_world
    from jumpnav.mapping.terrain import TerrainParams
    from jumpnav.perception import DepthCameraParams, TrackingCameraParams
    from jumpnav.robot.params import load_params
    from jumpnav.world import load_world

    world = load_world(Path(__file__).resolve().parents[2] / "worlds" / "window-ahead.yaml")
    kw = {} if noisy else dict(camera=DepthCameraParams(noise_coeff_per_m=0.0), tracking=TrackingCameraParams.perfect())
    res = scan_world(world, load_params(), seed=0, keep_frames=True,
                     terrain_params=TerrainParams(jumpable_height_m=0.40), **kw)
    low, high = PointBuffer(z_range_m=(0.02, 0.45)), PointBuffer(z_range_m=(0.32, 1.3))
    for _stamp, pts_cam, wfb, _vel in res.frames:
        T = wfb @ res.body_from_camera
        pts = np.asarray(pts_cam, float).reshape(-1, 3) @ T[:3, :3].T + T[:3, 3]
        low.add(pts, sensor_xyz=T[:3, 3])
        high.add(pts, sensor_xyz=T[:3, 3])
    return world, from_terrain(res.mapper.maps()), low, high


@pytest.mark.parametrize("noisy", [True, False])
def test_sensed_sill_is_the_bar_top_not_the_highest_noisy_return(noisy):
    # the map's height is the highest return of a cell rounded up to 1 cm (0.14 m here, 0.15-0.16 m
    # in the paper room's closed loop): the sill must come from the bar's points, within 5 mm
    world, m, low, high = scanned_window_ahead(noisy)
    win = world.windows[0]
    cls = classify(m)
    path = np.array([world.start[:2], world.goal_m])
    ob, cells = obstacle_ahead(path, cls, m, 3.0, points=low, overhead_points=high)
    assert ob is not None
    map_sill = float(np.nanmax(m.height[cells[:, 0], cells[:, 1]]))
    assert map_sill >= win.sill_m + 0.005           # the upper bound the map gives ...
    assert abs(ob.sill_m - win.sill_m) <= 0.005     # ... and the measured bar top
    # the clearance comes from the map, rounded down to 1 cm: never above the head bar, at most 1 cm below
    assert win.head_m - 0.01 - 1e-9 <= ob.clearance_m <= win.head_m
