"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import aircraft, bench, experiment, plan

COMMANDS = [plan, aircraft, bench, experiment]
