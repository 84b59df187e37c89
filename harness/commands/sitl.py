"""`harness sitl`: a SITL instance to fly by hand (MAVSDK, QGroundControl) — this project's
`make px4_sitl` for the Maja. Runs until Ctrl-C."""

from __future__ import annotations

import argparse
import signal
import threading

from rich.console import Console

from harness.sim.wind import TURBULENCE_LEVELS, WindSettings
from harness.sitl import MAVSDK_BASE_PORT, QGC_PORT, Sitl, SitlOptions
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


def add_wind_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by every command that flies (sitl, fly)."""
    g = p.add_argument_group("wind")
    g.add_argument("--wind", type=float, default=0.0, metavar="M/S", help="steady wind speed (default 0)")
    g.add_argument("--wind-dir", type=float, default=270.0, metavar="DEG",
                   help="compass bearing the wind comes from (default 270, westerly)")
    g.add_argument("--turbulence", choices=sorted(TURBULENCE_LEVELS), default="none")
    g.add_argument("--seed", type=int, default=1, help="seed of turbulence and sensor noise (default 1)")


def wind_from_args(args: argparse.Namespace) -> WindSettings:
    if not 0.0 <= args.wind < 100.0:
        raise InputError(f"--wind must be in [0, 100) m/s, got {args.wind:g}")
    return WindSettings(args.wind, args.wind_dir % 360.0, turbulence=args.turbulence, seed=args.seed)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sitl", help="run a SITL instance (JSBSim Maja + autopilot) until Ctrl-C",
                       description=__doc__)
    p.add_argument("--scenario", help="take home from this scenario (default: the thesis's airfield)")
    add_wind_arguments(p)
    p.add_argument("--speed-factor", type=speed_factor, default=1.0, metavar="X|max",
                   help="sim seconds per wall second (default 1: real time, for flying by hand)")
    p.add_argument("--instance", type=int, default=0, help="ports 4560+N, 14540+N (default 0)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    options = SitlOptions(instance=args.instance, wind=wind_from_args(args), seed=args.seed,
                          speed_factor=args.speed_factor)
    if args.scenario:
        from harness.mission import home_from_scenario
        from planner.scenario import load_scenario

        scenario = load_scenario(args.scenario)
        home = home_from_scenario(scenario)
        lat, lon, _ = scenario.origin.to_geodetic(home.x, home.y)
        options = SitlOptions(**{**options.__dict__, "home": (float(lat), float(lon), scenario.origin.alt_amsl_m),
                                 "heading_deg": home.heading_deg})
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
