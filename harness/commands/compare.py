"""`harness compare SCENARIO --px4-build DIR`: the same mission flown by the embedded autopilot and by
real PX4 SITL on the same aircraft, wind and seed; a side-by-side score table, one plot with both
tracks, and the embedded autopilot's fidelity to PX4 (the work: harness/compare.py)."""

from __future__ import annotations

import argparse
import math

from rich.console import Console
from rich.table import Table

from harness.commands.args import (
    add_flight_arguments,
    add_param_argument,
    add_px4_arguments,
    autopilot_from_args,
    live_observers,
    param_overrides_from_args,
    prepare,
)
from harness.compare import (
    AUTOPILOTS,
    FIDELITY_GOAL,
    FIDELITY_METRICS,
    Comparison,
    compare_flights,
    fidelity,
    relative_difference,
    within_goal,
)
from harness.console import fly_with_progress
from harness.flight.orchestrator import Flight, FlightOptions
from harness.flight.sitl import AutopilotChoice
from harness.score.console import format_value

ROWS = (
    ("xte_segments_rms_m", "XTE segments RMS", "m"),
    ("xte_segments_p95_m", "XTE segments p95", "m"),
    ("xte_segments_max_m", "XTE segments max", "m"),
    ("xte_turns_rms_m", "XTE turns RMS", "m"),
    ("xte_turns_p95_m", "XTE turns p95", "m"),
    ("altitude_error_rms_m", "altitude error RMS", "m"),
    ("heading_error_segments_rms_deg", "course error on segments RMS", "°"),
    ("airspeed_mean_m_s", "airspeed mean", "m/s"),
    ("airspeed_min_m_s", "airspeed min", "m/s"),
    ("bank_max_deg", "bank max", "°"),
    ("flight_time_s", "flight time", "s"),
    ("path_time_s", "path time", "s"),
    ("distance_m", "distance on the path", "m"),
    ("energy_wh", "energy", "Wh"),
    ("wall_time_s", "wall time", "s"),
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="fly one mission with the embedded autopilot and with real PX4 SITL; "
                                       "side-by-side scores and fidelity", description=__doc__)
    add_flight_arguments(p)
    g = p.add_argument_group("autopilots")
    add_px4_arguments(g)
    add_param_argument(g)
    p.set_defaults(run=run)


def print_comparison(console: Console, name: str, comparison: Comparison) -> None:
    scores = comparison.scores
    table = Table(title=f"{name}: embedded autopilot vs PX4 SITL")
    table.add_column("")
    for autopilot in scores:
        table.add_column(autopilot, justify="right")
    table.add_column("embedded − PX4", justify="right")
    first, second = scores["embedded"], scores["px4"]
    table.add_row("completed", *("yes" if s.completed else "no" for s in scores.values()), "")
    table.add_row("coverage", *(f"{100 * s.coverage_ratio['overall']:.2f} %" for s in scores.values()),
                  f"{100 * (first.coverage_ratio['overall'] - second.coverage_ratio['overall']):+.2f} pt")
    for key, label, unit in ROWS:
        a, b = getattr(first, key), getattr(second, key)
        rel = relative_difference(a, b) if a is not None and b is not None else math.nan
        table.add_row(label, format_value(a, unit), format_value(b, unit),
                      f"{100 * rel:+.0f} %" if math.isfinite(rel) else "")
    table.add_row("fence breaches", *(str(s.fence_breaches) for s in scores.values()), "")
    console.print(table)
    rel = fidelity(comparison.values["embedded"], comparison.values["px4"])
    fid = Table(title=f"fidelity to PX4 (goal: each within {100 * FIDELITY_GOAL:.0f} % of PX4's)")
    for column in ("", "embedded", "px4", "embedded − PX4", ""):
        fid.add_column(column, justify="left" if not column else "right")
    for key, label in FIDELITY_METRICS.items():
        unit = "s" if key.endswith("_s") else "m"
        fid.add_row(label, *(format_value(comparison.values[a][key], unit) for a in AUTOPILOTS),
                    f"{100 * rel[key]:+.0f} %" if math.isfinite(rel[key]) else "—",
                    "within" if within_goal(rel[key]) else "[red]beyond[/]")
    console.print(fid)
    d = comparison.deviation
    console.print(f"embedded track from PX4's over the whole flight (from the takeoff on): RMS "
                  f"{format_value(d['rms_m'], 'm')}, p95 {format_value(d['p95_m'], 'm')}, max "
                  f"{format_value(d['max_m'], 'm')} ({100 * d['matched_ratio']:.0f} % of the samples matched)")


def run(args: argparse.Namespace) -> int:
    console, err = Console(), Console(stderr=True)
    px4 = autopilot_from_args(args, "px4")
    scenario, plan, mission, fence, wind = prepare(args, console, err)
    live = live_observers(args, [f"{scenario.name}-{a}" for a in AUTOPILOTS])
    flights = []
    for autopilot in AUTOPILOTS:
        choice = px4 if autopilot == "px4" else AutopilotChoice(autopilot, px4.instance)
        label = f"{scenario.name}-{autopilot}"
        observers = (live[label],) if label in live else ()
        options = FlightOptions(wind, args.seed, choice, param_overrides=param_overrides_from_args(args))
        flights.append(Flight(scenario, plan, mission, fence, args.out, options, label=label, observers=observers))
    comparison = compare_flights(flights, lambda f: fly_with_progress(err, f, f"{scenario.name}: {f.autopilot}"),
                                 args.out)
    print_comparison(console, scenario.name, comparison)
    console.print(f"comparison: {comparison.json_path} and {comparison.png_path}; logs "
                  f"{', '.join(str(r.log_path) for r in comparison.results.values())}")
    return 0
