"""pybullet_data's Mini Cheetah URDF: a model of the robot that jumpnav did not write.

The URDF ships in the ``pybullet`` wheel (installed with the test and benchmark extras); it is
read from there, nothing of it is copied into jumpnav. Its hip and knee joints turn about
(0, -1, 0) on every leg and it is driven with MIT Cheetah-Software's joint angles unchanged,
so it checks jumpnav's leg convention independently. Its own lengths: thigh 0.209 m, shank
0.18 m from the knee to the toe-ball centre (ball radius 0.015 m); its own masses (the toes
0.15 kg each, no rotors), inertias and collision meshes.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from jumpnav.errors import ModelError
from jumpnav.robot.params import LEGS
from jumpnav.sim.indexing import RobotNaming

URDF_LEG = {"FL": "fl", "FR": "fr", "RL": "hl", "RR": "hr"}
"""jumpnav leg -> the URDF's leg suffix (h for hind)."""
URDF_JOINT_MAP = {
    **{f"{leg}_abad": f"torso_to_abduct_{s}_j" for leg, s in URDF_LEG.items()},
    **{f"{leg}_hip": f"abduct_{s}_to_thigh_{s}_j" for leg, s in URDF_LEG.items()},
    **{f"{leg}_knee": f"thigh_{s}_to_knee_{s}_j" for leg, s in URDF_LEG.items()},
}
"""jumpnav joint name -> the URDF's joint name."""
URDF_NAMING = RobotNaming.from_joint_map(URDF_JOINT_MAP, root="root", trunk="body",
                                         feet=tuple(f"toe_{URDF_LEG[leg]}" for leg in LEGS))
"""The URDF's names as jumpnav's controllers take them (feet: the toe links' ball geoms)."""


def urdf_path() -> Path:
    """The URDF in the installed pybullet_data.

    Raises:
        ModelError: pybullet (which carries pybullet_data) is not installed.
    """
    try:
        import pybullet_data
    except ImportError:
        raise ModelError("pybullet_data's Mini Cheetah needs the pybullet wheel (pip install pybullet)") from None
    path = Path(pybullet_data.getDataPath()) / "mini_cheetah" / "mini_cheetah.urdf"
    if not path.is_file():
        raise ModelError(f"{path}: no Mini Cheetah URDF in this pybullet_data")
    return path


def urdf_spec() -> mujoco.MjSpec:
    """The URDF as an MjSpec (:func:`jumpnav.sim.external_robot.load_urdf`), no free joint yet."""
    from jumpnav.sim.external_robot import load_urdf
    return load_urdf(urdf_path())


def urdf_kinematic_model() -> mujoco.MjModel:
    """The URDF alone with a free joint on its trunk (for forward kinematics)."""
    spec = urdf_spec()
    spec.body("body").add_freejoint(name="root")
    return spec.compile()
