"""`harness upload-parity`: the upload corpus (harness/upload_parity.py) against the embedded autopilot and a real
PX4 SITL build, each variant's MAV_MISSION_RESULT side by side."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from harness.flight.sitl import MAVSDK_BASE_PORT, PX4_BUILD_ENV, Sitl, SitlOptions
from harness.sim.server import SimConfig
from harness.upload_parity import PX4_ANSWERS, RawGcs, corpus, load_answers, markdown_table, run_corpus, save_answers
from planner.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "upload-parity", help="upload a corpus of missions, fences and rally points to each autopilot; compare answers",
        description="Upload a corpus of mission, fence and rally plans (frames × commands, edge cases, whole "
                    "missions) to the embedded autopilot and/or a real PX4 SITL build over raw MAVLink and print "
                    "each variant's MAV_MISSION_RESULT side by side. Exits 1 when the autopilots disagree.")
    p.add_argument("--autopilot", nargs="+", choices=("embedded", "px4"), default=["embedded", "px4"],
                   help="which autopilots to upload to (default: both; px4 needs --px4-build or "
                        f"{PX4_BUILD_ENV})")
    p.add_argument("--px4-build", type=Path, help=f"PX4 SITL build folder (default: ${PX4_BUILD_ENV})")
    p.add_argument("--recorded-px4", action="store_true",
                   help=f"take PX4's column from the answers recorded in {PX4_ANSWERS.name} instead of flying PX4")
    p.add_argument("--record", action="store_true", help=f"with px4: write PX4's answers to {PX4_ANSWERS}")
    p.add_argument("--instance", type=int, default=7, help="SITL instance number N (ports 4560+N, 14540+N; "
                                                           "PX4 needs N <= 9)")
    p.add_argument("--markdown", type=Path, metavar="OUT.md", help="also write the table as Markdown")
    p.set_defaults(run=run)


def answers_of(autopilot: str, instance: int, px4_build: Path | None, console: Console):
    variants = corpus()
    with Sitl(SitlOptions(SimConfig(instance=instance), autopilot, px4_build=px4_build)) as sitl:
        gcs = RawGcs(instance, sitl.options.sim.home)
        try:
            if not gcs.wait_heartbeat(60.0):
                raise RuntimeError(f"no HEARTBEAT from the {autopilot} autopilot on port {MAVSDK_BASE_PORT + instance}")
            if not gcs.wait_position(60.0, home=autopilot == "px4"):
                raise RuntimeError(f"the {autopilot} autopilot has no position (and home) after 60 s")
            with console.status(f"{autopilot}: uploading {len(variants)} variants"):
                return run_corpus(gcs, variants)
        finally:
            gcs.close()


def run(args: argparse.Namespace) -> int:
    console = Console()
    if args.record and "px4" not in args.autopilot:
        raise InputError("--record writes PX4's answers: add px4 to --autopilot")
    columns = {}
    for autopilot in args.autopilot:
        if autopilot == "px4" and args.recorded_px4:
            columns["px4 (recorded)"] = load_answers(PX4_ANSWERS)
            continue
        columns[autopilot] = answers_of(autopilot, args.instance, args.px4_build, console)
        if autopilot == "px4" and args.record:
            save_answers(PX4_ANSWERS, "px4", columns["px4"], about="`harness upload-parity --autopilot px4 --record`")
    table = markdown_table(columns, corpus())
    print(table)
    if args.markdown:
        args.markdown.write_text(table + "\n")
    rows = table.splitlines()[2:]
    differ = [r for r in rows if r.endswith("| **no** |")]
    console.print(f"{len(rows)} variants, {len(differ)} answered differently")
    return 1 if differ and len(columns) > 1 else 0

