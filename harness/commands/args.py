"""The arguments more than one command takes, and their reading: one place, so that `fly`, `compare`,
`preflight`, `campaign` and `regress` spell, default and check an option the same way.

The planner's, the flight's, the mission's and the campaign's modules are imported where an option needs them,
not here at once, so that a command still pays for its own imports alone (commands/__init__): `harness sitl`
loads no planner, `harness plan` no simulator."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from rich.console import Console

from harness.console import progress_bar
from harness.plan.console import print_plan
from harness.sim.wind import TURBULENCE_LEVELS, WindSettings, parse_gust
from planner.errors import InputError

if TYPE_CHECKING:
    from harness.flight.sitl import AutopilotChoice
    from harness.mission import Fence, Mission
    from harness.mission.source import FlyableMission
    from planner.plan import CoveragePlan
    from planner.scenario import Scenario

DEFAULT_OUT = Path(__file__).resolve().parent.parent.parent / "flightlogs"


def add_scenario_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="a scenario name in missions/ (e.g. scenario3) or a path to a scenario JSON")


def add_planning_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by every command that plans (plan, export, fly)."""
    from planner.gtsp import AUTO_EXACT_MAX_CLUSTERS, FORMULATIONS
    from planner.plan import SEARCHES
    from planner.search import SOLVERS

    g = p.add_argument_group("planning")
    g.add_argument("--turn-radius", type=float, metavar="M", help="Dubins turning radius (default: scenario's, 85 m)")
    g.add_argument("--footprint", type=float, metavar="M", help="camera footprint width (default: from the camera)")
    g.add_argument("--heading-step", type=float, default=5.0, metavar="DEG",
                   help="coverage-heading grid step in (0, 90] degrees (default 5)")
    g.add_argument("--search", choices=SEARCHES, default="auto",
                   help="auto (default): bounded where the instance is small enough for it, else descent; "
                        "bounded: bound-pruned grid + 1° refinement, the grid's optimum; descent: per-region "
                        "bounds and coordinate descent over the regions' headings, for up to 500 segments "
                        "(no proof of optimality: the plan says how far from a lower bound it is); "
                        "exhaustive: every grid combination")
    g.add_argument("--no-reentry", action="store_true", help="cover each region in one go (no re-entries)")
    g.add_argument("--optimize-strips", action="store_true",
                   help="beyond the thesis: slide each region's strips within their slack and trim segment ends "
                        "to where the camera's images still reach the region (coverage kept ≥ 99.9 %%)")
    g.add_argument("--convex-hull", action="store_true", help="plan non-convex regions as their convex hulls")
    g.add_argument("--solver", choices=SOLVERS, default="auto",
                   help="GTSP solver per combination: auto (default: Held-Karp up to "
                        f"{AUTO_EXACT_MAX_CLUSTERS} segments, LKH above), LKH (the thesis's), Held-Karp "
                        "(exact, ≤ 18 segments) or the thesis's DFJ ILP with HiGHS (exact within --ilp-time-limit)")
    g.add_argument("--ilp-time-limit", type=float, default=60.0, metavar="S",
                   help="wall-time limit per ILP solve (default 60 s); the result says if optimality was proven")
    g.add_argument("--formulation", choices=FORMULATIONS, default="symmetric",
                   help="how LKH sees the GTSP: symmetric endpoint TSP (default) or the thesis's Noon-Bean ATSP")
    g.add_argument("--lkh-runs", type=int, default=3, metavar="N", help="LKH runs per combination (default 3)")
    g.add_argument("--no-plan-cache", action="store_true",
                   help="plan again even if this scenario was planned with the same settings before "
                        "(cache: $HARNESS_PLAN_CACHE or ~/.cache/coverage-harness/plans)")
    g.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), metavar="N",
                   help="worker processes (default: 2)")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    from planner.scenario import load_scenario

    scenario = load_scenario(args.scenario, convex_hull=args.convex_hull)
    changes = {}
    for name, field in (("turn_radius", "turn_radius_m"), ("footprint", "footprint_m")):
        value = getattr(args, name)
        if value is not None:
            if not math.isfinite(value) or value <= 0:
                raise InputError(f"--{name.replace('_', '-')} must be a positive number of metres, got {value:g}")
            changes[field] = value
    return dataclasses.replace(scenario, **changes)


def plan_from_args(args: argparse.Namespace, console: Console) -> tuple[Scenario, CoveragePlan]:
    from harness.plan.cache import PlanSettings, plan_cached
    from planner.search import SolverOptions

    scenario = scenario_from_args(args)
    if args.lkh_runs < 1:
        raise InputError(f"--lkh-runs must be ≥ 1, got {args.lkh_runs}")
    if args.workers < 1:
        raise InputError(f"--workers must be ≥ 1, got {args.workers}")
    if not args.ilp_time_limit > 0:
        raise InputError(f"--ilp-time-limit must be > 0 s, got {args.ilp_time_limit:g}")
    options = SolverOptions(solver=args.solver, formulation=args.formulation, runs=args.lkh_runs,
                            ilp_time_limit_s=args.ilp_time_limit, optimize_strips=args.optimize_strips)
    settings = PlanSettings(args.no_reentry, args.search, args.heading_step, options=options)
    with progress_bar(console, f"planning {scenario.name}", "combinations") as update:
        plan, cached = plan_cached(scenario, settings, args.workers, update, use_cache=not args.no_plan_cache)
    if cached is not None:
        console.print(f"plan read from the plan cache: {cached} (--no-plan-cache re-plans)")
    return scenario, plan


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
    from harness.mission.source import FlyableMission, load_plan_json, load_qgc_mission, mission_kind

    kind = mission_kind(args.scenario)
    if kind == ".plan":
        m = load_qgc_mission(args.scenario, params)
    elif kind == "plan.json":
        m = load_plan_json(args.scenario, refuse_outside=refuse_outside)
    else:
        m = FlyableMission.of_scenario(*plan_from_args(args, err), refuse_outside=refuse_outside)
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
    from harness.autopilot.params import param_values
    from harness.flight.orchestrator import check_wind, output_folder
    from harness.flight.sitl import MAJA_PARAMS

    output_folder(args.out)
    wind = wind_from_args(args)
    params = param_values(MAJA_PARAMS)
    params.update(param_overrides_from_args(args))
    m = mission_from_args(args, console, err, params)
    for warning in check_wind(wind, m.plan, params):
        err.print(f"[yellow]warning:[/] {warning}")
    return m.scenario, m.plan, m.mission, m.fence, wind


def speed_factor(text: str) -> float | None:
    if text == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number or 'max', not {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, not {text!r}")
    return value


def add_speed_factor_argument(p: argparse.ArgumentParser, default: float | None, why: str) -> None:
    p.add_argument("--speed-factor", type=speed_factor, default=default, metavar="X|max",
                   help=f"sim seconds per wall second at most (default {why})")


def add_wind_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by every command that flies (sitl, fly)."""
    g = p.add_argument_group("wind")
    g.add_argument("--wind", type=float, default=0.0, metavar="M/S", help="steady wind speed (default 0)")
    g.add_argument("--wind-dir", type=float, default=270.0, metavar="DEG",
                   help="compass bearing the wind comes from (default 270, westerly)")
    g.add_argument("--gust", action="append", default=[], metavar="M/S@T[+S]",
                   help="a 1-cosine gust of M/S from the wind direction starting at sim time T s, lasting S s "
                        "(default 6); repeatable, e.g. --gust 4@120 --gust 6@300+10")
    g.add_argument("--turbulence", choices=sorted(TURBULENCE_LEVELS), default="none")
    g.add_argument("--seed", type=int, default=1, help="seed of turbulence and sensor noise (default 1)")


def add_autopilot_arguments(p: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """Which autopilot flies: the embedded one (no install) or a user's PX4 SITL build."""
    from harness.flight.sitl import EXCHANGE_RATE_HZ

    g = p.add_argument_group("autopilot")
    g.add_argument("--autopilot", choices=tuple(EXCHANGE_RATE_HZ), default="embedded",
                   help="embedded: the harness's PX4-compatible autopilot (default); px4: real PX4 SITL")
    add_px4_arguments(g)
    return g


def add_px4_arguments(g: argparse._ActionsContainer) -> None:
    add_px4_build_argument(g)
    g.add_argument("--instance", type=int, default=0, help="SITL instance: ports 4560+N, 14540+N (default 0)")


def add_px4_build_argument(g: argparse._ActionsContainer) -> None:
    from harness.flight.sitl import PX4_BUILD_ENV

    g.add_argument("--px4-build", type=Path, default=None, metavar="DIR",
                   help=f"PX4 SITL build folder (PX4-Autopilot/build/px4_sitl_default) for --autopilot px4; "
                        f"default ${PX4_BUILD_ENV}")


def add_param_argument(g: argparse._ActionsContainer) -> None:
    g.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a PX4 parameter over aircraft/maja/maja.params, for either autopilot; repeatable, "
                        "e.g. --param NPFG_PERIOD=25 --param NAV_ACC_RAD=3")


def param_overrides_from_args(args: argparse.Namespace) -> dict[str, float]:
    from harness.autopilot.params import parse_override

    return dict(parse_override(text) for text in args.param)


def autopilot_from_args(args: argparse.Namespace, autopilot: str | None = None) -> AutopilotChoice:
    """The chosen autopilot (`autopilot` overrides --autopilot) on --instance; the instance, then the PX4 build,
    are checked here, before anything starts."""
    from harness.flight.sitl import AutopilotChoice, px4_build_from

    choice = AutopilotChoice(autopilot or args.autopilot, args.instance)
    if choice.autopilot != "px4":
        return choice
    return dataclasses.replace(choice, px4_build=px4_build_from(args.px4_build))


def wind_from_args(args: argparse.Namespace) -> WindSettings:
    if not 0.0 <= args.wind < 100.0:
        raise InputError(f"--wind must be in [0, 100) m/s, got {args.wind:g}")
    gusts = tuple(parse_gust(text, args.wind_dir % 360.0) for text in args.gust)
    return WindSettings(args.wind, args.wind_dir % 360.0, gusts=gusts, turbulence=args.turbulence, seed=args.seed)


def add_live_arguments(p: argparse.ArgumentParser) -> None:
    """`--rerun` / `--rerun-save`: what every command that flies takes to stream the flight to rerun."""
    g = p.add_argument_group("live replay (rerun)")
    g.add_argument("--rerun", action="store_true",
                   help="stream the flight to a rerun viewer while flying (spawns the native viewer)")
    g.add_argument("--rerun-save", type=Path, metavar="OUT.rrd",
                   help="stream the flight to this .rrd while flying (no viewer needed)")


def live_observers(args: argparse.Namespace, names: list[str], batch_sim_s: float | None = None) -> dict:
    """One live observer per flight name on one recording (empty without --rerun / --rerun-save); batches
    of `batch_sim_s` of sim time (default: the observer's own)."""
    if not (args.rerun or args.rerun_save):
        return {}
    from harness.replay.live import LiveRerun
    from harness.replay.record import colour
    from harness.replay.replay import open_recording

    if args.rerun_save is not None and args.rerun_save.suffix.lower() != ".rrd":
        raise InputError(f"--rerun-save takes an .rrd file name, not {args.rerun_save}")
    rec = open_recording(names, save=args.rerun_save, spawn=args.rerun)
    batch = {} if batch_sim_s is None else {"batch_sim_s": batch_sim_s}
    return {name: LiveRerun(rec, name, colour(i), **batch) for i, name in enumerate(names)}


def add_engine_arguments(p: argparse.ArgumentParser) -> None:
    from harness.campaign.campaign import DEFAULT_WALL_TIMEOUT_S, ENGINES

    g = p.add_argument_group("engine (--workers: flights at a time, and planning processes)")
    g.add_argument("--engine", choices=ENGINES, default="local",
                   help="local: one process per flight (default); ray: Ray tasks of one CPU each "
                        "(pip install -e '.[ray]')")
    g.add_argument("--address", default=None, metavar="RAY_ADDRESS",
                   help="an existing Ray cluster (e.g. ray://head:10001 or auto); default: a local Ray instance")
    g.add_argument("--flight-timeout", type=float, default=DEFAULT_WALL_TIMEOUT_S, metavar="S",
                   help=f"wall-time guard per flight (default {DEFAULT_WALL_TIMEOUT_S:g} s); beyond it the flight "
                        "is stopped and is a failed row")


def engine_from_args(args: argparse.Namespace) -> dict:
    from harness.flight.sitl import px4_build_from

    if args.address and args.engine != "ray":
        raise InputError("--address is a Ray cluster's address: it needs --engine ray")
    if not args.flight_timeout > 0:
        raise InputError(f"--flight-timeout must be > 0 s, got {args.flight_timeout:g}")
    build = px4_build_from(args.px4_build) if "px4" in args.autopilots else None
    if args.engine == "ray":
        from harness.campaign.ray_engine import import_ray

        import_ray()
    return {"engine": args.engine, "address": args.address, "workers": args.workers,
            "wall_timeout_s": args.flight_timeout, "px4_build": build}
