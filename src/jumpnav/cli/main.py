"""Entry point of the ``jumpnav`` command: argument parsing and error handling.

Exit codes: 0 success, 1 the task ran but did not succeed (e.g. goal not reached),
2 bad input (argparse errors and every :class:`jumpnav.errors.JumpnavError`).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from jumpnav.errors import JumpnavError

# Command modules, each with register(subparsers). Listed by name so that a command
# group's heavy imports happen only when it is used.
COMMAND_MODULES = ("model", "demo", "world", "map", "jump")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jumpnav",
        description="Navigation with optimized jumping through window-shaped obstacles (MIT Mini Cheetah).",
    )
    parser.add_argument("--params", metavar="FILE.toml", help="robot parameter file (default: packaged Mini Cheetah)")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"jumpnav.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except JumpnavError as e:
        print(f"jumpnav: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("jumpnav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
