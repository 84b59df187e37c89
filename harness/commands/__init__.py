"""One module per `harness` sub-command; each has `register(subparsers)` that sets `run`."""

from harness.commands import (
    aircraft,
    bench,
    campaign,
    compare,
    experiment,
    export,
    fly,
    plan,
    preflight,
    regress,
    replay,
    score,
    sitl,
)

COMMANDS = [fly, preflight, campaign, regress, compare, plan, export, score, replay, sitl, aircraft, bench, experiment]
