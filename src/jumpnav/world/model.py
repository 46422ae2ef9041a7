"""The world: floor bounds, start, goal and obstacles, as frozen dataclasses.

Units are metres and radians. The floor is the plane z = 0 inside ``bounds``; outside the
bounds is not traversable. Every obstacle is made of solid boxes (:class:`Solid`), which is
what the MuJoCo scene, the top view and the mapping tests use:

* :class:`Box`: one box standing on the floor.
* :class:`Window`: a frame with an opening to jump through, made of a lower bar (floor to
  ``sill``), two posts, an upper bar (its underside at ``head``) and a top frame up to
  ``height``. The opening is ``width`` wide between the posts, ``head - sill`` high.

Frames: ``yaw`` of a box is the direction of its length; ``yaw`` of a window is the
direction of travel through the opening, so the bars run across it (along yaw + pi/2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jumpnav.errors import ParameterError

WINDOW_DEFAULT_POST_M = 0.05
"""Default post width [m]."""
WINDOW_DEFAULT_TOP_M = 0.10
"""Default frame height above the head [m] (height = head + this)."""
MAP_CELL_M = 0.1
"""Cell side of the navigation maps built over a world [m]: the voxel grid's and the global
planner's default resolution (a test keeps them equal)."""
MAX_MAP_CELLS = 250_000
"""Most map cells a world's bounds may cover at :data:`MAP_CELL_M` (50 m x 50 m): the voxel
grid keeps a z histogram of several hundred bytes per cell, so larger bounds would allocate
gigabytes before the robot moves."""


def _check_finite(owner: str, **values) -> None:
    for k, v in values.items():
        arr = np.atleast_1d(np.asarray(v, dtype=float))
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"{owner}: {k} must be finite, got {v!r}")


@dataclass(frozen=True)
class Solid:
    """A solid box in the world frame.

    Attributes:
        name: geom name in the MuJoCo scene.
        center_m: (x, y, z) of its centre [m].
        half_size_m: half extents along its own x, y, z [m].
        yaw_rad: rotation about z [rad].
    """

    name: str
    center_m: tuple[float, float, float]
    half_size_m: tuple[float, float, float]
    yaw_rad: float = 0.0

    @property
    def z_bottom_m(self) -> float:
        return self.center_m[2] - self.half_size_m[2]

    @property
    def z_top_m(self) -> float:
        return self.center_m[2] + self.half_size_m[2]

    def footprint(self) -> np.ndarray:
        """(4, 2) corners of its footprint on the floor, counter-clockwise [m]."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        hx, hy = self.half_size_m[0], self.half_size_m[1]
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.center_m[:2])

    def contains_xy(self, x, y, margin_m: float = 0.0) -> np.ndarray:
        """Whether floor points (x, y) lie under the solid (its footprint grown by margin)."""
        dx = np.asarray(x, dtype=float) - self.center_m[0]
        dy = np.asarray(y, dtype=float) - self.center_m[1]
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        u, v = c * dx + s * dy, -s * dx + c * dy
        return (np.abs(u) <= self.half_size_m[0] + margin_m) & (np.abs(v) <= self.half_size_m[1] + margin_m)


@dataclass(frozen=True)
class Box:
    """A box standing on the floor.

    Attributes:
        center_m: (x, y) of its centre [m].
        size_m: (length along yaw, width, height) [m], all > 0.
        yaw_rad: direction of its length [rad].
        name: geom name (set by the loader: ``box_0``, ``box_1``, ...).
    """

    center_m: tuple[float, float]
    size_m: tuple[float, float, float]
    yaw_rad: float = 0.0
    name: str = "box"

    def __post_init__(self):
        _check_finite(f"box {self.name!r}", center=self.center_m, size=self.size_m, yaw=self.yaw_rad)
        if len(self.center_m) != 2:
            raise ParameterError(f"box {self.name!r}: center must be [x, y], got {self.center_m!r}")
        if len(self.size_m) != 3:
            raise ParameterError(f"box {self.name!r}: size must be [length, width, height], got {self.size_m!r}")
        if min(self.size_m) <= 0:
            raise ParameterError(f"box {self.name!r}: size must be > 0 in every direction, got {self.size_m!r}")

    @property
    def height_m(self) -> float:
        return float(self.size_m[2])

    def solids(self) -> tuple[Solid, ...]:
        sx, sy, sz = self.size_m
        return (Solid(self.name, (self.center_m[0], self.center_m[1], sz / 2), (sx / 2, sy / 2, sz / 2), self.yaw_rad),)


@dataclass(frozen=True)
class Window:
    """A window-shaped frame to jump through.

    Attributes:
        center_m: (x, y) of the centre of the opening [m].
        yaw_rad: direction of travel through the opening [rad].
        width_m: clear opening between the posts [m] (> 0).
        sill_m: top of the lower bar [m] (>= 0; 0 means no lower bar).
        head_m: underside of the upper bar [m] (> sill).
        depth_m: thickness of bars and posts along the direction of travel [m] (> 0).
        height_m: top of the frame [m] (> head).
        post_m: width of each post [m] (> 0).
        name: geom name prefix (set by the loader: ``window_0``, ...).
    """

    center_m: tuple[float, float]
    yaw_rad: float
    width_m: float
    sill_m: float
    head_m: float
    depth_m: float
    height_m: float
    post_m: float = WINDOW_DEFAULT_POST_M
    name: str = "window"

    def __post_init__(self):
        _check_finite(f"window {self.name!r}", center=self.center_m, yaw=self.yaw_rad, width=self.width_m,
                      sill=self.sill_m, head=self.head_m, depth=self.depth_m, height=self.height_m, post=self.post_m)
        w = f"window {self.name!r}"
        if len(self.center_m) != 2:
            raise ParameterError(f"{w}: center must be [x, y], got {self.center_m!r}")
        for key in ("width", "depth", "post"):
            v = getattr(self, f"{key}_m")
            if v <= 0:
                raise ParameterError(f"{w}: {key} must be > 0, got {v!r}")
        if self.sill_m < 0:
            raise ParameterError(f"{w}: sill must be >= 0, got {self.sill_m!r}")
        if self.head_m <= self.sill_m:
            raise ParameterError(f"{w}: head ({self.head_m!r}) must be above sill ({self.sill_m!r})")
        if self.height_m <= self.head_m:
            raise ParameterError(f"{w}: height ({self.height_m!r}) must be above head ({self.head_m!r})")

    @property
    def opening_height_m(self) -> float:
        return self.head_m - self.sill_m

    def across(self) -> np.ndarray:
        """Unit vector along the bars (yaw + pi/2)."""
        return np.array([-math.sin(self.yaw_rad), math.cos(self.yaw_rad)])

    def solids(self) -> tuple[Solid, ...]:
        """Lower bar, two posts, upper bar (thickness ``post`` or up to height) and top frame."""
        cx, cy = self.center_m
        a = self.across()
        hd, hw, p = self.depth_m / 2, self.width_m / 2, self.post_m
        bar_top = min(self.head_m + p, self.height_m)
        out = []

        def solid(name, lateral, half_lat, z0, z1):
            x, y = cx + lateral * a[0], cy + lateral * a[1]
            out.append(Solid(f"{self.name}_{name}", (x, y, (z0 + z1) / 2), (hd, half_lat, (z1 - z0) / 2), self.yaw_rad))

        if self.sill_m > 0:
            solid("lower_bar", 0.0, hw, 0.0, self.sill_m)
        solid("post_left", hw + p / 2, p / 2, 0.0, bar_top)
        solid("post_right", -(hw + p / 2), p / 2, 0.0, bar_top)
        solid("upper_bar", 0.0, hw, self.head_m, bar_top)
        if self.height_m - bar_top > 1e-9:
            solid("top_frame", 0.0, hw + p, bar_top, self.height_m)
        return tuple(out)


Obstacle = Box | Window


@dataclass(frozen=True)
class World:
    """A scene: floor bounds, start pose, goal and obstacles.

    Attributes:
        bounds_m: (xmin, ymin, xmax, ymax) of the floor [m].
        start: (x, y, yaw) of the robot [m, m, rad], inside the bounds.
        goal_m: (x, y) [m], inside the bounds.
        obstacles: boxes and windows, each with a unique name.
        payload_kg: payload carried by the robot [kg].
        name: the world's name.
        source: where it was read from (for messages).
    """

    bounds_m: tuple[float, float, float, float]
    start: tuple[float, float, float]
    goal_m: tuple[float, float]
    obstacles: tuple[Obstacle, ...] = ()
    payload_kg: float = 0.0
    name: str = "world"
    source: str = "<world>"

    def __post_init__(self):
        src = self.source
        _check_finite(src, bounds=self.bounds_m, start=self.start, goal=self.goal_m, payload_kg=self.payload_kg)
        if len(self.bounds_m) != 4:
            raise ParameterError(f"{src}: bounds must be [xmin, ymin, xmax, ymax], got {self.bounds_m!r}")
        xmin, ymin, xmax, ymax = self.bounds_m
        if not (xmax > xmin and ymax > ymin):
            raise ParameterError(f"{src}: bounds must have xmax > xmin and ymax > ymin, got {self.bounds_m!r}")
        cells = math.ceil((xmax - xmin) / MAP_CELL_M - 1e-9) * math.ceil((ymax - ymin) / MAP_CELL_M - 1e-9)
        if cells > MAX_MAP_CELLS:
            raise ParameterError(
                f"{src}: bounds {list(self.bounds_m)} cover {xmax - xmin:g} m x {ymax - ymin:g} m, "
                f"{cells:.3g} map cells of {MAP_CELL_M:g} m; at most {MAX_MAP_CELLS} cells are allowed "
                "(e.g. 50 m x 50 m)")
        if len(self.start) != 3:
            raise ParameterError(f"{src}: start must be [x, y, yaw], got {self.start!r}")
        if len(self.goal_m) != 2:
            raise ParameterError(f"{src}: goal must be [x, y], got {self.goal_m!r}")
        if not self.inside(*self.start[:2]):
            raise ParameterError(f"{src}: start {list(self.start[:2])} is outside the bounds {list(self.bounds_m)}")
        if not self.inside(*self.goal_m):
            raise ParameterError(f"{src}: goal {list(self.goal_m)} is outside the bounds {list(self.bounds_m)}")
        if self.payload_kg < 0:
            raise ParameterError(f"{src}: payload_kg must be >= 0, got {self.payload_kg!r}")
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ParameterError(f"{src}: obstacle names must be unique, got {names}")

    def inside(self, x: float, y: float) -> bool:
        xmin, ymin, xmax, ymax = self.bounds_m
        return bool(xmin <= x <= xmax and ymin <= y <= ymax)

    @property
    def boxes(self) -> tuple[Box, ...]:
        return tuple(o for o in self.obstacles if isinstance(o, Box))

    @property
    def windows(self) -> tuple[Window, ...]:
        return tuple(o for o in self.obstacles if isinstance(o, Window))

    def solids(self) -> tuple[Solid, ...]:
        """Every solid box of every obstacle, in file order."""
        return tuple(s for o in self.obstacles for s in o.solids())

    def size_m(self) -> tuple[float, float]:
        xmin, ymin, xmax, ymax = self.bounds_m
        return (xmax - xmin, ymax - ymin)
