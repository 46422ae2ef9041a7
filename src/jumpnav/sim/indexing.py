"""Name-based lookup of the 3D robot's joints and actuators in a compiled MjModel.

Nothing in jumpnav remembers array positions: joints, actuators and sites are found by
their names (``FL_hip``, ``RR_knee_site``, ...). :class:`RobotIndex` resolves them once.
:class:`RobotNaming` says what those names are, so the controllers can drive any MuJoCo Mini
Cheetah in MIT's joint convention (jumpnav's own model by default, or e.g. a URDF somebody
else wrote, through a joint-name map).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from jumpnav.errors import ModelError
from jumpnav.robot.params import JOINTS, LEGS


def as_slice(ids: np.ndarray):
    """A contiguous index array as a slice (a view, cheaper to read and write every step);
    other index arrays are returned as they are."""
    ids = np.asarray(ids)
    if ids.size and np.all(np.diff(ids) == 1):
        return slice(int(ids[0]), int(ids[-1]) + 1)
    return ids


def joint_names() -> list[str]:
    """The 12 actuated joint names, FL abad .. RR knee."""
    return [f"{leg}_{j}" for leg in LEGS for j in JOINTS]


@dataclass(frozen=True)
class RobotNaming:
    """The names of a Mini Cheetah's parts in one MuJoCo model.

    Attributes:
        joints: the 12 leg joints, in jumpnav's order (FL, FR, RL, RR x abad, hip, knee).
        actuators: the 12 actuators driving them, same order.
        root: the trunk's free joint.
        trunk: the trunk body.
        feet: the 4 foot geoms, FL FR RL RR.
        payload: the payload body, if the model has one.
    """

    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    root: str = "root"
    trunk: str = "trunk"
    feet: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEGS)
    payload: str = "payload"

    def __post_init__(self):
        if len(self.joints) != 12 or len(self.actuators) != 12 or len(self.feet) != 4:
            raise ModelError("a RobotNaming needs 12 joints, 12 actuators and 4 feet")

    @classmethod
    def from_joint_map(cls, joint_map: dict[str, str], **parts) -> "RobotNaming":
        """A naming from ``{jumpnav joint name: model joint name}`` for the 12 joints; the
        actuators carry the joints' model names unless ``actuators=`` says otherwise."""
        missing = [n for n in joint_names() if n not in joint_map]
        if missing:
            raise ModelError(f"joint map lacks {', '.join(missing)}")
        joints = tuple(joint_map[n] for n in joint_names())
        return cls(joints=joints, actuators=tuple(parts.pop("actuators", joints)), **parts)


JUMPNAV_NAMING = RobotNaming(joints=tuple(joint_names()), actuators=tuple(joint_names()))
"""The names in jumpnav's own MJCF (:mod:`jumpnav.robot.mjcf`)."""


@dataclass(frozen=True)
class RobotIndex:
    """Addresses of the robot's state and actuators in one MjModel.

    Attributes:
        qpos_adr: (12,) qpos addresses of the joints, in :func:`joint_names` order.
        dof_adr: (12,) qvel addresses of the joints.
        actuator_id: (12,) actuator ids driving those joints.
        root_qpos_adr, root_dof_adr: start of the free joint's qpos (7) and qvel (6).
        trunk_body: body id of the trunk.
        robot_geoms: ids of every geom on the robot (trunk and its descendants).
        foot_geoms: (4,) ids of the foot balls, FL FR RL RR.
    """

    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_id: np.ndarray
    root_qpos_adr: int
    root_dof_adr: int
    trunk_body: int
    robot_geoms: np.ndarray
    foot_geoms: np.ndarray
    naming: RobotNaming = JUMPNAV_NAMING

    @classmethod
    def from_model(cls, model: mujoco.MjModel, naming: RobotNaming = JUMPNAV_NAMING) -> "RobotIndex":
        try:
            jids = [model.joint(n).id for n in naming.joints]
            aids = [model.actuator(n).id for n in naming.actuators]
            root = model.joint(naming.root).id
            trunk = model.body(naming.trunk).id
            feet = [model.geom(n).id for n in naming.feet]
        except KeyError as e:
            raise ModelError(f"model has no Mini Cheetah part named {e} (see RobotNaming)") from None
        if model.jnt_type[root] != mujoco.mjtJoint.mjJNT_FREE:
            raise ModelError(f"joint {naming.root!r} is not a free joint (the trunk must float)")
        for n, a, j in zip(naming.actuators, aids, jids):
            if model.actuator_trnid[a, 0] != j:
                raise ModelError(f"actuator {n!r} does not drive joint {model.joint(j).name!r}")
        robot_bodies = {trunk}
        for b in range(model.nbody):
            if model.body_parentid[b] in robot_bodies and b != 0:
                robot_bodies.add(b)
        geoms = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] in robot_bodies], dtype=int)
        return cls(
            qpos_adr=np.array([model.jnt_qposadr[j] for j in jids]),
            dof_adr=np.array([model.jnt_dofadr[j] for j in jids]),
            actuator_id=np.array(aids),
            root_qpos_adr=int(model.jnt_qposadr[root]),
            root_dof_adr=int(model.jnt_dofadr[root]),
            trunk_body=trunk,
            robot_geoms=geoms,
            foot_geoms=np.array(feet, dtype=int),
            naming=naming,
        )

    def payload_body(self, model: mujoco.MjModel) -> int | None:
        """Body id of the payload, or None when the model has none."""
        try:
            return model.body(self.naming.payload).id
        except KeyError:
            return None

    def joint_pos(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.qpos_adr]

    def joint_vel(self, data: mujoco.MjData) -> np.ndarray:
        return data.qvel[self.dof_adr]

    def set_torques(self, data: mujoco.MjData, tau: np.ndarray) -> None:
        data.ctrl[self.actuator_id] = tau
