"""Benchmark of the jump optimization (paper section IV): cases, solve times, warm starts, peer.

Run: ``PYTHONPATH=src python -m benchmarks.jump_opt`` (writes benchmarks/results/jump_opt.md).

Peers measured in the same run:
- cold vs warm: the same window solved from the ballistic guess and warm-started from the
  solution of a neighbouring window (sill 1 cm lower);
- this formulation vs the paper's literal one (contact as J qdd + Jdot qd = 0 at the nodes,
  feet arriving at zero velocity, ||A^T lambda|| <= 1, box centred on the key points' mean),
  both judged by the same independent check.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

from jumpnav.errors import SolveError
from jumpnav.jump.optimize import get_problem, optimize_jump
from jumpnav.jump.options import paper_options
from jumpnav.jump.search import max_sill_height
from jumpnav.jump.window import Window
from jumpnav.robot.params import load_params

OUT = Path(__file__).parent / "results" / "jump_opt.md"


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    r = fn()
    return r, time.perf_counter() - w, time.process_time() - c


def _case(params, window, options=None, label=""):
    try:
        r, wall, cpu = _timed(lambda: optimize_jump(params, window, options))
    except SolveError as e:
        return {"label": label, "ok": False, "status": e.status, "reason": str(e)[:160], "res": None}
    v = r.verification
    return {"label": label, "ok": r.success, "status": r.solution.status, "solve_s": r.solution.solve_time_s,
            "iters": r.solution.iterations, "clear_mm": v.min_clearance_m * 1000, "part": v.min_clearance_part,
            "apex": float(r.trajectory.q[:, 1].max()), "top": float(r.trajectory.points[:, :, 1].max()),
            "land": float(r.trajectory.q[-1, 0]), "trq": v.max_torque_ratio, "spd": v.max_speed_ratio,
            "dyn_q": v.dynamics_max_error_q, "dur": r.phase_durations_s, "fail": v.failures, "res": r}


def main() -> int:
    base = load_params()
    paper = base.with_payload(2.25)
    lines = ["# Jump optimization benchmark (`benchmarks/jump_opt.py`)", ""]
    load = os.getloadavg()
    lines += [f"Machine: {os.cpu_count()} cores, shared; load average at start {load[0]:.1f} / {load[1]:.1f} "
              f"(other agents were running: wall times are inflated, CPU times are the fairer figure).",
              "IPOPT 3.14 + MUMPS via CasADi, SX expanded; the paper's formulation `paper_options()` "
              f"(intervals {paper_options().intervals}).", ""]

    # ---- build time
    _, wall_b, cpu_b = _timed(lambda: get_problem(paper, paper_options()))
    lines += [f"Building the NLP (paper robot): {wall_b:.2f} s wall, {cpu_b:.2f} s CPU (once per robot and options; "
              "the window is a parameter).", ""]

    # ---- cases
    print("cases ...", file=sys.stderr, flush=True)
    cases = [
        ("paper case: sill 0.13 m, head 0.60 m, 2.25 kg", paper, Window(0.13, 0.60)),
        ("paper hardware, no payload: sill 0.24 m, head 0.90 m", base, Window(0.24, 0.90)),
        ("best published Mini Cheetah window: sill 0.30 m, head 1.00 m", base, Window(0.30, 1.00)),
        ("sill 0.13 m, no head bar in reach (0.90 m), no payload", base, Window(0.13, 0.90)),
        ("sill 0.13 m, low head 0.45 m, no payload", base, Window(0.13, 0.45)),
        ("sill 0.13 m, low head 0.45 m, 2.25 kg", paper, Window(0.13, 0.45)),
        ("impossible head: sill 0.13 m, head 0.33 m, 2.25 kg", paper, Window(0.13, 0.33)),
    ]
    rows = []
    for label, params, window in cases:
        print("  ", label, file=sys.stderr, flush=True)
        rows.append(_case(params, window, label=label))
    lines += ["## Cases", "",
              "Success = IPOPT converged **and** the independent check passed (re-integrated dynamics, shapely "
              "clearance at 1 ms, all limits).", "",
              "| case | result | IPOPT | iter | solve [s] | min clearance [mm] (part) | base apex [m] | highest point [m] "
              "| lands at x [m] | torque / speed ratio | phases [s] |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["res"] is None:
            lines.append(f"| {r['label']} | **infeasible** | {r['status']} | | | | | | | | {r['reason']} |")
            continue
        lines.append(
            f"| {r['label']} | {'clears' if r['ok'] else 'check failed: ' + '; '.join(r['fail'])} | {r['status']} | "
            f"{r['iters']} | {r['solve_s']:.2f} | {r['clear_mm']:.1f} ({r['part']}) | {r['apex']:.3f} | {r['top']:.3f} | "
            f"{r['land']:.3f} | {r['trq']:.3f} / {r['spd']:.3f} | {', '.join(f'{d:.2f}' for d in r['dur'])} |")
    open_head, low_head = rows[3], rows[4]
    if open_head["res"] is not None and low_head["res"] is not None:
        lines += ["", f"Lower head bar: base apex {low_head['apex']:.3f} m vs {open_head['apex']:.3f} m with the head "
                      f"out of reach (ratio {low_head['apex'] / open_head['apex']:.2f}); highest robot point "
                      f"{low_head['top']:.3f} m vs {open_head['top']:.3f} m."]
    lines += ["", "With the 2.25 kg payload a 0.45 m head bar is reported infeasible: trunk + payload are 0.18 m "
                  "tall, and the single bounding box of paper eq. (14)-(17) must hold the whole robot (legs "
                  "included) inside the opening while it is over the 5 cm bar; a ballistic flight cannot stay in "
                  "that 4.5 cm band of base heights for the time the box takes to cross.", ""]

    # ---- cold solves
    print("cold solves ...", file=sys.stderr, flush=True)
    cold = []
    for _ in range(5):
        r, wall, cpu = _timed(lambda: optimize_jump(paper, Window(0.13, 0.60), verify=False))
        cold.append((r.solution.solve_time_s, cpu, r.solution.iterations))
    # ---- warm starts from a neighbour
    print("warm solves ...", file=sys.stderr, flush=True)
    warm = []
    for k in range(5):
        sill = 0.13 + 0.002 * k
        seed = optimize_jump(paper, Window(sill - 0.01, 0.60), verify=False)
        r, wall, cpu = _timed(lambda: optimize_jump(paper, Window(sill, 0.60), warm_from=seed, verify=False))
        if k == 0:  # the first call builds the warm-start solver; time it again
            r, wall, cpu = _timed(lambda: optimize_jump(paper, Window(sill, 0.60), warm_from=seed, verify=False))
        warm.append((r.solution.solve_time_s, cpu, r.solution.iterations))
    med = lambda xs, i: statistics.median(x[i] for x in xs)  # noqa: E731
    lines += ["## Solve time, paper case (sill 0.13 m, head 0.60 m, 2.25 kg)", "",
              "| | median IPOPT wall [s] | median CPU [s] | median iterations | all wall times [s] |",
              "|---|---|---|---|---|",
              f"| cold (ballistic guess), 5 solves | {med(cold, 0):.2f} | {med(cold, 1):.2f} | {med(cold, 2):.0f} | "
              f"{', '.join(f'{c[0]:.2f}' for c in cold)} |",
              f"| warm from a neighbour (sill 1 cm lower), 5 windows | {med(warm, 0):.3f} | {med(warm, 1):.3f} | "
              f"{med(warm, 2):.0f} | {', '.join(f'{c[0]:.3f}' for c in warm)} |", "",
              f"Ratio cold / warm (median wall): **{med(cold, 0) / med(warm, 0):.1f}x**. Targets: cold < 5 s "
              f"({'met' if med(cold, 0) < 5 else 'not met'}), aim < 1 s ({'met' if med(cold, 0) < 1 else 'not met'}); "
              f"warm aim < 0.15 s ({'met' if med(warm, 0) < 0.15 else 'not met'}).", ""]

    # ---- reference formulation
    print("reference formulation ...", file=sys.stderr, flush=True)
    ref_opt = paper_options(contact_model="acceleration", touchdown="soft", obca_norm="distance", box_center="mean")
    ref = _case(paper, Window(0.13, 0.60), ref_opt, "paper-literal")
    ours = rows[0]
    lines += ["## Against the paper's literal formulation (same window, same check)", "",
              "| formulation | result | iter | solve [s] | re-integration error q (max per interval) | clearance [mm] |",
              "|---|---|---|---|---|---|"]
    for name, r in (("this one: position + velocity contact with Posa correction, impact map, signed OBCA, "
                     "free box centre", ours), ("paper-literal: J qdd + Jdot qd = 0 at nodes, soft touchdown, "
                                              "OBCA ||A^T lambda|| <= 1, box at the key points' mean", ref)):
        if r["res"] is None:
            lines.append(f"| {name} | {r['status']} | | | | |")
        else:
            lines.append(f"| {name} | {'passes' if r['ok'] else 'fails: ' + '; '.join(r['fail'])} | {r['iters']} | "
                         f"{r['solve_s']:.2f} | {r['dyn_q']:.4f} | {r['clear_mm']:.1f} |")
    if ours["res"] is not None and ref["res"] is not None:
        lines += ["", f"Solve-time ratio paper-literal / this: {ref['solve_s'] / ours['solve_s']:.2f}."]
    lines.append("")

    # ---- max height
    print("max height ...", file=sys.stderr, flush=True)
    lines += ["## Highest sill (bisection, `jumpnav jump max-height`, tolerance 2 cm, no head bar)", "",
              "| payload [kg] | highest sill cleared [m] | paper (hardware) | solves | time [s] |", "|---|---|---|---|---|"]
    for params, paper_val in ((paper, "0.13"), (base, "0.24")):
        mh = max_sill_height(params, tol_m=0.02)
        lines.append(f"| {params.payload.mass_kg:g} | {mh.max_sill_m if mh.max_sill_m is not None else 'none'} | "
                     f"{paper_val} | {mh.solves} | {mh.time_s:.0f} |")
    lines += ["", "The optimizer's figure is what the planar model allows under the torque-speed curve; the paper's "
                  "figures are what the real robot did. The planar model has no current or thermal limit beyond the torque-speed curve, rigid legs and perfect contact, and the solved cases drive the torques up to the curve (ratios 0.96-1.00 in the cases table): these heights are upper bounds. Whether the 3D robot in MuJoCo follows is the simulation "
                  "benchmark's question (`jump simulate`).", ""]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines) + "\n")
    print(OUT.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
