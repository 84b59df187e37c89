"""The embedded autopilot's fidelity to PX4 over a campaign that flew every flight with both (`harness campaign
--autopilot embedded,px4`): per condition (scenario, wind, direction, turbulence, gust, fault) each
FIDELITY_METRICS value's mean over the seeds for each autopilot, their relative difference against the goal,
and how far the embedded track flew from PX4's over the whole flight. One pair of flights alone is within an
autopilot's own seed-to-seed spread (issue 14), so the spread is reported beside the means."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.campaign.row import Row
from harness.campaign.spec import FlightSpec
from harness.compare import (
    FIDELITY_GOAL,
    FIDELITY_METRICS,
    fidelity_values,
    relative_difference,
    track_deviation,
    within_goal,
)
from harness.log.reader import Track, read_log

DEVIATION_KEYS = ("rms_m", "p95_m", "max_m")


@dataclass(frozen=True)
class Condition:
    """What a pair of flights shares but the seed."""

    scenario: str
    wind_m_s: float
    wind_dir_deg: float
    turbulence: str
    gust: str
    fault: str

    @classmethod
    def of(cls, spec: FlightSpec) -> Condition:
        return cls(Path(spec.scenario).stem, spec.wind_m_s, spec.wind_dir_deg, spec.turbulence, spec.gust,
                   spec.fault)

    @property
    def label(self) -> str:
        wind = "calm" if self.wind_m_s == 0 else f"{self.wind_m_s:g} m/s from {self.wind_dir_deg:g}°"
        extra = [x for x in (self.turbulence, self.gust, self.fault) if x != "none"]
        return ", ".join([self.scenario, wind, *extra])


@dataclass(frozen=True)
class ConditionFidelity:
    condition: Condition
    seeds: tuple[int, ...]
    embedded: dict[str, float]
    """Mean over the seeds of each FIDELITY_METRICS value."""
    px4: dict[str, float]
    relative: dict[str, float]
    """(embedded − PX4) / PX4 of the means."""
    pair_relative: dict[str, list[float]]
    """The same difference seed by seed: the spread of one pair."""
    deviation: dict[str, float]
    """Mean over the seeds of `track_deviation` (embedded track from PX4's, whole flight)."""

    @property
    def within_goal(self) -> bool:
        return all(within_goal(v) for v in self.relative.values())

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["condition"] = self.condition.label
        d["within_goal"] = self.within_goal
        return d


def pairs(rows: Sequence[Row]) -> dict[Condition, list[tuple[Row, Row]]]:
    """The completed (embedded, PX4) pairs of the same flight, by condition; a flight either autopilot did not
    complete has no pair."""
    px4 = {dataclasses.replace(r.spec, autopilot="embedded"): r for r in rows
           if r.spec.autopilot == "px4" and r.completed}
    out: dict[Condition, list[tuple[Row, Row]]] = {}
    for r in rows:
        if r.spec.autopilot == "embedded" and r.completed and r.spec in px4:
            out.setdefault(Condition.of(r.spec), []).append((r, px4[r.spec]))
    return out


def condition_fidelity(condition: Condition, flights: list[tuple[Row, Row]], track_of: Callable[[Row], Track],
                       window_m: float) -> ConditionFidelity:
    values: dict[str, list[dict[str, float]]] = {"embedded": [], "px4": []}
    deviations = []
    for emb, px4 in flights:
        emb_track, px4_track = track_of(emb), track_of(px4)
        values["embedded"].append(fidelity_values(emb.metrics, emb_track))
        values["px4"].append(fidelity_values(px4.metrics, px4_track))
        deviations.append(track_deviation(px4_track, emb_track, window_m))
    mean = {a: {k: float(np.mean([v[k] for v in vs])) for k in FIDELITY_METRICS} for a, vs in values.items()}
    return ConditionFidelity(
        condition, tuple(e.spec.seed for e, _ in flights), mean["embedded"], mean["px4"],
        {k: relative_difference(mean["embedded"][k], mean["px4"][k]) for k in FIDELITY_METRICS},
        {k: [relative_difference(e[k], p[k]) for e, p in zip(values["embedded"], values["px4"], strict=True)]
         for k in FIDELITY_METRICS},
        {k: float(np.mean([d[k] for d in deviations])) for k in (*DEVIATION_KEYS, "matched_ratio")})


def fidelity_report(rows: Sequence[Row], out_dir: Path, turn_radius_m: dict[str, float],
                    progress: Callable[[int, int], None] | None = None) -> list[ConditionFidelity]:
    """Every condition's fidelity, its tracks read from the flights' logs under `out_dir`; written to
    out_dir/fidelity.json and out_dir/fidelity.md. Empty (and nothing written) without a pair. `progress(done,
    total)` after each condition: a PX4 flight's log at 250 Hz takes seconds to read."""
    by_condition = pairs(rows)
    if not by_condition:
        return []

    def track_of(row: Row) -> Track:
        return read_log(out_dir / row.log).truth

    report = []
    for c, flights in by_condition.items():
        report.append(condition_fidelity(c, flights, track_of, math.pi * turn_radius_m[flights[0][0].spec.scenario]))
        if progress is not None:
            progress(len(report), len(by_condition))
    (out_dir / "fidelity.json").write_text(json.dumps(
        {"goal": FIDELITY_GOAL, "metrics": FIDELITY_METRICS, "conditions": [c.to_dict() for c in report]},
        indent=1, allow_nan=True))
    (out_dir / "fidelity.md").write_text(markdown(report))
    return report


def _cell(c: ConditionFidelity, key: str) -> str:
    unit = "s" if key.endswith("_s") else "m"
    fmt = ".0f" if unit == "s" else ".2f"
    rel = c.relative[key]
    diff = f"{100 * rel:+.0f} %" if math.isfinite(rel) else "n/a"
    text = f"{c.embedded[key]:{fmt}} / {c.px4[key]:{fmt}} {unit} ({diff})"
    return text if within_goal(rel) else f"**{text}**"


def markdown(report: Sequence[ConditionFidelity]) -> str:
    """One row per condition: each metric as `embedded / PX4 (difference)`, bold beyond the goal, and the
    embedded track's deviation from PX4's."""
    head = ["condition", "seeds", *FIDELITY_METRICS.values(), "embedded track from PX4's: RMS / p95 / max",
            f"all within {100 * FIDELITY_GOAL:.0f} %"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in report:
        d = c.deviation
        lines.append("| " + " | ".join([
            c.condition.label, ",".join(map(str, c.seeds)), *(_cell(c, k) for k in FIDELITY_METRICS),
            " / ".join(f"{d[k]:.1f}" for k in DEVIATION_KEYS) + " m", "yes" if c.within_goal else "no"]) + " |")
    met = sum(c.within_goal for c in report)
    lines.append("")
    lines.append(f"Each cell: embedded / PX4, mean over the seeds, and (embedded − PX4) / PX4; bold: beyond the "
                 f"{100 * FIDELITY_GOAL:.0f} % goal. {met} of {len(report)} conditions within the goal on every "
                 f"metric.")
    return "\n".join(lines) + "\n"
