"""`harness fly SCENARIO`: plan it, fly it in SITL against the JSBSim Maja with wind and a geofence,
log to MCAP and print the score against the planned path."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from harness.commands.plan import add_planning_arguments, add_scenario_argument, plan_from_args, print_plan
from harness.commands.replay import add_live_arguments, live_observers
from harness.commands.score import print_score
from harness.commands.sitl import add_autopilot_arguments, add_wind_arguments, autopilot_from_args, wind_from_args
from harness.fly import Flight, FlightResult, FlightStatus, check_wind
from harness.mission import Fence, Mission, mission_for_scenario
from harness.sim.wind import WindSettings
from harness.sitl import MAJA_PARAMS
from planner.errors import InputError
from planner.plan import CoveragePlan
from planner.scenario import Scenario

DEFAULT_OUT = Path(__file__).resolve().parent.parent.parent / "flightlogs"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fly", help="plan a scenario and fly it in SITL with wind and a geofence; log and score",
                       description=__doc__)
    add_flight_arguments(p)
    add_autopilot_arguments(p)
    p.set_defaults(run=run)


def add_flight_arguments(p: argparse.ArgumentParser) -> None:
    """Scenario, wind, output folder and planning: what every command that flies a plan takes."""
    add_scenario_argument(p)
    add_wind_arguments(p)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                   help="where the .mcap, .score.json and .png go (default flightlogs/)")
    add_planning_arguments(p)
    add_live_arguments(p)


def prepare(args: argparse.Namespace, console: Console, err: Console
            ) -> tuple[Scenario, CoveragePlan, Mission, Fence, WindSettings]:
    """Plan, print the plan, check the wind against the Maja, build mission and fence."""
    from harness.autopilot.params import parse_param_file

    wind = wind_from_args(args)
    scenario, plan = plan_from_args(args, err)
    print_plan(console, scenario, plan)
    params = {name: value for name, (value, _) in parse_param_file(MAJA_PARAMS).items()}
    for warning in check_wind(wind, plan, params):
        err.print(f"[yellow]warning:[/] {warning}")
    mission, fence = mission_for_scenario(scenario, plan)
    return scenario, plan, mission, fence, wind


def fly_with_progress(err: Console, flight: Flight, description: str) -> FlightResult:
    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"), TimeElapsedColumn())
    with Progress(*columns, console=err, transient=True) as bar:
        task = bar.add_task(description, total=len(flight.mission.items), info="starting SITL")

        def status(s: FlightStatus) -> None:
            xte = "—" if s.xte_m is None else f"{s.xte_m:+.1f} m"
            bar.update(task, completed=s.item, info=f"sim {s.sim_time_s:6.0f} s | item {s.item}/{s.items} | "
                                                   f"XTE {xte} | {s.mode}")

        flight.status = status
        return flight.run()


def run(args: argparse.Namespace) -> int:
    console, err = Console(), Console(stderr=True)
    autopilot = autopilot_from_args(args)
    scenario, plan, mission, fence, wind = prepare(args, console, err)
    live = live_observers(args, [scenario.name])
    flight = Flight(scenario, plan, mission, fence, wind, args.seed, args.out, observers=tuple(live.values()),
                    **autopilot)
    result = fly_with_progress(err, flight, f"flying {scenario.name}")
    if result.score is not None:
        print_score(console, scenario.name, result.score)
    console.print(f"log: {result.log_path} (score and plot beside it)")
    if args.rerun_save:
        console.print(f"rerun recording: {args.rerun_save}")
    if not result.completed:
        raise InputError(f"flight not completed: {result.reason}; the log is kept at {result.log_path}")
    return 0
