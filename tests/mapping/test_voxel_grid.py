"""The voxel grid against a slow reference; bad data leaves it unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jumpnav.errors import ParameterError
from jumpnav.mapping.voxel_grid import VoxelGrid, VoxelGridParams

BOUNDS = (-1.0, 0.5, 2.0, 2.5)


def reference(points, params=VoxelGridParams(), bounds=BOUNDS):
    """Per-point loop: the obvious implementation."""
    res = params.resolution_m
    cols = math.ceil((bounds[2] - bounds[0]) / res - 1e-9)
    rows = math.ceil((bounds[3] - bounds[1]) / res - 1e-9)
    nz = math.ceil(params.z_top_m / res - 1e-9)
    hits, zmin, zmax, floor = {}, {}, {}, {}
    for x, y, z in points:
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            continue
        if not (bounds[0] <= x <= bounds[0] + cols * res and bounds[1] <= y <= bounds[1] + rows * res):
            continue
        c = min(int(math.floor((x - bounds[0]) / res)), cols - 1)
        r = min(int(math.floor((y - bounds[1]) / res)), rows - 1)
        if abs(z) <= params.floor_tol_m:
            floor[(r, c)] = floor.get((r, c), 0) + 1
        elif params.floor_tol_m < z < nz * res:
            k = (min(int(z / res), nz - 1), r, c)
            hits[k] = hits.get(k, 0) + 1
            zmin[k] = min(zmin.get(k, np.inf), z)
            zmax[k] = max(zmax.get(k, -np.inf), z)
    return hits, zmin, zmax, floor


def as_dicts(vg: VoxelGrid):
    h = vg.hits.reshape(vg.shape)
    idx = list(zip(*np.nonzero(h)))
    hits = {tuple(int(v) for v in k): int(h[k]) for k in idx}
    zmin = {tuple(int(v) for v in k): float(vg.zmin.reshape(vg.shape)[k]) for k in idx}
    zmax = {tuple(int(v) for v in k): float(vg.zmax.reshape(vg.shape)[k]) for k in idx}
    f = vg.floor_hits.reshape(vg.grid.shape)
    floor = {tuple(int(v) for v in k): int(f[k]) for k in zip(*np.nonzero(f))}
    return hits, zmin, zmax, floor


def random_cloud(rng, n):
    lo = np.array([BOUNDS[0] - 0.3, BOUNDS[1] - 0.3, -0.2])
    hi = np.array([BOUNDS[2] + 0.3, BOUNDS[3] + 0.3, 2.3])
    pts = lo + rng.random((n, 3)) * (hi - lo)
    floor = rng.random(n) < 0.3
    pts[floor, 2] = rng.normal(0.0, 0.03, floor.sum())
    return pts


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.integers(1, 400))
def test_matches_the_reference_on_random_clouds(seed, n):
    rng = np.random.default_rng(seed)
    pts = random_cloud(rng, n)
    vg = VoxelGrid.covering(BOUNDS)
    stats = vg.integrate(pts)
    ref = reference(pts)
    got = as_dicts(vg)
    assert got[0] == ref[0] and got[3] == ref[3]
    q = VoxelGridParams().z_quantum_m
    for k in ref[1]:
        # z range rounded outwards to the 1 cm histogram bins
        assert ref[1][k] - q - 1e-6 <= got[1][k] <= ref[1][k] + 1e-6
        assert ref[2][k] - 1e-6 <= got[2][k] <= ref[2][k] + q + 1e-6
    assert stats.n_floor == sum(ref[3].values()) and stats.n_obstacle == sum(ref[0].values())
    assert stats.n_floor + stats.n_obstacle + stats.n_outside + stats.n_nonfinite == n and stats.n_far == 0


def test_sensor_frame_update_equals_map_frame_update():
    rng = np.random.default_rng(3)
    pts_w = random_cloud(rng, 3000)
    yaw, pitch = 0.7, 0.3
    Rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    Ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry
    T[:3, 3] = [0.3, 1.2, 0.35]
    pts_s = (pts_w - T[:3, 3]) @ T[:3, :3]  # the same points, in the sensor frame
    a, b = VoxelGrid.covering(BOUNDS), VoxelGrid.covering(BOUNDS)
    a.integrate(pts_w)
    b.integrate(pts_s, T)
    # (the range limit uses the horizontal distance for floor returns, z ~ 0)
    d2 = np.sum((pts_w[:, :2] - T[:2, 3]) ** 2, axis=1) + T[2, 3] ** 2
    far = d2 > VoxelGridParams().floor_max_range_m ** 2
    on_edge = np.abs(pts_w * 10 - np.round(pts_w * 10)).min(axis=1) < 1e-9
    assert not on_edge.any()
    # the sensor-frame update drops far floor returns (range limit); everything else agrees
    assert np.array_equal(a.hits, b.hits)
    np.testing.assert_allclose(a.zmax[a.hits > 0], b.zmax[b.hits > 0], atol=0.0101)
    floor = np.abs(pts_w[:, 2]) <= VoxelGridParams().floor_tol_m
    c = VoxelGrid.covering(BOUNDS)
    c.integrate(pts_w[~(floor & far)])
    assert np.array_equal(c.floor_hits, b.floor_hits)


def test_incremental_updates_add_up():
    rng = np.random.default_rng(5)
    pts = random_cloud(rng, 2000)
    whole, parts = VoxelGrid.covering(BOUNDS), VoxelGrid.covering(BOUNDS)
    whole.integrate(pts)
    for chunk in np.array_split(pts, 7):
        parts.integrate(chunk)
    assert whole.state_equal(parts)


def test_bad_points_are_dropped_and_change_nothing():
    rng = np.random.default_rng(7)
    good = random_cloud(rng, 500)
    bad = good.copy()
    bad[::10, 0] = np.nan
    bad[1::10, 2] = np.inf
    bad[2::10, 1] = -np.inf
    clean = VoxelGrid.covering(BOUNDS)
    clean.integrate(bad[np.isfinite(bad).all(axis=1)])
    dirty = VoxelGrid.covering(BOUNDS)
    stats = dirty.integrate(bad)
    assert stats.n_nonfinite == 150 and "150 NaN/inf points dropped" in stats.message()
    assert dirty.state_equal(clean)


def test_empty_cloud_and_nan_pose_are_rejected_whole():
    vg = VoxelGrid.covering(BOUNDS)
    vg.integrate(np.array([[0.5, 1.0, 0.3], [0.5, 1.0, 0.35]]))
    before = vg.copy()
    s = vg.integrate(np.zeros((0, 3)))
    assert s.rejected == "empty cloud" and "map unchanged" in s.message()
    T = np.eye(4)
    T[0, 3] = np.nan
    s = vg.integrate(np.array([[0.1, 0.0, 0.0]]), T)
    assert "not finite" in s.rejected and s.n_accepted == 0
    assert vg.state_equal(before)
    with pytest.raises(ParameterError, match=r"shape \(N, 3\)"):
        vg.integrate(np.zeros((4, 2)))


def test_points_outside_the_map_are_counted_not_binned():
    vg = VoxelGrid.covering(BOUNDS)
    s = vg.integrate(np.array([[5.0, 1.0, 0.3], [0.0, -3.0, 0.3], [0.0, 1.0, 2.5], [0.0, 1.0, -0.5], [0.0, 1.0, 0.3]]))
    assert s.n_outside == 4 and s.n_obstacle == 1 and "4 points outside the map" in s.message()
    assert vg.hits.sum() == 1


def test_floor_returns_mark_columns_not_voxels():
    vg = VoxelGrid.covering(BOUNDS)
    vg.integrate(np.array([[0.05, 1.05, 0.01], [0.05, 1.05, -0.02], [0.05, 1.05, 0.04]]))
    assert vg.hits.sum() == 0
    r, c = vg.grid.cell_of(0.05, 1.05)
    assert vg.floor_hits.reshape(vg.grid.shape)[r, c] == 3 and vg.observed_floor()[r, c]


@pytest.mark.parametrize("kw", [dict(resolution_m=0.0), dict(floor_tol_m=0.2), dict(min_hits=0), dict(z_top_m=0.05)])
def test_bad_params(kw):
    with pytest.raises(ParameterError):
        VoxelGridParams(**kw)


def test_range_limits_drop_far_returns_when_the_sensor_is_known():
    vg = VoxelGrid.covering((0.0, 0.0, 10.0, 2.0))
    T = np.eye(4)
    T[:3, 3] = [0.0, 1.0, 0.3]
    # in the sensor frame (x ahead): an obstacle return at 3.4 m and one at 3.6 m; floor at 2.9 m and 3.2 m
    pts = np.array([[3.4, 0.0, 0.1], [3.6, 0.0, 0.1], [2.9, 0.0, -0.3], [3.2, 0.0, -0.3]])
    s = vg.integrate(pts, T)
    assert (s.n_obstacle, s.n_floor, s.n_far, s.n_outside) == (1, 1, 2, 0) and s.message() == ""
    # the same points in the map frame without a sensor position: all used
    s2 = VoxelGrid.covering((0.0, 0.0, 10.0, 2.0)).integrate(pts + T[:3, 3])
    assert (s2.n_obstacle, s2.n_floor, s2.n_far) == (2, 2, 0)
