"""``jumpnav demo``: the deepest pipeline that exists so far.

Now: build the model from the parameter file, print its summary, and stand it in MuJoCo.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from jumpnav.cli.common import add_payload_arg, robot_params
from jumpnav.robot.summary import format_summary, robot_summary
from jumpnav.sim.stand import simulate_stand


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the main demonstration and write a report folder")
    add_payload_arg(p, default=2.25)
    p.add_argument("--out", type=Path, default=Path("demo-report"), help="report folder (default demo-report)")
    p.set_defaults(func=_demo)


def _demo(args) -> int:
    params = robot_params(args)
    summary = robot_summary(params)
    print(format_summary(summary))
    res = simulate_stand(params, duration_s=2.0)
    print(f"MuJoCo stand, 2 s at 1 kHz: height {res.final_height_m:.3f} m, max tilt "
          f"{res.max_tilt_deg:.2f} deg, max torque {res.max_torque_nm:.1f} N m, warnings {res.warnings}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "model_summary.json").write_text(json.dumps(summary, indent=2))
    print(f"report: {args.out.resolve()}")
    return 0 if res.warnings == 0 else 1
