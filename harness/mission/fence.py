"""Geofence: the scenario's inclusion polygon and ceiling, or a stated default around everything planned.

Default (no "fence" in the scenario): the convex hull of the planned path, the home position and every
mission waypoint (takeoff point, lead-ins), buffered by 2·R + 50 m. 2·R is one full turning circle: an
aircraft that misses a waypoint and circles back, or loiters at home with radius R, stays inside; the
50 m absorb tracking error in wind and GPS error. The ceiling is the plan altitude + 50 m (TECS overshoot
at the end of the climb, updrafts). The buffer's round corners are polygons with 4 segments per quarter
circle, simplified to 2 m (a few dozen vertices instead of hundreds: PX4 and QGC keep fences small),
so the true buffer is at least cos(π/16)·b − 2 m ≥ 97 % of the stated b = 2·R + 50 m everywhere.

No-fly zones ride on the fence as exclusion polygons (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, as PX4
takes them): the polygon is the zone itself, so PX4 reacts (GF_ACTION) only to a real entry; the zone's
margin is the clearance the planner keeps and the score states, never part of the uploaded polygon.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon

from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.plan import CoveragePlan
from planner.scenario import NoFlyZone, Scenario

CEILING_MARGIN_M = 50.0
BUFFER_MARGIN_M = 50.0
_QUAD_SEGS = 4
_SIMPLIFY_M = 2.0


@dataclass(frozen=True)
class Fence:
    """Inclusion polygon (n, 2) in ENU metres, counter-clockwise, a ceiling in metres above home, and the
    exclusion polygons (no-fly zones) inside it."""

    polygon_enu: np.ndarray
    max_altitude_m: float
    source: str
    exclusions: tuple[NoFlyZone, ...] = ()

    @property
    def polygon(self) -> Polygon:
        return Polygon(self.polygon_enu)

    def vertices_deg(self, origin: GeodeticOrigin) -> list[tuple[float, float]]:
        """(lat, lon) vertices in degrees, e.g. for `harness.sim.server.FenceSpec`."""
        return _deg(origin, self.polygon_enu)

    def exclusions_deg(self, origin: GeodeticOrigin) -> list[tuple[str, list[tuple[float, float]]]]:
        """(name, (lat, lon) vertices in degrees) of each exclusion polygon, as `FenceSpec` takes them."""
        return [(zone.name, _deg(origin, zone.vertices)) for zone in self.exclusions]

    def first_outside(self, points_enu: np.ndarray) -> int | None:
        """Index of the first point (x, y[, z]) outside the polygon, above the ceiling or inside an exclusion
        polygon, else None."""
        pts = np.atleast_2d(np.asarray(points_enu, dtype=float))
        out = ~shapely.contains_xy(self.polygon, pts[:, 0], pts[:, 1])
        if pts.shape[1] > 2:
            out |= pts[:, 2] > self.max_altitude_m
        for zone in self.exclusions:
            out |= shapely.intersects_xy(zone.polygon, pts[:, 0], pts[:, 1])
        hits = np.flatnonzero(out)
        return int(hits[0]) if hits.size else None

    def breach(self, point_enu: np.ndarray) -> str | None:
        """How the point (x, y[, z]) breaches the fence ("above the ceiling, …", "outside the polygon",
        "inside the no-fly zone NAME"), else None."""
        p = np.asarray(point_enu, dtype=float)
        if len(p) > 2 and p[2] > self.max_altitude_m:
            return f"above the ceiling, {p[2]:.0f} m > {self.max_altitude_m:.0f} m"
        if not shapely.contains_xy(self.polygon, p[0], p[1]):
            return "outside the polygon"
        for zone in self.exclusions:
            if shapely.intersects_xy(zone.polygon, p[0], p[1]):
                return f"inside the no-fly zone {zone.name!r}"
        return None


def _deg(origin: GeodeticOrigin, enu: np.ndarray) -> list[tuple[float, float]]:
    geo = origin.to_geodetic(enu[:, 0], enu[:, 1])
    return [(float(lat), float(lon)) for lat, lon, _ in geo]


def default_fence(plan: CoveragePlan, extra_points_enu: np.ndarray | None = None) -> Fence:
    """Hull of the path (and any extra points: home, mission waypoints) buffered by 2·R + 50 m."""
    pts = plan.points(5.0)[:, :2]
    if extra_points_enu is not None and len(extra_points_enu):
        pts = np.vstack([pts, np.asarray(extra_points_enu, dtype=float)[:, :2]])
    buffer_m = 2.0 * plan.turn_radius_m + BUFFER_MARGIN_M
    poly = MultiPoint(pts).convex_hull.buffer(buffer_m, quad_segs=_QUAD_SEGS).simplify(_SIMPLIFY_M)
    poly = shapely.geometry.polygon.orient(poly, sign=1.0)
    return Fence(np.asarray(poly.exterior.coords)[:-1], plan.altitude_agl_m + CEILING_MARGIN_M,
                 f"default: hull of the plan buffered by {buffer_m:g} m, ceiling +{CEILING_MARGIN_M:g} m")


def scenario_fence(scenario: Scenario) -> Fence | None:
    """The scenario's optional "fence" (missions/README.md), or None when it has none."""
    d = scenario.raw.get("fence")
    if d is None:
        return None
    where = f"{scenario.name}: fence"
    if not isinstance(d, dict):
        raise InputError(f"{where} must be an object")
    pts = _fence_points(d, scenario.origin, where)
    try:
        ceiling = float(d["max_altitude_m"])
    except KeyError:
        raise InputError(f"{where}: missing 'max_altitude_m'") from None
    except (TypeError, ValueError):
        raise InputError(f"{where}: 'max_altitude_m' must be a number") from None
    if not np.isfinite(ceiling) or ceiling <= 0:
        raise InputError(f"{where}: 'max_altitude_m' must be > 0, got {ceiling:g}")
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise InputError(f"{where}: a polygon needs at least 3 vertices")
    poly = Polygon(pts)
    if not poly.is_valid or poly.area <= 0:
        raise InputError(f"{where}: polygon is degenerate or crosses itself")
    poly = shapely.geometry.polygon.orient(poly, sign=1.0)
    return Fence(np.asarray(poly.exterior.coords)[:-1], ceiling, "scenario")


def _fence_points(d: dict[str, Any], origin: GeodeticOrigin, where: str) -> np.ndarray:
    try:
        if "enu_m" in d:
            pts = np.asarray(d["enu_m"], dtype=float)[:, :2]
        elif "latlon_deg" in d:
            ll = np.asarray(d["latlon_deg"], dtype=float)
            pts = origin.to_enu(ll[:, 0], ll[:, 1])[:, :2]
        else:
            raise InputError(f"{where}: needs 'enu_m' ([[x, y], …]) or 'latlon_deg' ([[lat, lon], …])")
    except (TypeError, ValueError, IndexError):
        raise InputError(f"{where}: vertices must be a list of number pairs") from None
    if not np.isfinite(pts).all():
        raise InputError(f"{where}: vertices contain NaN or infinity")
    return pts


def with_no_fly(fence: Fence, zones: Sequence[NoFlyZone]) -> Fence:
    """The fence with each no-fly zone as an exclusion polygon (counter-clockwise, as the inclusion polygon)."""
    exclusions = tuple(NoFlyZone(z.name, np.asarray(shapely.geometry.polygon.orient(Polygon(z.vertices), sign=1.0)
                                                    .exterior.coords)[:-1], float(z.margin_m)) for z in zones)
    return replace(fence, exclusions=fence.exclusions + exclusions)


def require_inside(fence: Fence, points_enu: np.ndarray, origin: GeodeticOrigin, what: str) -> None:
    """Refuse (InputError naming the first offending point) unless every point is inside the fence and outside
    its exclusion polygons."""
    i = fence.first_outside(points_enu)
    if i is None:
        return
    p = np.atleast_2d(points_enu)[i]
    lat, lon, _ = origin.to_geodetic(p[0], p[1])
    raise InputError(f"the fence ({fence.source}) does not contain the {what}: point {i} at "
                     f"E {p[0]:.1f} m N {p[1]:.1f} m (lat {lat:.6f}, lon {lon:.6f}) is {fence.breach(p)}")


def zone_crossed(fence: Fence, waypoints_enu: np.ndarray) -> tuple[int, str] | None:
    """The first leg (index of its first waypoint) of the straight legs between consecutive waypoints that
    enters a no-fly zone, and the zone's name; None when every leg is clear. The autopilot flies these legs,
    not the planned Dubins path, so a zone the plan avoids can still be cut by a leg between two waypoints."""
    pts = np.atleast_2d(waypoints_enu)[:, :2]
    for i in range(len(pts) - 1):
        leg = shapely.LineString(pts[i:i + 2])
        for zone in fence.exclusions:
            if leg.intersects(zone.polygon):
                return i, zone.name
    return None


def require_legs_clear(fence: Fence, waypoints_enu: np.ndarray) -> None:
    """Refuse (InputError naming the leg and the zone) a mission whose legs enter a no-fly zone."""
    crossed = zone_crossed(fence, waypoints_enu)
    if crossed is not None:
        i, name = crossed
        raise InputError(f"the mission's leg from waypoint {i} to {i + 1} crosses the no-fly zone {name!r}; the "
                         "autopilot flies straight legs between waypoints, so the mission cannot be flown as planned")

