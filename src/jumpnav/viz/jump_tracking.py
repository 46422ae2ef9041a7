"""The paper's Fig. 6 for a simulated jump: measured (solid) against desired (dashed) joint
angles, speeds and torques of the front right and back right legs, with the phases shaded.

The desired torque is the feed-forward torque the controller used for that leg joint
(half the lumped planned torque, times lambda over the landing phase); the measured torque
is what the motors gave after the torque and torque-speed limits.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jumpnav.control.jump_controller import STAGES  # noqa: E402
from jumpnav.sim.indexing import joint_names  # noqa: E402

_PHASE_COLOURS = {"all_feet": "#e8f0fb", "rear_feet": "#fbeee0", "flight": "#e9f7e9", "landing": "#f6e6f3"}
_JOINT_COLOURS = {"hip": "tab:blue", "knee": "tab:red"}


def plot_jump_tracking(log, path: str | Path, title: str = "", legs=("FR", "RR"), margin_s: float = 0.15) -> Path:
    """Draw Fig. 6 (3 rows: angle, speed, torque; one column per leg) into ``path`` (PNG)."""
    names = joint_names()
    t = log.t_s - log.ref_t_s
    stages = np.asarray(log.stage)
    in_jump = (stages >= 1) & (stages <= 4)
    if in_jump.any():
        lo, hi = t[in_jump][0] - margin_s, t[in_jump][-1] + margin_s
    else:
        lo, hi = t[0], t[-1]
    win = (t >= lo) & (t <= hi)
    fig, axes = plt.subplots(3, len(legs), figsize=(5.2 * len(legs), 8.2), sharex=True, squeeze=False)
    rows = (("angle [rad]", log.q, log.q_des), ("speed [rad/s]", log.qd, log.qd_des),
            ("torque [N m]", log.tau, log.tau_ff))
    for c, leg in enumerate(legs):
        for r, (label, meas, des) in enumerate(rows):
            ax = axes[r, c]
            _shade(ax, t[win], stages[win])
            for joint in ("hip", "knee"):
                j = names.index(f"{leg}_{joint}")
                col = _JOINT_COLOURS[joint]
                ax.plot(t[win], meas[win, j], color=col, lw=1.4, label=f"{joint} measured")
                ax.plot(t[win], des[win, j], color=col, lw=1.2, ls="--", label=f"{joint} desired")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if r == 0:
                ax.set_title({"FR": "front right leg", "RR": "back right leg"}.get(leg, leg))
            if r == 2:
                ax.set_xlabel("time from the start of the jump [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    from matplotlib.patches import Patch

    handles += [Patch(color=_PHASE_COLOURS[s], label=s.replace("_", " ")) for s in _PHASE_COLOURS]
    labels += [s.replace("_", " ") for s in _PHASE_COLOURS]
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(title or "jump tracking in MuJoCo: measured (solid) vs desired (dashed)")
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _shade(ax, t, stages) -> None:
    if len(t) == 0:
        return
    edges = np.flatnonzero(np.diff(stages)) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [len(t) - 1]])
    for a, b in zip(starts, ends):
        name = STAGES[int(stages[a])]
        if name in _PHASE_COLOURS:
            ax.axvspan(t[a], t[b], color=_PHASE_COLOURS[name], lw=0)
