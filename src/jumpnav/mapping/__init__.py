"""Mapping (paper Sec. V-A): voxel grid, 2D occupancy map, 2.5D height map with clearance."""

from jumpnav.mapping.grid import GridSpec
from jumpnav.mapping.mapper import Mapper
from jumpnav.mapping.terrain import Cell, TerrainMaps, TerrainParams, terrain_maps
from jumpnav.mapping.voxel_grid import UpdateStats, VoxelGrid, VoxelGridParams

__all__ = ["Cell", "GridSpec", "Mapper", "TerrainMaps", "TerrainParams", "UpdateStats", "VoxelGrid",
           "VoxelGridParams", "terrain_maps"]
