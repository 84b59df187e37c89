"""`harness replay LOG…`: flight logs in rerun — map (regions, fence, planned path, waypoints, flown track,
camera footprints), 3D in the scenario's ENU frame (track coloured by cross-track error, aircraft pose,
wind) and time series on the sim-time timeline; several logs side by side. Reads logs; never flies."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from rich.console import Console

from planner.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="show flight logs (.mcap, or PX4 .ulg with --plan) in rerun, or save an .rrd",
                       description=__doc__)
    p.add_argument("logs", nargs="+", metavar="LOG",
                   help="flight logs: .mcap of harness fly/compare, or PX4 ULogs (.ulg, with --plan); each becomes "
                        "its own entity subtree and colour on the shared sim-time timeline")
    p.add_argument("--plan", type=Path, metavar="FILE",
                   help="for .ulg logs: the plan they flew (plan.json of harness plan --out, or a harness "
                        "flight's .mcap)")
    p.add_argument("--save", type=Path, metavar="OUT.rrd", help="write the recording to an .rrd instead of a viewer")
    p.add_argument("--web", action="store_true",
                   help="serve rerun's web viewer on http://localhost:9090 (runs until Ctrl-C)")
    p.add_argument("--from", dest="t_from", type=float, metavar="S", help="start at this sim time (s)")
    p.add_argument("--to", dest="t_to", type=float, metavar="S", help="end at this sim time (s)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from harness.replay import load_flight, unique_names
    from harness.replay.replay import open_recording, replay

    err = Console(stderr=True)
    if args.t_from is not None and args.t_to is not None and args.t_to <= args.t_from:
        raise InputError(f"--to ({args.t_to:g} s) must be after --from ({args.t_from:g} s)")
    if args.save is not None and args.save.suffix.lower() != ".rrd":
        raise InputError(f"--save takes an .rrd file name, not {args.save}")
    paths = [Path(p) for p in args.logs]
    flights = []
    for path, name in zip(paths, unique_names(paths), strict=True):
        flight = load_flight(path, args.plan, name)
        flight.crop(args.t_from, args.t_to)  # an empty window is refused before anything is sent
        if flight.truncated:
            err.print(f"[yellow]{path}: the log was cut off (writer killed?); replaying up to its last complete "
                      f"record at {flight.track.t_s[-1]:.1f} s[/yellow]")
        flights.append(flight)
    rec = open_recording([f.name for f in flights], save=args.save, web=args.web,
                         spawn=args.save is None and not args.web)
    replay(flights, rec, args.t_from, args.t_to, lambda name: err.print(f"replaying {name}"))
    if args.save is not None:
        rec.disconnect()
        err.print(f"recording written to {args.save} (open it with: rerun {args.save})")
    if args.web:
        err.print("Ctrl-C to stop the web viewer.")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0
