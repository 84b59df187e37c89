"""`harness preflight MISSION`: go/no-go before a real Maja flight, on the mission file that will be uploaded.

Checks the aircraft, the PX4 parameters, the mission and its energy against the forecast, then flies the
mission in SITL in the forecast wind from directions all around it. Writes preflight.html (self-contained),
preflight.md, preflight.json and preflight.plan (load it into QGroundControl). Exit 0 go, 1 no-go (the
failing items first), 2 bad input.
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
from pathlib import Path

from rich.console import Console

from harness.autopilot.params import param_values
from harness.commands.args import (
    DEFAULT_OUT,
    add_autopilot_arguments,
    add_mission_argument,
    add_planning_arguments,
    autopilot_from_args,
    mission_from_args,
)
from harness.console import progress_bar
from harness.flight.sitl import MAJA_PARAMS
from harness.mission.source import mission_kind
from harness.preflight import DEFAULT_LIMITS, Conditions, PreflightRequest, load_limits, run_preflight, write_report
from harness.preflight.checks import CAUTION, NO_GO
from harness.preflight.report import ordered, verdict_line
from harness.sim.wind import TURBULENCE_LEVELS
from planner.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("preflight", help="go/no-go report before a real flight: checks and SITL flights in the "
                                         "forecast wind", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_mission_argument(p)
    g = p.add_argument_group("forecast")
    g.add_argument("--wind", type=float, default=0.0, metavar="M/S", help="forecast steady wind (default 0)")
    g.add_argument("--wind-dir", type=float, default=270.0, metavar="DEG",
                   help="compass bearing the wind comes from (default 270); the flights turn it all around")
    g.add_argument("--gust", type=float, default=0.0, metavar="M/S",
                   help="forecast gusts above the steady wind: in the checks, and in every flight as 1-cosine gusts")
    g.add_argument("--turbulence", choices=sorted(TURBULENCE_LEVELS), default="none")
    g.add_argument("--seed", type=int, default=1, help="seed of turbulence and sensor noise (default 1)")
    g = p.add_argument_group("aircraft and limits")
    g.add_argument("--params", type=Path, default=MAJA_PARAMS, metavar="FILE",
                   help="the PX4 parameter file that will be on the aircraft (default aircraft/maja/maja.params)")
    g.add_argument("--thresholds", type=Path, default=DEFAULT_LIMITS, metavar="FILE",
                   help="go/no-go limits (default aircraft/maja/preflight.toml)")
    g.add_argument("--battery-wh", type=float, metavar="WH", help="battery energy (default: the thresholds file's)")
    g.add_argument("--reserve", type=float, metavar="FRACTION",
                   help="share of the battery to have left (default: the thresholds file's, 0.3)")
    g.add_argument("--max-agl", type=float, metavar="M", help="legal ceiling above ground (default 120 m)")
    g = p.add_argument_group("flights")
    g.add_argument("--directions", type=int, metavar="N", help="wind directions to fly (default 8)")
    g.add_argument("--fly-anyway", action="store_true", help="fly even when the static checks already say no-go")
    g.add_argument("--no-failsafes", dest="failsafes", action="store_false",
                   help="skip the failsafe flights (the thresholds file's failsafe_faults, default datalink loss "
                        "and critical battery at the farthest point)")
    add_autopilot_arguments(p)
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="report folder (default flightlogs/preflight-<mission>-<UTC>/)")
    add_planning_arguments(p)
    p.set_defaults(run=run)


def _positive(name: str, value: float | None, low: float = 0.0, high: float = math.inf) -> None:
    if value is not None and not (math.isfinite(value) and low <= value < high):
        raise InputError(f"--{name} must be in [{low:g}, {high:g}), got {value:g}")


def run(args: argparse.Namespace) -> int:
    console, err = Console(), Console(stderr=True)
    limits = load_limits(args.thresholds)
    _positive("wind", args.wind, 0.0, 100.0)
    _positive("gust", args.gust, 0.0, 50.0)
    _positive("battery-wh", args.battery_wh, 1e-9)
    _positive("reserve", args.reserve, 0.0, 1.0)
    _positive("max-agl", args.max_agl, 1e-9)
    directions = args.directions if args.directions is not None else limits.flights.directions
    if directions < 1:
        raise InputError(f"--directions must be ≥ 1, got {directions}")
    autopilot = autopilot_from_args(args)
    if args.workers < 1:
        raise InputError(f"--workers must be ≥ 1, got {args.workers}")
    params = param_values(args.params)
    mission = mission_from_args(args, console, err, params, refuse_outside=False)
    conditions = Conditions(args.wind, args.wind_dir % 360.0, args.gust,
                            args.battery_wh if args.battery_wh is not None else limits.battery.nominal_wh,
                            args.reserve if args.reserve is not None else limits.battery.reserve,
                            args.max_agl if args.max_agl is not None else limits.limits.legal_ceiling_agl_m)
    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    out = args.out or DEFAULT_OUT / f"preflight-{mission.scenario.name}-{stamp}"
    request = PreflightRequest(mission, args.params, conditions, limits, directions, autopilot.autopilot,
                               autopilot.px4_build, out, args.workers, args.seed, args.turbulence, args.fly_anyway,
                               args.failsafes)
    with progress_bar(err, "preflight: SITL flights in the forecast wind", "flights") as update:
        report = run_preflight(request, update)
    mission_file = Path(args.scenario) if mission_kind(args.scenario) == ".plan" else None
    paths = write_report(report, out, mission_file)
    console.print(verdict_line(report), style="bold green" if report.go else "bold red", highlight=False,
                  soft_wrap=True)
    for c in ordered(report.checks):
        style = {NO_GO: "bold red", CAUTION: "yellow"}.get(c.verdict, "green")
        console.print(f"[{style}]{c.verdict.upper():8}[/] {c.group}: {c.name}: {c.value}  [dim](threshold "
                      f"{c.threshold})[/]" + (f" — {c.note}" if c.note and c.verdict != "go" else ""),
                      highlight=False, soft_wrap=True)
    if report.flights_note:
        console.print(f"flights: {report.flights_note}")
    console.print(f"report: {paths['html']} (and {paths['md'].name}); load {paths['plan']} into QGroundControl")
    return 0 if report.go else 1
