"""`harness compare`'s job: one mission flown by the embedded autopilot and by real PX4 SITL on the same
aircraft, wind and seed, and the embedded autopilot's fidelity to PX4 (how far its tracking and time are
from PX4's); the report as JSON and both tracks in one PNG."""

from __future__ import annotations

import datetime as dt
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from harness.flight.orchestrator import Flight, FlightResult
from harness.score import Score
from planner.errors import InputError

AUTOPILOTS = ("embedded", "px4")
FIDELITY_METRICS = {
    "xte_segments_rms_m": "XTE segments RMS",
    "xte_segments_p95_m": "XTE segments p95",
    "path_time_s": "path time",
}
"""What the embedded autopilot must reproduce of PX4's flights (goal: within FIDELITY_GOAL). Time is the
time on the planned path: the whole flight time also holds the time on the ground before arming, which
runs on MAVSDK's wall-clock heartbeat and so lasts longer in sim time the faster the autopilot runs."""
FIDELITY_GOAL = 0.25


def fidelity(embedded: Score, px4: Score) -> dict[str, float]:
    """Relative difference embedded vs PX4 of each FIDELITY_METRICS entry: (embedded − PX4) / PX4."""
    out = {}
    for key in FIDELITY_METRICS:
        a, b = getattr(embedded, key), getattr(px4, key)
        out[key] = (a - b) / b if b else math.nan
    return out


@dataclass(frozen=True)
class Comparison:
    """Both flights of one mission, by autopilot, and where their report went."""

    results: dict[str, FlightResult]
    json_path: Path
    png_path: Path

    @property
    def scores(self) -> dict[str, Score]:
        return {a: r.score for a, r in self.results.items()}


def compare_flights(flights: Sequence[Flight], fly: Callable[[Flight], FlightResult], out_dir: Path) -> Comparison:
    """Fly the embedded and the PX4 flight (in AUTOPILOTS order, each with `fly`, e.g. under a progress bar),
    refuse an incomplete one, and write `<scenario>-compare-<UTC>.json` and `.png` to `out_dir`."""
    from harness.score.plot import plot_flights

    results: dict[str, FlightResult] = {}
    for flight in flights:
        results[flight.autopilot] = result = fly(flight)
        if result.score is None or not result.completed:
            raise InputError(f"the {flight.autopilot} flight did not complete: {result.reason}; log {result.log_path}")
    first = flights[0]
    scenario, plan, wind = first.scenario, first.plan, first.wind
    scores = {a: r.score for a, r in results.items()}
    stem = out_dir / f"{scenario.name}-compare-{dt.datetime.now(dt.UTC).strftime('%Y%m%dT%H%M%SZ')}"
    report = {"scenario": scenario.name, "wind": {"speed_m_s": wind.speed_m_s, "from_deg": wind.from_deg,
                                                  "turbulence": wind.turbulence}, "seed": first.seed,
              "logs": {a: str(r.log_path) for a, r in results.items()},
              "scores": {a: s.to_dict() for a, s in scores.items()},
              "fidelity": fidelity(scores["embedded"], scores["px4"]), "fidelity_goal": FIDELITY_GOAL}
    stem.with_suffix(".json").write_text(json.dumps(report, indent=2))
    plot_flights(plan, [(a, r.track, scores[a]) for a, r in results.items()], stem.with_suffix(".png"),
                 f"{scenario.name}, wind {wind.speed_m_s:g} m/s from {wind.from_deg:g}°: embedded vs PX4 SITL (truth)")
    return Comparison(results, stem.with_suffix(".json"), stem.with_suffix(".png"))
