"""The MuJoCo scene of a world: the robot (from :func:`jumpnav.robot.mjcf.scene_mjcf`), the
floor, and every obstacle solid as a named box geom in the world collision class.

Geom names: ``box_0``, ``box_1``, ... for boxes; ``window_0_lower_bar``, ``window_0_post_left``,
``window_0_post_right``, ``window_0_upper_bar``, ``window_0_top_frame`` for windows (in file
order). The robot stands at the world's start (x, y, yaw), in the body and in the ``home`` key.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from jumpnav.errors import ModelError, ParameterError
from jumpnav.robot.mjcf import home_qpos, load, scene_mjcf, world_geom_attrs
from jumpnav.robot.params import RobotParams
from jumpnav.world.model import Box, World

BOX_RGBA = "0.55 0.45 0.35 1"
WINDOW_RGBA = "0.25 0.55 0.75 1"


def _fmt(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in np.atleast_1d(v))


def yaw_quat(yaw_rad: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation about z."""
    return np.array([math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)])


def obstacle_geom_names(world: World) -> tuple[str, ...]:
    """Names of every obstacle geom the scene of ``world`` contains, in file order."""
    return tuple(s.name for s in world.solids())


def world_scene_mjcf(world: World, params: RobotParams, name: str | None = None) -> ET.Element:
    """The MJCF tree of the world with the robot at its start pose.

    ``params`` should already carry the world's payload (``params.with_payload(world.payload_kg)``);
    :func:`world_params` does that.
    """
    root = scene_mjcf(params, name=name or f"jumpnav_{world.name}")
    body = root.find("worldbody")
    rgba = {}
    for o in world.obstacles:
        for s in o.solids():
            rgba[s.name] = BOX_RGBA if isinstance(o, Box) else WINDOW_RGBA
    for s in world.solids():
        ET.SubElement(body, "geom", world_geom_attrs(
            name=s.name, type="box", pos=_fmt(s.center_m), size=_fmt(s.half_size_m),
            quat=_fmt(yaw_quat(s.yaw_rad)), rgba=rgba[s.name]))
    x, y, yaw = world.start
    trunk = body.find("body[@name='trunk']")
    if trunk is None:
        raise ModelError("scene_mjcf produced no body named 'trunk'")
    z = params.standing_height_m()
    trunk.set("pos", _fmt([x, y, z]))
    trunk.set("quat", _fmt(yaw_quat(yaw)))
    key = root.find("keyframe/key[@name='home']")
    if key is not None:
        q = home_qpos(params)
        q[0:3] = [x, y, z]
        q[3:7] = yaw_quat(yaw)
        key.set("qpos", _fmt(q))
    return root


def world_params(world: World, params: RobotParams) -> RobotParams:
    """The robot parameters with the world's payload (unchanged when it carries none).

    Raises:
        ParameterError: the payload is more than the robot can carry; the message names the
            world file and its ``payload_kg`` key.
    """
    if world.payload_kg <= 0:
        return params
    try:
        return params.with_payload(world.payload_kg)
    except ParameterError as e:
        raise ParameterError(f"{world.source}: payload_kg: {e}") from None


def build_world_model(world: World, params: RobotParams) -> mujoco.MjModel:
    """The compiled scene of ``world`` (payload from the world file)."""
    return load(world_scene_mjcf(world, world_params(world, params)))


def obstacle_geom_ids(model: mujoco.MjModel, world: World) -> np.ndarray:
    """Geom ids of the world's obstacles in a compiled scene, in :func:`obstacle_geom_names` order."""
    out = []
    for n in obstacle_geom_names(world):
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
        if gid < 0:
            raise ModelError(f"geom {n!r} of world {world.name!r} is not in the model")
        out.append(gid)
    return np.array(out, dtype=int)
