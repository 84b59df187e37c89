"""`harness plan`: placeholder until the planner lands."""

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan a scenario's coverage path")
    p.set_defaults(run=lambda args: 0)
