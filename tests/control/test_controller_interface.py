"""Both controllers offer the one interface the loops use (reset, compute, status)."""

from __future__ import annotations

import mujoco
import numpy as np

from jump_fixtures import standing_arrays, write_npz
from jumpnav.control.interface import Controller
from jumpnav.control.jump_controller import JumpController
from jumpnav.control.jump_reference import load_reference
from jumpnav.control.walking import WalkingController
from jumpnav.robot.mjcf import build_scene_model
from jumpnav.robot.params import load_params


def test_jump_and_walking_controllers_share_the_interface(tmp_path):
    params = load_params()
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    ref = load_reference(write_npz(tmp_path / "stand", standing_arrays(params)), params)
    for ctrl in (JumpController(params, ref), WalkingController(params, model)):
        assert isinstance(ctrl, Controller)
        ctrl.reset(data, 0.0)
        tau = ctrl.compute(data, 0.001)
        assert tau.shape == (12,) and np.all(np.isfinite(tau))
        assert ctrl.status in ("crouch", "stand")
