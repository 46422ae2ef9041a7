"""Benchmark: optimized window jumps played on the 3D Mini Cheetah in MuJoCo (issue 4).

    PYTHONPATH=src python -m benchmarks.jump_sim [--trials 100] [--quick]

For each case (the paper's 0.13 m sill with the 2.25 kg payload, a 0.24 m sill without it,
and 0.30 m without it), the jump is optimized (``jumpnav.jump.optimize_jump`` with
the default options, preset "robust"), simulated with the 1 kHz controller under the torque limits, and
measured: cleared, window contacts, landed upright, bar clearance, tracking. The paper's case
then runs the robustness trials (two seeds, and the previous option set as a peer), and a
deliberately too-weak feed-forward (tau_des x 0.5) as a negative control.

Speed is reported as a ratio against a peer measured in the same run: the same scene
stepped for the same simulated time by MuJoCo alone (no controller, no bookkeeping), so the
figure separates our Python cost from MuJoCo's. CPU time of this process is used (other
programs on the shared machine inflate the wall clock); both are reported.

Writes benchmarks/results/jump_sim.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from jumpnav.control.jump_gains import JumpGains, paper_gains
from jumpnav.control.jump_reference import load_reference
from jumpnav.jump.optimize import optimize_jump
from jumpnav.jump.options import JumpOptions, box_options, paper_options
from jumpnav.jump.trajectory import save_npz
from jumpnav.jump.window import Window
from jumpnav.robot.params import load_params
from jumpnav.runs.jump_robustness import run_robustness
from jumpnav.runs.jump_sim import JumpPerturbation, simulate_jump

CASES = (("paper: 0.13 m sill, 2.25 kg", 0.13, 0.60, 2.25, JumpOptions),
         ("0.24 m sill, no payload", 0.24, 0.60, 0.0, JumpOptions),
         ("0.30 m sill, no payload (aim)", 0.30, 0.60, 0.0, JumpOptions))
OUT = Path(__file__).resolve().parent / "results" / "jump_sim.md"
SPEED_RUNS = 5
UNTUNED_SEED = 11
"""A robustness seed never used while tuning the option set or the controller."""


def bare_physics_cpu_s(scene, sim_time_s: float) -> float:
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    n = int(round(sim_time_s / m.opt.timestep))
    c0 = time.process_time()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return time.process_time() - c0


def friction_bins(rep) -> list[str]:
    """'successes/trials' per friction bin of 0.1 from 0.4 to 1.0."""
    mu = np.array([r.perturbation["friction"] for r in rep.results])
    ok = np.array([r.success for r in rep.results])
    edges = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0 + 1e-9]
    return [f"{int(ok[(mu >= a) & (mu < b)].sum())}/{int(((mu >= a) & (mu < b)).sum())}"
            for a, b in zip(edges[:-1], edges[1:])]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    base = load_params()
    rows, details = [], {}
    tmp = Path(tempfile.mkdtemp(prefix="jump_sim_bench_"))
    paper_ref = paper_params = None
    paper_rows = []
    for label, sill, head, payload, options in CASES:
        params = base.with_payload(payload) if payload else base
        t0 = time.perf_counter()
        try:
            res = optimize_jump(params, Window(sill, head), options())
            opt_ok, opt_note = res.success, "" if res.success else "; ".join(res.verification.failures)[:120]
            traj = res.trajectory
        except Exception as e:  # a failed solve is a result of this benchmark, not a crash
            rows.append((label, "no (optimizer: " + str(e).splitlines()[0][:80] + ")", *["-"] * 8))
            continue
        opt_s = time.perf_counter() - t0
        d = tmp / f"case_{sill:.2f}_{payload:g}"
        d.mkdir()
        save_npz(traj, d / "trajectory.npz")
        ref = load_reference(d, params)
        r, log, scene = simulate_jump(params, ref)
        # speed: the best of SPEED_RUNS runs of the same (deterministic) jump and of the peer,
        # as timeit does: the machine is shared, and the minimum is the least disturbed run
        cpu = min([r.cpu_time_s] + [simulate_jump(params, ref)[0].cpu_time_s for _ in range(SPEED_RUNS - 1)])
        bare = min(bare_physics_cpu_s(scene, r.sim_time_s) for _ in range(SPEED_RUNS))
        rp, _, _ = simulate_jump(params, ref, gains=paper_gains())
        paper_rows.append((label, "yes" if r.success else "no (" + ", ".join(r.failures) + ")",
                           "yes" if rp.success else "no (" + ", ".join(rp.failures) + ")"))
        worst = max(r.max_joint_error_rad.values())
        rows.append((label, f"{'yes' if opt_ok else 'no'} ({opt_s:.1f} s){' ' + opt_note if opt_note else ''}",
                     "yes" if r.cleared else "no", str(r.window_contacts), "yes" if r.landed_upright else "no",
                     f"{100 * r.min_bar_clearance_m:.1f}", f"{worst:.3f}", f"{100 * r.torque_saturation_fraction:.0f}",
                     f"{r.sim_time_s / cpu:.1f}x (one run: {r.realtime_factor_cpu:.1f}x CPU, {r.realtime_factor:.1f}x wall)",
                     f"{cpu / bare:.2f}"))
        details[label] = r.to_dict()
        if sill == 0.13:
            paper_ref, paper_params = ref, params
    lines = ["# Jump execution in MuJoCo", "",
             f"Machine: {platform.machine()}, Python {platform.python_version()}, MuJoCo {mujoco.__version__}; "
             "one process, 1 kHz controller in Python, 0.5 ms physics step, TorqueLimiter every step; "
             "the robot in MIT's joint convention (knees behind the hips).", "",
             "| case | optimized (time) | cleared | window contacts | upright | min bar clearance [cm] | "
             "max joint error [rad] | torque saturated [% steps] | real time (CPU, best of 5) | loop / bare MuJoCo |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines += ["", "*loop / bare MuJoCo*: CPU time of the whole simulated jump (controller, limiter, contact "
              "counting, logging) over MuJoCo stepping the same scene for the same time alone (the peer: from the "
              "standing keyframe with no torques, so the robot folds onto the floor and MuJoCo has more contacts "
              "than in the jump), each the best of 5 runs."]
    lines += ["", "## This controller against the paper's (same plan, same MuJoCo scene)", "",
              "| case | jumpnav defaults (`JumpGains()`) | paper's controller (`paper_gains()`: eq. 18, Kp 10 / Kd 1, "
              "plan landing, lambda 0.5) |", "|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in paper_rows]
    if paper_ref is not None:
        lines += ["", "## One perturbation at a time (paper's case)", "", "| perturbation | success | failures |",
                  "|---|---|---|"]
        for kw in [dict(strength=0.9), dict(strength=0.95), dict(strength=1.1), dict(body_mass_scale=1.1),
                   dict(body_mass_scale=0.9), dict(payload_mass_scale=1.1), dict(payload_offset_m=(0.02, 0.01)),
                   dict(friction=0.4), dict(friction=0.6), dict(friction=0.8), dict(latency_s=0.002),
                   dict(ground_dz_m=0.03), dict(ground_dz_m=-0.03)]:
            rr, _, _ = simulate_jump(paper_params, paper_ref, perturbation=JumpPerturbation(**kw))
            lines.append(f"| {kw} | {'yes' if rr.success else 'no'} | {', '.join(rr.failures) or '-'} "
                         f"(first contact: {next(iter(rr.contacts_first_s), '-')}) |")
        weak, _, _ = simulate_jump(paper_params, paper_ref, gains=JumpGains(ff_scale=0.5))
        lines += ["", "## Negative control", "",
                  f"Paper's case with the feed-forward torque halved (tau_des x 0.5): success **{weak.success}**, "
                  f"failures: {', '.join(weak.failures) or 'none'}."]
        lines += ["", "## Robustness (paper's case)", "",
                  "Each trial: trunk and payload mass x U(0.9, 1.1), payload moved U(+-2 cm) x, U(+-1 cm) y, "
                  "friction U(0.4, 1.0), motor strength U(0.9, 1.1), control latency U(0, 2 ms), touchdown "
                  "timing U(+-20 ms) via the landing ground height. The option set was tuned on seed 0 "
                  f"(30 trials); seed {UNTUNED_SEED} was never used for tuning. The peers: the plans of the "
                  "paper's formulation and of `box_options()` (the paper's one bounding box with "
                  "margins) with the same controller.", "",
                  "| plan | seed | trials | success | friction 0.4-0.5 | 0.5-0.6 | 0.6-0.7 | 0.7-0.8 | 0.8-0.9 | "
                  "0.9-1.0 | failure reasons (trials) | time |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        runs = [("default (`JumpOptions()`)", paper_ref, args.seed), ("default (`JumpOptions()`)", paper_ref, args.seed + 1),
                ("default (`JumpOptions()`)", paper_ref, args.seed + 2),
                ("default (`JumpOptions()`), seed never used for tuning", paper_ref, UNTUNED_SEED)]
        unsolved = []
        for peer_name, peer_options in (("paper's formulation `paper_options()` (peer)", paper_options()),
                                        ("box set `box_options()` (peer)", box_options())):
            try:
                peer = optimize_jump(paper_params, Window(0.13, 0.60), peer_options)
            except Exception as e:  # an unsolvable peer is a row of the table, not a crash
                unsolved.append(f"| {peer_name} | - | - | optimizer failed: {str(e).splitlines()[0][:90]} |"
                                + " - |" * 8)
                continue
            d = tmp / f"peer_{len(runs)}"
            d.mkdir()
            save_npz(peer.trajectory, d / "trajectory.npz")
            runs.append((peer_name, load_reference(d, paper_params), args.seed))
        for name, ref_, seed in runs:
            t0 = time.perf_counter()
            rep = run_robustness(paper_params, ref_, trials=args.trials, seed=seed)
            rob_s = time.perf_counter() - t0
            lines.append(f"| {name} | {seed} | {rep.trials} | **{100 * rep.success_rate:.0f} %** | "
                         + " | ".join(friction_bins(rep)) + " | "
                         + ", ".join(f"{k} {v}" for k, v in sorted(rep.failures.items(), key=lambda kv: -kv[1]))
                         + f" | {rob_s:.0f} s |")
            details[f"robustness {name} seed {seed}"] = rep.to_dict()
        lines += unsolved
    lines += ["", "<details><summary>full results (JSON)</summary>", "", "```json",
              json.dumps(details, indent=1, default=float), "```", "</details>", ""]
    OUT.write_text("\n".join(lines))
    print("\n".join(lines[:40]))


if __name__ == "__main__":
    main()
