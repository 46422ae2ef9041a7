"""A figure like the paper's Fig. 5: the occupancy map, the 2.5D height map, the clearance."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch, Polygon  # noqa: E402

from jumpnav.mapping.terrain import Cell, TerrainMaps  # noqa: E402


def _outline(ax, world) -> None:
    if world is None:
        return
    for s in world.solids():
        ax.add_patch(Polygon(s.footprint(), closed=True, fill=False, edgecolor="tab:cyan", lw=0.7, alpha=0.9))


def save_maps_figure(maps: TerrainMaps, path: str | Path, world=None, path_xy=None, title: str = "") -> Path:
    """Three panels: occupancy (0.1 m), obstacle height z_obs (0.2 m tiles), overhead clearance."""
    path = Path(path)
    ext = maps.grid.extent_m
    extent = (ext[0], ext[2], ext[1], ext[3])
    w, h = ext[2] - ext[0], ext[3] - ext[1]
    fig, axes = plt.subplots(1, 3, figsize=(min(18.0, 3 * (1.6 + 0.55 * w)), 1.8 + 0.55 * h * (1 if w > h else 1.2)),
                             constrained_layout=True)
    occ = np.zeros(maps.occupancy.shape)
    occ[maps.occupancy == Cell.UNKNOWN] = 1
    occ[maps.occupancy == Cell.OCCUPIED] = 2
    cmap = ListedColormap(["#f4f4f4", "#b9b9c8", "#202020"])
    ax = axes[0]
    ax.imshow(occ, origin="lower", extent=extent, cmap=cmap, vmin=0, vmax=2, interpolation="nearest")
    ax.legend(handles=[Patch(color="#f4f4f4", ec="0.5", label="free"), Patch(color="#b9b9c8", label="unknown"),
                       Patch(color="#202020", label=f"> {maps.params.jumpable_height_m:.2f} m")],
              loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_title(f"occupancy ({maps.grid.resolution_m:.1f} m)")
    text = maps.tiles.extent_m
    textent = (text[0], text[2], text[1], text[3])
    hmax = float(np.nanmax(maps.height)) if np.isfinite(maps.height).any() else 1.0
    hm = np.ma.masked_invalid(maps.height)
    cm_h = plt.get_cmap("Greys").with_extremes(bad="#dfe6f0")
    im = axes[1].imshow(hm, origin="lower", extent=textent, cmap=cm_h, vmin=0, vmax=max(hmax, 0.2), interpolation="nearest")
    fig.colorbar(im, ax=axes[1], shrink=0.8, label="z_obs [m]")
    axes[1].set_title(f"2.5D obstacle height ({maps.tiles.resolution_m:.1f} m tiles)")
    c = maps.clearance.copy()
    none = np.isinf(c)
    cm_c = plt.get_cmap("viridis").with_extremes(bad="#dfe6f0")
    cmask = np.ma.masked_invalid(np.where(none, np.nan, c))
    axes[2].imshow(np.ma.masked_where(~none, np.ones_like(c)), origin="lower", extent=textent,
                   cmap=ListedColormap(["#fbfbfb"]), interpolation="nearest")
    im = axes[2].imshow(cmask, origin="lower", extent=textent, cmap=cm_c, vmin=0, interpolation="nearest",
                        vmax=max(1.0, float(np.nanmax(cmask)) if cmask.count() else 1.0))
    fig.colorbar(im, ax=axes[2], shrink=0.8, label="clearance [m]")
    axes[2].set_title("overhead clearance (white: none)")
    for ax in axes:
        _outline(ax, world)
        if path_xy is not None and len(path_xy):
            p = np.asarray(path_xy)
            ax.plot(p[:, 0], p[:, 1], "-", color="tab:orange", lw=1.0, alpha=0.8)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    if title:
        fig.suptitle(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
