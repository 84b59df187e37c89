"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import aircraft, bench, export, plan, score

COMMANDS = [plan, export, score, aircraft, bench]
