"""Figures of a navigation run: Fig. 5-like snapshots and the run seen from above."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from jumpnav.behavior.nav_maps import LOW, TALL  # noqa: E402

BODY_L, BODY_W = 0.38, 0.30  # footprint drawn for the robot [m]
CAPTIONS = {"a_walk": "(a) walking around an obstacle", "b_prepare": "(b) preparing to jump",
            "c_flight": "(c) in flight through the window", "d_after": "(d) walking on to the goal",
            "e_end": "(e) end of the run"}
MODE_NAMES = {0: "stand", 1: "walk", 2: "jump"}
MODE_COLORS = {0: "#7f7f7f", 1: "#1f77b4", 2: "#d62728"}


def _robot(ax, pose, color="red"):
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.array([[BODY_L / 2, BODY_W / 2], [-BODY_L / 2, BODY_W / 2], [-BODY_L / 2, -BODY_W / 2],
                    [BODY_L / 2, -BODY_W / 2]])
    pts = pts @ np.array([[c, s], [-s, c]]) + [x, y]
    ax.add_patch(Polygon(pts, closed=True, fc=color, ec="black", lw=0.8, alpha=0.85, zorder=5))
    ax.plot([x, x + 0.25 * c], [y, y + 0.25 * s], color="black", lw=1.2, zorder=6)


def _class_image(snap):
    """0 unknown, 1 free, 2 low (jumpable), 3 tall."""
    img = np.ones(snap.classes.shape, dtype=int)
    img[snap.classes == LOW] = 2
    img[snap.classes == TALL] = 3
    img[~snap.maps.known] = 0
    return img


def draw_snapshot(ax, snap, world) -> None:
    cmap = ListedColormap(["#d9d9d9", "#ffffff", "#fdae61", "#404040"])
    m = snap.maps
    h, w = snap.classes.shape
    x0, y0 = m.origin_m
    ext = [x0, x0 + w * m.resolution_m, y0, y0 + h * m.resolution_m]
    ax.imshow(_class_image(snap), origin="lower", extent=ext, cmap=cmap, vmin=0, vmax=3, interpolation="nearest")
    if len(snap.path):
        ax.plot(snap.path[:, 0], snap.path[:, 1], color="#2ca02c", lw=2, label="global path")
    if len(snap.local_plan):
        ax.plot(snap.local_plan[:, 0], snap.local_plan[:, 1], ".", color="#e6c200", ms=3, label="local plan")
    wp = snap.waypoint
    ax.plot(*wp, "o", color="#2ca02c", mec="black", ms=7, zorder=7, label="waypoint")
    ax.arrow(wp[0], wp[1], 0.3 * math.cos(snap.yaw_des), 0.3 * math.sin(snap.yaw_des), color="#2ca02c",
             width=0.02, zorder=7)
    _robot(ax, snap.pose)
    ax.plot(*world.start[:2], "o", color="red", ms=8, mec="black")
    ax.plot(*world.goal_m, "o", color="gold", ms=10, mec="black")
    ax.set_xlim(world.bounds_m[0], world.bounds_m[2])
    ax.set_ylim(world.bounds_m[1], world.bounds_m[3])
    ax.set_aspect("equal")
    ax.set_title(f"{CAPTIONS.get(snap.label, snap.label)}\nt = {snap.t:.1f} s, mode {MODE_NAMES[snap.mode]}",
                 fontsize=9)
    ax.tick_params(labelsize=7)


def snapshots_figure(snaps, world, path: Path) -> Path | None:
    order = [s for s in sorted(snaps, key=lambda s: s.label) if s.label != "e_end" or len(snaps) < 4]
    order = order[:4]
    if not order:
        return None
    fig, axes = plt.subplots(1, len(order), figsize=(4.2 * len(order), 3.8), squeeze=False)
    for ax, s in zip(axes[0], order):
        draw_snapshot(ax, s, world)
    axes[0][0].legend(loc="lower left", fontsize=7, framealpha=0.8)
    fig.suptitle(f"{world.name}: map (white free, orange jumpable, dark untraversable, grey unknown),\n"
                 "global path (green), local plan (yellow), waypoint and its yaw (green), robot (red)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def topview_figure(world, log: dict, summary: dict, events: list, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 8 * (world.size_m()[1] / world.size_m()[0]) + 0.8))
    xmin, ymin, xmax, ymax = world.bounds_m
    ax.add_patch(Polygon([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], fill=False, ec="black", lw=1.5))
    for s in world.solids():
        low = s.z_top_m <= 0.4 and s.z_bottom_m < 0.01 and "lower_bar" in s.name
        ax.add_patch(Polygon(s.footprint(), closed=True, fc="#fdae61" if low else "#8c6d4f", ec="black", lw=0.5,
                             alpha=0.9 if s.z_bottom_m < 0.01 else 0.3))
    p, mode = log["base_pos"], log["mode"]
    if len(p):
        for m in (0, 1, 2):
            sel = mode == m
            if sel.any():
                ax.scatter(p[sel, 0], p[sel, 1], s=2, color=MODE_COLORS[m], label=MODE_NAMES[m])
        step = max(1, len(p) // 12)
        for i in range(0, len(p), step):
            yaw = log["base_rpy"][i, 2]
            ax.arrow(p[i, 0], p[i, 1], 0.15 * math.cos(yaw), 0.15 * math.sin(yaw), width=0.01, color="black")
    ax.plot(*world.start[:2], "o", color="red", ms=9, mec="black", label="start")
    ax.plot(*world.goal_m, "o", color="gold", ms=11, mec="black", label="goal")
    ax.add_patch(plt.Circle(world.goal_m, 0.3, fill=False, ls="--", ec="goldenrod"))
    ax.set_xlim(xmin - 0.2, xmax + 0.2)
    ax.set_ylim(ymin - 0.2, ymax + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ok = "reached the goal" if summary.get("reached_goal") else f"did not reach the goal ({summary.get('reason')})"
    ax.set_title(f"{world.name}: {ok}\n{summary.get('jumps', 0)} jump(s), {summary.get('collisions', 0)} collisions, "
                 f"{summary.get('falls', 0)} falls, {summary.get('path_length_m', 0):.1f} m in "
                 f"{summary.get('sim_time_s', 0):.1f} s", fontsize=10)
    leg = ax.legend(loc="upper left", fontsize=8)
    for h in leg.legend_handles:
        if hasattr(h, "set_sizes"):
            h.set_sizes([30])
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
