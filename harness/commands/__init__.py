"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import aircraft, bench, compare, experiment, export, fly, plan, preflight, score, sitl

COMMANDS = [fly, preflight, compare, plan, export, score, sitl, aircraft, bench, experiment]
