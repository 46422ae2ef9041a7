"""``jumpnav jump``: optimized jumps through window-shaped obstacles."""

from __future__ import annotations

import argparse

from jumpnav.cli import jump_sim


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("jump", help="optimized jumps through window-shaped obstacles")
    jsub = p.add_subparsers(dest="jump_command", required=True)
    jump_sim.add_commands(jsub)
