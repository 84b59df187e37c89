"""`harness sitl`: a SITL instance to fly by hand (MAVSDK, QGroundControl) — this project's
`make px4_sitl` for the Maja. Runs until Ctrl-C."""

from __future__ import annotations

import argparse
import signal
import threading
from dataclasses import replace
from pathlib import Path

from rich.console import Console

from harness.commands.replay import add_live_arguments, live_observers
from harness.sim.server import SimConfig
from harness.sim.wind import TURBULENCE_LEVELS, WindSettings, parse_gust
from harness.sitl import (
    EXCHANGE_RATE_HZ,
    MAVSDK_BASE_PORT,
    PX4_BUILD_ENV,
    QGC_PORT,
    AutopilotChoice,
    Sitl,
    SitlOptions,
    px4_build_from,
)
from planner.errors import InputError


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
    g = p.add_argument_group("autopilot")
    g.add_argument("--autopilot", choices=tuple(EXCHANGE_RATE_HZ), default="embedded",
                   help="embedded: the harness's PX4-compatible autopilot (default); px4: real PX4 SITL")
    add_px4_arguments(g)
    return g


def add_px4_arguments(g: argparse._ActionsContainer) -> None:
    add_px4_build_argument(g)
    g.add_argument("--instance", type=int, default=0, help="SITL instance: ports 4560+N, 14540+N (default 0)")


def add_px4_build_argument(g: argparse._ActionsContainer) -> None:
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
    choice = AutopilotChoice(autopilot or args.autopilot, args.instance)
    return replace(choice, px4_build=px4_build_from(args.px4_build)) if choice.autopilot == "px4" else choice


def wind_from_args(args: argparse.Namespace) -> WindSettings:
    if not 0.0 <= args.wind < 100.0:
        raise InputError(f"--wind must be in [0, 100) m/s, got {args.wind:g}")
    gusts = tuple(parse_gust(text, args.wind_dir % 360.0) for text in args.gust)
    return WindSettings(args.wind, args.wind_dir % 360.0, gusts=gusts, turbulence=args.turbulence, seed=args.seed)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sitl", help="run a SITL instance (JSBSim Maja + autopilot) until Ctrl-C",
                       description=__doc__)
    p.add_argument("--scenario", help="take home from this scenario (default: the thesis's airfield)")
    add_wind_arguments(p)
    add_speed_factor_argument(p, 1.0, "1: real time, for flying by hand")
    add_autopilot_arguments(p)
    add_live_arguments(p)
    p.set_defaults(run=run)


def _scenario_site(name: str) -> dict:
    """Home (and the scenario's own fence, if it has one) for a SITL instance: SimConfig fields."""
    from harness.mission import home_from_scenario, scenario_fence
    from harness.sim.server import FenceSpec
    from planner.geodesy import GeodeticOrigin
    from planner.geometry import enu_rad_to_compass_deg
    from planner.scenario import load_scenario

    scenario = load_scenario(name)
    home = home_from_scenario(scenario)
    lat, lon, _ = scenario.origin.to_geodetic(home.x, home.y)
    site = {"home": GeodeticOrigin(float(lat), float(lon), scenario.origin.alt_amsl_m),
            "heading_deg": enu_rad_to_compass_deg(home.heading)}
    fence = scenario_fence(scenario)
    if fence is not None:
        site["fence"] = FenceSpec(fence.vertices_deg(scenario.origin), fence.max_altitude_m)
    return site


SITL_BATCH_SIM_S = 1.0
"""`--rerun` sends the session once a second of sim time: a session is mostly flown near real time, where a
flight's 5 s batches would leave the viewer seconds behind."""


def _live_session(sitl: Sitl, scenario: str | None):
    """What `--rerun` streams of a SITL session: truth in the scenario's frame (or home's), its regions and fence."""
    from harness.mission import scenario_fence
    from harness.replay.flight import Site
    from harness.replay.live import SitlSession
    from planner.scenario import load_scenario

    if scenario is None:
        return SitlSession(sitl.simulator, Site(sitl.options.sim.home))
    s = load_scenario(scenario)
    return SitlSession(sitl.simulator, Site(s.origin, tuple((r.name, r.vertices) for r in s.regions)),
                       scenario_fence(s))


def run(args: argparse.Namespace) -> int:
    site = _scenario_site(args.scenario) if args.scenario else {}
    sim = SimConfig(wind=wind_from_args(args), seed=args.seed, speed_factor=args.speed_factor, **site)
    options = SitlOptions.flown_by(autopilot_from_args(args), sim)
    console = Console()
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    name = f"sitl-{args.instance}"
    live = live_observers(args, [name], batch_sim_s=SITL_BATCH_SIM_S).get(name)
    sitl = Sitl(options)
    session = _live_session(sitl, args.scenario) if live is not None else None
    with sitl:
        n = args.instance
        console.print(f"SITL instance {n} running: simulator tcp://127.0.0.1:{sitl.simulator.config.port}, "
                      f"{options.autopilot} autopilot")
        console.print(f"  MAVSDK:          udpin://0.0.0.0:{MAVSDK_BASE_PORT + n}")
        console.print(f"  QGroundControl:  UDP {QGC_PORT}")
        if args.rerun_save:
            console.print(f"  rerun recording: {args.rerun_save}")
        console.print("Ctrl-C to stop.")
        if live is not None:
            live.start(session)
        try:
            while not stop.is_set() and sitl.autopilot_alive() and sitl.simulator.running:
                stop.wait(0.2)
        finally:
            if live is not None:
                live.stop()
        if not stop.is_set():
            raise InputError("the SITL stopped: " + (str(sitl.simulator.error) if sitl.simulator.error
                                                     else "the autopilot process exited"))
    console.print("SITL stopped.")
    return 0
