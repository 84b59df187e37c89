"""A campaign's output per flight: its settings, whether it completed (or why not), and its score flattened
into columns. The campaign reads nothing of a score but these columns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from harness.campaign.spec import FlightSpec

WALL_COLUMNS = ("wall_time_s", "real_time_factor")
"""The only columns that depend on the machine rather than on the flight."""


def flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts as dotted columns (`coverage_ratio.regions.A1`), lists of records numbered
    (`failsafe.0.reaction_mode`), other lists as `; `-joined text."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, name + "."))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, x in enumerate(v):
                out.update(flatten(x, f"{name}.{i}."))
        elif isinstance(v, list):
            out[name] = "; ".join(str(x) for x in v)
        else:
            out[name] = v
    return out


@dataclass(frozen=True)
class Row:
    spec: FlightSpec
    completed: bool
    """The autopilot flew the mission to the end of the planned path."""
    reason: str
    """`mission finished`, or why the flight failed."""
    metrics: dict[str, Any] = field(default_factory=dict)
    """The flattened score; empty when the flight left no track to score."""
    plan_length_m: float = math.nan
    log: str = ""
    """The flight's MCAP, relative to the campaign folder."""
    failsafe_outcome: str | None = None
    """After an injected fault, how the flight ended instead of at the path's end: "home" (returned and held
    over home) or "landed"; None otherwise."""

    @property
    def status(self) -> str:
        """completed (the mission's end), failsafe (a fault's reaction ended it: home or landed), or failed."""
        if self.completed:
            return "completed"
        return "failsafe" if self.failsafe_outcome else "failed"

    @property
    def failed(self) -> bool:
        return self.status == "failed"

    def record(self) -> dict[str, Any]:
        """One CSV row: key, settings, status, reason, plan length, log, then the metrics."""
        return {"key": self.spec.key, **self.spec.to_dict(), "status": self.status, "reason": self.reason,
                "plan_length_m": round(self.plan_length_m, 3), "log": self.log, **self.metrics}

    def comparable(self) -> dict[str, Any]:
        """What two runs of the same flight must agree on: the record without wall time."""
        return {k: v for k, v in self.record().items() if k not in WALL_COLUMNS}

    def to_dict(self) -> dict[str, Any]:
        return {"spec": self.spec.to_dict(), "completed": self.completed, "reason": self.reason,
                "metrics": self.metrics, "plan_length_m": self.plan_length_m, "log": self.log,
                "failsafe_outcome": self.failsafe_outcome}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Row:
        return cls(FlightSpec.from_dict(d["spec"]), bool(d["completed"]), d["reason"], dict(d["metrics"]),
                   float(d["plan_length_m"]), d["log"], d.get("failsafe_outcome"))
