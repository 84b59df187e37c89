"""Assemble a scenario dict (missions/README.md) from imported fields, no-fly zones and the CLI's numbers.

Regions and no-fly zones are written as GeoJSON Polygons in the files' own lon/lat (RFC 7946 winding:
exterior counter-clockwise, holes clockwise), so nothing is lost to a conversion; the planner's loader
turns them into ENU about the scenario's origin. Poses are written in the frame they were given in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from harness.fields.polygon import FieldPolygon
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin

SCHEMA = "coverage-harness/scenario/1"
ENU_PREFIX = "enu:"


@dataclass(frozen=True)
class PoseArg:
    """A start or end pose as given: lat/lon degrees, or ENU metres about the origin; compass heading."""

    heading_deg: float
    lat_deg: float | None = None
    lon_deg: float | None = None
    enu_m: tuple[float, float] | None = None

    def as_dict(self) -> dict[str, Any]:
        if self.enu_m is not None:
            return {"enu_m": list(self.enu_m), "heading_deg": self.heading_deg}
        return {"lat_deg": self.lat_deg, "lon_deg": self.lon_deg, "heading_deg": self.heading_deg}


def _numbers(text: str, counts: tuple[int, ...], what: str, form: str) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{what} {text!r} is not {form}") from None
    if len(values) not in counts or not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} {text!r} is not {form}")
    return values


def _check_latlon(lat: float, lon: float, what: str, text: str) -> None:
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise InputError(f"{what} {text!r}: latitude must be in [-90, 90] and longitude in [-180, 180]")


def parse_pose(text: str, what: str) -> PoseArg:
    """`LAT,LON,HEADING_DEG` (degrees) or `enu:E,N,HEADING_DEG` (metres east/north of the origin)."""
    if text.lower().startswith(ENU_PREFIX):
        e, n, h = _numbers(text[len(ENU_PREFIX):], (3,), what, "enu:E,N,HEADING_DEG")
        return PoseArg(h, enu_m=(e, n))
    lat, lon, h = _numbers(text, (3,), what, "LAT,LON,HEADING_DEG (or enu:E,N,HEADING_DEG)")
    _check_latlon(lat, lon, what, text)
    return PoseArg(h, lat_deg=lat, lon_deg=lon)


def parse_origin(text: str) -> GeodeticOrigin:
    """`LAT,LON` or `LAT,LON,ALT_AMSL_M`."""
    values = _numbers(text, (2, 3), "--origin", "LAT,LON or LAT,LON,ALT_AMSL_M")
    _check_latlon(values[0], values[1], "--origin", text)
    return GeodeticOrigin(*values)


def default_origin(fields: Sequence[FieldPolygon]) -> GeodeticOrigin:
    """The south-west corner of the fields' lon/lat bounding box, on the ground at 0 m AMSL.

    With it every field vertex lies east and north of (0, 0), like the thesis's computational coordinates;
    the files carry no ground elevation, so 0 m stands in (it only shifts AMSL altitudes in SITL)."""
    pts = np.concatenate([f.exterior for f in fields])
    return GeodeticOrigin(float(pts[:, 1].min()), float(pts[:, 0].min()), 0.0)


def _closed(ring: np.ndarray) -> list[list[float]]:
    return [*ring.tolist(), ring[0].tolist()]


def geojson_polygon(field: FieldPolygon) -> dict[str, Any]:
    """The field as a GeoJSON Polygon, exterior counter-clockwise and holes clockwise (RFC 7946 §3.1.6)."""
    def oriented(ring: np.ndarray, ccw: bool) -> np.ndarray:
        return ring if shapely.LinearRing(ring).is_ccw == ccw else ring[::-1]

    rings = [oriented(field.exterior, True), *(oriented(h, False) for h in field.holes)]
    return {"type": "Polygon", "coordinates": [_closed(r) for r in rings]}


def _unique_names(polygons: Sequence[FieldPolygon], what: str) -> None:
    seen: dict[str, FieldPolygon] = {}
    for p in polygons:
        if p.name in seen:
            raise InputError(f"{what} name '{p.name}' appears twice ({seen[p.name].source} and {p.source}); "
                             "rename one in its file")
        seen[p.name] = p


def new_scenario(
    fields: Sequence[FieldPolygon],
    start: PoseArg,
    end: PoseArg,
    *,
    no_fly: Sequence[FieldPolygon] = (),
    name: str = "scenario",
    origin: GeodeticOrigin | None = None,
    altitude_agl_m: float,
    fov_deg: float | None = None,
    footprint_m: float | None = None,
    turn_radius_m: float,
    cruise_speed_m_s: float,
    no_fly_margin_m: float | None = None,
) -> dict[str, Any]:
    """The scenario dict; the loader (`planner.scenario`) is what validates it."""
    if not fields:
        raise InputError("a scenario needs at least one field (--fields FILE)")
    if (fov_deg is None) == (footprint_m is None):
        raise InputError("give the camera's fov_deg or the footprint width, not both")
    _unique_names(fields, "field")
    _unique_names(no_fly, "no-fly zone")
    for zone in no_fly:
        if zone.holes:
            raise InputError(f"{zone.source}: no-fly zone '{zone.name}' has a hole; a no-fly zone is one ring "
                             "(give each part as its own polygon)")
    origin = origin or default_origin(fields)
    data: dict[str, Any] = {
        "schema": SCHEMA,
        "name": name,
        "origin": {"lat_deg": origin.lat_deg, "lon_deg": origin.lon_deg, "alt_amsl_m": origin.alt_amsl_m},
        "start": start.as_dict(),
        "end": end.as_dict(),
        "altitude_agl_m": altitude_agl_m,
    }
    if fov_deg is not None:
        data["camera"] = {"fov_deg": fov_deg}
    else:
        data["footprint_m"] = footprint_m
    data["turn_radius_m"] = turn_radius_m
    data["cruise_speed_m_s"] = cruise_speed_m_s
    data["regions"] = [{"name": f.name, "geometry": geojson_polygon(f)} for f in fields]
    if no_fly:
        data["no_fly"] = [{"name": z.name, "geometry": geojson_polygon(z)} for z in no_fly]
        if no_fly_margin_m is not None:
            data["no_fly_margin_m"] = no_fly_margin_m
    sources = dict.fromkeys(p.source for p in [*fields, *no_fly])
    data["notes"] = [f"Made by `harness scenario new` from {', '.join(sources)}."]
    return data


def area_m2(field: FieldPolygon, origin: GeodeticOrigin) -> float:
    """The field's area minus its holes in m², in ENU about `origin` (for the command's summary)."""
    def enu(ring: np.ndarray) -> np.ndarray:
        return origin.to_enu(ring[:, 1], ring[:, 0])[:, :2]

    return Polygon(enu(field.exterior), [enu(h) for h in field.holes]).area
