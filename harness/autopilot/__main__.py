"""`python -m harness.autopilot`: run one embedded-autopilot instance until SIGINT/SIGTERM."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from harness.autopilot.params import ParamStore
from harness.autopilot.simlink import BASE_PORT
from harness.autopilot.vehicle import GCS_BASE_PORT, MAX_INSTANCE, QGC_PORT, Vehicle
from planner.errors import InputError


def parse_home(text: str) -> tuple[float, float, float]:
    """`lat,lon,alt` in degrees and metres AMSL."""
    parts = text.split(",")
    try:
        lat, lon, alt = (float(p) for p in parts)
    except ValueError as exc:
        raise InputError(f"--home must be lat,lon,alt (degrees, degrees, metres), got {text!r}") from exc
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise InputError(f"--home {text!r}: latitude must be within ±90 and longitude within ±180")
    return lat, lon, alt


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are InputErrors, so every bad input gives one line and exit 2."""

    def error(self, message: str):
        raise InputError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m harness.autopilot",
        description="Embedded PX4-compatible fixed-wing autopilot: connects to the simulator on TCP "
        f"{BASE_PORT}+N and serves MAVLink to MAVSDK on UDP {GCS_BASE_PORT}+N and QGC on {QGC_PORT}.",
    )
    p.add_argument("--instance", "-i", type=int, default=0, help="SITL instance N (ports +N, sysid 1+N)")
    p.add_argument(
        "--params", type=Path, default=None, help="PX4 parameter file (QGC format) over the defaults"
    )
    p.add_argument("--home", default=None, help="home as lat,lon,alt (default: position at arming)")
    p.add_argument("--verbose", "-v", action="store_true", help="print status texts to stderr")
    p.add_argument("--parent-pid", type=int, default=None, metavar="PID",
                   help="stop once this process (the one that started the autopilot) is gone")
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if not 0 <= args.instance <= MAX_INSTANCE:
            raise InputError(f"--instance must be 0..{MAX_INSTANCE}, got {args.instance}")
        params = ParamStore(args.params)
        home = parse_home(args.home) if args.home is not None else None
        vehicle = Vehicle(args.instance, params, home, verbose=args.verbose)
        vehicle.parent_pid = args.parent_pid
    except InputError as exc:
        print(f"harness.autopilot: error: {exc}", file=sys.stderr)
        return 2

    def stop(_sig, _frame) -> None:
        vehicle.running = False

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    print(
        f"autopilot instance {args.instance}: simulator tcp://127.0.0.1:{BASE_PORT + args.instance}, "
        f"MAVSDK udpin://0.0.0.0:{GCS_BASE_PORT + args.instance}, QGC udp {QGC_PORT}, sysid {vehicle.sysid}",
        flush=True,
    )
    vehicle.run()
    print(f"autopilot instance {args.instance}: stopped after {vehicle.steps} steps", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
