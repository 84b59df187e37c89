"""`harness scenario new`: assemble a scenario JSON from field files (KML/KMZ, GeoJSON, shapefile, QGC .plan)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

from harness.fields import FORMAT_NAMES, read_fields
from harness.fields.scenario import FRAMES, area_m2, new_scenario, parse_origin, parse_pose
from planner.errors import InputError
from planner.scenario import DEFAULT_CRUISE_SPEED_M_S, DEFAULT_TURN_RADIUS_M, Scenario, load_scenario

DEFAULT_ALTITUDE_AGL_M = 100.0
MAJA_FOV_DEG = math.degrees(2.0 * math.atan(75.0 / 200.0))
"""The thesis's Maja camera: a 75 m footprint at 100 m AGL (scenarios 1-3)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenario", help="make scenario files from the formats fields come in",
                       description="Scenario files (missions/README.md) from field files.")
    verbs = p.add_subparsers(dest="verb", required=True, metavar="VERB")
    new = verbs.add_parser(
        "new",
        help="assemble a scenario JSON from field and no-fly polygon files",
        description="Read field polygons (each polygon of each file becomes a region; a MultiPolygon's parts are "
        "'<name> 1', '<name> 2', …; interior rings are holes) and no-fly polygons, add the start and end poses "
        f"and flight parameters, and write a scenario JSON. Formats, chosen by suffix: {FORMAT_NAMES}. "
        "The result is loaded back through the planner's scenario loader before it is written.",
        epilog="Poses: LAT,LON,HEADING_DEG in degrees, or enu:E,N,HEADING_DEG in metres east and north of the "
        "origin; headings are compass bearings (0 = north, clockwise). A value that starts with '-' is given "
        "with '=', e.g. --start=-33.86,151.21,90. Example: harness scenario new --fields "
        "missions/sources/field-l.kml --origin 50.4314,13.8013,300 --start enu:-250,-150,90 "
        "--end enu:-250,-200,270 -o field-l.json",
    )
    new.add_argument("--fields", nargs="+", required=True, metavar="FILE", help="files with the fields to cover")
    new.add_argument("--no-fly", nargs="+", default=[], metavar="FILE",
                     help="files with polygons the aircraft must never enter")
    new.add_argument("--start", required=True, metavar="POSE", help="where coverage starts (see Poses below)")
    new.add_argument("--end", required=True, metavar="POSE", help="where coverage ends (see Poses below)")
    new.add_argument("--origin", metavar="LAT,LON[,ALT_AMSL_M]",
                     help="the ENU frame's origin and its ground elevation (default: the south-west corner of the "
                     "fields' bounding box at 0 m AMSL, so field coordinates are metres east and north of the fields)")
    new.add_argument("--altitude-agl", type=float, default=DEFAULT_ALTITUDE_AGL_M, metavar="M",
                     help=f"flight altitude above ground (default {DEFAULT_ALTITUDE_AGL_M:g} m, the thesis's)")
    cam = new.add_mutually_exclusive_group()
    cam.add_argument("--fov-deg", type=float, metavar="DEG",
                     help=f"camera across-track field of view (default {MAJA_FOV_DEG:.4f}°, the thesis Maja's: "
                     "a 75 m footprint at 100 m)")
    cam.add_argument("--footprint", type=float, metavar="M", help="footprint width instead of --fov-deg")
    new.add_argument("--turn-radius", type=float, default=DEFAULT_TURN_RADIUS_M, metavar="M",
                     help=f"Dubins turning radius (default {DEFAULT_TURN_RADIUS_M:g} m)")
    new.add_argument("--cruise-speed", type=float, default=DEFAULT_CRUISE_SPEED_M_S, metavar="M/S",
                     help=f"cruise speed (default {DEFAULT_CRUISE_SPEED_M_S:g} m/s)")
    new.add_argument("--no-fly-margin", type=float, metavar="M",
                     help="keep-out margin around every no-fly zone (default: half the footprint width)")
    new.add_argument("--frame", choices=FRAMES, default="enu",
                     help="how polygons are written: enu (default; enu_m metres about the origin, like the shipped "
                     "missions) or lonlat (GeoJSON geometry in the files' own lon/lat)")
    new.add_argument("--name", help="scenario name (default: the output file's stem)")
    new.add_argument("-o", "--out", metavar="OUT.json", help="write here (default: print the JSON)")
    new.set_defaults(run=run_new)


def run_new(args: argparse.Namespace) -> int:
    start, end = parse_pose(args.start, "--start"), parse_pose(args.end, "--end")
    origin = parse_origin(args.origin) if args.origin else None
    fields = [p for f in args.fields for p in read_fields(f)]
    no_fly = [p for f in args.no_fly for p in read_fields(f)]
    name = args.name or (Path(args.out).stem if args.out else "scenario")
    fov = args.fov_deg if args.fov_deg is not None or args.footprint is not None else MAJA_FOV_DEG
    data = new_scenario(
        fields, start, end, no_fly=no_fly, name=name, origin=origin, altitude_agl_m=args.altitude_agl,
        fov_deg=fov, footprint_m=args.footprint, turn_radius_m=args.turn_radius,
        cruise_speed_m_s=args.cruise_speed, no_fly_margin_m=args.no_fly_margin, frame=args.frame,
    )
    text = json.dumps(data, indent=1) + "\n"
    scenario = _validated(text, Path(args.out) if args.out else None)
    if not args.out:
        sys.stdout.write(text)
    areas = ", ".join(f"'{f.name}' {area_m2(f, scenario.origin) / 1e4:.2f} ha" for f in fields)
    print(f"{len(fields)} regions ({areas}), {len(no_fly)} no-fly zones"
          + (f" written to {args.out}" if args.out else ""), file=sys.stderr)
    return 0


def _validated(text: str, out: Path | None) -> Scenario:
    """The scenario `text` loaded back through the planner's loader; written to `out` only if it loads."""
    directory = out.parent if out else None
    if directory and not directory.is_dir():
        raise InputError(f"{out}: its folder does not exist")
    fd, tmp = tempfile.mkstemp(suffix=".json", dir=directory)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        scenario = load_scenario(tmp)
        if out:
            os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return scenario
