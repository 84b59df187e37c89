"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import aircraft, bench, experiment, export, fly, plan, score, sitl

COMMANDS = [fly, plan, export, score, sitl, aircraft, bench, experiment]
