"""Worlds: the YAML world file, its frozen dataclasses, its MuJoCo scene and a top view."""

from jumpnav.world.file import load_world, save_world, world_from_dict, world_to_dict
from jumpnav.world.model import Box, Solid, Window, World
from jumpnav.world.scene import (build_world_model, obstacle_geom_ids, obstacle_geom_names, world_params,
                                 world_scene_mjcf)

__all__ = ["Box", "Solid", "Window", "World", "build_world_model", "load_world", "obstacle_geom_ids",
           "obstacle_geom_names", "save_world", "world_from_dict", "world_params", "world_scene_mjcf",
           "world_to_dict"]
