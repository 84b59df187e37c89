"""`harness export`: plan a scenario and write its mission and fence as a QGC `.plan` or GeoJSON file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rich.console import Console

from harness.commands.args import add_planning_arguments, add_scenario_argument, plan_from_args
from harness.mission import MissionOptions, mission_for_scenario, to_geojson, write_qgc_plan
from harness.mission.build import FINISHES

SUFFIX = {"qgc": ".plan", "geojson": ".geojson"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="write a scenario's mission and fence as a QGroundControl .plan or GeoJSON",
        description="Plan a scenario and write the mission the harness would fly (takeoff, planned path as "
        "waypoints, camera triggering on the coverage segments, loiter or RTL at home) with its geofence.",
    )
    add_scenario_argument(p)
    p.add_argument("--format", choices=tuple(SUFFIX), default="qgc", help="qgc (.plan, default) or geojson")
    p.add_argument("--out", metavar="FILE", help="output file (default: <scenario>.plan / .geojson here)")
    p.add_argument("--finish", choices=FINISHES, default="loiter",
                   help="after the end pose: loiter at home (default) or return to launch")
    add_planning_arguments(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    console = Console(stderr=True)
    scenario, plan = plan_from_args(args, console)
    mission, fence = mission_for_scenario(scenario, plan, MissionOptions(finish=args.finish))
    out = Path(args.out or f"{scenario.name}{SUFFIX[args.format]}")
    if args.format == "qgc":
        write_qgc_plan(mission, out)
    else:
        out.write_text(json.dumps(to_geojson(plan, mission, fence), indent=1))
    console.print(f"{len(mission.items)} mission items, {len(mission.fence_items)} fence vertices "
                  f"({fence.source}; ceiling {fence.max_altitude_m:.0f} m) written to {out}")
    return 0
