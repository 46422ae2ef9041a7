"""Top view of a world (matplotlib): bounds, obstacles coloured by height, start and goal."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402

from jumpnav.world.model import Box, World  # noqa: E402


def draw_world(ax, world: World, labels: bool = True) -> None:
    """Draw ``world`` from above into ``ax`` (equal aspect, metres)."""
    xmin, ymin, xmax, ymax = world.bounds_m
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, facecolor="0.96", edgecolor="0.2", lw=1.5))
    solids = world.solids()
    zmax = max([s.z_top_m for s in solids] + [1.0])
    cmap, norm = plt.get_cmap("copper_r"), Normalize(0.0, zmax)
    for o in world.obstacles:
        for s in sorted(o.solids(), key=lambda s: s.z_top_m):
            face = cmap(norm(s.z_top_m)) if isinstance(o, Box) else (0.25, 0.55, 0.75, 0.9)
            ax.add_patch(Polygon(s.footprint(), closed=True, facecolor=face, edgecolor="0.15", lw=0.6))
        if labels:
            if isinstance(o, Box):
                dark = norm(o.height_m) > 0.45
                ax.annotate(f"{o.height_m:.2f} m", o.center_m, ha="center", va="center", fontsize=7,
                            color="w" if dark else "0.1")
            else:
                c = o.center_m
                d = 0.25
                ax.annotate("", xy=(c[0] + d * math.cos(o.yaw_rad), c[1] + d * math.sin(o.yaw_rad)),
                            xytext=(c[0] - d * math.cos(o.yaw_rad), c[1] - d * math.sin(o.yaw_rad)),
                            arrowprops=dict(arrowstyle="->", color="tab:blue", lw=1.2))
                a = o.across() * (o.width_m / 2 + o.post_m + 0.08)
                ax.annotate(f"window\nsill {o.sill_m:.2f}\nhead {o.head_m:.2f}", (c[0] + a[0], c[1] + a[1]),
                            ha="center", va="center", fontsize=6.5, color="tab:blue",
                            bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.8))
    x, y, yaw = world.start
    ax.plot([x], [y], "o", color="tab:green", ms=8, zorder=5)
    ax.annotate("", xy=(x + 0.35 * math.cos(yaw), y + 0.35 * math.sin(yaw)), xytext=(x, y),
                arrowprops=dict(arrowstyle="->", color="tab:green", lw=2), zorder=5)
    ax.plot([world.goal_m[0]], [world.goal_m[1]], "*", color="tab:red", ms=14, zorder=5)
    if labels:
        ax.annotate("start", (x, y - 0.25), ha="center", fontsize=8, color="tab:green")
        ax.annotate("goal", (world.goal_m[0], world.goal_m[1] - 0.3), ha="center", fontsize=8, color="tab:red")
    pad = 0.05 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def save_top_view(world: World, path: str | Path, dpi: int = 130) -> Path:
    """Write the top view of ``world`` as a PNG (the folder of ``path`` must exist)."""
    path = Path(path)
    w, h = world.size_m()
    fig, ax = plt.subplots(figsize=(min(12.0, 2.0 + 0.9 * w), min(9.0, 1.5 + 0.9 * h)))
    draw_world(ax, world)
    solids = world.solids()
    zmax = max([s.z_top_m for s in solids] + [1.0])
    sm = plt.cm.ScalarMappable(cmap=plt.get_cmap("copper_r"), norm=Normalize(0.0, zmax))
    fig.colorbar(sm, ax=ax, label="box height [m]", shrink=0.8)
    nb, nw = len(world.boxes), len(world.windows)
    ax.set_title(f"{world.name}: {nb} box{'es' if nb != 1 else ''}, {nw} window{'s' if nw != 1 else ''}")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
