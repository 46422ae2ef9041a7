"""The low obstacle the global path crosses next, measured from the map.

Along the path from the robot, the first cell classified LOW (see
:func:`jumpnav.behavior.nav_maps.classify`) starts the search; its 8-connected component of LOW
cells is the obstacle (a window's sill is bounded by its posts, which are TALL). From the
component's cell centres:

* the crossing direction ``normal``: perpendicular to the component's principal axis when it
  is elongated (a bar), else the path's direction; pointing along the path;
* ``center_xy``: the centroid (the middle of the opening, on the bar);
* ``depth_m``: the extent of the cell centres along the normal plus half a cell (a bar seen in
  one column of cells measures 0.05 m at 0.1 m cells). Where the bar lies inside its cells is not
  known to better than a cell: that uncertainty (at most half a cell less half the bar's depth) is
  taken by the jump's own clearance margin (the optimizer's d_min and the clearance measured in
  its MuJoCo verification), not by a deeper requested bar;
* ``sill_m``: the highest cell (an upper bound: the maximum of noisy returns, rounded up to 1 cm),
  refined by :func:`refine_with_points` to a high quantile of the sensed points on the bar;
  ``clearance_m``: the lowest overhead clearance.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from jumpnav.behavior.nav_maps import LOW, NavMaps
from jumpnav.behavior.state_machine import ObstacleAhead

ELONGATION = 2.0  # principal-axis std ratio above which a component counts as a bar [-]


def first_low_on_path(path_xy: np.ndarray, classes: np.ndarray, maps: NavMaps, max_distance_m: float):
    """(cell, arc length [m], path direction) of the first LOW cell along the path within
    ``max_distance_m``, or None."""
    p = np.asarray(path_xy, float)
    if len(p) < 2:
        return None
    seg = np.diff(p, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    s0 = 0.0
    step = maps.resolution_m / 3
    for a, d, L in zip(p[:-1], seg, seg_len):
        if L <= 0:
            continue
        for u in np.arange(0.0, L, step):
            if s0 + u > max_distance_m:
                return None
            x, y = a + d * (u / L)
            r, c = maps.cell_of(x, y)
            if 0 <= r < classes.shape[0] and 0 <= c < classes.shape[1] and classes[r, c] == LOW:
                return (r, c), s0 + u, d / L
        s0 += L
    return None


def component_cells(classes: np.ndarray, cell) -> np.ndarray:
    """Cells (K, 2) of the 8-connected LOW component containing ``cell``."""
    lab, _ = ndimage.label(classes == LOW, structure=np.ones((3, 3), bool))
    k = lab[cell]
    return np.argwhere(lab == k)


def measure_obstacle(cells: np.ndarray, maps: NavMaps, path_dir: np.ndarray, distance_m: float) -> ObstacleAhead:
    xy = maps.centers(cells)
    center = xy.mean(axis=0)
    d = np.asarray(path_dir, float) / max(np.linalg.norm(path_dir), 1e-12)
    normal = d
    if len(xy) >= 3:
        cov = np.cov((xy - center).T)
        w, v = np.linalg.eigh(cov)
        if w[1] > 0 and math.sqrt(max(w[1], 0) / max(w[0], 1e-12)) > ELONGATION:
            axis = v[:, 1]
            normal = np.array([-axis[1], axis[0]])
    if normal @ d < 0:
        normal = -normal
    proj = (xy - center) @ normal
    depth = float(proj.max() - proj.min() + 0.5 * maps.resolution_m)
    center = center + normal * 0.5 * (proj.max() + proj.min())
    h = maps.height[cells[:, 0], cells[:, 1]]
    c = maps.clearance[cells[:, 0], cells[:, 1]]
    c = c[np.isfinite(c)]
    return ObstacleAhead(center_xy=center, normal=normal, sill_m=float(np.nanmax(h)), depth_m=depth,
                         clearance_m=float(c.min()) if len(c) else math.inf, distance_m=float(distance_m))


SILL_QUANTILE = 0.95
"""The quantile of a frame's z on a bar taken as that frame's bar top (see :func:`refine_with_points`)."""
NEAR_RANGE_M = 1.6
"""Points taken from farther than this (horizontally) measure a bar only when too few nearer ones exist [m]."""


def bar_top(z: np.ndarray, frame: np.ndarray | None = None, quantile: float = SILL_QUANTILE,
            min_frame_points: int = 10) -> float:
    """The top of a bar from the z [m] of the sensed points on it (its top and near face).

    Per depth frame, the ``quantile`` of its points' z (the top is a horizontal surface most of a
    frame's returns on the bar hit, so a high quantile is that surface and a few stray high
    returns do not move it); the bar top is the median over the frames with at least
    ``min_frame_points`` points, which rejects the tracking camera's per-frame position and tilt
    noise (every point of a frame is lifted or lowered together). Without frame numbers (or too
    few points per frame), the quantile of all points."""
    z = np.asarray(z, float)
    if frame is not None and len(frame) == len(z):
        tops = []
        for f in np.unique(frame):
            zf = z[frame == f]
            if len(zf) >= min_frame_points:
                tops.append(np.quantile(zf, quantile))
        if len(tops) >= 3:
            return float(np.median(tops))
    return float(np.quantile(z, quantile))


HEAD_QUANTILE = 0.03
"""The quantile of the sensed z on an upper bar taken as its underside (see :func:`refine_head`)."""


def refine_head(ob: ObstacleAhead, points: np.ndarray, min_points: int = 30,
                quantile: float = HEAD_QUANTILE, band_m: float = 0.10) -> ObstacleAhead:
    """The overhead clearance (the upper bar's underside) from the sensed points in the
    obstacle's cells within ``band_m`` above the map's clearance: their ``quantile`` (a low one:
    most of them are on the bar's face above its underside, which only a few frames see, so
    there is no per-frame median as for the sill). The map's clearance is the lowest return of
    the cells rounded down to 1 cm, biased low by the same noise that biases the sill high
    (0.58 m for the paper's 0.60 m head in the closed loop); this estimate is never below it.
    ``points``: (K, 5) as :class:`jumpnav.behavior.nav_maps.PointBuffer` gives them. Unchanged
    with too few points or no overhead surface."""
    if points is None or len(points) < min_points or not math.isfinite(ob.clearance_m):
        return ob
    points = np.asarray(points, float)
    p = points[(points[:, 2] >= ob.clearance_m) & (points[:, 2] <= ob.clearance_m + band_m)]
    if len(p) < min_points:
        return ob
    head = max(ob.clearance_m, float(np.quantile(p[:, 2], quantile)))
    return ObstacleAhead(center_xy=ob.center_xy, normal=ob.normal, sill_m=ob.sill_m, depth_m=ob.depth_m,
                         clearance_m=head, distance_m=ob.distance_m)


def refine_with_points(ob: ObstacleAhead, points: np.ndarray, min_points: int = 30,
                       quantile: float = 0.03, near_range_m: float = NEAR_RANGE_M) -> ObstacleAhead:
    """The bar's top, depth and middle along the normal from the sensed points in its cells
    (the bar's top and near face, above half its height). ``points``: (K, 3) x, y, z or (K, 5)
    x, y, z, range from the sensor, frame number (:class:`jumpnav.behavior.nav_maps.PointBuffer`);
    with ranges, only the points taken from within ``near_range_m`` are used when there are at
    least ``min_points`` of them (the range noise grows with the square of the distance).

    * sill: :func:`bar_top`, not above the map's sill. The map's height is the maximum over every
      return of a cell, rounded up to the voxel grid's 1 cm z bins; with the cameras' range noise
      and the tracking camera's position and tilt noise (a 0.002 rad pitch error lifts a return
      3 m away by 6 mm) the highest of thousands of returns sits several standard deviations above
      the surface: the map read the paper's 0.13 m sill as 0.14-0.15 m, too high for any verified
      jump with the 2.25 kg payload. The tracking camera's slow z drift (0.002 m/sqrt(m) travelled)
      is not rejected: it shifts the measured sill by a few millimetres, either way;
    * depth and middle: between the ``quantile`` and 1 - ``quantile`` of their projections on the
      normal (range noise spreads them); unchanged when the points would make it deeper than the
      cells say.

    Unchanged with too few points."""
    if points is None or len(points) < min_points:
        return ob
    points = np.asarray(points, float)
    p = points[(points[:, 2] >= 0.5 * ob.sill_m) & (points[:, 2] <= ob.sill_m)]
    if points.shape[1] >= 5:
        near = p[p[:, 3] <= near_range_m]
        if len(near) >= min_points:
            p = near
    if len(p) < min_points:
        return ob
    sill = min(ob.sill_m, bar_top(p[:, 2], p[:, 4] if p.shape[1] >= 5 else None))
    proj = (p[:, :2] - ob.center_xy) @ ob.normal
    lo, hi = np.quantile(proj, [quantile, 1.0 - quantile])
    depth = float(hi - lo)
    center, depth_out = ob.center_xy, ob.depth_m
    if depth < ob.depth_m:
        center = ob.center_xy + ob.normal * 0.5 * (lo + hi)
        depth_out = max(depth, 0.01)
    return ObstacleAhead(center_xy=center, normal=ob.normal, sill_m=sill, depth_m=depth_out,
                         clearance_m=ob.clearance_m, distance_m=ob.distance_m)


def obstacle_ahead(path_xy: np.ndarray, classes: np.ndarray, maps: NavMaps, max_distance_m: float,
                   points=None, overhead_points=None):
    """(ObstacleAhead, its cells) of the next low obstacle on the path, or (None, None).
    ``points``: a :class:`jumpnav.behavior.nav_maps.PointBuffer` of low points to locate the bar in
    its cells and measure its top; ``overhead_points``: one of higher points to measure the
    clearance above it."""
    hit = first_low_on_path(path_xy, classes, maps, max_distance_m)
    if hit is None:
        return None, None
    cell, s, d = hit
    cells = component_cells(classes, cell)
    ob = measure_obstacle(cells, maps, d, s)
    if points is not None:
        ob = refine_with_points(ob, points.in_cells(maps, cells))
    if overhead_points is not None:
        ob = refine_head(ob, overhead_points.in_cells(maps, cells))
    return ob, cells
