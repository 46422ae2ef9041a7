"""Benchmark: MIT's jump.dat played Cheetah-Software-style on a Mini Cheetah jumpnav did not write.

    PYTHONPATH=src python -m benchmarks.urdf_playback

The paper's case (0.13 m sill, 0.60 m head, 2.25 kg) is optimized with jumpnav's default
options and written to MIT's ``jump.dat``. That file is played by
:func:`jumpnav.runs.dat_playback.play_dat` (joint PD + tau/2 feed-forward, no trunk feedback, as
MIT's jump controllers do) on pybullet_data's Mini Cheetah URDF in MuJoCo, over a grid of PD
gains, and on jumpnav's own model as the peer in the same run. A halved feed-forward is the
negative control. Writes benchmarks/results/urdf_playback.md.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from benchmarks.common import write_result
from jumpnav.jump.optimize import optimize_jump
from jumpnav.jump.options import JumpOptions
from jumpnav.jump.trajectory import read_dat, write_dat
from jumpnav.jump.window import Window
from jumpnav.robot.params import load_params
from jumpnav.runs.dat_playback import PlaybackGains, play_dat
from jumpnav.sim.external_robot import external_window_scene
from jumpnav.sim.jump_scene import build_window_scene
from jumpnav.sim.pybullet_model import URDF_NAMING, urdf_spec

GAINS = [(kp, kd) for kp in (10.0, 20.0, 40.0) for kd in (1.0, 2.0, 3.0)]


def _cell(r) -> str:
    if r.success:
        return "clears"
    why = []
    if r.window_contacts:
        why.append(f"{r.window_contacts} window contacts")
    if r.body_floor_contacts:
        why.append("body on floor")
    if not r.cleared:
        why.append("not past")
    if not r.upright:
        why.append(f"tilt {r.final_tilt_deg:.0f} deg")
    return "fails: " + ", ".join(why)


def main() -> None:
    params = load_params().with_payload(2.25)
    t0 = time.perf_counter()
    res = optimize_jump(params, Window(0.13, 0.60), JumpOptions())
    solve_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        dat = read_dat(write_dat(res.trajectory, Path(d) / "jump.dat"))
    obstacles = res.trajectory.obstacles
    scenes = {"pybullet_data URDF": lambda: external_window_scene(params, urdf_spec(), URDF_NAMING, obstacles),
              "jumpnav MJCF (peer)": lambda: build_window_scene(params, obstacles)}
    rows = ["| Kp | Kd | feed-forward | " + " | ".join(scenes) + " |", "|---|---|---|" + "---|" * len(scenes)]
    wins = {name: 0 for name in scenes}
    for ff in (1.0, 0.5):
        for kp, kd in GAINS:
            cells = []
            for name, make in scenes.items():
                r = play_dat(params, make(), dat, PlaybackGains(kp=kp, kd=kd, ff_scale=ff))
                wins[name] += r.success and ff == 1.0
                cells.append(_cell(r))
            rows.append(f"| {kp:g} | {kd:g} | {'tau/2' if ff == 1.0 else 'tau/4 (control)'} | " + " | ".join(cells) + " |")
    summary = ", ".join(f"{name}: {n} of {len(GAINS)}" for name, n in wins.items())
    body = f"""The paper's case optimized with the default options (`JumpOptions()`) (check passed: {res.success}, {solve_s:.0f} s),
written to MIT's `jump.dat` and played as Cheetah-Software's jump controllers play it: a 700-step
crouch, then joint PD to the file's angles and rates with half the lumped torque as feed-forward per
leg, no trunk feedback, then a hold with Kp 25 / Kd 2 (`jumpnav.runs.dat_playback`). Success: no
window contact, no body part on the floor, every link past the window, tilt under 20 deg at the end.

Clears the window at full feed-forward: {summary}.

{chr(10).join(rows)}
"""
    write_result("urdf_playback", "MIT-style playback on an independent Mini Cheetah model (issue 14)", body)


if __name__ == "__main__":
    main()
