"""The mapper: clouds + tracking-camera poses -> voxel grid -> occupancy / 2.5D maps.

Clouds are put in the map frame with the *estimated* pose (the tracking camera's, never the
simulator's ground truth): ``world_from_camera = world_from_body(estimate) @ body_from_camera``.
Every update returns :class:`UpdateStats`; the messages of dropped or rejected data are kept
in :attr:`Mapper.log`, and bad data never changes the map.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.mapping.grid import GridSpec
from jumpnav.mapping.terrain import TerrainMaps, TerrainParams, terrain_maps
from jumpnav.mapping.voxel_grid import UpdateStats, VoxelGrid, VoxelGridParams


class Mapper:
    """Incremental mapping over a fixed floor rectangle.

    Args:
        bounds_m: (xmin, ymin, xmax, ymax) the maps cover [m].
        voxel_params, terrain_params: see :class:`VoxelGridParams`, :class:`TerrainParams`.
    """

    def __init__(self, bounds_m, voxel_params: VoxelGridParams = VoxelGridParams(),
                 terrain_params: TerrainParams = TerrainParams()):
        self.voxels = VoxelGrid(GridSpec.covering(bounds_m, voxel_params.resolution_m), voxel_params)
        self.terrain_params = terrain_params
        self.totals = UpdateStats(0)
        self.n_clouds = 0
        self.n_rejected = 0
        self.log: list[str] = []

    @property
    def grid(self) -> GridSpec:
        return self.voxels.grid

    def integrate(self, points: np.ndarray, world_from_sensor: np.ndarray | None = None,
                  label: str = "", sensor_origin_m=None) -> UpdateStats:
        """Add one cloud (sensor frame with its 4x4 pose, or map frame when the pose is None;
        then ``sensor_origin_m``, the sensor's position, enables the floor range limit)."""
        try:
            stats = self.voxels.integrate(points, world_from_sensor, sensor_origin_m=sensor_origin_m)
        except ParameterError as e:
            stats = UpdateStats(int(np.shape(points)[0]) if np.ndim(points) else 0, rejected=str(e))
        self.n_clouds += 1
        if stats.rejected:
            self.n_rejected += 1
        self.totals = self.totals + replace(stats, rejected="")
        msg = stats.message()
        if msg:
            self.log.append(f"{label}: {msg}" if label else msg)
        return stats

    def integrate_camera(self, points_cam: np.ndarray, world_from_body: np.ndarray,
                         body_from_camera: np.ndarray, label: str = "") -> UpdateStats:
        """Add a cloud in the camera frame, given the body pose estimate and the camera mount."""
        T = np.asarray(world_from_body, dtype=float) @ np.asarray(body_from_camera, dtype=float)
        return self.integrate(points_cam, T, label=label)

    def maps(self) -> TerrainMaps:
        """The current occupancy map, heights and clearances."""
        return terrain_maps(self.voxels, self.terrain_params)

    def summary(self) -> dict:
        """Totals over every cloud: points offered and used, and the points each limit dropped
        (with the range limits in force, so a report can name them)."""
        t = self.totals
        p = self.voxels.params
        return {"clouds": self.n_clouds, "rejected_clouds": self.n_rejected, "points": t.n_points,
                "floor_points": t.n_floor, "obstacle_points": t.n_obstacle, "nonfinite_dropped": t.n_nonfinite,
                "outside_dropped": t.n_outside, "beyond_max_range_dropped": t.n_beyond_range,
                "floor_beyond_floor_range_dropped": t.n_floor_beyond_range,
                "max_range_m": p.max_range_m, "floor_max_range_m": p.floor_max_range_m,
                "extent_m": list(self.grid.extent_m)}
