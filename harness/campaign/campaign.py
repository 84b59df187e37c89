"""`run_campaign`: fly a list of `FlightSpec`s on the local engine (processes) or Ray, resumably, and keep one
row per flight in `out_dir` (`flights/<key>.row.json`, gathered into campaign.csv as each flight ends)."""

from __future__ import annotations

import json
import signal
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from rich.console import Console

from harness.campaign.flight import FLIGHTS_DIR, check_flyable, plan_once, spec_faults
from harness.campaign.report import write_csv
from harness.campaign.row import Row
from harness.campaign.spec import FlightSpec
from harness.console import progress_bar
from harness.mission.source import FlyableMission
from planner.errors import InputError

ENGINES = ("local", "ray")
DEFAULT_WALL_TIMEOUT_S = 3600.0
"""Wall-time guard per flight, a last resort: a flight ends itself on its sim-time timeout (3× the planned time
+ 600 s) or when the simulator's clock stands still; on a loaded machine a flight can run slower than real
time."""
CSV_NAME = "campaign.csv"


def row_path(out_dir: Path, spec: FlightSpec) -> Path:
    return out_dir / FLIGHTS_DIR / f"{spec.key}.row.json"


def done_row(out_dir: Path, spec: FlightSpec, planned: FlyableMission) -> Row | None:
    """The stored row of this flight if it was flown before with the same plan (a re-planned scenario flies
    again)."""
    path = row_path(out_dir, spec)
    if not path.is_file():
        return None
    try:
        row = Row.from_dict(json.loads(path.read_text()))
    except (ValueError, KeyError, TypeError):
        return None
    if row.spec != spec or abs(row.plan_length_m - planned.plan.total_length_m) > 1e-3:
        return None
    return row


def run_campaign(specs: Sequence[FlightSpec], *, out_dir: Path, workers: int | None = 2, engine: str = "local",
                 address: str | None = None, plans: dict[str, FlyableMission] | None = None, resume: bool = True,
                 wall_timeout_s: float = DEFAULT_WALL_TIMEOUT_S, px4_build: Path | None = None,
                 progress: Callable[[int, int], None] | None = None) -> list[Row]:
    """Fly every spec (each on its own SITL instance) and return their rows in the order of `specs`.

    Scenarios are planned once here unless `plans` has them. With `resume`, flights whose rows are already in
    `out_dir` are not flown again. A flight that fails, crashes or outlives `wall_timeout_s` is a failed
    row; the others go on. `workers` flights run at a time (Ray with an `address` and None: the cluster's
    CPUs). Rows of flights stopped by Ctrl-C are not kept, so the next run flies them."""
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be ≥ 1, got {workers}")
    if engine == "ray":
        from harness.campaign.ray_engine import import_ray

        import_ray()
    specs = list(dict.fromkeys(specs))
    for spec in specs:
        check_flyable(spec)
    plans = dict(plans or {})
    for name in dict.fromkeys(s.scenario for s in specs):
        if name not in plans:
            plans[name] = plan_once(name)
    for spec in specs:
        spec_faults(spec, plans[spec.scenario])
    (out_dir / FLIGHTS_DIR).mkdir(parents=True, exist_ok=True)
    rows: dict[FlightSpec, Row] = {}
    if resume:
        for spec in specs:
            row = done_row(out_dir, spec, plans[spec.scenario])
            if row is not None:
                rows[spec] = row
    todo = [s for s in specs if s not in rows]
    if progress:
        progress(len(rows), len(specs))

    def on_row(row: Row) -> None:
        row_path(out_dir, row.spec).write_text(json.dumps(row.to_dict(), indent=1))
        rows[row.spec] = row
        write_csv([rows[s] for s in specs if s in rows], out_dir / CSV_NAME)
        if progress:
            progress(len(rows), len(specs))

    if todo:
        if engine == "ray":
            from harness.campaign.ray_engine import run_ray

            run_ray(todo, plans, out_dir, workers, wall_timeout_s, on_row, address, px4_build)
        else:
            from harness.campaign.local import run_local

            run_local(todo, plans, out_dir, workers or 1, wall_timeout_s, on_row, px4_build)
    ordered = [rows[s] for s in specs if s in rows]
    write_csv(ordered, out_dir / CSV_NAME)
    return ordered


def _interrupt(*_) -> None:
    raise KeyboardInterrupt


def fly_campaign(options: dict, specs: list[FlightSpec], plans: dict[str, FlyableMission], out: Path,
                 err: Console, resume: bool = True) -> tuple[list[Row], dict]:
    """Run the campaign with a progress bar over flights on `err`, with the engine `options` of
    `harness.commands.args.engine_from_args`; the rows and how it ran (engine, flights/minute)."""
    t0 = time.time()
    interrupted = False
    previous = signal.signal(signal.SIGTERM, _interrupt)  # a CI cancel stops the flights as Ctrl-C does
    try:
        with progress_bar(err, f"campaign: {len(specs)} flights ({options['engine']})", "flights") as update:
            rows = run_campaign(specs, out_dir=out, plans=plans, resume=resume, progress=update, **options)
    except KeyboardInterrupt:  # the finished flights' rows are kept: report them, then stop
        interrupted = True
        rows = [r for s in specs if (r := done_row(out, s, plans[s.scenario])) is not None]
    finally:
        signal.signal(signal.SIGTERM, previous)
    wall = time.time() - t0
    flown = sum(1 for r in rows if row_path(out, r.spec).stat().st_mtime >= t0)
    run = {"engine": options["engine"], "address": options["address"], "workers": options["workers"],
           "flown": flown, "resumed": len(rows) - flown, "wall_time_s": round(wall, 1),
           "flights_per_minute": round(60.0 * flown / wall, 2) if flown else None, "interrupted": interrupted}
    return rows, run
