"""Periodic gait scheduler (trot) counted in MPC steps, as Cheetah-Software's OffsetDurationGait.

A gait is a cycle of ``segments`` MPC steps; each leg starts its stance at ``offsets[leg]``
segments into the cycle and stays in stance ``durations[leg]`` segments. Because the clock is
the MPC step counter, contact changes happen exactly at MPC solves. ``standing`` has every
foot in stance all the time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.robot.params import LEGS


@dataclass(frozen=True)
class Gait:
    """A periodic contact pattern.

    Attributes:
        name: gait name.
        segments: cycle length in MPC steps.
        offsets: stance start of each leg (FL, FR, RL, RR) [MPC steps into the cycle].
        durations: stance length of each leg [MPC steps]; equal to ``segments`` for always down.
    """

    name: str
    segments: int
    offsets: tuple[int, int, int, int]
    durations: tuple[int, int, int, int]

    def __post_init__(self):
        if self.segments < 1:
            raise ParameterError(f"gait {self.name!r}: segments must be >= 1, got {self.segments}")
        if len(self.offsets) != len(LEGS) or len(self.durations) != len(LEGS):
            raise ParameterError(f"gait {self.name!r}: offsets and durations need {len(LEGS)} entries (FL, FR, RL, RR)")
        for o, d in zip(self.offsets, self.durations):
            if not (0 <= o < self.segments and 1 <= d <= self.segments):
                raise ParameterError(f"gait {self.name!r}: offset {o} / duration {d} outside a {self.segments}-step cycle")

    def contact(self, step: int) -> np.ndarray:
        """(4,) bool: which feet are in stance at MPC step ``step`` (any integer)."""
        k = step % self.segments
        return np.array([((k - o) % self.segments) < d for o, d in zip(self.offsets, self.durations)])

    def table(self, step: int, horizon: int) -> np.ndarray:
        """(horizon, 4) contact table for the MPC starting at ``step``."""
        return np.array([self.contact(step + k) for k in range(horizon)])

    def stance_phase(self, step: int, sub: float) -> np.ndarray:
        """(4,) progress through each leg's stance in [0, 1), or -1 for legs in swing.
        ``sub`` in [0, 1) is the fraction of the current MPC step elapsed."""
        return self._phase(step, sub, stance=True)

    def swing_phase(self, step: int, sub: float) -> np.ndarray:
        """(4,) progress through each leg's swing in [0, 1), or -1 for legs in stance."""
        return self._phase(step, sub, stance=False)

    def _phase(self, step: int, sub: float, stance: bool) -> np.ndarray:
        k = step % self.segments
        out = np.full(len(LEGS), -1.0)
        for i, (o, d) in enumerate(zip(self.offsets, self.durations)):
            into = (k - o) % self.segments
            if stance and into < d:
                out[i] = (into + sub) / d
            elif not stance and into >= d:
                out[i] = (into - d + sub) / (self.segments - d)
        return out

    def swing_steps(self, leg: int) -> int:
        return self.segments - self.durations[leg]

    def stance_steps(self, leg: int) -> int:
        return self.durations[leg]


def trot(segments: int = 10) -> Gait:
    """Diagonal pairs FL+RR and FR+RL, half a cycle apart, each in stance half the cycle."""
    if segments % 2:
        raise ParameterError(f"a trot needs an even number of segments, got {segments}")
    h = segments // 2
    return Gait("trot", segments, (0, h, h, 0), (h, h, h, h))


def standing(segments: int = 10) -> Gait:
    """All four feet in stance."""
    return Gait("standing", segments, (0, 0, 0, 0), (segments,) * 4)
