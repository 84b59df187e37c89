"""The simulator's ground truth as the tester reads it: typed rows, and the checks made on them after a flight."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol


@dataclass(frozen=True)
class TruthRow:
    """One sample of ground truth: sim time, ENU metres about home, attitude (rad), true airspeed, throttle."""

    t_s: float
    east_m: float
    north_m: float
    up_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    """Heading, NED yaw (0 = north, clockwise)."""
    tas_m_s: float
    throttle: float
    on_ground: bool

    @property
    def bank_deg(self) -> float:
        return abs(math.degrees(self.roll_rad))

    @property
    def pitch_deg(self) -> float:
        return math.degrees(self.pitch_rad)

    def distance_m(self, east_m: float, north_m: float) -> float:
        """Horizontal distance to a point (ENU metres about home)."""
        return math.hypot(self.east_m - east_m, self.north_m - north_m)


class Truth(Protocol):
    """Where the truth comes from (a simulator in this process or a peer's file): rows so far, in time order."""

    rows: list[TruthRow]

    def poll(self) -> float:
        """Take in what has arrived; the latest sim time (0 before the first row)."""
        ...


def leg_cross_track_m(rows: Iterable[TruthRow], a: tuple[float, float], b: tuple[float, float]) -> list[float]:
    """Signed cross-track errors (left of a→b positive) of the rows on the established middle of the straight leg
    a→b: from 25 % to 90 % of its length, within 100 m of the line (not on a neighbouring leg)."""
    ux, uy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(ux, uy)
    ux, uy = ux / length, uy / length
    out = []
    for r in rows:
        along = (r.east_m - a[0]) * ux + (r.north_m - a[1]) * uy
        cross = (r.north_m - a[1]) * ux - (r.east_m - a[0]) * uy
        if 0.25 * length <= along <= 0.9 * length and abs(cross) < 100.0:
            out.append(cross)
    return out


def rms(values: Sequence[float]) -> float:
    return math.sqrt(sum(v * v for v in values) / len(values))
