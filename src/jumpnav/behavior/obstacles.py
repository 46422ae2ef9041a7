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
* ``sill_m``: the highest cell; ``clearance_m``: the lowest overhead clearance.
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


def refine_with_points(ob: ObstacleAhead, points: np.ndarray, min_points: int = 30,
                       quantile: float = 0.03) -> ObstacleAhead:
    """The bar's depth and its middle along the normal from the sensed points in its cells
    (the bar's top and near face, above half its height), between the ``quantile`` and
    1 - ``quantile`` of their projections (range noise spreads them). Unchanged with too few points
    or when the points would make it deeper than the cells say."""
    if points is None or len(points) < min_points:
        return ob
    p = points[points[:, 2] >= 0.5 * ob.sill_m]
    if len(p) < min_points:
        return ob
    proj = (p[:, :2] - ob.center_xy) @ ob.normal
    lo, hi = np.quantile(proj, [quantile, 1.0 - quantile])
    depth = float(hi - lo)
    if depth >= ob.depth_m:
        return ob
    center = ob.center_xy + ob.normal * 0.5 * (lo + hi)
    return ObstacleAhead(center_xy=center, normal=ob.normal, sill_m=ob.sill_m, depth_m=max(depth, 0.01),
                         clearance_m=ob.clearance_m, distance_m=ob.distance_m)


def obstacle_ahead(path_xy: np.ndarray, classes: np.ndarray, maps: NavMaps, max_distance_m: float,
                   points=None):
    """(ObstacleAhead, its cells) of the next low obstacle on the path, or (None, None).
    ``points``: a :class:`jumpnav.behavior.nav_maps.PointBuffer` to locate the bar in its cells."""
    hit = first_low_on_path(path_xy, classes, maps, max_distance_m)
    if hit is None:
        return None, None
    cell, s, d = hit
    cells = component_cells(classes, cell)
    ob = measure_obstacle(cells, maps, d, s)
    if points is not None:
        ob = refine_with_points(ob, points.in_cells(maps, cells))
    return ob, cells
