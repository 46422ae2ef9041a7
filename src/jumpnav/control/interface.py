"""The interface every jumpnav controller offers the loops that run it.

A run (:mod:`jumpnav.runs`) or the navigator resets a controller once, then at every control
tick asks it for the 12 joint torques and hands them to :meth:`jumpnav.sim.stepping.Stepper.tick`;
what the controller is doing is readable at any time, and nothing else of it is.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import mujoco
import numpy as np


@runtime_checkable
class Controller(Protocol):
    """``reset(data, t)``: begin from the robot's state now; ``compute(data, t)``: the 12 joint
    torques [N m] (FL abad .. RR knee) for the state in ``data`` at time ``t`` [s];
    ``status``: what it is doing (a mode or phase name)."""

    def reset(self, data: mujoco.MjData, t: float) -> None: ...

    def compute(self, data: mujoco.MjData, t: float) -> np.ndarray: ...

    @property
    def status(self) -> str: ...
