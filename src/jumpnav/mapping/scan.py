"""``map scan``: move the sensor head along a path in a world and build the maps.

Sensing only, no locomotion: the robot's trunk is placed (kinematically, standing pose) at
successive points of the path at ``speed_m_s``, facing along it; at each depth-camera frame
(its rate) the tracking camera's estimate puts the cloud into the map. Poses where the
camera would sit inside an obstacle are skipped (a real robot cannot be there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.mapping.mapper import Mapper
from jumpnav.mapping.online import OnlineMapper
from jumpnav.mapping.terrain import TerrainParams
from jumpnav.mapping.voxel_grid import VoxelGridParams
from jumpnav.perception import DepthCameraParams, TrackingCameraParams
from jumpnav.robot.mjcf import home_qpos
from jumpnav.robot.params import RobotParams
from jumpnav.world import World, build_world_model, world_params
from jumpnav.world.scene import yaw_quat


@dataclass
class ScanResult:
    """The mapper after the scan and what happened on the way.

    Attributes:
        mapper: holds the voxel grid and builds the maps.
        n_frames: depth frames integrated; n_skipped: poses skipped inside obstacles;
        true_path, estimated_path: (K, 3) trunk x, y, yaw at each frame (simulator / tracking camera).
        frames: with ``keep_frames``, (stamp_ns, points_cam, estimated world_from_body,
            estimated velocity) of every frame (what :func:`write_scan_bag` records).
        body_from_camera: the camera mount (4x4).
    """

    mapper: Mapper
    n_frames: int = 0
    n_skipped: int = 0
    true_path: list = field(default_factory=list)
    estimated_path: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    body_from_camera: np.ndarray | None = None


def straight_path(world: World) -> np.ndarray:
    """(2, 2) the straight line from the world's start to its goal."""
    return np.array([world.start[:2], world.goal_m], dtype=float)


def scan_world(world: World, params: RobotParams, path_xy: np.ndarray | None = None,
               camera: DepthCameraParams = DepthCameraParams(),
               tracking: TrackingCameraParams = TrackingCameraParams(),
               voxel_params: VoxelGridParams = VoxelGridParams(),
               terrain_params: TerrainParams = TerrainParams(),
               speed_m_s: float = 0.5, yaw_sweep_rad: float = 0.0, sweep_period_s: float = 4.0,
               seed: int = 0, keep_frames: bool = False) -> ScanResult:
    """Scan ``world`` along ``path_xy`` ((K, 2) polyline; default start -> goal).

    ``yaw_sweep_rad`` makes the head look left and right (a sinusoid of that amplitude about
    the path direction, period ``sweep_period_s``) to see more of the sides.
    """
    path = straight_path(world) if path_xy is None else np.asarray(path_xy, dtype=float)
    if path.ndim != 2 or path.shape[1] != 2 or len(path) < 2 or not np.all(np.isfinite(path)):
        raise ParameterError(f"scan path must be (K >= 2, 2) finite points, got shape {path.shape}")
    if not (speed_m_s > 0 and math.isfinite(speed_m_s)):
        raise ParameterError(f"scan speed must be > 0, got {speed_m_s!r}")
    seg = np.diff(path, axis=0)
    seglen = np.linalg.norm(seg, axis=1)
    if np.any(seglen <= 0):
        raise ParameterError("scan path has repeated points")
    cum = np.concatenate([[0.0], np.cumsum(seglen)])
    rp = world_params(world, params)
    model = build_world_model(world, params)
    data = mujoco.MjData(model)
    q0 = home_qpos(rp)
    online = OnlineMapper(model, world.bounds_m, camera=camera, tracking=tracking, voxel_params=voxel_params,
                          terrain_params=terrain_params, seed=seed)
    solids = world.solids()
    out = ScanResult(online.mapper, body_from_camera=online.body_from_camera)
    duration = cum[-1] / speed_m_s
    n = int(math.floor(duration / camera.period_s)) + 1
    for k in range(n):
        t = k * camera.period_s
        s = min(t * speed_m_s, cum[-1])
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
        u = seg[i] / seglen[i]
        xy = path[i] + (s - cum[i]) * u
        yaw = math.atan2(u[1], u[0]) + yaw_sweep_rad * math.sin(2 * math.pi * t / sweep_period_s)
        q = q0.copy()
        q[0:2] = xy
        q[3:7] = yaw_quat(yaw)
        data.qpos[:] = q
        data.qvel[:] = 0.0
        data.qvel[0:2] = speed_m_s * u
        data.time = t
        mujoco.mj_forward(model, data)
        cam_pos = online.camera.world_from_camera(data)[:3, 3]
        if any(bool(sd.contains_xy(cam_pos[0], cam_pos[1], margin_m=0.05))
               and sd.z_bottom_m - 0.05 < cam_pos[2] < sd.z_top_m + 0.05 for sd in solids):
            out.n_skipped += 1
            continue
        if online.update(data) is None:
            continue
        est = online.pose
        out.n_frames += 1
        out.true_path.append((float(xy[0]), float(xy[1]), float(yaw)))
        out.estimated_path.append((est.position_m[0], est.position_m[1], est.yaw_rad))
        if keep_frames:
            out.frames.append((int(round(t * 1e9)), online.last_frame.points_cam, est.world_from_body(),
                               np.array(est.velocity_m_s)))
    return out
