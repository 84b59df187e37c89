"""`harness campaign SCENARIO…`: the cartesian matrix of flights (scenarios × wind × direction × turbulence ×
gust × fault × seeds), each on its own SITL instance, planned once per scenario; on local processes or Ray tasks.
Writes DIR/campaign.csv (one row per flight), DIR/campaign.json (settings, versions, summary), each flight's
MCAP under DIR/flights/ and the plots; running the same command again flies only what is not done yet."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.table import Table

from harness.autopilot.params import check_override_names
from harness.campaign import FlightSpec, Row, matrix, parse_values, plot_campaign
from harness.campaign.campaign import fly_campaign
from harness.campaign.fidelity import ConditionFidelity, fidelity_report
from harness.campaign.flight import check_flyable
from harness.campaign.report import fault_reaction, write_json
from harness.commands.args import (
    DEFAULT_OUT,
    add_engine_arguments,
    add_param_argument,
    add_planning_arguments,
    add_px4_build_argument,
    engine_from_args,
    param_overrides_from_args,
    plan_from_args,
)
from harness.compare import FIDELITY_GOAL, FIDELITY_METRICS, within_goal
from harness.console import progress_bar, report_console
from harness.flight.sitl import EXCHANGE_RATE_HZ, MAJA_PARAMS
from harness.mission.source import FlyableMission
from harness.sim.wind import TURBULENCE_LEVELS
from planner.errors import InputError
from planner.scenario import load_scenario

SUMMARY_COLUMNS = (("xte_segments_rms_m", "XTE seg RMS m"), ("xte_segments_p95_m", "XTE seg p95 m"),
                   ("xte_turns_p95_m", "XTE turn p95 m"), ("coverage_ratio.overall", "coverage"),
                   ("flight_time_s", "flight time s"), ("energy_wh", "energy Wh"))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help="fly a matrix of scenarios × wind × direction × turbulence × seeds "
                                        "(local processes or Ray); CSV, JSON and plots", description=__doc__)
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenario names in missions/ or JSON paths")
    add_matrix_arguments(p)
    add_engine_arguments(p)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT / "campaign", metavar="DIR",
                   help="campaign folder (default flightlogs/campaign); flights already in it are not flown again")
    add_planning_arguments(p)
    p.set_defaults(run=run)


def add_matrix_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("matrix (lists a,b,c or ranges START:STOP[:STEP], STOP included)")
    g.add_argument("--wind", default="0", metavar="LIST", help="wind speeds m/s (default 0), e.g. 0,3,5,7")
    g.add_argument("--wind-dir", default="270", metavar="LIST",
                   help="compass bearings the wind comes from (default 270), e.g. 0:360:45 (360 = 0: eight "
                        "directions); calm flights are flown once, not per direction")
    g.add_argument("--turbulence", default="none", metavar="LIST",
                   help=f"turbulence levels (default none) of {', '.join(sorted(TURBULENCE_LEVELS))}")
    g.add_argument("--gust", default="none", metavar="LIST",
                   help="gust settings: none or one 1-cosine gust M/S@T[+S] each (default none), e.g. none,4@120")
    g.add_argument("--fault", default="none", metavar="LIST",
                   help="faults: none or one KIND[=V]@T[+S] each, as harness fly --fault (default none), e.g. "
                        "none,datalink-loss@farthest,battery-critical@farthest")
    g.add_argument("--seeds", default="1", metavar="LIST", help="seeds of turbulence and sensor noise (default 1), "
                                                                "e.g. 1:5")
    a = p.add_argument_group("autopilot")
    a.add_argument("--autopilot", default="embedded", metavar="LIST",
                   help="embedded (default), px4 (real PX4 SITL, --px4-build) or embedded,px4: both fly every "
                        "flight, and DIR/fidelity.md compares them (the embedded autopilot's fidelity to PX4)")
    add_px4_build_argument(a)
    add_param_argument(a)


def autopilot_list(text: str) -> tuple[str, ...]:
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    unknown = [n for n in names if n not in EXCHANGE_RATE_HZ]
    if unknown or not names:
        raise InputError(f"autopilots are {', '.join(EXCHANGE_RATE_HZ)} (comma-separated), "
                                         f"not {text!r}")
    return names


def specs_from_args(args: argparse.Namespace, scenarios: list[str]) -> list[FlightSpec]:
    if "embedded" in args.autopilots:
        check_override_names(MAJA_PARAMS, param_overrides_from_args(args))
    turbulences = [t.strip() for t in args.turbulence.split(",") if t.strip()]
    gusts = [g.strip() for g in args.gust.split(",") if g.strip()]
    faults = [f.strip() for f in args.fault.split(",") if f.strip()]
    return matrix(scenarios, parse_values(args.wind, "wind"), parse_values(args.wind_dir, "wind-dir", wrap=360.0),
                  turbulences, [int(s) for s in parse_values(args.seeds, "seeds", integer=True)], gusts,
                  args.autopilots, param_overrides_from_args(args), faults)


def plan_all(args: argparse.Namespace, names: list[str], err: Console) -> dict[str, FlyableMission]:
    """Each scenario planned once, with the planning options of the command line."""
    plans = {}
    for name in names:
        scenario, plan = plan_from_args(argparse.Namespace(**{**vars(args), "scenario": name}), err)
        plans[scenario.name] = FlyableMission.of_scenario(scenario, plan)
    return plans


def run(args: argparse.Namespace) -> int:
    console, err = report_console(), Console(stderr=True)
    args.autopilots = autopilot_list(args.autopilot)
    for spec in specs_from_args(args, [load_scenario(name).name for name in args.scenarios]):
        check_flyable(spec)  # before anything is planned
    options = engine_from_args(args)
    plans = plan_all(args, args.scenarios, err)
    specs = specs_from_args(args, list(plans))
    rows, run_info = fly_campaign(options, specs, plans, args.out, err)
    settings = {"scenarios": list(plans), "wind_m_s": args.wind, "wind_dir_deg": args.wind_dir,
                "turbulence": args.turbulence, "gust": args.gust, "fault": args.fault, "seeds": args.seeds,
                "autopilots": list(args.autopilots),
                "params": param_overrides_from_args(args), "flights": len(specs),
                "plans": {n: {"total_length_m": p.plan.total_length_m, "headings_deg":
                              p.plan.to_dict(ds=1e9)["headings_deg"]} for n, p in plans.items()}}
    write_json(args.out / "campaign.json", rows, settings, run_info)
    plots = plot_campaign(rows, args.out) if rows else []
    print_campaign(console, rows, run_info)
    with progress_bar(err, "fidelity to PX4: both autopilots' logs", "conditions") as update:
        fidelity = fidelity_report(rows, args.out, {n: p.plan.turn_radius_m for n, p in plans.items()}, update)
    print_fidelity(console, fidelity, args.out / "fidelity.md")
    console.print(f"campaign: {args.out / 'campaign.csv'}, {args.out / 'campaign.json'}, "
                  f"plots {', '.join(p.name for p in plots)}; flight logs in {args.out / 'flights'}")
    if run_info["interrupted"]:
        raise KeyboardInterrupt
    return 0


def print_fidelity(console: Console, report: list[ConditionFidelity], table: Path) -> None:
    """Per condition flown by both autopilots: within the goal, or which metrics are beyond it."""
    for c in report:
        beyond = [f"{FIDELITY_METRICS[k]} {100 * v:+.0f} %" for k, v in c.relative.items() if not within_goal(v)]
        verdict = "[green]within[/]" if not beyond else "[red]beyond[/]: " + ", ".join(beyond)
        console.print(f"fidelity to PX4, {c.condition.label} (seeds {','.join(map(str, c.seeds))}): {verdict}; "
                      f"embedded track from PX4's RMS {c.deviation['rms_m']:.1f} m")
    if report:
        console.print(f"fidelity to PX4 ({100 * FIDELITY_GOAL:.0f} % goal): {table} and {table.with_suffix('.json')}")


def print_campaign(console: Console, rows: list[Row], run_info: dict) -> None:
    table = Table(title="campaign: medians over the completed flights")
    for name in ("scenario", "flights", "completed", *(label for _, label in SUMMARY_COLUMNS)):
        table.add_column(name, justify="left" if name == "scenario" else "right")
    for scenario in dict.fromkeys(r.spec.scenario for r in rows):
        mine = [r for r in rows if r.spec.scenario == scenario]
        done = [r for r in mine if r.completed]
        cells = []
        for column, _ in SUMMARY_COLUMNS:
            values = sorted(v for r in done if isinstance(v := r.metrics.get(column), int | float))
            median = values[len(values) // 2] if values else None
            cells.append("—" if median is None else (f"{100 * median:.1f} %" if column.startswith("coverage")
                                                     else f"{median:.2f}"))
        table.add_row(scenario, str(len(mine)), str(len(done)), *cells)
    console.print(table)
    for r in rows:
        if r.failed:
            console.print(f"[red]failed[/] {r.spec.key}: {r.reason}")
        elif r.spec.fault != "none":
            x = fault_reaction(r)
            react = "no mode change" if x["reaction_mode"] is None else (
                f"{x['first_reaction_mode']} after {x['time_to_first_reaction_s']:.1f} s → {x['reaction_mode']} "
                f"after {x['time_to_reaction_s']:.1f} s")
            console.print(f"[bold]{r.spec.fault}[/] {r.spec.key}: {react}; {r.reason}; "
                          f"{x['fence_breaches_after_fault']} fence breaches after it")
    rate = run_info["flights_per_minute"]
    console.print(f"{run_info['flown']} flown, {run_info['resumed']} already done; {run_info['wall_time_s']:g} s"
                  + (f", {rate:g} flights/minute on {run_info['engine']} with {run_info['workers']} workers"
                     if rate else ""))
