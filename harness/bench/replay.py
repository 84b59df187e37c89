"""The replay's stages on one log, in this process (imports excluded): read the log, match the track as the
score does, send every entity to an .rrd."""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from harness.replay import load_flight
from harness.replay.replay import open_recording, replay


def replay_stages(log: Path, plan: Path | None, repeats: int) -> Iterator[str]:
    """Wall and CPU (process) time of each stage, medians over `repeats`."""
    stages: dict[str, list[tuple[float, float]]] = {"read": [], "match + send + write .rrd": [], "total": []}
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        flight = load_flight(log, plan)
        w1, c1 = time.perf_counter(), time.process_time()
        with tempfile.TemporaryDirectory() as tmp:
            rec = open_recording([flight.name], save=Path(tmp) / "replay.rrd")
            replay([flight], rec)
            rec.disconnect()
        w2, c2 = time.perf_counter(), time.process_time()
        stages["read"].append((w1 - w0, c1 - c0))
        stages["match + send + write .rrd"].append((w2 - w1, c2 - c1))
        stages["total"].append((w2 - w0, c2 - c0))
    duration = flight.track.t_s[-1] - flight.track.t_s[0]
    yield (f"{log.name}: {duration / 60:.1f} min of flight, {len(flight.track)} track samples, "
           f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    yield "| stage | wall median (s) | CPU median (s) |\n|---|---|---|"
    for name, runs in stages.items():
        yield f"| {name} | {statistics.median(w for w, _ in runs):.2f} | {statistics.median(c for _, c in runs):.2f} |"
