"""Walking benchmarks (issue 5): tracking, top speed, random commands, stop, MPC and loop timing.

    python -m benchmarks.walking            # writes benchmarks/results/walking.md

Every figure comes from MuJoCo with the 3D robot under its torque limits. Peers measured in the
same run: Clarabel on the very QPs OSQP solved; the 500 Hz loop against the 1 kHz loop.
Timing uses process CPU time (one thread) as well as wall time: the machine is shared.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import math
import platform
import time
from multiprocessing import Pool
from pathlib import Path

import mujoco
import numpy as np
import osqp
import scipy.sparse as sp

from jumpnav.control.mpc import ConvexMpc
from jumpnav.control.qp_convert import condense, to_clarabel
from jumpnav.runs.walk_sim import constant_command, make_scene, random_commands, simulate_walk
from jumpnav.control.walking import CommandLimits, VelocityCommand, WalkingController, WalkingSettings
from jumpnav.rotations import rpy_from_rotation
from jumpnav.robot.params import load_params
from jumpnav.sim.actuation import TorqueLimiter

OUT = Path(__file__).parent / "results" / "walking.md"
SEEDS = (0, 1, 2, 3, 4)
PAYLOAD_KG = 2.25
RANDOM_S = 60.0


def _params(payload):
    p = load_params()
    return p.with_payload(payload) if payload else p


def tracking(payload: float) -> dict:
    p = _params(payload)
    out = {}
    for name, cmd in (("vx 0.5 m/s", VelocityCommand(0.5, 0.0, 0.0)), ("yaw rate 1 rad/s", VelocityCommand(0.0, 0.0, 1.0))):
        log = simulate_walk(p, constant_command(cmd), 10.0, stand_first_s=0.5)
        e = log.rms_errors(1.0) if log.fall is None else {}
        out[name] = {"fall": log.fall, **e}
    return out


def top_speed() -> list[dict]:
    p = load_params()
    rows = []
    settings = WalkingSettings(limits=CommandLimits(vx_forward_m_s=3.0))
    for v in (1.0, 1.5, 2.0, 2.5):
        log = simulate_walk(p, constant_command(VelocityCommand(v, 0.0, 0.0)), 6.0, settings=settings)
        m = log.t >= 4.0
        mean = float(log.measured[m, 0].mean()) if log.fall is None else math.nan
        rows.append({"cmd": v, "fall": log.fall, "mean_vx": mean, "slips": log.foot_slips})
    return rows


def random_run(args) -> dict:
    seed, payload = args
    p = _params(payload)
    log = simulate_walk(p, random_commands(seed, duration_s=RANDOM_S), RANDOM_S, stand_first_s=0.5)
    return {"seed": seed, "payload": payload, "fall": log.fall, "fall_time_s": log.fall_time_s,
            "slips": log.foot_slips, "sim_s": log.sim_time_s, "cpu_s": log.cpu_time_s,
            "solve_failures": log.solve_failures}


def stop_hold(payload: float) -> dict:
    """Walk, stop at a commanded yaw, then measure drift over 5 s of standing."""
    p = _params(payload)
    model, data = make_scene(p)
    ctrl = WalkingController(p, model)
    lim = TorqueLimiter(p)
    idx = ctrl.idx
    ctrl.reset(data)
    t = [0.0]

    def run(seconds, cmd=VelocityCommand(), until_still=False):
        for _ in range(int(seconds * 1000)):
            tau = ctrl.compute(data, t[0], cmd)
            data.ctrl[idx.actuator_id] = lim.clamp(tau, data.qvel[idx.dof_adr])
            mujoco.mj_step(model, data, nstep=2)
            t[0] += 0.001
            if until_still and ctrl.standing_still():
                return True
        return False

    ctrl.set_mode("walk")
    run(3.0, VelocityCommand(0.5, 0.1, 0.4))
    target = 2.0
    t_stop = t[0]
    ctrl.set_mode("stand", yaw=target)
    settled = run(8.0, until_still=True)
    t_settle = t[0] - t_stop
    pose = lambda: (data.qpos[0:3].copy(), rpy_from_rotation(data.xmat[idx.trunk_body].reshape(3, 3)))
    p0, r0 = pose()
    dp, dr = 0.0, 0.0
    for _ in range(50):
        run(0.1)
        p1, r1 = pose()
        dp = max(dp, float(np.linalg.norm(p1 - p0)))
        dr = max(dr, float(np.degrees(np.max(np.abs(r1 - r0)))))
    return {"settled": settled, "settle_s": t_settle, "yaw_error_deg": math.degrees(r0[2] - target),
            "max_drift_m": dp, "max_angle_drift_deg": dr, "fall": ctrl.fall}


def mpc_timing() -> dict:
    """Solve and build times in a random-command run; the captured QPs re-solved by Clarabel."""
    import clarabel

    captured = []
    orig_solve = ConvexMpc.solve

    def solve(self, qp):
        if len(captured) < 400:
            captured.append(qp)
        return orig_solve(self, qp)

    ConvexMpc.solve = solve
    try:
        log = simulate_walk(load_params(), random_commands(7, duration_s=20.0), 20.0, stand_first_s=0.5)
    finally:
        ConvexMpc.solve = orig_solve
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cl_times, cl_ok = [], 0
    for qp in captured:
        P, q, A, b, cones = to_clarabel(qp)
        t0 = time.perf_counter()
        res = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        cl_times.append(time.perf_counter() - t0)
        cl_ok += str(res.status) == "Solved"
    # OSQP cold (no warm start) on the same QPs, the same way Clarabel runs
    cold = []
    for qp in captured:
        s = osqp.OSQP()
        t0 = time.perf_counter()
        s.setup(P=sp.triu(qp.P).tocsc(), q=qp.q, A=qp.A, l=qp.l, u=qp.u, verbose=False, polishing=False,
                eps_abs=1e-3, eps_rel=1e-3, max_iter=400)
        s.solve(raise_error=False)
        cold.append(time.perf_counter() - t0)
    # condensed form (states eliminated, dense 120 x 120 Hessian), warm-started OSQP on the same sequence
    n_u = captured[0].q.size - 13 * 10
    iu, ju = np.triu_indices(n_u)
    order = np.lexsort((iu, ju))                 # CSC order of the upper triangle: by column, then row
    iu, ju = iu[order], ju[order]
    indptr = np.concatenate([[0], np.cumsum(np.bincount(ju, minlength=n_u))])
    cond_build, cond_solve, cond_diff = [], [], []
    csolver = None
    for qp in captured:
        t0 = time.perf_counter()
        cqp, free, Su = condense(qp, 10)
        H = cqp.P.toarray()
        Pu = sp.csc_matrix((H[iu, ju], iu, indptr), shape=(n_u, n_u))
        t1 = time.perf_counter()
        if csolver is None:
            csolver = osqp.OSQP()
            csolver.setup(P=Pu, q=cqp.q, A=cqp.A.tocsc(), l=cqp.l, u=cqp.u, verbose=False, polishing=False,
                          eps_abs=1e-3, eps_rel=1e-3, max_iter=400, warm_starting=True)
        else:
            csolver.update(Px=Pu.data, q=cqp.q, l=cqp.l, u=cqp.u)
        r = csolver.solve(raise_error=False)
        t2 = time.perf_counter()
        cond_build.append(t1 - t0)
        cond_solve.append(t2 - t1)
    solve = np.array(log.solve_times_s)
    build = np.array(log.build_times_s)
    return {"n": len(solve), "solve_med": np.median(solve), "solve_p90": np.percentile(solve, 90),
            "build_med": np.median(build), "total_med": np.median(solve + build),
            "clarabel_med": np.median(cl_times), "clarabel_ok": cl_ok, "n_cap": len(captured),
            "osqp_cold_med": np.median(cold), "fall": log.fall,
            "cond_build_med": np.median(cond_build), "cond_solve_med": np.median(cond_solve)}


def loop_speed() -> list[dict]:
    rows = []
    p = load_params()
    for hz in (1000.0, 500.0):
        best = None
        for _ in range(3):  # best of three: other jobs on the machine only ever slow a run down
            log = simulate_walk(p, constant_command(VelocityCommand(0.5, 0.0, 0.3)), 10.0, control_hz=hz)
            if best is None or log.cpu_time_s < best.cpu_time_s:
                best = log
        e = best.rms_errors(1.0)
        rows.append({"hz": hz, "cpu_rtf": best.sim_time_s / best.cpu_time_s,
                     "wall_rtf": best.sim_time_s / best.wall_time_s, "vx_rms": e["vx_rms_error"], "fall": best.fall,
                     "load": os.getloadavg()[0]})
    return rows


def main() -> None:
    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]
    with Pool(2) as pool:
        rnd = pool.map_async(random_run, [(s, pl) for pl in (0.0, PAYLOAD_KG) for s in SEEDS])
        track = {pl: tracking(pl) for pl in (0.0, PAYLOAD_KG)}
        top = top_speed()
        stop = {pl: stop_hold(pl) for pl in (0.0, PAYLOAD_KG)}
        random_rows = rnd.get()
    mpc = mpc_timing()
    loop = loop_speed()
    lines = ["# Walking benchmarks (convex-MPC trot, MuJoCo, 3D Mini Cheetah under torque limits)", "",
             f"Generated by `python -m benchmarks.walking` on {platform.machine()} / Python {platform.python_version()}, "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; total {time.perf_counter() - t_start:.0f} s wall; "
             f"load average at the start {load0:.1f}. "
             "Control at 1 kHz unless stated; state from the simulator (no estimator).", "",
             "## Velocity tracking (10 s, RMS error after the first second)", "",
             "| command | payload | vx RMS [m/s] | vy RMS [m/s] | yaw-rate RMS [rad/s] | target | fall |", "|---|---|---|---|---|---|---|"]
    for pl, res in track.items():
        for name, r in res.items():
            tgt = "vx ≤ 0.05" if name.startswith("vx") else "ω ≤ 0.1"
            if r["fall"]:
                lines.append(f"| {name} | {pl:g} kg | – | – | – | {tgt} | {r['fall']} |")
            else:
                lines.append(f"| {name} | {pl:g} kg | {r['vx_rms_error']:.3f} | {r['vy_rms_error']:.3f} | "
                             f"{r['yaw_rate_rms_error']:.3f} | {tgt} | no |")
    lines += ["", "## Top forward speed (6 s at a constant command, mean over the last 2 s; no payload)", "",
              "| command [m/s] | mean vx [m/s] | ratio | foot slips | fall |", "|---|---|---|---|---|"]
    best = 0.0
    for r in top:
        ok = r["fall"] is None and r["mean_vx"] >= 0.9 * r["cmd"]
        if ok:
            best = max(best, r["cmd"])
        mv = f"{r['mean_vx']:.2f}" if r["fall"] is None else "–"
        ratio = f"{r['mean_vx'] / r['cmd']:.2f}" if r["fall"] is None else "–"
        lines.append(f"| {r['cmd']:.1f} | {mv} | {ratio} | {r['slips']} | {r['fall'] or 'no'} |")
    lines += ["", f"Top speed reached (no fall, mean ≥ 90 % of the command): **{best:.1f} m/s** "
              "(target ≥ 1.0; MIT reports 2.45 m/s with MPC on hardware).", "",
              f"## Random commands ({RANDOM_S:g} s, new command every 2 s, |vx| ≤ 0.8, |vy| ≤ 0.3 m/s, |ω| ≤ 1.5 rad/s)", "",
              "| payload | seed | fall | foot slips | MPC failures |", "|---|---|---|---|---|"]
    for r in random_rows:
        fall = f"{r['fall']} at {r['fall_time_s']:.1f} s" if r["fall"] else "no"
        lines.append(f"| {r['payload']:g} kg | {r['seed']} | {fall} | {r['slips']} | {r['solve_failures']} |")
    n_falls = sum(r["fall"] is not None for r in random_rows)
    lines += ["", f"Falls: **{n_falls} of {len(random_rows)}** runs (target 0). A foot slip is a scheduled stance "
              "foot on the floor sliding faster than 0.25 m/s for at least 5 ms.", "",
              "## Stop at a commanded yaw, then stand 5 s", "",
              "Walk 3 s at (0.5, 0.1) m/s and 0.4 rad/s, then `set_mode('stand', yaw=2.0)`: the robot trots in place to "
              "the yaw, puts all feet down, and holds.", "",
              "| payload | settled | time to settle [s] | yaw error [deg] | max drift over 5 s [cm] | max angle drift [deg] | target |",
              "|---|---|---|---|---|---|---|"]
    for pl, r in stop.items():
        lines.append(f"| {pl:g} kg | {r['settled']} | {r['settle_s']:.2f} | {r['yaw_error_deg']:.2f} | "
                     f"{100 * r['max_drift_m']:.2f} | {r['max_angle_drift_deg']:.2f} | ≤ 2 cm, ≤ 2° |")
    lines += ["", "## MPC solve time (20 s of random commands, horizon 10 × 30 ms, sparse QP: 250 variables, 330 rows)", "",
              "| figure | median [ms] | note |", "|---|---|---|",
              f"| OSQP solve (warm-started, in the loop) | {1e3 * mpc['solve_med']:.2f} | p90 {1e3 * mpc['solve_p90']:.2f} ms, {mpc['n']} solves |",
              f"| QP build (matrices from the state) | {1e3 * mpc['build_med']:.2f} | |",
              f"| build + solve | {1e3 * mpc['total_med']:.2f} | target ≤ 3 ms |",
              f"| OSQP cold (setup + solve, no warm start) | {1e3 * mpc['osqp_cold_med']:.2f} | same {mpc['n_cap']} QPs |",
              f"| Clarabel (interior point) | {1e3 * mpc['clarabel_med']:.2f} | same {mpc['n_cap']} QPs, {mpc['clarabel_ok']} solved |",
              f"| condensed form: OSQP solve (warm) | {1e3 * mpc['cond_solve_med']:.2f} | same {mpc['n_cap']} QPs, 120 variables, dense Hessian |",
              f"| condensed form: condensing | {1e3 * mpc['cond_build_med']:.2f} | on top of the sparse build |",
              "", f"Ratio Clarabel / OSQP warm: **{mpc['clarabel_med'] / mpc['solve_med']:.1f}×**; "
              f"Clarabel / OSQP cold: **{mpc['clarabel_med'] / mpc['osqp_cold_med']:.1f}×**. "
              f"Condensed / sparse OSQP solve: **{mpc['cond_solve_med'] / mpc['solve_med']:.1f}×** (the controller uses the sparse form).", "",
              "## Whole loop speed (10 s walking at 0.5 m/s, 0.3 rad/s; controller + MuJoCo + logging, one thread)", "",
              "| leg control | real-time factor (CPU time) | real-time factor (wall) | vx RMS [m/s] | target |", "|---|---|---|---|---|"]
    for r in loop:
        lines.append(f"| {r['hz']:.0f} Hz | {r['cpu_rtf']:.2f}× | {r['wall_rtf']:.2f}× | {r['vx_rms']:.3f} | ≥ 3× |")
    lines += ["", f"Best of three runs each. Ratio 500 Hz / 1 kHz (CPU): {loop[1]['cpu_rtf'] / loop[0]['cpu_rtf']:.2f}. "
              f"The 2-core machine was shared with other jobs (1-minute load average {loop[0]['load']:.1f} and "
              f"{loop[1]['load']:.1f} at the end of these runs); even CPU time grows with that load "
              "(shared caches and cores), so these factors are lower bounds.", ""]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
