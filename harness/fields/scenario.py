"""Assemble a scenario dict (missions/README.md) from imported fields, no-fly zones and the CLI's numbers.

Regions and no-fly zones are written in one of the schema's two forms: "enu" (default) as `enu_m` (+ `holes`)
metres about the origin, like the shipped missions and readable by every consumer of the scenario (the
planner and `harness preflight`'s no-fly check); "lonlat" as GeoJSON Polygons in the files' own lon/lat,
nothing lost to a conversion. Either way exteriors run counter-clockwise and holes clockwise (RFC 7946,
and the planner's `Region`). Poses are written in the frame they were given in.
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
FRAMES = ("enu", "lonlat")
ENU_DECIMALS = 3
"""ENU vertices are written to the millimetre: far below anything a field boundary or the planner resolves."""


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


def _oriented(ring: np.ndarray, ccw: bool) -> np.ndarray:
    return ring if shapely.LinearRing(ring).is_ccw == ccw else ring[::-1]


def _rings(field: FieldPolygon) -> list[np.ndarray]:
    """Exterior counter-clockwise, then the holes clockwise (lon/lat and ENU wind the same way)."""
    return [_oriented(field.exterior, True), *(_oriented(h, False) for h in field.holes)]


def _enu(ring: np.ndarray, origin: GeodeticOrigin) -> np.ndarray:
    return origin.to_enu(ring[:, 1], ring[:, 0])[:, :2]


def geojson_polygon(field: FieldPolygon) -> dict[str, Any]:
    """The field as a GeoJSON Polygon in lon/lat, rings closed (RFC 7946 §3.1.6)."""
    return {"type": "Polygon", "coordinates": [[*r.tolist(), r[0].tolist()] for r in _rings(field)]}


def enu_polygon(field: FieldPolygon, origin: GeodeticOrigin) -> dict[str, Any]:
    """The field as `enu_m` (and `holes` if it has any): metres about `origin`, rings not closed."""
    rings = [(np.round(_enu(r, origin), ENU_DECIMALS) + 0.0).tolist() for r in _rings(field)]  # + 0.0: no -0.0
    return {"enu_m": rings[0], **({"holes": rings[1:]} if len(rings) > 1 else {})}


def _entry(p: FieldPolygon, origin: GeodeticOrigin, frame: str) -> dict[str, Any]:
    return {"name": p.name, **(enu_polygon(p, origin) if frame == "enu" else {"geometry": geojson_polygon(p)})}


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
    frame: str = "enu",
) -> dict[str, Any]:
    """The scenario dict with its polygons in `frame` ("enu" or "lonlat"); the loader (`planner.scenario`)
    is what validates it."""
    if frame not in FRAMES:
        raise InputError(f"unknown frame {frame!r}; known: {', '.join(FRAMES)}")
    if not fields:
        raise InputError("a scenario needs at least one field (--fields FILE)")
    if (fov_deg is None) == (footprint_m is None):
        raise InputError("give exactly one of the camera's fov_deg and the footprint width")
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
    data["regions"] = [_entry(f, origin, frame) for f in fields]
    if no_fly:
        data["no_fly"] = [_entry(z, origin, frame) for z in no_fly]
        if no_fly_margin_m is not None:
            data["no_fly_margin_m"] = no_fly_margin_m
    sources = dict.fromkeys(p.source for p in [*fields, *no_fly])
    data["notes"] = [f"Made by `harness scenario new` from {', '.join(sources)}."]
    return data


def area_m2(field: FieldPolygon, origin: GeodeticOrigin) -> float:
    """The field's area minus its holes in m², in ENU about `origin` (for the command's summary)."""
    return Polygon(_enu(field.exterior, origin), [_enu(h, origin) for h in field.holes]).area
