"""`harness` command line: parses arguments, runs one command, reports. The work lives elsewhere."""

from __future__ import annotations

import argparse
import atexit
import os
import sys
import threading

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


def entry() -> None:
    """The `harness` executable: `main`, then the interpreter's own shutdown (threads joined, atexit handlers
    run) without its teardown of every object and module: once a command has returned its files are closed and
    its children stopped, and freeing a flight's objects costs more than half a wall second."""
    code = main()
    threading._shutdown()
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    entry()
