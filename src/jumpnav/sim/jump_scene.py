"""The MuJoCo scene of a window jump: the 3D Mini Cheetah on a floor and a window-shaped
obstacle built from a trajectory's bar rectangles.

Each bar (xmin, xmax, zmin, zmax in the planar x-z plane) becomes a box geom wide enough
for the robot (``window_width_m`` along y, centred on the robot's path); two posts stand
beside the bars, their inner faces at +-``window_width_m``/2, from the floor to the top of
the highest bar. Every window geom is in the world collision class
(:func:`jumpnav.robot.mjcf.world_geom_attrs`), so the robot collides with it, and is named
``window_*`` so contacts with it can be counted.

The touchdown-timing perturbation of the robustness trials is a ground step: the floor
beyond ``step_x_m`` is raised (or, for a negative height, the take-off area is a raised
platform and the floor beyond is at zero, everything shifted down by that height).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.robot.mjcf import (CONTACT_TIMECONST_S, FRICTION_CONE, FRICTION_CONES, add_floor, robot_header, scene_mjcf,
                               to_xml, world_geom_attrs)
from jumpnav.robot.params import RobotParams
from jumpnav.sim.indexing import JUMPNAV_NAMING, RobotNaming

WINDOW_PREFIX = "window_"
GROUND_NAMES = ("floor", "ground_takeoff", "ground_landing")
"""Geoms that are the ground (a foot on them is a foot on the ground)."""


@dataclass(frozen=True)
class WindowScene:
    """A compiled jump scene.

    Attributes:
        model: the MjModel.
        window_geoms: ids of the bars and posts.
        bar_geoms: ids of the bars only (for clearance measurement).
        ground_geoms: ids of the geoms that are the ground.
        window_x_max_m: x of the window's far face [m] (cleared = the robot past it).
        ground_dz_m: height of the landing ground relative to the take-off ground [m].
        xml: the MJCF text the model was compiled from (for rendering).
        naming: the names of the robot's parts in ``model`` (jumpnav's own by default).
    """

    model: mujoco.MjModel
    window_geoms: np.ndarray
    bar_geoms: np.ndarray
    ground_geoms: np.ndarray
    window_x_max_m: float
    ground_dz_m: float
    xml: str = ""
    naming: RobotNaming = JUMPNAV_NAMING


def _fmt(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in np.atleast_1d(v))


def _box(world: ET.Element, name: str, lo, hi, rgba: str) -> None:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    ET.SubElement(world, "geom", world_geom_attrs(name=name, type="box", pos=_fmt((lo + hi) / 2),
                                                  size=_fmt((hi - lo) / 2), rgba=rgba))


def window_scene_mjcf(params: RobotParams, obstacles_m: np.ndarray, window_width_m: float = 0.6,
                      post_width_m: float = 0.05, bar_top_cap_m: float = 0.4, ground_dz_m: float = 0.0,
                      step_x_m: float | None = None, contact_timeconst_s: float = CONTACT_TIMECONST_S,
                      friction_cone: str = FRICTION_CONE, robot: bool = True) -> ET.Element:
    """MJCF of the robot, the floor and the window.

    Args:
        obstacles_m: (K, 4) bars (xmin, xmax, zmin, zmax) [m] in the world x-z plane, the
            robot moving along +x at y = 0.
        window_width_m: opening width along y (the bars' length) [m].
        post_width_m: post thickness along y [m].
        bar_top_cap_m: an upper bar's box is at most this tall above its lower face [m]
            (the optimizer's bar may reach very high).
        ground_dz_m: landing ground height relative to the take-off ground [m].
        step_x_m: where the landing ground starts [m] (default: the window's far face).
        contact_timeconst_s: contact stiffness as MuJoCo's solref time constant [s], for
            every geom of the scene (see CONTACT_TIMECONST_S).
        friction_cone: MuJoCo's friction cone, "elliptic" (Coulomb, the default: see
            :data:`jumpnav.robot.mjcf.FRICTION_CONE`) or "pyramidal" (MuJoCo's default), for
            studies of the contact model.
        robot: include jumpnav's robot (False: the floor and the window only, for another
            robot model to be attached, :mod:`jumpnav.sim.external_robot`).
    """
    obs = np.asarray(obstacles_m, float)
    if obs.ndim != 2 or obs.shape[1] != 4 or len(obs) == 0:
        raise ParameterError(f"obstacles must be a (K, 4) array of bars with K >= 1, got shape {obs.shape}")
    if not np.all(np.isfinite(obs)):
        raise ParameterError("obstacles must be finite")
    for name, v in (("window_width_m", window_width_m), ("post_width_m", post_width_m),
                    ("bar_top_cap_m", bar_top_cap_m)):
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a positive length in m, got {v!r}")
    robot_width = 2 * (params.leg.abad_location_m[1] + params.leg.hip_location_m[1]) + 0.05
    if window_width_m < robot_width:
        raise ParameterError(f"window_width_m {window_width_m:g} m is narrower than the robot ({robot_width:.2f} m)")
    if not np.isfinite(ground_dz_m) or abs(ground_dz_m) > 0.2:
        raise ParameterError(f"ground_dz_m must be within +-0.2 m, got {ground_dz_m!r}")
    if not (np.isfinite(contact_timeconst_s) and 0.001 <= contact_timeconst_s <= 0.1):
        raise ParameterError(f"contact_timeconst_s must be in [0.001, 0.1] s, got {contact_timeconst_s!r}")
    if friction_cone not in FRICTION_CONES:
        raise ParameterError(f"friction_cone must be 'elliptic' or 'pyramidal', got {friction_cone!r}")
    if robot:
        root = scene_mjcf(params, name="mini_cheetah_window_jump")
    else:
        root = robot_header("window_jump")
        ET.SubElement(root, "worldbody")
        add_floor(root)
    root.find("default/geom").set("solref", f"{contact_timeconst_s:g} 1")
    root.find("option").set("cone", friction_cone)
    world = root.find("worldbody")
    half = window_width_m / 2
    top = 0.0
    for i, (x0, x1, z0, z1) in enumerate(obs):
        z1 = min(z1, z0 + bar_top_cap_m)
        top = max(top, z1)
        _box(world, f"{WINDOW_PREFIX}bar_{i}", (x0, -half, z0), (x1, half, z1), "0.85 0.35 0.1 1")
    x0, x1 = obs[:, 0].min(), obs[:, 1].max()
    for side, s in (("left", 1.0), ("right", -1.0)):
        y_in, y_out = s * half, s * (half + post_width_m)
        _box(world, f"{WINDOW_PREFIX}post_{side}", (x0, min(y_in, y_out), 0.0), (x1, max(y_in, y_out), top),
             "0.55 0.35 0.2 0.3")
    if ground_dz_m != 0.0:
        edge = x1 if step_x_m is None else step_x_m
        floor = world.find("geom[@name='floor']")
        far = 20.0
        if ground_dz_m > 0:
            _box(world, "ground_landing", (edge, -far, -0.05), (edge + far, far, ground_dz_m), "0.6 0.6 0.65 1")
        else:
            floor.set("pos", _fmt([0, 0, ground_dz_m]))
            _box(world, "ground_takeoff", (-far, -far, ground_dz_m - 0.05), (edge, far, 0.0), "0.6 0.6 0.65 1")
    return root


def build_window_scene(params: RobotParams, obstacles_m: np.ndarray, **kwargs) -> WindowScene:
    """Compile :func:`window_scene_mjcf` and look its geoms up by name."""
    root = window_scene_mjcf(params, obstacles_m, **kwargs)
    xml = to_xml(root)
    return scene_from_model(mujoco.MjModel.from_xml_string(xml), obstacles_m, xml=xml,
                            ground_dz_m=float(kwargs.get("ground_dz_m", 0.0)))


def scene_from_model(model: mujoco.MjModel, obstacles_m: np.ndarray, xml: str = "", ground_dz_m: float = 0.0,
                     naming: RobotNaming = JUMPNAV_NAMING) -> WindowScene:
    """A :class:`WindowScene` of a compiled model, its window and ground geoms found by name."""
    names = [model.geom(g).name for g in range(model.ngeom)]
    window = np.array([g for g, n in enumerate(names) if n.startswith(WINDOW_PREFIX)], dtype=int)
    bars = np.array([g for g, n in enumerate(names) if n.startswith(WINDOW_PREFIX + "bar_")], dtype=int)
    ground = np.array([g for g, n in enumerate(names) if n in GROUND_NAMES], dtype=int)
    obs = np.asarray(obstacles_m, float)
    return WindowScene(model=model, window_geoms=window, bar_geoms=bars, ground_geoms=ground,
                       window_x_max_m=float(obs[:, 1].max()), ground_dz_m=ground_dz_m, xml=xml, naming=naming)
