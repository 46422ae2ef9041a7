"""Mapping (paper Sec. V-A): voxel grid, 2D occupancy map, 2.5D height map with clearance.

``OnlineMapper`` (in :mod:`jumpnav.mapping.online`) runs the simulated cameras and the mapper
inside a simulation loop; ``scan_world`` (:mod:`jumpnav.mapping.scan`) maps a world along a path.
"""

from jumpnav.mapping.grid import GridSpec
from jumpnav.mapping.mapper import Mapper
from jumpnav.mapping.terrain import Cell, TerrainMaps, TerrainParams, terrain_maps
from jumpnav.mapping.voxel_grid import UpdateStats, VoxelGrid, VoxelGridParams

__all__ = ["Cell", "GridSpec", "Mapper", "TerrainMaps", "TerrainParams", "UpdateStats", "VoxelGrid",
           "VoxelGridParams", "terrain_maps"]
