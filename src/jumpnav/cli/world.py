"""``jumpnav world``: draw a world file from above, export its MuJoCo scene.

The output file's folder must exist; on bad input (exit code 2) nothing is written."""

from __future__ import annotations

import argparse
from pathlib import Path

from jumpnav.cli.common import check_output_file, robot_params


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("world", help="world files: show (top view), export (MuJoCo scene)")
    wsub = p.add_subparsers(dest="world_cmd", required=True)
    s = wsub.add_parser("show", help="draw the world from above as a PNG")
    s.add_argument("world", type=Path, metavar="W.yaml")
    s.add_argument("-o", "--out", required=True, type=Path, metavar="top.png")
    s.set_defaults(func=_show)
    e = wsub.add_parser("export", help="write the MuJoCo scene (floor, named obstacle geoms, robot at start)")
    e.add_argument("world", type=Path, metavar="W.yaml")
    e.add_argument("-o", "--out", required=True, type=Path, metavar="scene.xml")
    e.set_defaults(func=_export)


def _show(args) -> int:
    from jumpnav.world import load_world
    from jumpnav.world.topview import save_top_view

    check_output_file(args.out, "-o/--out")
    world = load_world(args.world)
    save_top_view(world, args.out)
    print(f"wrote {args.out}")
    return 0


def _export(args) -> int:
    from jumpnav.robot.mjcf import load, to_xml
    from jumpnav.world import load_world, world_params, world_scene_mjcf

    check_output_file(args.out, "-o/--out")
    world = load_world(args.world)
    root = world_scene_mjcf(world, world_params(world, robot_params(args)))
    load(root)  # compile once so that a scene that MuJoCo rejects is never written
    args.out.write_text(to_xml(root))
    print(f"wrote {args.out} ({len(world.solids())} obstacle geoms)")
    return 0
