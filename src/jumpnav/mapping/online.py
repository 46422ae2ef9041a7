"""Mapping inside a simulation loop: the two cameras and the mapper, at their own rates.

:class:`OnlineMapper` is what a navigation loop calls every control step: it reads the
tracking camera at its rate, takes a depth frame when one is due and puts it into the map
with the latest *estimated* pose. The planner reads :meth:`maps` and :attr:`pose`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from jumpnav.errors import JumpnavError
from jumpnav.mapping.mapper import Mapper
from jumpnav.mapping.terrain import TerrainMaps, TerrainParams
from jumpnav.mapping.voxel_grid import UpdateStats, VoxelGridParams
from jumpnav.perception import (DepthCamera, DepthCameraParams, DepthFrame, PoseEstimate, TrackingCamera,
                                TrackingCameraParams)


class OnlineMapper:
    """Depth camera + tracking camera + mapper on one model.

    Args:
        model: a compiled scene with the jumpnav robot.
        bounds_m: (xmin, ymin, xmax, ymax) the maps cover [m].
        camera, tracking, voxel_params, terrain_params: settings of each part.
        seed: seeds the camera noise (seed) and the tracking noise (seed + 1).
    """

    def __init__(self, model: mujoco.MjModel, bounds_m, camera: DepthCameraParams = DepthCameraParams(),
                 tracking: TrackingCameraParams = TrackingCameraParams(),
                 voxel_params: VoxelGridParams = VoxelGridParams(),
                 terrain_params: TerrainParams = TerrainParams(), seed: int = 0):
        self.model = model
        self.camera = DepthCamera(model, camera, seed=seed)
        self.tracking = TrackingCamera(model, tracking, seed=seed + 1)
        self.mapper = Mapper(bounds_m, voxel_params, terrain_params)
        self.body_from_camera = self.camera.mount_transform()
        self.pose: PoseEstimate | None = None
        self.last_frame: DepthFrame | None = None
        self.n_frames = 0
        self._next_track_s = -math.inf
        self._maps: TerrainMaps | None = None

    def update(self, data: mujoco.MjData) -> UpdateStats | None:
        """Call after each physics step (kinematics up to date). Returns the map update of a
        depth frame taken now, or None when no frame was due."""
        t = float(data.time)
        if t + 1e-12 >= self._next_track_s or self.pose is None:
            self.pose = self.tracking.measure(self.model, data)
            self._next_track_s = t + 1.0 / self.tracking.params.rate_hz
        if not self.camera.due(t):
            return None
        if self.pose.time_s != t:  # the depth frame gets a pose of its own instant
            self.pose = self.tracking.measure(self.model, data)
        frame = self.camera.maybe_capture(data)
        self.last_frame = frame
        self.n_frames += 1
        self._maps = None
        return self.mapper.integrate_camera(frame.points_cam, self.pose.world_from_body(), self.body_from_camera,
                                            label=f"frame t={t:.3f}s")

    def maps(self) -> TerrainMaps:
        """The current maps (recomputed only after new frames)."""
        if self._maps is None:
            self._maps = self.mapper.maps()
        return self._maps

    def state_estimate(self) -> np.ndarray:
        """The paper's [x, y, z, yaw, xd, yd, zd, yawd] from the tracking camera."""
        if self.pose is None:
            raise JumpnavError("no tracking estimate yet: call update(data) first")
        return self.pose.state
