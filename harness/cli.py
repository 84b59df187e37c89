"""`harness` command line: parses arguments, runs one command, reports. The work lives elsewhere."""

from __future__ import annotations

import argparse
import sys

from harness.commands import command_modules
from planner.errors import InputError


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser for `argv` (default: every command's)."""
    parser = argparse.ArgumentParser(
        prog="harness",
        description="Plan fixed-wing multi-region coverage missions and fly them in SITL "
        "before the real flight.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in command_modules(list(argv or [])):
        command.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(argv).parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except InputError as exc:
        print(f"harness {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"harness {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
