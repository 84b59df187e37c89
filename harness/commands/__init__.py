"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`.

Modules are imported by name when a parser is built, and only the one a command line names: a command
then pays for its own imports alone (`harness plan` does not import matplotlib, the campaign or the
experiments), while `harness --help` still lists them all."""

from __future__ import annotations

import importlib
from types import ModuleType

COMMANDS = ("fly", "preflight", "campaign", "regress", "compare", "plan", "export", "score", "replay", "sitl",
            "aircraft", "bench", "experiment", "scenario", "upload-parity")


def command_modules(argv: list[str]) -> list[ModuleType]:
    """The module of the command `argv` names (its first word), or all of them for anything else."""
    names = [argv[0]] if argv and argv[0] in COMMANDS else COMMANDS
    return [importlib.import_module(f"harness.commands.{name.replace('-', '_')}") for name in names]
