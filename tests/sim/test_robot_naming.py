"""RobotNaming: the controllers find another model's parts by name, and a wrong name is refused
with a message that names it."""

from __future__ import annotations

import dataclasses

import pytest

from jumpnav.errors import ModelError
from jumpnav.robot.mjcf import build_scene_model
from jumpnav.robot.params import load_params
from jumpnav.sim.external_robot import load_urdf
from jumpnav.sim.indexing import JUMPNAV_NAMING, RobotIndex, RobotNaming, joint_names


def test_joint_map_must_name_all_twelve_joints():
    partial = {n: n.lower() for n in joint_names()[:-1]}
    with pytest.raises(ModelError, match="RR_knee"):
        RobotNaming.from_joint_map(partial)
    full = RobotNaming.from_joint_map({n: f"x_{n}" for n in joint_names()})
    assert full.joints[0] == "x_FL_abad" and full.actuators == full.joints


def test_a_wrong_part_name_is_refused_by_name():
    model = build_scene_model(load_params())
    assert RobotIndex.from_model(model).naming == JUMPNAV_NAMING
    with pytest.raises(ModelError, match="torso"):
        RobotIndex.from_model(model, dataclasses.replace(JUMPNAV_NAMING, trunk="torso"))
    with pytest.raises(ModelError, match="not a free joint"):
        RobotIndex.from_model(model, dataclasses.replace(JUMPNAV_NAMING, root="FL_hip"))


def test_a_file_that_is_not_urdf_is_refused(tmp_path):
    bad = tmp_path / "robot.urdf"
    bad.write_bytes(b"\x00\x01 not xml")
    with pytest.raises(ModelError, match="robot.urdf"):
        load_urdf(bad)
