"""Run one simulator instance in its own process: `python -m harness.sim --instance N ...`.

For the orchestrator (and for pointing a real PX4 SITL at it by hand). Runs until Ctrl-C or until
the autopilot times out / disconnects; prints the events it reports, one a line.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import signal
import sys
import threading

from harness.sim.server import FenceSpec, SimConfig, Simulator
from harness.sim.wind import TURBULENCE_LEVELS, WindSettings
from planner.errors import InputError
from planner.geodesy import THESIS_AIRFIELD, GeodeticOrigin


def parse_speed_factor(text: str) -> float | None:
    if text == "max":
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed factor must be a number or 'max', not {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m harness.sim", description=__doc__.splitlines()[0])
    p.add_argument("--instance", type=int, default=0, help="TCP port 4560+N")
    p.add_argument("--home", type=float, nargs=3, metavar=("LAT_DEG", "LON_DEG", "ALT_AMSL_M"),
                   default=dataclasses.astuple(THESIS_AIRFIELD))
    p.add_argument("--heading-deg", type=float, default=68.0)
    p.add_argument("--wind", type=float, default=0.0, help="steady wind speed, m/s")
    p.add_argument("--wind-dir", type=float, default=0.0, help="compass bearing the wind comes from, deg")
    p.add_argument("--turbulence", choices=sorted(TURBULENCE_LEVELS), default="none")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fence", help='JSON file {"vertices_deg": [[lat, lon], ...], "max_alt_m": 120}')
    p.add_argument("--rate", type=int, default=250, help="exchange rate, Hz (250, 125, 50, 25, ...)")
    p.add_argument("--speed-factor", type=parse_speed_factor, default=None, help="X or max (default)")
    return p


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        fence = None
        if a.fence:
            with open(a.fence) as fh:
                spec = json.load(fh)
            fence = FenceSpec([tuple(v) for v in spec["vertices_deg"]], float(spec["max_alt_m"]))
        cfg = SimConfig(instance=a.instance, home=GeodeticOrigin(*a.home), heading_deg=a.heading_deg,
                        wind=WindSettings(a.wind, a.wind_dir, turbulence=a.turbulence, seed=a.seed),
                        seed=a.seed, fence=fence, exchange_rate_hz=a.rate, speed_factor=a.speed_factor)
        sim = Simulator(cfg)
        sim.start()
    except (InputError, OSError, KeyError, ValueError) as exc:
        print(f"harness.sim: error: {exc}", file=sys.stderr)
        return 2
    done = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: done.set())
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    print(f"simulator instance {cfg.instance} listening on tcp://{cfg.host}:{cfg.port}", flush=True)
    events = sim.event_queue()
    while not done.is_set() and (sim.running or not events.empty()):
        try:
            ev = events.get(timeout=0.2)
        except Exception:
            continue
        print(f"[t={ev.time_s:9.3f} s] {ev.kind}: {ev.message}", flush=True)
    sim.stop()
    return 1 if sim.error else 0


if __name__ == "__main__":
    sys.exit(main())
