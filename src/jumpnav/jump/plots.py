"""Figures of an optimized jump: a Fig. 6-like plot of the joints, and a side-view GIF.

Both use matplotlib with the Agg backend; the GIF is written with Pillow.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from PIL import Image  # noqa: E402

from jumpnav.jump.geometry import BodyOutline, rot  # noqa: E402
from jumpnav.jump.phases import PHASES  # noqa: E402
from jumpnav.jump.trajectory import Trajectory  # noqa: E402
from jumpnav.jump.verify import robot_shapes  # noqa: E402
from jumpnav.robot.params import RobotParams  # noqa: E402
from jumpnav.robot.planar import PlanarModel  # noqa: E402

PHASE_COLOURS = ("#dde8f5", "#fbe8cf", "#e2f2dc", "#efe0f2")


def _shade_phases(ax, traj: Trajectory):
    for ph in PHASES:
        m = traj.phase == ph.number
        if not np.any(m):
            continue
        idx = np.nonzero(m)[0]
        t0 = traj.t[idx[0]]
        t1 = traj.t[min(idx[-1] + 1, len(traj.t) - 1)]
        ax.axvspan(t0, t1, color=PHASE_COLOURS[ph.number - 1], zorder=0, lw=0)


def plot_joints(traj: Trajectory, params: RobotParams, path: str | Path, title: str = "") -> Path:
    """Joint angles, speeds and torques of the front and back leg (like the paper's Fig. 6),
    with the phases shaded and the limits dashed (torque: the torque-speed curve)."""
    s = traj.sample_1ms()
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    lim = params.limits
    for col, (leg, off) in enumerate((("front", 3), ("back", 5))):
        for row, (key, unit) in enumerate((("q", "rad"), ("qd", "rad/s"), ("tau", "N m"))):
            ax = axes[row, col]
            _shade_phases(ax, traj)
            for k, (joint, colour) in enumerate((("hip", "C0"), ("knee", "C3"))):
                if key == "tau":
                    y = s["tau"][:, off - 3 + k]
                    lo, hi = params.torque_limits_at_speed(joint, s["qd"][:, off + k])
                    ax.plot(s["t"], 2 * np.asarray(hi), "--", color=colour, lw=0.8, alpha=0.7)
                    ax.plot(s["t"], 2 * np.asarray(lo), "--", color=colour, lw=0.8, alpha=0.7)
                else:
                    y = s[key][:, off + k]
                    if key == "q":
                        for b in lim.range(joint):
                            ax.axhline(b, ls="--", color=colour, lw=0.8, alpha=0.5)
                    else:
                        for b in (-lim.speed_max(joint), lim.speed_max(joint)):
                            ax.axhline(b, ls="--", color=colour, lw=0.8, alpha=0.5)
                ax.plot(s["t"], y, color=colour, lw=1.6, label=f"{joint}")
            if key == "q":
                ax.set_ylim(min(s["q"][:, off:off + 2].min(), 0) - 0.5, s["q"][:, off:off + 2].max() + 0.5)
            elif key == "qd":
                m = np.abs(s["qd"][:, off:off + 2]).max() * 1.3 + 1
                ax.set_ylim(-m, m)
            else:
                m = np.abs(s["tau"][:, off - 3:off - 1]).max() * 1.3 + 2
                ax.set_ylim(-m, m)
            ax.set_ylabel(f"{leg} {key.replace('tau', 'torque')} [{unit}]")
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(f"{leg} leg (lumped)")
                ax.legend(loc="upper right", fontsize=8)
            if row == 2:
                ax.set_xlabel("time [s]")
    names = [f"{p.number} {p.name.replace('_', ' ')}" for p in PHASES]
    handles = [Rectangle((0, 0), 1, 1, color=c) for c in PHASE_COLOURS]
    fig.legend(handles, names, loc="lower center", ncol=4, frameon=False)
    fig.suptitle(title or "optimized jump: joints of the planar model (limits dashed)")
    fig.tight_layout(rect=(0, 0.04, 1, 0.97))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_robot(ax, model: PlanarModel, outline: BodyOutline, q: np.ndarray, link_radius_m: float,
               colour="C0", alpha=1.0):
    """The planar robot at q, drawn as the very shapes the independent check measures: trunk and
    payload boxes, links as buffered segments, feet as discs."""
    for name, shp in robot_shapes(model, outline, q, link_radius_m).items():
        fc = "#8c6d46" if name == "payload" else (colour if name == "trunk" else "#404040")
        ax.add_patch(MplPolygon(np.asarray(shp.exterior.coords), closed=True, fc=fc, ec="k",
                                lw=0.6, alpha=alpha))


def animate(traj: Trajectory, params: RobotParams, boxes: np.ndarray | None, path: str | Path,
            link_radius_m: float = 0.02, frame_s: float = 0.02, title: str = "") -> Path:
    """Side-view GIF of the jump: bars, robot, its optimized bounding box, the trace of the base."""
    model = PlanarModel(params)
    outline = BodyOutline.from_params(params)
    times = np.arange(traj.t[0], traj.t[-1] + 1e-9, frame_s)
    s = traj.sample(times)
    xlo = min(traj.points[:, :, 0].min(), traj.q[:, 0].min() - 0.25) - 0.1
    xhi = max(traj.points[:, :, 0].max(), traj.q[:, 0].max() + 0.25) + 0.1
    zhi = max(traj.points[:, :, 1].max() + 0.25, 0.8)
    frames = []
    fig, ax = plt.subplots(figsize=(8, 8 * zhi / (xhi - xlo) * 0.9 + 0.8))
    for k, t in enumerate(times):
        ax.clear()
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(-0.03, zhi)
        ax.set_aspect("equal")
        ax.axhspan(-0.05, 0.0, color="#999999")
        for o in traj.obstacles:
            ax.add_patch(Rectangle((o[0], o[2]), o[1] - o[0], min(o[3], zhi + 1) - o[2], fc="#c0392b", ec="k"))
        m = traj.t <= t
        ax.plot(traj.q[m, 0], traj.q[m, 1], ":", color="C1", lw=1)
        draw_robot(ax, model, outline, s["q"][k], link_radius_m)
        if boxes is not None:
            j = int(np.searchsorted(traj.t, t, side="right") - 1)
            b = boxes[min(max(j, 0), len(boxes) - 1)]
            if np.all(np.isfinite(b)):
                R = rot(b[4])
                corners = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * b[2:4]
                ax.add_patch(MplPolygon(b[0:2] + corners @ R.T, closed=True, fill=False, ec="C0", ls="--", lw=1.2))
        ax.set_title(f"{title}  t = {t:.2f} s  phase {int(s['phase'][k])}", fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        fig.canvas.draw()
        img = np.asarray(fig.canvas.buffer_rgba())[:, :, :3]
        frames.append(Image.fromarray(img.copy()))
    plt.close(fig)
    path = Path(path)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(frame_s * 1000 * 2), loop=0)
    return path
