"""The locomotion state machine (paper §V-C): walk, stand or jump, and the target yaw.

On free ground the robot walks towards the global planner's waypoint with its yaw pointing at
it. When the path ahead crosses a jumpable obstacle (a window's sill: low, with room above it),
the machine asks the jump library for a verified jump for that obstacle; it then sets the yaw
perpendicular to the obstacle and holds the waypoint at the take-off point that jump needs in
front of it, walks there, stands, jumps, lands, stands, and walks on (global planning resumes).
Mode changes always pass through standing. An obstacle that no verified jump clears is returned
as ``untraversable`` (the navigator marks it for the global planner) and never jumped.

Phases (:class:`Phase`) and the locomotion mode each one commands (:class:`Mode`):
START (stand) -> WALK (walk) -> APPROACH (walk, held waypoint) -> PRE_JUMP (stand) -> JUMP
(jump) -> POST_JUMP (stand) -> WALK ... -> GOAL (stand).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum, IntEnum

import numpy as np

from jumpnav.behavior.jump_library import JumpEntry
from jumpnav.rotations import wrap_angle
from jumpnav.validation import require_positive


class Mode(IntEnum):
    """Locomotion modes, with the codes of ``log.npz``'s ``mode``."""

    STAND = 0
    WALK = 1
    JUMP = 2


class Phase(Enum):
    START = "start"
    WALK = "walk"
    APPROACH = "approach"
    PRE_JUMP = "pre_jump"
    JUMP = "jump"
    POST_JUMP = "post_jump"
    GOAL = "goal"


PHASE_MODE = {Phase.START: Mode.STAND, Phase.WALK: Mode.WALK, Phase.APPROACH: Mode.WALK,
              Phase.PRE_JUMP: Mode.STAND, Phase.JUMP: Mode.JUMP, Phase.POST_JUMP: Mode.STAND,
              Phase.GOAL: Mode.STAND}


@dataclass(frozen=True)
class ObstacleAhead:
    """A low obstacle the path crosses: ``center_xy`` [m] the middle of its crossing (e.g. the
    window opening's centre on the sill), ``normal`` unit vector of travel across it, ``sill_m``
    its height, ``depth_m`` its extent along the normal, ``clearance_m`` the free height above it
    (inf when nothing is above), ``distance_m`` along the path from the robot."""

    center_xy: np.ndarray
    normal: np.ndarray
    sill_m: float
    depth_m: float
    clearance_m: float
    distance_m: float


@dataclass(frozen=True)
class StateMachineConfig:
    """detect_distance_m: react to an obstacle this far along the path [m]; goal_tolerance_m [m];
    takeoff_tolerance_m: position error at the take-off point [m]; takeoff_yaw_tolerance_rad;
    still_speed_mps: 'standing still' below this planar speed [m/s]; settle_s: least stand time
    [s] at each mode change; approach_timeout_s: give up reaching a take-off point after [s]."""

    detect_distance_m: float = 1.5
    goal_tolerance_m: float = 0.2
    takeoff_tolerance_m: float = 0.04
    takeoff_yaw_tolerance_rad: float = math.radians(3.0)
    still_speed_mps: float = 0.08
    settle_s: float = 0.6
    approach_timeout_s: float = 20.0

    def __post_init__(self):
        require_positive(self, self.__dict__)


@dataclass(frozen=True)
class Decision:
    """What the machine commands this tick: ``mode``, ``phase``, ``waypoint_xy`` [m] and
    ``yaw_des`` [rad] for the local planner, the selected ``jump`` and its ``obstacle`` while
    preparing or jumping, ``untraversable`` an obstacle no verified jump clears, ``event`` a
    short note when the phase changed."""

    mode: Mode
    phase: Phase
    waypoint_xy: np.ndarray
    yaw_des: float
    jump: JumpEntry | None = None
    obstacle: ObstacleAhead | None = None
    untraversable: ObstacleAhead | None = None
    event: str = ""


@dataclass
class _Memory:
    phase: Phase = Phase.START
    since_s: float = 0.0
    jump: JumpEntry | None = None
    obstacle: ObstacleAhead | None = None
    takeoff_xy: np.ndarray | None = None
    takeoff_yaw: float = 0.0
    held_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))


class StateMachine:
    """``step`` once per planning tick; ``select_jump(obstacle) -> JumpEntry | None``."""

    def __init__(self, select_jump, cfg: StateMachineConfig | None = None):
        self.select_jump = select_jump
        self.cfg = cfg or StateMachineConfig()
        self.m = _Memory()

    @property
    def phase(self) -> Phase:
        return self.m.phase

    def _go(self, phase: Phase, t: float) -> str:
        old = self.m.phase
        self.m.phase = phase
        self.m.since_s = t
        return f"{old.value} -> {phase.value}"

    @staticmethod
    def takeoff_pose(obstacle: ObstacleAhead, jump: JumpEntry) -> tuple[np.ndarray, float]:
        """Where the trunk must stand, and its yaw, so that the jump's lower bar coincides with
        the obstacle: the bar's middle lies (bar_near + bar_far)/2 ahead of the start."""
        n = np.asarray(obstacle.normal, dtype=float)
        n = n / np.linalg.norm(n)
        bar_mid = 0.5 * (jump.bar_near_x_m + jump.bar_far_x_m)
        return np.asarray(obstacle.center_xy, float) - bar_mid * n, math.atan2(n[1], n[0])

    def abort(self, t: float) -> str:
        """Call off a prepared jump (e.g. its landing zone is not clear): stand, then walk on."""
        self.m.jump, self.m.obstacle = None, None
        return self._go(Phase.POST_JUMP, t)

    def step(self, t: float, pose, speed_mps: float, waypoint_xy, goal_xy,
             obstacle: ObstacleAhead | None, jump_finished: bool = False) -> Decision:
        """One tick. pose = (x, y, yaw); speed_mps planar speed; waypoint_xy from the global
        planner (None when there is no path); obstacle: the first low obstacle on the path
        ahead; jump_finished: the jump controller has landed and is standing."""
        c, m = self.cfg, self.m
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        here = np.array([x, y])
        goal = np.asarray(goal_xy, dtype=float)
        wp = here if waypoint_xy is None else np.asarray(waypoint_xy, dtype=float)
        event = ""
        untraversable = None
        still = speed_mps < c.still_speed_mps
        settled = (t - m.since_s) >= c.settle_s and still

        if m.phase in (Phase.START, Phase.POST_JUMP) and settled:
            event = self._go(Phase.WALK, t)
            m.jump, m.obstacle = None, None
        elif m.phase == Phase.GOAL and np.linalg.norm(goal - here) > 2 * c.goal_tolerance_m and settled:
            event = self._go(Phase.WALK, t)  # pushed off the goal: walk back
        elif m.phase == Phase.WALK:
            if np.linalg.norm(goal - here) < c.goal_tolerance_m:
                event = self._go(Phase.GOAL, t)
            elif obstacle is not None and obstacle.distance_m <= c.detect_distance_m:
                jump = self.select_jump(obstacle)
                if jump is None:
                    untraversable = obstacle
                else:
                    m.jump, m.obstacle = jump, obstacle
                    m.takeoff_xy, m.takeoff_yaw = self.takeoff_pose(obstacle, jump)
                    event = self._go(Phase.APPROACH, t)
        elif m.phase == Phase.APPROACH:
            err = float(np.linalg.norm(m.takeoff_xy - here))
            yaw_err = abs(wrap_angle(m.takeoff_yaw - yaw))
            if err < c.takeoff_tolerance_m and yaw_err < c.takeoff_yaw_tolerance_rad:
                event = self._go(Phase.PRE_JUMP, t)
            elif t - m.since_s > c.approach_timeout_s:
                untraversable = m.obstacle
                event = self._go(Phase.WALK, t) + " (take-off point not reached)"
                m.jump, m.obstacle = None, None
        elif m.phase == Phase.PRE_JUMP:
            err = float(np.linalg.norm(m.takeoff_xy - here))
            if err > 2 * c.takeoff_tolerance_m:
                event = self._go(Phase.APPROACH, t) + " (drifted off the take-off point)"
            elif settled:
                event = self._go(Phase.JUMP, t)
        elif m.phase == Phase.JUMP and jump_finished:
            event = self._go(Phase.POST_JUMP, t)

        if m.phase in (Phase.APPROACH, Phase.PRE_JUMP, Phase.JUMP):
            target, yaw_des = m.takeoff_xy, m.takeoff_yaw
        elif m.phase == Phase.GOAL:
            target, yaw_des = goal, yaw
        elif m.phase in (Phase.START, Phase.POST_JUMP):
            target, yaw_des = here, yaw
        else:
            target = wp
            d = wp - here
            yaw_des = math.atan2(d[1], d[0]) if np.linalg.norm(d) > 0.05 else yaw
        return Decision(PHASE_MODE[m.phase], m.phase, np.asarray(target, float).copy(), float(yaw_des),
                        m.jump, m.obstacle, untraversable, event)
