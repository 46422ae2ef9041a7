"""The window-shaped obstacle: two bar rectangles in the sagittal (x, z) plane.

A window is a lower bar (the sill) standing on the floor and an upper bar (the head) above
the opening, both ``depth_m`` thick along x, with their near face ``distance_m`` ahead of the
standing robot's base (whose x is 0 at rest). Paper section IV-D models each bar as a convex
set O = {y : A y <= b}; :meth:`Rect.halfspaces` gives A and b.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from jumpnav.errors import ParameterError

if TYPE_CHECKING:
    from jumpnav.robot.params import RobotParams

DEFAULT_DISTANCE_M = 0.45
"""Default distance from the standing base (x = 0) to the bars' near face [m]."""
DEFAULT_DEPTH_M = 0.05
"""Default bar thickness along x [m]."""
HEAD_BAR_HEIGHT_M = 1.0
"""Vertical size of the upper bar rectangle above the head height [m] (the wall above)."""
REACH_LEG_LENGTHS = 2.0
"""How far above its standing height a jump is tried, in leg lengths (see :func:`sill_reach_m`)."""


def _finite(name: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(f):
        raise ParameterError(f"{name} must be finite, got {v!r}")
    return f


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle [m]: xmin <= x <= xmax, zmin <= z <= zmax."""

    name: str
    xmin: float
    xmax: float
    zmin: float
    zmax: float

    def __post_init__(self):
        for k in ("xmin", "xmax", "zmin", "zmax"):
            _finite(f"{self.name}.{k}", getattr(self, k))
        if not (self.xmin < self.xmax and self.zmin < self.zmax):
            raise ParameterError(
                f"rectangle {self.name!r} must have xmin < xmax and zmin < zmax, got "
                f"x [{self.xmin}, {self.xmax}], z [{self.zmin}, {self.zmax}]")

    def halfspaces(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) with A y <= b; faces in the order +x, +z, -x, -z."""
        A = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
        b = np.array([self.xmax, self.zmax, -self.xmin, -self.zmin])
        return A, b

    def as_row(self) -> np.ndarray:
        """[xmin, xmax, zmin, zmax], the row format of ``trajectory.npz``'s ``obstacles``."""
        return np.array([self.xmin, self.xmax, self.zmin, self.zmax])


@dataclass(frozen=True)
class Window:
    """A window opening between a sill bar and a head bar [m].

    Attributes:
        sill_m: top of the lower bar above the floor [m], >= 0 (0: no lower bar).
        head_m: bottom of the upper bar above the floor [m], > sill_m; ``math.inf``: no upper bar.
        depth_m: bar thickness along x [m], > 0.
        distance_m: x of the bars' near face, from the standing base at x = 0 [m], > 0.
    """

    sill_m: float
    head_m: float
    depth_m: float = DEFAULT_DEPTH_M
    distance_m: float = DEFAULT_DISTANCE_M

    def __post_init__(self):
        sill = _finite("sill_m", self.sill_m)
        try:
            head = float(self.head_m)
        except (TypeError, ValueError):
            raise ParameterError(f"head_m must be a number, got {self.head_m!r}") from None
        if math.isnan(head) or head == -math.inf:
            raise ParameterError(f"head_m must be a height in metres or inf (no head bar), got {self.head_m!r}")
        depth = _finite("depth_m", self.depth_m)
        dist = _finite("distance_m", self.distance_m)
        if sill < 0:
            raise ParameterError(f"sill height must be >= 0 m, got {sill}")
        if head <= sill:
            raise ParameterError(f"head height ({head} m) must be above the sill height ({sill} m)")
        if depth <= 0:
            raise ParameterError(f"bar depth must be > 0 m, got {depth}")
        if dist <= 0:
            raise ParameterError(f"distance to the bar must be > 0 m, got {dist}")
        if depth > 1.0 or dist > 2.0 or (math.isfinite(head) and head > 3.0):
            raise ParameterError(
                f"window out of the jump's reach (depth {depth} m <= 1, distance {dist} m <= 2, "
                f"head {head} m <= 3 expected)")

    @property
    def x_near_m(self) -> float:
        return float(self.distance_m)

    @property
    def x_far_m(self) -> float:
        """x of the bars' far face: the robot must land past it (paper eq. 18, x_obs)."""
        return float(self.distance_m + self.depth_m)

    @property
    def has_head(self) -> bool:
        return math.isfinite(self.head_m)

    def rectangles(self) -> list[Rect]:
        """The bar rectangles: the lower bar (floor to sill) if sill > 0, the upper bar if any."""
        rects = []
        if self.sill_m > 0:
            rects.append(Rect("lower_bar", self.x_near_m, self.x_far_m, 0.0, float(self.sill_m)))
        if self.has_head:
            rects.append(Rect("upper_bar", self.x_near_m, self.x_far_m, float(self.head_m),
                              float(self.head_m) + HEAD_BAR_HEIGHT_M))
        return rects

    def obstacles_array(self) -> np.ndarray:
        """K x 4 array [xmin, xmax, zmin, zmax] of the bar rectangles."""
        rects = self.rectangles()
        return np.array([r.as_row() for r in rects]) if rects else np.zeros((0, 4))

    def slots(self) -> tuple[Rect, Rect]:
        """Exactly two rectangles (lower, upper) for the optimization problem, whose structure is
        fixed: a missing bar is replaced by a rectangle far behind the robot, which never binds."""
        far = Rect("absent_bar", -50.0, -49.0, 0.0, 1.0)
        lower = (Rect("lower_bar", self.x_near_m, self.x_far_m, 0.0, float(self.sill_m))
                 if self.sill_m > 0 else far)
        upper = (Rect("upper_bar", self.x_near_m, self.x_far_m, float(self.head_m),
                      float(self.head_m) + HEAD_BAR_HEIGHT_M) if self.has_head else far)
        return lower, upper


def sill_reach_m(params: "RobotParams") -> float:
    """The highest sill a jump is tried for [m]: the robot's standing height plus
    :data:`REACH_LEG_LENGTHS` leg lengths (hip link + knee link).

    One leg length bounds what straightening the legs adds to the body's height before take-off;
    the second is the allowance for the flight. This is a plausibility check from the robot's
    geometry, neither a proven physical limit nor the optimizer's: a window below it may still be
    infeasible (IPOPT reports it), a sill above it is refused before the NLP is built or solved.
    It grows with the legs, so the parameter file of a larger robot gets a larger reach.
    """
    return params.standing_height_m() + REACH_LEG_LENGTHS * params.leg_length_m


def check_reach(params: "RobotParams", window: Window, sill_key: str = "sill_m") -> None:
    """Raise :class:`ParameterError` naming ``sill_key`` (e.g. ``--sill``) when the window's sill
    is above :func:`sill_reach_m`."""
    reach = sill_reach_m(params)
    if window.sill_m > reach:
        raise ParameterError(
            f"{sill_key} {window.sill_m:g} m is out of the robot's reach: sills up to {reach:.2f} m are tried "
            f"(standing height {params.standing_height_m():.3f} m + {REACH_LEG_LENGTHS:g} x leg length "
            f"{params.leg_length_m:.3f} m)")
