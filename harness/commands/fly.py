"""`harness fly SCENARIO`: plan it, fly it in SITL against the JSBSim Maja with wind and a geofence,
log to MCAP and print the score against the planned path."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from harness.commands.plan import add_planning_arguments, plan_from_args, print_plan
from harness.commands.replay import add_live_arguments, live_observers
from harness.commands.score import print_score
from harness.commands.sitl import (
    add_autopilot_arguments,
    add_param_argument,
    add_speed_factor_argument,
    add_wind_arguments,
    autopilot_from_args,
    param_overrides_from_args,
    wind_from_args,
)
from harness.flight.faults import KINDS, parse_fault
from harness.flight.orchestrator import Flight, FlightResult, FlightStatus, check_wind, flight_faults, output_folder
from harness.flight.sitl import MAJA_PARAMS
from harness.mission import Fence, Mission, mission_for_scenario
from harness.mission.source import FlyableMission, load_plan_json, load_qgc_mission, mission_kind
from harness.sim.wind import WindSettings
from planner.errors import InputError
from planner.plan import CoveragePlan
from planner.scenario import Scenario

DEFAULT_OUT = Path(__file__).resolve().parent.parent.parent / "flightlogs"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fly", help="plan a scenario and fly it in SITL with wind and a geofence; log and score",
                       description=__doc__)
    add_flight_arguments(p)
    add_speed_factor_argument(p, None, "max: as fast as the loop goes; with the embedded autopilot the flight "
                                       "is the same at any factor")
    add_param_argument(add_autopilot_arguments(p))
    p.add_argument("--fault", action="append", default=[], metavar="KIND@T[+S]",
                   help=f"inject a fault (repeatable): KIND one of {', '.join(KINDS)} (packet-loss=P, "
                        f"sim-stall=S); T sim seconds, farthest (the mission item farthest from home) or item=N; "
                        f"+S ends it after S sim seconds")
    p.set_defaults(run=run)


def add_flight_arguments(p: argparse.ArgumentParser) -> None:
    """Mission, wind, output folder and planning: what every command that flies a plan takes."""
    add_mission_argument(p)
    add_wind_arguments(p)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                   help="where the .mcap, .score.json and .png go (default flightlogs/)")
    add_planning_arguments(p)
    add_live_arguments(p)


def mission_from_args(args: argparse.Namespace, console: Console, err: Console, params: dict[str, float],
                      refuse_outside: bool = True) -> FlyableMission:
    """MISSION as one of its three kinds (harness/mission/source.py); a scenario is planned (and the plan
    printed) here. `refuse_outside` False lets a fence that cuts the path through (preflight reports it)."""
    kind = mission_kind(args.scenario)
    if kind == ".plan":
        m = load_qgc_mission(args.scenario, params)
    elif kind == "plan.json":
        m = load_plan_json(args.scenario, refuse_outside=refuse_outside)
    else:
        scenario, plan = plan_from_args(args, err)
        mission, fence = mission_for_scenario(scenario, plan, refuse_outside=refuse_outside)
        m = FlyableMission(kind, scenario, plan, mission, fence)
    print_plan(console, m.scenario, m.plan)
    return m


def add_mission_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="MISSION",
                   help="a scenario (name in missions/, e.g. scenario3, or a scenario JSON; planned here), a "
                        "plan.json from `harness plan`, or a QGroundControl .plan (its survey polygons are the "
                        "regions scored)")


def prepare(args: argparse.Namespace, console: Console, err: Console
            ) -> tuple[Scenario, CoveragePlan, Mission, Fence, WindSettings]:
    """Plan (or read) the mission, print the plan, check the wind against the Maja (with the --param overrides),
    build mission and fence."""
    output_folder(args.out)
    wind = wind_from_args(args)
    params = maja_params()
    params.update(param_overrides_from_args(args))
    m = mission_from_args(args, console, err, params)
    for warning in check_wind(wind, m.plan, params):
        err.print(f"[yellow]warning:[/] {warning}")
    return m.scenario, m.plan, m.mission, m.fence, wind


def maja_params(path: Path = MAJA_PARAMS) -> dict[str, float]:
    """A PX4 parameter file's values by name."""
    from harness.autopilot.params import param_values

    return param_values(path)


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
    faults = [parse_fault(spec) for spec in args.fault]
    scenario, plan, mission, fence, wind = prepare(args, console, err)
    params = maja_params()
    params.update(param_overrides_from_args(args))
    faults = flight_faults(faults, mission, plan, params)
    live = live_observers(args, [scenario.name])
    flight = Flight(scenario, plan, mission, fence, wind, args.seed, args.out, speed_factor=args.speed_factor,
                    param_overrides=param_overrides_from_args(args), observers=tuple(live.values()),
                    faults=faults, **autopilot)
    result = fly_with_progress(err, flight, f"flying {scenario.name}")
    if result.score is not None:
        print_score(console, scenario.name, result.score)
    console.print(f"log: {result.log_path} (score and plot beside it)")
    if args.rerun_save:
        console.print(f"rerun recording: {args.rerun_save}")
    if result.score is not None and result.score.failsafe:
        print_failsafe(console, result.score.failsafe)
    if not result.completed and result.failsafe_outcome is None:
        raise InputError(f"flight not completed: {result.reason}; the log is kept at {result.log_path}")
    return 0


def print_failsafe(console: Console, entries: list[dict]) -> None:
    """The score's failsafe section, one small table per fault."""
    from rich.table import Table

    for e in entries:
        table = Table(title=f"failsafe: {e['fault']}", show_header=False)
        table.add_column("", style="bold")
        table.add_column("")
        table.add_row("fault at", f"{e['fault_t_s']:.1f} s (flying {e['mode_at_fault'] or 'unknown'})")
        modes = " → ".join(f"{m['mode']} after {m['after_s']:.1f} s" for m in e["reaction_modes"]) or "none"
        table.add_row("reaction", modes)
        table.add_row("reached home / landed", f"{'yes' if e['reached_home'] else 'no'} / "
                                               f"{'yes' if e['landed'] else 'no'}")
        if e["stall_wall_s"] is not None:
            table.add_row("simulator stood still", f"{e['stall_wall_s']:.1f} s of wall time")
        table.add_row("fence breaches after the fault", str(e["fence_breaches_after_fault"]))
        table.add_row("battery left", "—" if e["battery_left_pct"] is None else f"{e['battery_left_pct']:.0f} %")
        table.add_row("log complete", f"{'yes' if e.get('log_complete') else 'no'} "
                                      f"({e.get('log_truth_records')} of {e.get('truth_samples_flown')} truth records)")
        console.print(table)
