"""jumpnav: autonomous navigation with optimized jumping for the MIT Mini Cheetah.

The public API is small; each name below is documented where it is defined.

    >>> import jumpnav
    >>> params = jumpnav.load_params().with_payload(2.25)
    >>> planar = jumpnav.PlanarModel(params)        # CasADi dynamics for optimization
    >>> model = jumpnav.build_scene_model(params)   # mujoco.MjModel of the 3D robot
"""

from jumpnav.errors import JumpnavError, ModelError, ParameterError, SolveError
from jumpnav.robot.mjcf import build_planar_twin, build_scene_model, scene_mjcf, to_xml
from jumpnav.robot.params import LEGS, JOINTS, RobotParams, load_params
from jumpnav.robot.planar import PlanarModel

__version__ = "0.1.0"

__all__ = [
    "JOINTS",
    "LEGS",
    "JumpnavError",
    "ModelError",
    "ParameterError",
    "PlanarModel",
    "RobotParams",
    "SolveError",
    "build_planar_twin",
    "build_scene_model",
    "load_params",
    "scene_mjcf",
    "to_xml",
]
