"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import aircraft, bench, compare, experiment, export, fly, plan, replay, score, sitl

COMMANDS = [fly, compare, plan, export, score, replay, sitl, aircraft, bench, experiment]
