"""The commands' console: one progress bar for long work (planning searches, campaigns, preflight flights) and
one for a flight, on stderr so tables stay clean; the console reports are printed on. What a table shows lives
beside what it shows (`harness.plan.console`, `harness.score.console`)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

if TYPE_CHECKING:
    from harness.flight.orchestrator import Flight, FlightResult, FlightStatus


@contextmanager
def progress_bar(console: Console, description: str, unit: str) -> Iterator[Callable[[int, int], None]]:
    """Yields update(done, total); the bar disappears when the work is done."""
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn(unit),
                  TimeElapsedColumn(), console=console, transient=True) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update


def fly_with_progress(err: Console, flight: Flight, description: str) -> FlightResult:
    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"), TimeElapsedColumn())
    with Progress(*columns, console=err, transient=True) as bar:
        task = bar.add_task(description, total=len(flight.mission.items), info="starting SITL")

        def status(s: FlightStatus) -> None:
            xte = "—" if s.xte_m is None else f"{s.xte_m:+.1f} m"
            bar.update(task, completed=s.item, info=f"sim {s.sim_time_s:6.0f} s | item {s.item}/{s.items} | "
                                                   f"XTE {xte} | {s.mode}")

        flight.status = status
        return flight.run()


REPORT_WIDTH = 180
"""Console width when stdout is not a terminal (CI logs, files): wide enough that no name or number wraps."""


def report_console() -> Console:
    return Console(width=None if sys.stdout.isatty() else REPORT_WIDTH)
