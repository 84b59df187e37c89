"""`harness plan`: the shortest Dubins coverage path of a scenario, as a table, plan.json and a PNG."""

from __future__ import annotations

import argparse

from rich.console import Console

from harness.commands.args import add_planning_arguments, add_scenario_argument, plan_from_args
from harness.plan.console import print_plan
from planner.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a scenario's shortest Dubins coverage path",
        description="Plan the shortest Dubins coverage path over a scenario's regions (the thesis's method: "
        "segments per region and heading, GTSP solved with LKH, best heading combination).",
    )
    add_scenario_argument(p)
    add_planning_arguments(p)
    p.add_argument("--out", metavar="PLAN.json", help="write the plan (with the path sampled at 1 m) here")
    p.add_argument("--plot", metavar="PLAN.png", help="write a PNG of regions, segments and path here")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    console = Console(stderr=True)
    scenario, plan = plan_from_args(args, console)
    print_plan(Console(), scenario, plan)
    try:
        if args.out:
            plan.save(args.out)
            console.print(f"plan written to {args.out}")
        if args.plot:
            from harness.plan.plot import plot_plan

            plot_plan(plan, args.plot)
            console.print(f"plot written to {args.plot}")
    except OSError as exc:
        raise InputError(f"cannot write {exc.filename or args.out}: {exc.strerror or exc}") from None
    return 0
