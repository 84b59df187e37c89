"""`harness sitl`: a SITL instance to fly by hand (MAVSDK, QGroundControl) — this project's
`make px4_sitl` for the Maja. Runs until Ctrl-C."""

from __future__ import annotations

import argparse
import signal
import threading
from dataclasses import replace
from pathlib import Path

from rich.console import Console

from harness.flight.sitl import (
    EXCHANGE_RATE_HZ,
    MAVSDK_BASE_PORT,
    PX4_BUILD_ENV,
    QGC_PORT,
    Sitl,
    SitlOptions,
    px4_build_from,
)
from harness.sim.wind import TURBULENCE_LEVELS, WindSettings, parse_gust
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


def autopilot_from_args(args: argparse.Namespace, autopilot: str | None = None) -> dict:
    """SitlOptions fields for the chosen autopilot (`autopilot` overrides --autopilot); the instance and the PX4
    build are checked here, before anything starts."""
    autopilot = autopilot or args.autopilot
    if args.instance < 0 or (autopilot == "px4" and args.instance > 9):
        raise InputError(f"--instance must be in 0..9 for PX4 (above 9 it shares MAVSDK port 14549), got "
                         f"{args.instance}" if args.instance >= 0 else f"--instance must be ≥ 0, got {args.instance}")
    build = px4_build_from(args.px4_build) if autopilot == "px4" else None
    return {"autopilot": autopilot, "px4_build": build, "instance": args.instance}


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
    p.set_defaults(run=run)


def _scenario_site(name: str) -> dict:
    """Home (and the scenario's own fence, if it has one) for a SITL instance."""
    from harness.mission import home_from_scenario, scenario_fence
    from harness.sim.server import FenceSpec
    from planner.geometry import enu_rad_to_compass_deg
    from planner.scenario import load_scenario

    scenario = load_scenario(name)
    home = home_from_scenario(scenario)
    lat, lon, _ = scenario.origin.to_geodetic(home.x, home.y)
    site = {"home": (float(lat), float(lon), scenario.origin.alt_amsl_m),
            "heading_deg": enu_rad_to_compass_deg(home.heading)}
    fence = scenario_fence(scenario)
    if fence is not None:
        site["fence"] = FenceSpec(fence.vertices_deg(scenario.origin), fence.max_altitude_m)
    return site


def run(args: argparse.Namespace) -> int:
    options = SitlOptions(wind=wind_from_args(args), seed=args.seed, speed_factor=args.speed_factor,
                          **autopilot_from_args(args))
    if args.scenario:
        options = replace(options, **_scenario_site(args.scenario))
    console = Console()
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    with Sitl(options) as sitl:
        n = args.instance
        console.print(f"SITL instance {n} running: simulator tcp://127.0.0.1:{4560 + n}, {options.autopilot} autopilot")
        console.print(f"  MAVSDK:          udpin://0.0.0.0:{MAVSDK_BASE_PORT + n}")
        console.print(f"  QGroundControl:  UDP {QGC_PORT}")
        console.print("Ctrl-C to stop.")
        while not stop.is_set() and sitl.autopilot_alive() and sitl.simulator.running:
            stop.wait(0.2)
        if not stop.is_set():
            raise InputError("the SITL stopped: " + (str(sitl.simulator.error) if sitl.simulator.error
                                                     else "the autopilot process exited"))
    console.print("SITL stopped.")
    return 0
