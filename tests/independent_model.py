"""pybullet_data's Mini Cheetah URDF: a model of the robot that jumpnav did not write.

The URDF ships in the ``pybullet`` wheel (a test extra); nothing of it is copied into the
project. Its hip and knee joints turn about (0, -1, 0) on every leg and it is driven with MIT
Cheetah-Software's joint angles unchanged, so it is an independent check of jumpnav's leg
convention. Its own lengths: thigh 0.209 m, shank 0.18 m from the knee to the toe-ball centre
(ball radius 0.015 m).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import pytest

from jumpnav.sim.indexing import RobotNaming

URDF_SHANK_M = 0.18
"""Knee to toe-ball centre in the URDF [m]."""
URDF_LEG = {"FL": "fl", "FR": "fr", "RL": "hl", "RR": "hr"}
"""jumpnav leg -> the URDF's leg suffix (h for hind)."""
URDF_JOINT_MAP = {
    **{f"{leg}_abad": f"torso_to_abduct_{s}_j" for leg, s in URDF_LEG.items()},
    **{f"{leg}_hip": f"abduct_{s}_to_thigh_{s}_j" for leg, s in URDF_LEG.items()},
    **{f"{leg}_knee": f"thigh_{s}_to_knee_{s}_j" for leg, s in URDF_LEG.items()},
}
"""jumpnav joint name -> the URDF's joint name."""
URDF_NAMING = RobotNaming.from_joint_map(URDF_JOINT_MAP, root="root", trunk="body",
                                         feet=tuple(f"toe_{URDF_LEG[leg]}" for leg in ("FL", "FR", "RL", "RR")))
"""The URDF's names as jumpnav's controllers take them (feet: the toe links' ball geoms)."""


def urdf_path() -> Path:
    """The URDF in the installed pybullet_data (the test is skipped without the wheel)."""
    pybullet_data = pytest.importorskip("pybullet_data")
    path = Path(pybullet_data.getDataPath()) / "mini_cheetah" / "mini_cheetah.urdf"
    if not path.exists():
        pytest.skip(f"{path} is not in this pybullet_data")
    return path


def urdf_spec() -> mujoco.MjSpec:
    from jumpnav.sim.external_robot import load_urdf
    return load_urdf(urdf_path())


def urdf_kinematic_model() -> mujoco.MjModel:
    """The URDF alone, with a free joint on its trunk (for forward kinematics)."""
    spec = urdf_spec()
    spec.body("body").add_freejoint(name="root")
    return spec.compile()
