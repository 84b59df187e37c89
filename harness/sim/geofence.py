"""Geofence monitor: checks the TRUE state against an inclusion polygon, a height ceiling and exclusion
polygons (no-fly zones).

Independent of what the autopilot believes, so a test can tell whether the aircraft really left
the fence (and when), not just whether the autopilot noticed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import shapely

from planner.errors import InputError
from planner.geodesy import GeodeticOrigin


@dataclass(frozen=True)
class Breach:
    """The aircraft crossed out of one limit at this instant (ENU about the fence origin)."""

    time_s: float
    east_m: float
    north_m: float
    up_m: float
    limit: str
    """"polygon" (left the inclusion polygon), "max_altitude" (above the ceiling) or "no-fly zone NAME"
    (entered that exclusion polygon)."""


class _SideOfBoundary:
    """Whether a point is in a polygon (`test`: shapely's contains_xy or intersects_xy), asked of the exact test
    only once the point has left the disk about the last point asked whose radius is that point's distance to
    the boundary: inside that disk the answer cannot change. The aircraft moves 0.6 m per exchange, so a fence
    hundreds of metres away is tested about once per hundred exchanges, not at every one, and every answer is
    the exact test's."""

    def __init__(self, polygon: shapely.Polygon, test: Callable[[shapely.Polygon, float, float], bool]) -> None:
        self._polygon, self._test = polygon, test
        self._boundary = polygon.boundary
        shapely.prepare(polygon)
        self._x = self._y = math.nan
        self._clear2 = -1.0
        self._answer = False

    def __call__(self, x: float, y: float) -> bool:
        dx, dy = x - self._x, y - self._y
        if dx * dx + dy * dy < self._clear2:
            return self._answer
        self._answer = bool(self._test(self._polygon, x, y))
        # the distance less a margin for its rounding and for the disk test's
        clear = shapely.distance(self._boundary, shapely.Point(x, y)) * (1.0 - 1e-9) - 1e-6
        self._x, self._y, self._clear2 = x, y, clear * clear if clear > 0.0 else -1.0
        return self._answer


@dataclass
class GeofenceMonitor:
    """Inclusion polygon (ENU metres about origin), a ceiling in metres above the origin, and named exclusion
    polygons (ENU metres) that must not be entered.

    Reports a Breach when a limit goes from respected to violated; `breaches` keeps them all.
    """

    polygon_en_m: Sequence[tuple[float, float]]
    max_alt_m: float
    origin: GeodeticOrigin
    exclusions_en_m: Sequence[tuple[str, Sequence[tuple[float, float]]]] = ()
    breaches: list[Breach] = field(default_factory=list)

    def __post_init__(self) -> None:
        if len(self.polygon_en_m) < 3:
            raise InputError("a fence polygon needs at least 3 vertices")
        self._poly = shapely.Polygon(self.polygon_en_m)
        if not self._poly.is_valid:
            raise InputError("the fence polygon is not simple (it crosses itself)")
        self._inside = _SideOfBoundary(self._poly, shapely.contains_xy)
        self._zones = {f"no-fly zone {name}": _SideOfBoundary(shapely.Polygon(v), shapely.intersects_xy)
                       for name, v in self.exclusions_en_m}
        self._outside = {"polygon": False, "max_altitude": False} | dict.fromkeys(self._zones, False)

    @classmethod
    def from_latlon(
        cls,
        vertices_deg: Sequence[tuple[float, float]],
        max_alt_m: float,
        origin: GeodeticOrigin,
        exclusions_deg: Sequence[tuple[str, Sequence[tuple[float, float]]]] = (),
    ) -> GeofenceMonitor:
        """Fence from (lat, lon) vertices in degrees; ENU about the given origin (usually home)."""

        def en(vertices: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
            out = []
            for lat, lon in vertices:
                e, n, _ = origin.point_to_enu(lat, lon, origin.alt_amsl_m)
                out.append((e, n))
            return out

        return cls(en(vertices_deg), max_alt_m, origin, [(name, en(v)) for name, v in exclusions_deg])

    def check_enu(self, time_s: float, east_m: float, north_m: float, up_m: float) -> list[Breach]:
        """New breaches at this position (empty while inside, or while still outside)."""
        now = {
            "polygon": not self._inside(east_m, north_m),
            "max_altitude": up_m > self.max_alt_m,
        } | {limit: zone(east_m, north_m) for limit, zone in self._zones.items()}
        new = [Breach(time_s, east_m, north_m, up_m, limit)
               for limit, out in now.items() if out and not self._outside[limit]]
        self._outside = now
        self.breaches.extend(new)
        return new

    def check(self, time_s: float, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> list[Breach]:
        return self.check_enu(time_s, *self.origin.point_to_enu(lat_deg, lon_deg, alt_amsl_m))

    @property
    def outside(self) -> bool:
        return any(self._outside.values())
