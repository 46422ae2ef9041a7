"""Seeded navigation worlds for the benchmark: a wall across the room with a window in it (various
sills, heads and wall angles), boxes to walk around, random start yaws. In a "window-only" world
the wall spans the room, so the window is the only passage; in an "open" world the wall leaves a
gap at one end that the robot can walk through.
"""

from __future__ import annotations

import math

import numpy as np

from jumpnav.world import Box, Window, World

WALL_THICKNESS_M = 0.10
WALL_HEIGHT_M = 1.0


def generate_world(seed: int, window_only: bool | None = None, payload_kg: float = 0.0,
                   sill_range_m=(0.06, 0.13), head_range_m=(0.50, 0.70)) -> World:
    """One world from ``seed`` (a window-only world with probability 0.7 unless given)."""
    rng = np.random.default_rng(seed)
    if window_only is None:
        window_only = bool(rng.random() < 0.7)
    L, W = float(rng.uniform(6.0, 8.0)), float(rng.uniform(3.5, 5.0))
    wx = L * float(rng.uniform(0.45, 0.6))
    wy = W * float(rng.uniform(0.35, 0.65))
    yaw = math.radians(float(rng.uniform(-20.0, 20.0)))  # direction of travel through the window
    width, post = 0.70, 0.05
    sill = round(float(rng.uniform(*sill_range_m)), 3)
    head = round(float(rng.uniform(*head_range_m)), 3)
    window = Window(center_m=(wx, wy), yaw_rad=yaw, width_m=width, sill_m=sill, head_m=head, depth_m=0.05,
                    height_m=WALL_HEIGHT_M, post_m=post, name="window_0")
    across = np.array([-math.sin(yaw), math.cos(yaw)])
    obstacles: list = [window]
    # wall pieces either side of the window, along `across`
    half_open = width / 2 + post
    reach = [(-1, (wy - 0.0) / max(abs(across[1]), 1e-6)), (+1, (W - wy) / max(abs(across[1]), 1e-6))]
    gap_side = int(rng.integers(0, 2))
    for i, (side, dist) in enumerate(reach):
        length = dist - half_open + 0.3
        if not window_only and i == gap_side:
            length = max(0.3, dist - half_open - 1.7)  # leave a walkable gap at this end
        c = np.array([wx, wy]) + side * across * (half_open + length / 2)
        obstacles.append(Box(center_m=(float(c[0]), float(c[1])), size_m=(WALL_THICKNESS_M, float(length), WALL_HEIGHT_M),
                             yaw_rad=yaw, name=f"wall_{i}"))
    start = (0.8, float(rng.uniform(0.8, W - 0.8)), float(rng.uniform(-math.pi, math.pi)))
    goal = (L - 0.8, float(rng.uniform(0.8, W - 0.8)))
    # boxes to walk around, kept clear of the start, the goal and the window's approach
    n_boxes = int(rng.integers(1, 4))
    k = 0
    for _ in range(40):
        if k >= n_boxes:
            break
        bx = float(rng.uniform(1.6, wx - 1.0)) if k % 2 == 0 else float(rng.uniform(wx + 1.0, L - 1.6))
        by = float(rng.uniform(0.5, W - 0.5))
        size = (float(rng.uniform(0.3, 0.7)), float(rng.uniform(0.3, 0.9)), float(rng.uniform(0.4, 0.8)))
        p = np.array([bx, by])
        clear = min(np.linalg.norm(p - start[:2]), np.linalg.norm(p - goal)) > 1.3
        rel = p - np.array([wx, wy])
        along = rel @ np.array([math.cos(yaw), math.sin(yaw)])
        near_window = abs(along) < 1.6 and abs(rel @ across) < 1.6
        near_wall = abs(along) < (0.9 if window_only else 1.8)
        apart = all(np.linalg.norm(p - np.array(b.center_m)) > 1.2 for b in obstacles if isinstance(b, Box)
                    and b.name.startswith("box"))
        if clear and apart and not near_window and not near_wall:
            obstacles.append(Box(center_m=(bx, by), size_m=size, yaw_rad=float(rng.uniform(0, math.pi)),
                                 name=f"box_{k}"))
            k += 1
    kind = "window-only" if window_only else "open"
    return World(bounds_m=(0.0, 0.0, L, W), start=start, goal_m=goal, obstacles=tuple(obstacles),
                 payload_kg=payload_kg, name=f"gen-{seed}-{kind}", source=f"<generated seed {seed}>")


def is_window_only(world: World) -> bool:
    return world.name.endswith("window-only")
