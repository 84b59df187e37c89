"""`harness sitl`: a SITL instance to fly by hand (MAVSDK, QGroundControl) — this project's
`make px4_sitl` for the Maja. Runs until Ctrl-C."""

from __future__ import annotations

import argparse
import signal
import threading

from rich.console import Console

from harness.commands.args import (
    add_autopilot_arguments,
    add_live_arguments,
    add_speed_factor_argument,
    add_wind_arguments,
    autopilot_from_args,
    live_observers,
    wind_from_args,
)
from harness.flight.sitl import MAVSDK_BASE_PORT, QGC_PORT, Sitl, SitlOptions
from harness.sim.server import SimConfig
from planner.errors import InputError

SITL_BATCH_SIM_S = 1.0
"""`--rerun` sends the session once a second of sim time: a session is mostly flown near real time, where a
flight's 5 s batches would leave the viewer seconds behind."""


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
