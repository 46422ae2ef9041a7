"""The independent Mini Cheetah model of the tests: pybullet_data's URDF
(:mod:`jumpnav.sim.pybullet_model`); the tests that use it are skipped without the wheel."""

from __future__ import annotations

import pytest

pytest.importorskip("pybullet_data")

from jumpnav.sim.pybullet_model import (URDF_JOINT_MAP, URDF_LEG, URDF_NAMING,  # noqa: E402,F401
                                        urdf_kinematic_model, urdf_spec)
