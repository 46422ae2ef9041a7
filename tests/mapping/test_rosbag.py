"""Bags written with rosbags' writers (ROS 1 and ROS 2) read back into the same map."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from jumpnav.errors import ParameterError
from jumpnav.mapping.rosbag_io import map_from_bag, write_scan_bag
from jumpnav.mapping.scan import scan_world
from jumpnav.mapping.voxel_grid import VoxelGridParams
from jumpnav.robot.params import load_params
from jumpnav.world import load_world

WORLDS = Path(__file__).resolve().parents[2] / "worlds"
CLOUD, ODOM = "/camera/depth/points", "/odom"


@pytest.fixture(scope="module")
def scan():
    w = load_world(WORLDS / "window-ahead.yaml")
    return w, scan_world(w, load_params(), seed=1, keep_frames=True)


@pytest.mark.parametrize("ros1", [True, False], ids=["ros1", "ros2"])
def test_bag_round_trip_gives_the_same_map(tmp_path, scan, ros1):
    w, res = scan
    bag = write_scan_bag(tmp_path / ("scan.bag" if ros1 else "scan"), res.frames, ros1=ros1,
                         body_from_camera=res.body_from_camera)
    out = map_from_bag(bag, CLOUD, ODOM, bounds_m=w.bounds_m)
    assert out.n_clouds == res.n_frames and out.n_skipped == 0
    assert out.mapper.voxels.state_equal(res.mapper.voxels)
    a, b = res.mapper.maps(), out.mapper.maps()
    assert np.array_equal(a.occupancy, b.occupancy)
    np.testing.assert_array_equal(a.height, b.height)


def _pose(x, y, yaw):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", yaw).as_matrix()
    T[:3, 3] = [x, y, 0.3]
    return T


def test_odometry_is_interpolated_at_the_cloud_stamp(tmp_path):
    """Odometry at 0 s and 1 s, a cloud at 0.5 s (written as odometry-less frames)."""
    from rosbags.rosbag2 import Writer

    from jumpnav.mapping import rosbag_io as rb

    ts = rb._typestore(False)
    mount = np.eye(4)
    mount[:3, 3] = [0.2, 0.0, 0.05]
    point = np.array([[1.0, 0.0, -0.15]], dtype=np.float32)  # 1 m ahead of the camera, 0.2 m above floor
    point = np.repeat(point, 3, axis=0)
    path = tmp_path / "interp"
    with Writer(path, version=9) as wr:
        c_cloud = wr.add_connection(CLOUD, rb.CLOUD_TYPE, typestore=ts)
        c_odom = wr.add_connection(ODOM, rb.ODOM_TYPE, typestore=ts)
        c_tf = wr.add_connection("/tf_static", rb.TF_TYPE, typestore=ts)
        tf = ts.types["geometry_msgs/msg/TransformStamped"](
            header=rb._header(ts, 0, "base_link", False), child_frame_id="camera_link",
            transform=ts.types["geometry_msgs/msg/Transform"](
                translation=ts.types["geometry_msgs/msg/Vector3"](x=0.2, y=0.0, z=0.05),
                rotation=ts.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)))
        wr.write(c_tf, 0, ts.serialize_cdr(ts.types[rb.TF_TYPE](transforms=[tf]), rb.TF_TYPE))
        for t_ns, pose in ((0, _pose(1.0, 1.0, 0.0)), (1_000_000_000, _pose(2.0, 1.0, np.pi / 2))):
            wr.write(c_odom, t_ns, ts.serialize_cdr(rb._odometry(ts, t_ns, pose, None, "odom", "base_link", False), rb.ODOM_TYPE))
        wr.write(c_cloud, 500_000_000, ts.serialize_cdr(rb.make_cloud(ts, point, 500_000_000, "camera_link", False), rb.CLOUD_TYPE))
    out = map_from_bag(path, CLOUD, ODOM, bounds_m=(0, 0, 4, 3))
    # at 0.5 s: base at (1.5, 1.0), yaw 45 deg; camera 0.2 m ahead; the point 1.2 m ahead of the base
    yaw = np.pi / 4
    want = np.array([1.5 + 1.2 * np.cos(yaw), 1.0 + 1.2 * np.sin(yaw)])
    occ = out.mapper.voxels.hits.reshape(out.mapper.voxels.shape).sum(axis=0)
    r, c = np.argwhere(occ > 0)[0]
    x, y = out.mapper.grid.center_of(r, c)
    assert abs(x - want[0]) <= 0.05 + 1e-9 and abs(y - want[1]) <= 0.05 + 1e-9
    assert out.mapper.maps().cell_height[r, c] == pytest.approx(0.2, abs=0.011)


def test_cloud_in_the_odometry_frame_needs_no_transform(tmp_path):
    from jumpnav.mapping import rosbag_io as rb
    from rosbags.rosbag1 import Writer

    ts = rb._typestore(True)
    path = tmp_path / "odomframe.bag"
    pts = np.array([[2.05, 1.05, z] for z in np.repeat(np.linspace(0.06, 0.4, 8), 3)] + [[2.05, 1.05, 0.0]] * 3,
                   dtype=np.float32)  # a 0.4 m post on a seen floor, already in the odometry frame
    with Writer(path) as wr:
        c_cloud = wr.add_connection(CLOUD, rb.CLOUD_TYPE, typestore=ts)
        c_odom = wr.add_connection(ODOM, rb.ODOM_TYPE, typestore=ts)
        wr.write(c_odom, 0, ts.serialize_ros1(rb._odometry(ts, 0, _pose(0.5, 0.5, 1.0), None, "odom", "base_link", True), rb.ODOM_TYPE))
        wr.write(c_cloud, 0, ts.serialize_ros1(rb.make_cloud(ts, pts, 0, "odom", True), rb.CLOUD_TYPE))
    out = map_from_bag(path, CLOUD, ODOM, bounds_m=(0, 0, 4, 3))
    r, c = out.mapper.grid.cell_of(2.05, 1.05)
    assert out.mapper.maps().cell_height[r, c] == pytest.approx(0.4, abs=0.011)


def test_bad_bags(tmp_path, scan):
    w, res = scan
    bag = write_scan_bag(tmp_path / "b", res.frames[:3], ros1=False, body_from_camera=res.body_from_camera)
    with pytest.raises(ParameterError, match=r"no cloud topic '/points'; topics are .*/camera/depth/points"):
        map_from_bag(bag, "/points", ODOM)
    with pytest.raises(ParameterError, match="is sensor_msgs/msg/PointCloud2, expected nav_msgs/msg/Odometry"):
        map_from_bag(bag, CLOUD, CLOUD)
    with pytest.raises(ParameterError, match="bag not found"):
        map_from_bag(tmp_path / "nope", CLOUD, ODOM)
    no_tf = write_scan_bag(tmp_path / "c", res.frames[:3], ros1=False, body_from_camera=None)
    out = map_from_bag(no_tf, CLOUD, ODOM, bounds_m=w.bounds_m)
    assert out.n_skipped == 3 and "no transform from 'base_link' to the cloud frame 'camera_link'" in out.messages[0]
    assert out.mapper.voxels.hits.sum() == 0


def test_nan_odometry_rejects_the_cloud_and_leaves_the_map(tmp_path, scan):
    w, res = scan
    frames = list(res.frames[:4])
    nan_pose = frames[2][2].copy()
    nan_pose[0, 3] = np.nan
    frames[2] = (frames[2][0], frames[2][1], nan_pose, frames[2][3])
    good = map_from_bag(write_scan_bag(tmp_path / "g", [f for i, f in enumerate(frames) if i != 2], ros1=False,
                                       body_from_camera=res.body_from_camera), CLOUD, ODOM, bounds_m=w.bounds_m)
    # frame 2's cloud meets the NaN pose: rejected; the others identical
    bad = map_from_bag(write_scan_bag(tmp_path / "n", frames, ros1=False, body_from_camera=res.body_from_camera),
                       CLOUD, ODOM, bounds_m=w.bounds_m)
    assert any("not finite" in m for m in bad.messages)
    assert bad.n_skipped == 1 and good.n_skipped == 0
    assert bad.mapper.voxels.state_equal(good.mapper.voxels)


def test_organized_cloud_with_padding_and_nan_pixels():
    """A D435-style organized cloud (height > 1, 16-byte points with an rgb field, NaN where
    there is no depth) decodes to its points, NaNs kept for the mapper to drop and count."""
    from types import SimpleNamespace as NS

    from jumpnav.mapping.rosbag_io import cloud_points

    h, w = 2, 3
    rec = np.zeros((h, w), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<f4")])
    rec["x"] = np.arange(6).reshape(h, w)
    rec["y"] = 10 + np.arange(6).reshape(h, w)
    rec["z"] = 20 + np.arange(6).reshape(h, w)
    rec["x"][1, 2] = np.nan
    fields = [NS(name=k, offset=4 * i, datatype=7, count=1) for i, k in enumerate(("x", "y", "z", "rgb"))]
    msg = NS(fields=fields, width=w, height=h, point_step=16, row_step=16 * w, is_bigendian=False,
             data=rec.view(np.uint8).reshape(-1))
    pts = cloud_points(msg)
    assert pts.shape == (6, 3) and pts.dtype == np.float32
    np.testing.assert_array_equal(pts[:5, 1], 10 + np.arange(5))
    assert np.isnan(pts[5, 0]) and pts[5, 2] == 25
    msg.fields = fields[1:]
    with pytest.raises(ParameterError, match=r"no field\(s\) \['x'\]"):
        cloud_points(msg)


def test_static_transform_chains_through_tf_static():
    """base_link -> camera_link -> camera_depth_optical_frame (the RealSense convention: optical
    z forward, x right, y down), composed; unrelated frames are not connected."""
    from types import SimpleNamespace as NS

    from jumpnav.mapping.rosbag_io import _static_tree, static_transform

    def tf(parent, child, t, q):
        return NS(header=NS(frame_id=parent), child_frame_id=child,
                  transform=NS(translation=NS(x=t[0], y=t[1], z=t[2]), rotation=NS(x=q[0], y=q[1], z=q[2], w=q[3])))

    q_opt = Rotation.from_matrix(np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=float)).as_quat()
    tree = _static_tree([NS(transforms=[tf("base_link", "camera_link", [0.2, 0.0, 0.05], [0, 0, 0, 1])]),
                         NS(transforms=[tf("camera_link", "camera_depth_optical_frame", [0.0, 0.015, 0.0], q_opt),
                                        tf("map", "other", [1, 2, 3], [0, 0, 0, 1])])])
    T = static_transform(tree, "base_link", "camera_depth_optical_frame")
    # a point 1 m along the optical axis is 1 m ahead of the camera
    p = T @ np.array([0.0, 0.0, 1.0, 1.0])
    np.testing.assert_allclose(p[:3], [1.2, 0.015, 0.05], atol=1e-12)
    assert static_transform(tree, "base_link", "other") is None
    np.testing.assert_allclose(static_transform(tree, "camera_link", "camera_link"), np.eye(4))


def window_bag(path: Path, distance_m: float = 4.0, n_frames: int = 4) -> tuple[Path, dict]:
    """A bag whose camera stands still at (1.2, 2.0, 0.4) looking along +x at a window whose
    plane is ``distance_m`` ahead: a wall under the sill (z 0.1..0.3 m), a head bar (0.9..1.1 m),
    and floor returns from 0.5 m to 2.5 m. Returns the bag and the point counts per frame."""
    mount = np.eye(4)
    mount[:3, 3] = [0.2, 0.0, 0.1]
    body = np.eye(4)
    body[:3, 3] = [1.0, 2.0, 0.3]
    ys = np.arange(-0.5, 0.5001, 0.05)
    zs = np.concatenate([np.arange(0.1, 0.3001, 0.05), np.arange(0.9, 1.1001, 0.05)])
    Y, Z = np.meshgrid(ys, zs)
    window = np.stack([np.full(Y.size, distance_m), Y.ravel(), Z.ravel() - 0.4], axis=1)  # camera frame
    D, Yf = np.meshgrid(np.arange(0.5, 2.5001, 0.25), ys)
    floor = np.stack([D.ravel(), Yf.ravel(), np.full(D.size, -0.4)], axis=1)
    pts = np.vstack([window, floor])
    frames = [(k * 100_000_000, pts, body, None) for k in range(n_frames)]
    return write_scan_bag(path, frames, ros1=False, body_from_camera=mount), {"window": len(window), "floor": len(floor)}


def test_a_window_beyond_the_range_limit_is_counted_and_mapped_with_a_longer_range(tmp_path):
    bag, n = window_bag(tmp_path / "window4m")
    short = map_from_bag(bag, CLOUD, ODOM)
    s = short.mapper.summary()
    # the default 3.5 m limit drops every window return, and says so; nothing is lost to the extent
    assert s["beyond_max_range_dropped"] == 4 * n["window"] and s["obstacle_points"] == 0
    assert s["outside_dropped"] == 0 and s["floor_points"] == 4 * n["floor"]
    assert short.bounds_m == pytest.approx((1.2 - 3.5, 2.0 - 3.5, 1.2 + 3.5, 2.0 + 3.5))
    long = map_from_bag(bag, CLOUD, ODOM, voxel_params=VoxelGridParams(max_range_m=5.0))
    s = long.mapper.summary()
    assert s["beyond_max_range_dropped"] == 0 and s["outside_dropped"] == 0
    assert s["obstacle_points"] == 4 * n["window"]
    # the default extent grows with the range and holds the window (x = 5.2 m)
    assert long.bounds_m[2] == pytest.approx(1.2 + 5.0)
    maps = long.mapper.maps()
    r, c = maps.grid.cell_of(5.2 + 0.01, 2.0)
    assert maps.occupied()[r, c]
    # a 1 m floor range (sensor 0.4 m up: floor returns within 0.92 m) keeps the rows at 0.5 and
    # 0.75 m of the 9 floor rows and counts the other 7 as dropped by the floor range
    s = map_from_bag(bag, CLOUD, ODOM, voxel_params=VoxelGridParams(floor_max_range_m=1.0)).mapper.summary()
    assert s["floor_points"] == 4 * n["floor"] * 2 // 9
    assert s["floor_beyond_floor_range_dropped"] == 4 * n["floor"] * 7 // 9


def test_given_bounds_that_miss_the_window_count_it_as_outside(tmp_path):
    bag, n = window_bag(tmp_path / "window4m")
    s = map_from_bag(bag, CLOUD, ODOM, bounds_m=(0.0, 0.0, 4.0, 4.0),
                     voxel_params=VoxelGridParams(max_range_m=5.0)).mapper.summary()
    assert s["outside_dropped"] == 4 * n["window"] and s["beyond_max_range_dropped"] == 0
