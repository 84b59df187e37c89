"""Geofence from the uploaded fence plan plus GF_MAX_HOR_DIST / GF_MAX_VER_DIST, in the local ENU frame.

PX4 semantics: PX4 treats several inclusion
zones as a union (inside any one is fine) and every exclusion zone as forbidden; GF_MAX_HOR_DIST
and GF_MAX_VER_DIST (0 = off) bound the distance from home and the height above home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from harness.autopilot import mission as mp
from planner.geodesy import GeodeticOrigin


def point_in_polygon(x: float, y: float, poly: list[tuple[float, float]]) -> bool:
    """Even-odd ray casting; polygons here are a few vertices, so plain Python beats vectorising."""
    inside = False
    n = len(poly)
    xj, yj = poly[-1]
    for i in range(n):
        xi, yi = poly[i]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            inside = not inside
        xj, yj = xi, yi
    return inside


@dataclass
class Geofence:
    """Zones in ENU metres relative to the local origin."""

    inclusion_polygons: list[list[tuple[float, float]]] = field(default_factory=list)
    exclusion_polygons: list[list[tuple[float, float]]] = field(default_factory=list)
    inclusion_circles: list[tuple[float, float, float]] = field(default_factory=list)
    exclusion_circles: list[tuple[float, float, float]] = field(default_factory=list)

    @classmethod
    def from_items(cls, items: list[mp.Item], origin: GeodeticOrigin) -> Geofence:
        fence = cls()
        i = 0
        while i < len(items):
            it = items[i]
            if it.command in mp.POLYGON_COMMANDS:
                n = int(it.param1)
                poly = [origin.point_to_enu(v.lat_deg, v.lon_deg, origin.alt_amsl_m)[:2] for v in items[i : i + n]]
                inclusion = it.command == mp.mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
                (fence.inclusion_polygons if inclusion else fence.exclusion_polygons).append(poly)
                i += n
                continue
            if it.command in mp.CIRCLE_COMMANDS:
                cx, cy, _ = origin.point_to_enu(it.lat_deg, it.lon_deg, origin.alt_amsl_m)
                inclusion = it.command == mp.mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
                (fence.inclusion_circles if inclusion else fence.exclusion_circles).append(
                    (cx, cy, it.param1)
                )
            i += 1
        return fence

    def violation(
        self,
        x: float,
        y: float,
        height_above_home_m: float,
        home_xy: tuple[float, float],
        max_hor_dist_m: float,
        max_ver_dist_m: float,
    ) -> str | None:
        """Why (x, y) at that height breaches the fence, or None if it does not."""
        if max_hor_dist_m > 0 and math.hypot(x - home_xy[0], y - home_xy[1]) > max_hor_dist_m:
            return "max horizontal distance"
        if max_ver_dist_m > 0 and height_above_home_m > max_ver_dist_m:
            return "max vertical distance"
        if self.inclusion_polygons or self.inclusion_circles:
            inside = any(point_in_polygon(x, y, p) for p in self.inclusion_polygons) or any(
                math.hypot(x - cx, y - cy) <= r for cx, cy, r in self.inclusion_circles
            )
            if not inside:
                return "outside inclusion zone"
        if any(point_in_polygon(x, y, p) for p in self.exclusion_polygons) or any(
            math.hypot(x - cx, y - cy) < r for cx, cy, r in self.exclusion_circles
        ):
            return "inside exclusion zone"
        return None
