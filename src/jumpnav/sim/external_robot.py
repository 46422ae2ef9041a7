"""Another MuJoCo Mini Cheetah in jumpnav's window scene: a robot model somebody else wrote.

jumpnav's controllers drive any Mini Cheetah in MIT's joint convention whose parts they can
find by name (:class:`jumpnav.sim.indexing.RobotNaming`). This module puts such a model, e.g.
a URDF, into the same floor-and-window scene as jumpnav's own robot: the model keeps its own
links, masses, inertias, joint axes and collision shapes; the scene adds what a URDF does not
carry: a free joint on the trunk, one torque motor per leg joint (limits from
:class:`RobotParams`), jumpnav's payload box where jumpnav places it, and the scene's contact
settings (collision classes, contact stiffness) on the robot's geoms, so that both robots meet
the floor and the bars under the same contact model.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from jumpnav.errors import ModelError
from jumpnav.robot.mjcf import CONTACT_TIMECONST_S, ROBOT_CONAFFINITY, ROBOT_CONTYPE, to_xml
from jumpnav.robot.params import JOINTS, RobotParams
from jumpnav.sim.indexing import RobotNaming
from jumpnav.sim.jump_scene import WindowScene, scene_from_model, window_scene_mjcf

PREFIX = "robot/"
"""Prefix of every name of the attached robot in the scene."""


def load_urdf(path: Path) -> mujoco.MjSpec:
    """A URDF as an MjSpec: meshes found beside the file, visual geoms kept, static links (the
    toes) kept as bodies, and inertias that violate the triangle inequality balanced (MuJoCo
    refuses them otherwise)."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise ModelError(f"{path}: not a readable URDF: {e}") from None
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(ext, "compiler", {"meshdir": str(path.parent), "balanceinertia": "true",
                                    "discardvisual": "false", "fusestatic": "false"})
    return mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))


def external_window_scene(params: RobotParams, robot: mujoco.MjSpec, naming: RobotNaming,
                          obstacles_m: np.ndarray, window_width_m: float = 0.6) -> WindowScene:
    """The window scene of :func:`jumpnav.sim.jump_scene.window_scene_mjcf` with ``robot``
    in it instead of jumpnav's model.

    Args:
        params: jumpnav's robot, for the motors' torque limits and the payload (mass, size and
            place on the trunk's top face, ``params.body.size_m`` giving the top).
        robot: the robot's spec (see :func:`load_urdf`); its trunk body is ``naming.trunk``
            and must not have a joint yet.
        naming: the robot's names for the trunk, the 12 joints and the 4 foot geoms (the
            foot geoms are named here if the spec left them unnamed: ``naming.feet`` then
            names the bodies that carry them). ``naming.root`` and ``naming.actuators`` are
            created.
        obstacles_m: (K, 4) bars as in :func:`window_scene_mjcf`.

    Returns:
        the scene, its ``naming`` with every name prefixed by :data:`PREFIX`.
    """
    world = mujoco.MjSpec.from_string(to_xml(window_scene_mjcf(params, obstacles_m, window_width_m=window_width_m,
                                                               robot=False)))
    trunk = robot.body(naming.trunk)
    if trunk is None:
        raise ModelError(f"the robot model has no body {naming.trunk!r}")
    _name_feet(robot, naming)
    for g in _collision_geoms(robot):
        g.contype, g.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
        g.solref = [CONTACT_TIMECONST_S, 1.0]
        g.friction = [1.0, 0.005, 0.0001]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # MuJoCo's note on saving attached specs
        body = world.worldbody.add_frame().attach_body(trunk, PREFIX, "")
    body.add_freejoint(name=PREFIX + naming.root)
    if params.payload.present:
        _add_payload(body, params)
    for joint, joint_type in zip(naming.joints, JOINTS * 4):
        t = params.torque_max(joint_type)
        world.add_actuator(name=PREFIX + joint, target=PREFIX + joint, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                           ctrllimited=1, ctrlrange=[-t, t])
    prefixed = RobotNaming(joints=tuple(PREFIX + n for n in naming.joints),
                           actuators=tuple(PREFIX + n for n in naming.joints), root=PREFIX + naming.root,
                           trunk=PREFIX + naming.trunk, feet=tuple(PREFIX + n for n in naming.feet),
                           payload=PREFIX + naming.payload)
    return scene_from_model(world.compile(), obstacles_m, naming=prefixed)


def _collision_geoms(robot: mujoco.MjSpec) -> list:
    """The geoms that collide (a URDF's visual geoms come in with contype = conaffinity = 0)."""
    return [g for g in robot.geoms if g.contype or g.conaffinity]


def _name_feet(robot: mujoco.MjSpec, naming: RobotNaming) -> None:
    """Give each foot geom its name in ``naming.feet``: a geom of that name, or else the one
    collision geom of the body of that name."""
    names = {g.name for g in robot.geoms}
    for foot in naming.feet:
        if foot in names:
            continue
        body = robot.body(foot)
        geoms = [] if body is None else [g for g in _collision_geoms(robot) if g.parent.name == foot]
        if len(geoms) != 1:
            raise ModelError(f"no foot geom {foot!r} in the robot model (nor a body of that name with one geom)")
        geoms[0].name = foot


def _add_payload(trunk: mujoco.MjsBody, params: RobotParams) -> None:
    p = params.payload
    sx, sy, sz = p.size_m
    m = p.mass_kg
    b = trunk.add_body(name=PREFIX + "payload", pos=list(params.payload_center_m()), mass=m,
                       inertia=[m * (sy**2 + sz**2) / 12, m * (sx**2 + sz**2) / 12, m * (sx**2 + sy**2) / 12],
                       explicitinertial=True)
    b.add_geom(name=PREFIX + "payload", type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx / 2, sy / 2, sz / 2],
               contype=ROBOT_CONTYPE, conaffinity=ROBOT_CONAFFINITY, rgba=[0.2, 0.3, 0.8, 1])
