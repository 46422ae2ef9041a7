"""``jumpnav model``: export the MuJoCo model, print the robot's figures."""

from __future__ import annotations

import argparse
from pathlib import Path

from jumpnav.cli.common import add_json_arg, add_payload_arg, emit_json, robot_params
from jumpnav.robot.mjcf import scene_mjcf, to_xml
from jumpnav.robot.summary import robot_summary, format_summary


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("model", help="the Mini Cheetah model: export, info")
    msub = p.add_subparsers(dest="model_cmd", required=True)
    e = msub.add_parser("export", help="write the MuJoCo scene (robot on a floor) as MJCF XML")
    add_payload_arg(e)
    e.add_argument("-o", "--out", required=True, type=Path, metavar="FILE.xml")
    e.set_defaults(func=_export)
    i = msub.add_parser("info", help="masses, limits and standing height")
    add_payload_arg(i)
    add_json_arg(i)
    i.set_defaults(func=_info)


def _export(args) -> int:
    params = robot_params(args)
    xml = to_xml(scene_mjcf(params))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(xml)
    print(f"wrote {args.out}")
    return 0


def _info(args) -> int:
    s = robot_summary(robot_params(args))
    if args.json:
        emit_json(s)
    else:
        print(format_summary(s))
    return 0
