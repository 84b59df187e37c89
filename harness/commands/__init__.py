"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import aircraft, bench, experiment, plan, sitl

COMMANDS = [plan, sitl, aircraft, bench, experiment]
