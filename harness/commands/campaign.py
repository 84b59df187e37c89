"""`harness campaign SCENARIO…`: the cartesian matrix of flights (scenarios × wind × direction × turbulence ×
gust × seeds), each on its own SITL instance, planned once per scenario; on local processes or Ray tasks.
Writes DIR/campaign.csv (one row per flight), DIR/campaign.json (settings, versions, summary), each flight's
MCAP under DIR/flights/ and the plots; running the same command again flies only what is not done yet."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from harness.autopilot.params import check_override_names
from harness.campaign import ENGINES, FlightSpec, Planned, Row, matrix, parse_values, plot_campaign, run_campaign
from harness.campaign.campaign import DEFAULT_WALL_TIMEOUT_S, done_row, row_path
from harness.campaign.flight import check_flyable
from harness.campaign.report import write_json
from harness.commands.fly import DEFAULT_OUT
from harness.commands.plan import add_planning_arguments, plan_from_args
from harness.commands.sitl import add_param_argument, add_px4_build_argument, param_overrides_from_args
from harness.console import progress_bar
from harness.flight.sitl import EXCHANGE_RATE_HZ, MAJA_PARAMS, px4_build_from
from harness.sim.wind import TURBULENCE_LEVELS
from planner.errors import InputError
from planner.scenario import load_scenario

SUMMARY_COLUMNS = (("xte_segments_rms_m", "XTE seg RMS m"), ("xte_segments_p95_m", "XTE seg p95 m"),
                   ("xte_turns_p95_m", "XTE turn p95 m"), ("coverage_ratio.overall", "coverage"),
                   ("flight_time_s", "flight time s"), ("energy_wh", "energy Wh"))


REPORT_WIDTH = 180
"""Console width when stdout is not a terminal (CI logs, files): wide enough that no name or number wraps."""


def report_console() -> Console:
    return Console(width=None if sys.stdout.isatty() else REPORT_WIDTH)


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
    g.add_argument("--seeds", default="1", metavar="LIST", help="seeds of turbulence and sensor noise (default 1), "
                                                                "e.g. 1:5")
    a = p.add_argument_group("autopilot")
    a.add_argument("--autopilot", choices=tuple(EXCHANGE_RATE_HZ), default="embedded",
                   help="embedded (default) or px4 (real PX4 SITL, --px4-build)")
    add_px4_build_argument(a)
    add_param_argument(a)


def add_engine_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("engine (--workers: flights at a time, and planning processes)")
    g.add_argument("--engine", choices=ENGINES, default="local",
                   help="local: one process per flight (default); ray: Ray tasks of one CPU each "
                        "(pip install -e '.[ray]')")
    g.add_argument("--address", default=None, metavar="RAY_ADDRESS",
                   help="an existing Ray cluster (e.g. ray://head:10001 or auto); default: a local Ray instance")
    g.add_argument("--flight-timeout", type=float, default=DEFAULT_WALL_TIMEOUT_S, metavar="S",
                   help=f"wall-time guard per flight (default {DEFAULT_WALL_TIMEOUT_S:g} s); beyond it the flight "
                        "is stopped and is a failed row")


def specs_from_args(args: argparse.Namespace, scenarios: list[str]) -> list[FlightSpec]:
    if args.autopilot == "embedded":
        check_override_names(MAJA_PARAMS, param_overrides_from_args(args))
    turbulences = [t.strip() for t in args.turbulence.split(",") if t.strip()]
    gusts = [g.strip() for g in args.gust.split(",") if g.strip()]
    return matrix(scenarios, parse_values(args.wind, "wind"), parse_values(args.wind_dir, "wind-dir", wrap=360.0),
                  turbulences, [int(s) for s in parse_values(args.seeds, "seeds", integer=True)], gusts,
                  args.autopilot, param_overrides_from_args(args))


def plan_all(args: argparse.Namespace, names: list[str], err: Console) -> dict[str, Planned]:
    """Each scenario planned once, with the planning options of the command line."""
    plans = {}
    for name in names:
        scenario, plan = plan_from_args(argparse.Namespace(**{**vars(args), "scenario": name}), err)
        plans[scenario.name] = Planned.of(scenario, plan)
    return plans


def engine_from_args(args: argparse.Namespace) -> dict:
    if args.address and args.engine != "ray":
        raise InputError("--address is a Ray cluster's address: it needs --engine ray")
    if not args.flight_timeout > 0:
        raise InputError(f"--flight-timeout must be > 0 s, got {args.flight_timeout:g}")
    build = px4_build_from(args.px4_build) if args.autopilot == "px4" else None
    if args.engine == "ray":
        from harness.campaign.ray_engine import import_ray

        import_ray()
    return {"engine": args.engine, "address": args.address, "workers": args.workers,
            "wall_timeout_s": args.flight_timeout, "px4_build": build}


def _interrupt(*_) -> None:
    raise KeyboardInterrupt


def fly_campaign(args: argparse.Namespace, specs: list[FlightSpec], plans: dict[str, Planned], out: Path,
                 err: Console, resume: bool = True) -> tuple[list[Row], dict]:
    """Run the campaign with a progress bar over flights; the rows and how it ran (engine, flights/minute)."""
    options = engine_from_args(args)
    t0 = time.time()
    interrupted = False
    previous = signal.signal(signal.SIGTERM, _interrupt)  # a CI cancel stops the flights as Ctrl-C does
    try:
        with progress_bar(err, f"campaign: {len(specs)} flights ({options['engine']})", "flights") as update:
            rows = run_campaign(specs, out_dir=out, plans=plans, resume=resume, progress=update, **options)
    except KeyboardInterrupt:  # the finished flights' rows are kept: report them, then stop
        interrupted = True
        rows = [r for s in specs if (r := done_row(out, s, plans[s.scenario])) is not None]
    finally:
        signal.signal(signal.SIGTERM, previous)
    wall = time.time() - t0
    flown = sum(1 for r in rows if row_path(out, r.spec).stat().st_mtime >= t0)
    run = {"engine": options["engine"], "address": options["address"], "workers": options["workers"],
           "flown": flown, "resumed": len(rows) - flown, "wall_time_s": round(wall, 1),
           "flights_per_minute": round(60.0 * flown / wall, 2) if flown else None, "interrupted": interrupted}
    return rows, run


def run(args: argparse.Namespace) -> int:
    console, err = report_console(), Console(stderr=True)
    for spec in specs_from_args(args, [load_scenario(name).name for name in args.scenarios]):
        check_flyable(spec)  # before anything is planned
    engine_from_args(args)
    plans = plan_all(args, args.scenarios, err)
    specs = specs_from_args(args, list(plans))
    rows, run_info = fly_campaign(args, specs, plans, args.out, err)
    settings = {"scenarios": list(plans), "wind_m_s": args.wind, "wind_dir_deg": args.wind_dir,
                "turbulence": args.turbulence, "gust": args.gust, "seeds": args.seeds, "autopilot": args.autopilot,
                "params": param_overrides_from_args(args), "flights": len(specs),
                "plans": {n: {"total_length_m": p.plan.total_length_m, "headings_deg":
                              p.plan.to_dict(ds=1e9)["headings_deg"]} for n, p in plans.items()}}
    write_json(args.out / "campaign.json", rows, settings, run_info)
    plots = plot_campaign(rows, args.out) if rows else []
    print_campaign(console, rows, run_info)
    console.print(f"campaign: {args.out / 'campaign.csv'}, {args.out / 'campaign.json'}, "
                  f"plots {', '.join(p.name for p in plots)}; flight logs in {args.out / 'flights'}")
    if run_info["interrupted"]:
        raise KeyboardInterrupt
    return 0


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
        if not r.completed:
            console.print(f"[red]failed[/] {r.spec.key}: {r.reason}")
    rate = run_info["flights_per_minute"]
    console.print(f"{run_info['flown']} flown, {run_info['resumed']} already done; {run_info['wall_time_s']:g} s"
                  + (f", {rate:g} flights/minute on {run_info['engine']} with {run_info['workers']} workers"
                     if rate else ""))
