"""Robot–obstacle contacts: which MuJoCo contacts touch an obstacle, and their tally over a run.

The floor is not an obstacle: only contacts between a robot geom and one of the world's
obstacle geoms count.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import mujoco
import numpy as np

from jumpnav.sim.indexing import RobotIndex


def geom_masks(model: mujoco.MjModel, idx: RobotIndex, obstacle_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks over the model's geoms: (robot geoms, obstacle geoms)."""
    robot = np.zeros(model.ngeom, dtype=bool)
    robot[idx.robot_geoms] = True
    obst = np.zeros(model.ngeom, dtype=bool)
    obst[obstacle_ids] = True
    return robot, obst


def count_contacts(data: mujoco.MjData, robot: np.ndarray, obst: np.ndarray) -> tuple[int, set]:
    """Contacts between a robot geom and an obstacle geom in ``data`` (count, geom id pairs)."""
    if data.ncon == 0:
        return 0, set()
    g1 = data.contact.geom1[: data.ncon]
    g2 = data.contact.geom2[: data.ncon]
    hit = (robot[g1] & obst[g2]) | (robot[g2] & obst[g1])
    if not hit.any():
        return 0, set()
    return int(hit.sum()), {(int(min(a, b)), int(max(a, b))) for a, b in zip(g1[hit], g2[hit])}


@dataclass
class ContactTally:
    """Robot–obstacle contacts summed over the physics steps of a run: ``count`` contacts in all,
    the geom id ``pairs`` that touched, and ``steps_by_pair`` the number of physics steps each
    pair was in contact."""

    count: int = 0
    pairs: set = field(default_factory=set)
    steps_by_pair: dict = field(default_factory=dict)

    def add(self, n: int, pairs: set) -> bool:
        """Add one physics step's ``n`` contacts between ``pairs``; True when these are the run's
        first (the caller reports the first collision)."""
        if not n:
            return False
        first = self.count == 0
        for pr in pairs:
            self.steps_by_pair[pr] = self.steps_by_pair.get(pr, 0) + 1
        self.count += n
        self.pairs |= pairs
        return first

    def geom_names(self, name: Callable[[int], str]) -> list[str]:
        """The sorted names of every geom that took part in a contact."""
        return sorted({name(g) for pr in self.pairs for g in pr})

    def steps_by_pair_named(self, name: Callable[[int], str]) -> dict[str, int]:
        """``steps_by_pair`` keyed by "geomA/geomB" names, in the order of the id pairs."""
        return {"/".join(name(g) for g in pr): c for pr, c in sorted(self.steps_by_pair.items())}


def geom_namer(model: mujoco.MjModel) -> Callable[[int], str]:
    """A geom id's name in ``model`` (its id as text when it has none)."""
    return lambda g: mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or str(g)
