"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import aircraft, bench, campaign, compare, experiment, export, fly, plan, regress, score, sitl

COMMANDS = [fly, campaign, regress, compare, plan, export, score, sitl, aircraft, bench, experiment]
