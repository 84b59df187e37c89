"""The score's no-fly section: per zone, how many true samples were inside it and how close the flown track came.

A zone is 2-D (an exclusion polygon is a column from the ground up, as PX4's geofence takes it) and counts for
the whole flight, takeoff to the last sample, not only the scored path: the aircraft must never be in it. The
distance is the truth track's closest approach to the zone's boundary (0 when inside); the margin is the
clearance the planner was asked to keep, stated beside it so the reader sees whether it was kept.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely

from planner.scenario import NoFlyZone


def inside_any(zones: Sequence[NoFlyZone], xy: np.ndarray) -> np.ndarray:
    """Per point (x, y): inside (or on) any of the zones."""
    inside = np.zeros(len(xy), dtype=bool)
    for zone in zones:
        inside |= shapely.intersects_xy(zone.polygon, xy[:, 0], xy[:, 1])
    return inside


def no_fly(zones: Sequence[NoFlyZone], track_enu_m: np.ndarray) -> dict[str, dict[str, Any]]:
    """Per zone name, for a truth track (n, 2+) in ENU metres about the plan's origin: `samples_inside` (its
    boundary counts as inside), `min_distance_m` (closest approach of the track, 0 when it was inside; NaN
    without a track), `margin_m` (the clearance the plan keeps) and `margin_kept`."""
    xy = np.asarray(track_enu_m, dtype=float)[:, :2]
    track = shapely.LineString(xy) if len(xy) > 1 else shapely.MultiPoint(xy)
    out = {}
    for zone in zones:
        inside = int(np.count_nonzero(shapely.intersects_xy(zone.polygon, xy[:, 0], xy[:, 1])))
        distance = float(shapely.distance(zone.polygon, track)) if len(xy) else math.nan
        out[zone.name] = {"samples_inside": inside, "min_distance_m": distance, "margin_m": zone.margin_m,
                          "margin_kept": bool(distance >= zone.margin_m)}
    return out


def describe(zone: dict[str, Any]) -> str:
    """One line of the score's print for a zone of `no_fly`: samples inside, closest approach, margin."""
    kept = "kept" if zone["margin_kept"] else "NOT kept"
    return (f"{zone['samples_inside']} samples inside, closest {zone['min_distance_m']:.1f} m "
            f"(margin {zone['margin_m']:g} m {kept})")
