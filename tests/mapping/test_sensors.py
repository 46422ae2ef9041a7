"""The simulated depth and tracking cameras against exact geometry."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from jumpnav.errors import ParameterError
from jumpnav.perception import DepthCamera, DepthCameraParams, TrackingCamera, TrackingCameraParams
from jumpnav.robot.params import load_params
from jumpnav.world import build_world_model, world_from_dict

WALL_X = 2.0


@pytest.fixture(scope="module")
def wall_scene():
    """The robot at the origin facing +x, a tall wall whose face is at x = WALL_X."""
    w = world_from_dict({"bounds": [-1, -3, 4, 3], "start": [0, 0, 0], "goal": [3, 0],
                         "obstacles": [{"box": {"center": [WALL_X + 0.1, 0.0], "size": [0.2, 6.0, 2.0]}}]})
    m = build_world_model(w, load_params())
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    return m, d


def test_ray_grid_spans_the_field_of_view():
    p = DepthCameraParams()
    d = p.ray_directions()
    assert d.shape == (64 * 48, 3) and np.allclose(np.linalg.norm(d, axis=1), 1)
    h = np.arctan2(d[:, 1], d[:, 0])
    v = np.arctan2(d[:, 2], d[:, 0])
    # pixel centres: the outermost rays are half a pixel inside the field of view
    fx = 32 / math.tan(p.hfov_rad / 2)
    assert h.max() == pytest.approx(math.atan(31.5 / fx)) and h.min() == pytest.approx(-h.max())
    assert v.max() < p.vfov_rad / 2 and v.max() > p.vfov_rad / 2 - math.radians(2)


def test_noiseless_points_lie_on_the_wall_and_the_floor(wall_scene):
    m, d = wall_scene
    cam = DepthCamera(m, DepthCameraParams(noise_coeff_per_m=0.0))
    f = cam.capture(d)
    assert f.points_cam.dtype == np.float32 and len(f.points_cam) > 1000
    T = cam.world_from_camera(d)
    P = f.points_cam.astype(float) @ T[:3, :3].T + T[:3, 3]
    on_wall = np.abs(P[:, 0] - WALL_X) < 1e-4
    on_floor = np.abs(P[:, 2]) < 1e-4
    assert np.all(on_wall | on_floor)
    assert on_wall.sum() > 100 and on_floor.sum() > 100
    r = np.linalg.norm(f.points_cam, axis=1)
    assert r.min() >= 0.2 and r.max() <= 4.0
    # the camera sits at the mount site, tilted down by 15 degrees
    site = d.site("camera_mount").xpos
    np.testing.assert_allclose(T[:3, 3], site, atol=1e-12)
    assert math.degrees(math.asin(-T[2, 0])) == pytest.approx(15.0)


def test_the_robot_never_sees_itself(wall_scene):
    m, d0 = wall_scene
    d = mujoco.MjData(m)
    d.qpos[:] = d0.qpos
    for leg in ("FL", "FR"):  # the front feet reach forward, into the camera's view
        d.qpos[m.jnt_qposadr[m.joint(f"{leg}_hip").id]] = 0.5
        d.qpos[m.jnt_qposadr[m.joint(f"{leg}_knee").id]] = 1.0
    mujoco.mj_forward(m, d)
    steep = DepthCamera(m, DepthCameraParams(noise_coeff_per_m=0.0, tilt_down_rad=math.radians(60)))
    f = steep.capture(d)
    assert f.n_self > 50  # the front legs are in view...
    T = steep.world_from_camera(d)
    P = f.points_cam.astype(float) @ T[:3, :3].T + T[:3, 3]
    assert np.all(np.abs(P[:, 2]) < 1e-4)  # ...but every return is on the floor behind them


def test_range_noise_grows_with_the_square_of_the_distance(wall_scene):
    m, d = wall_scene
    k = 0.01
    cam = DepthCamera(m, DepthCameraParams(noise_coeff_per_m=k, width_px=32, height_px=24), seed=3)
    clean = DepthCamera(m, DepthCameraParams(noise_coeff_per_m=0.0, width_px=32, height_px=24)).capture(d).points_cam
    r0 = np.linalg.norm(clean, axis=1)
    errs = []
    for _ in range(40):
        p = cam.capture(d).points_cam
        if len(p) == len(clean):
            errs.append(np.linalg.norm(p, axis=1) - r0)
    e = np.array(errs)
    near, far = r0 < 1.0, r0 > 2.0
    for sel in (near, far):
        ratio = e[:, sel].std(axis=0) / (k * r0[sel] ** 2)
        assert 0.8 < ratio.mean() < 1.2


def test_frames_come_at_the_rate(wall_scene):
    m, d = wall_scene
    cam = DepthCamera(m, DepthCameraParams(rate_hz=15.0, width_px=8, height_px=6))
    n = 0
    for i in range(1000):  # 1 s at 1 kHz
        d.time = i * 1e-3
        n += cam.maybe_capture(d) is not None
    d.time = 0.0
    assert n == 15


def test_tracking_perfect_mode_equals_the_simulator(wall_scene):
    m, d = wall_scene
    est = TrackingCamera(m, TrackingCameraParams.perfect()).measure(m, d)
    np.testing.assert_allclose(est.position_m, d.xpos[m.body("trunk").id], atol=1e-12)
    assert est.yaw_rad == pytest.approx(0.0, abs=1e-12) and est.is_finite()
    np.testing.assert_allclose(est.world_from_body()[:3, :3], d.xmat[m.body("trunk").id].reshape(3, 3), atol=1e-9)


def test_tracking_drift_grows_with_distance(wall_scene):
    m, _ = wall_scene
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    p = TrackingCameraParams(position_noise_m=0, yaw_noise_rad=0, tilt_noise_rad=0, velocity_noise_m_s=0,
                             yaw_rate_noise_rad_s=0, drift_xy_per_sqrt_s=0)
    err = {10: [], 90: []}  # after 1 m and after 9 m, in 0.1 m steps
    for seed in range(60):
        trk = TrackingCamera(m, p, seed=seed)
        for i in range(91):
            d.qpos[0] = 0.1 * i
            mujoco.mj_kinematics(m, d)
            est = trk.measure(m, d)
            if i in err:
                err[i].append(est.position_m[1] - d.xpos[m.body("trunk").id][1])
    err = {1.0: err[10], 9.0: err[90]}
    s1, s9 = np.std(err[1.0]), np.std(err[9.0])
    # a random walk in distance: sigma ~ drift * sqrt(s), so 3x larger after 9 m than after 1 m
    assert s1 == pytest.approx(p.drift_xy_per_sqrt_m * 1.0, rel=0.35)
    assert s9 / s1 == pytest.approx(3.0, rel=0.35)


@pytest.mark.parametrize("kw", [dict(width_px=1), dict(hfov_rad=0.0), dict(range_min_m=5.0), dict(rate_hz=0.0),
                                dict(noise_coeff_per_m=-1.0), dict(tilt_down_rad=2.0)])
def test_bad_depth_camera_params(kw):
    with pytest.raises(ParameterError):
        DepthCameraParams(**kw)


def test_bad_tracking_params():
    with pytest.raises(ParameterError, match="position_noise_m"):
        TrackingCameraParams(position_noise_m=-0.1)
    with pytest.raises(ParameterError, match="rate_hz"):
        TrackingCameraParams(rate_hz=0.0)
