"""`harness fly SCENARIO`: plan it, fly it in SITL against the JSBSim Maja with wind and a geofence,
log to MCAP and print the score against the planned path."""

from __future__ import annotations

import argparse

from rich.console import Console

from harness.autopilot.params import param_values
from harness.commands.args import (
    add_autopilot_arguments,
    add_flight_arguments,
    add_param_argument,
    add_speed_factor_argument,
    autopilot_from_args,
    live_observers,
    param_overrides_from_args,
    prepare,
)
from harness.console import fly_with_progress
from harness.flight.faults import KINDS, parse_fault
from harness.flight.orchestrator import (
    Flight,
    FlightOptions,
    flight_faults,
)
from harness.flight.sitl import MAJA_PARAMS
from harness.score.console import print_score
from planner.errors import InputError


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


def run(args: argparse.Namespace) -> int:
    console, err = Console(), Console(stderr=True)
    autopilot = autopilot_from_args(args)
    faults = [parse_fault(spec) for spec in args.fault]
    scenario, plan, mission, fence, wind = prepare(args, console, err)
    params = param_values(MAJA_PARAMS)
    params.update(param_overrides_from_args(args))
    faults = flight_faults(faults, mission, plan, params)
    live = live_observers(args, [scenario.name])
    options = FlightOptions(wind, args.seed, autopilot, args.speed_factor, param_overrides_from_args(args),
                            tuple(faults))
    flight = Flight(scenario, plan, mission, fence, args.out, options, observers=tuple(live.values()))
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
        if e.get("injection") is not None:
            table.add_row("MAV_CMD_INJECT_FAILURE", injection_text(e["injection"]))
        if e.get("recovery") is not None:
            table.add_row("… FAILURE_TYPE_OK", injection_text(e["recovery"]))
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


def injection_text(answer: dict) -> str:
    """A sensor fault's MAV_CMD_INJECT_FAILURE and what the autopilot answered (a refusal said as one)."""
    result = answer["mav_result"] or "no answer"
    refused = "" if result == "MAV_RESULT_ACCEPTED" else " — NOT injected"
    return f"{answer['unit']} {answer['type']}: {result} (MAVSDK {answer['mavsdk_result']}){refused}"
