"""Scenario files (missions/*.json): regions, start and end pose, altitude, camera, turning radius.

The schema is documented in missions/README.md. Positions are ENU metres about the scenario's origin
("enu_m") or lat/lon ("lat_deg"/"lon_deg"; regions also as GeoJSON Polygon geometries, [lon, lat]).
Every region is checked here, once, so the planner can assume finite, simple, convex, disjoint regions.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.geometry import Pose, compass_deg_to_enu_rad

MISSIONS_DIR = Path(__file__).resolve().parent.parent / "missions"
DEFAULT_CRUISE_SPEED_M_S = 15.0
DEFAULT_TURN_RADIUS_M = 85.0
_MIN_AREA_M2 = 1.0


@dataclass(frozen=True)
class Region:
    """A convex field to cover: vertices (n, 2) in ENU metres, counter-clockwise, not closed."""

    name: str
    vertices: np.ndarray

    @property
    def polygon(self) -> Polygon:
        return Polygon(self.vertices)


@dataclass(frozen=True)
class Scenario:
    name: str
    origin: GeodeticOrigin
    regions: tuple[Region, ...]
    start: Pose
    end: Pose
    altitude_agl_m: float
    footprint_m: float
    turn_radius_m: float = DEFAULT_TURN_RADIUS_M
    cruise_speed_m_s: float = DEFAULT_CRUISE_SPEED_M_S
    title: str = ""
    notes: tuple[str, ...] = ()
    reference: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict, repr=False)


def known_scenarios() -> list[str]:
    return sorted(p.stem for p in MISSIONS_DIR.glob("*.json"))


def load_scenario(ref: str | Path, convex_hull: bool = False) -> Scenario:
    """A scenario by name (a file in missions/) or by path."""
    path = Path(ref)
    if not path.suffix and not path.exists():
        path = MISSIONS_DIR / f"{ref}.json"
    if not path.is_file():
        raise InputError(f"unknown scenario {str(ref)!r}; known: {', '.join(known_scenarios())}")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from None
    return scenario_from_dict(data, name=path.stem, convex_hull=convex_hull)


def scenario_from_dict(data: dict[str, Any], name: str = "scenario", convex_hull: bool = False) -> Scenario:
    if not isinstance(data, dict):
        raise InputError(f"{name}: a scenario is a JSON object")
    name = str(data.get("name", name))
    origin_d = _object(data, "origin", name)
    origin = GeodeticOrigin(
        _number(origin_d, "lat_deg", name), _number(origin_d, "lon_deg", name),
        _number(origin_d, "alt_amsl_m", name, default=0.0),
    )
    if not (-90.0 <= origin.lat_deg <= 90.0 and -180.0 <= origin.lon_deg <= 180.0):
        raise InputError(f"{name}: origin ({origin.lat_deg:g}, {origin.lon_deg:g}) is not a latitude in "
                         "[-90, 90] and a longitude in [-180, 180]")
    altitude = _number(data, "altitude_agl_m", name)
    if altitude <= 0:
        raise InputError(f"{name}: altitude_agl_m must be > 0, got {altitude}")
    regions_d = _require(data, "regions", name)
    if isinstance(regions_d, dict) and regions_d.get("type") == "FeatureCollection":
        regions_d = [
            {"name": f.get("properties", {}).get("name", f"region {i + 1}"), "geometry": f.get("geometry")}
            for i, f in enumerate(regions_d.get("features", []))
        ]
    if not isinstance(regions_d, list) or not regions_d:
        raise InputError(f"{name}: 'regions' must be a non-empty list or a GeoJSON FeatureCollection")
    regions = tuple(
        _region(r, i, origin, name, convex_hull) for i, r in enumerate(regions_d)
    )
    _check_disjoint(regions, name)
    return Scenario(
        name=name,
        origin=origin,
        regions=regions,
        start=_pose(_object(data, "start", name), origin, f"{name}: start"),
        end=_pose(_object(data, "end", name), origin, f"{name}: end"),
        altitude_agl_m=altitude,
        footprint_m=_footprint(data, altitude, name),
        turn_radius_m=_positive(data, "turn_radius_m", name, DEFAULT_TURN_RADIUS_M),
        cruise_speed_m_s=_positive(data, "cruise_speed_m_s", name, DEFAULT_CRUISE_SPEED_M_S),
        title=str(data.get("title", "")),
        notes=tuple(str(n) for n in data.get("notes", [])),
        reference=dict(data.get("thesis", {})),
        raw=data,
    )


def _require(d: dict, key: str, where: str) -> Any:
    if key not in d:
        raise InputError(f"{where}: missing '{key}'")
    return d[key]


def _object(d: dict, key: str, where: str) -> dict:
    value = _require(d, key, where)
    if not isinstance(value, dict):
        raise InputError(f"{where}: '{key}' must be an object, got {value!r}")
    return value


def _number(d: dict, key: str, where: str, default: float | None = None) -> float:
    if key not in d:
        if default is None:
            raise InputError(f"{where}: missing '{key}'")
        return default
    try:
        value = float(d[key])
    except (TypeError, ValueError):
        raise InputError(f"{where}: '{key}' must be a number, got {d[key]!r}") from None
    if not math.isfinite(value):
        raise InputError(f"{where}: '{key}' is not finite ({d[key]!r})")
    return value


def _positive(d: dict, key: str, where: str, default: float) -> float:
    value = _number(d, key, where, default=default)
    if value <= 0:
        raise InputError(f"{where}: '{key}' must be > 0, got {d[key]!r}")
    return value


def _footprint(data: dict, altitude: float, where: str) -> float:
    """Footprint width f = 2·z·tan(α/2) from the camera's across-track field of view, or given directly."""
    if "footprint_m" in data:
        f = _number(data, "footprint_m", where)
    else:
        camera = _object(data, "camera", where)
        fov = _number(camera, "fov_deg", f"{where}: camera")
        if not 0.0 < fov < 180.0:
            raise InputError(f"{where}: camera fov_deg must be in (0, 180), got {fov}")
        f = 2.0 * altitude * math.tan(math.radians(fov) / 2.0)
    if f <= 0:
        raise InputError(f"{where}: footprint must be > 0, got {f}")
    return f


def _points(value: Any, origin: GeodeticOrigin, where: str) -> np.ndarray:
    try:
        pts = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: coordinates must be numbers") from None
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise InputError(f"{where}: coordinates must be a list of [x, y] pairs")
    if not np.isfinite(pts).all():
        raise InputError(f"{where}: coordinates contain NaN or infinity")
    return pts[:, :2]


def _pose(d: dict, origin: GeodeticOrigin, where: str) -> Pose:
    if "enu_m" in d:
        x, y = _points([d["enu_m"]], origin, where)[0]
    else:
        lat, lon = _number(d, "lat_deg", where), _number(d, "lon_deg", where)
        x, y = origin.to_enu(lat, lon)[:2]
    return Pose(float(x), float(y), compass_deg_to_enu_rad(_number(d, "heading_deg", where)))


def _region(d: Any, index: int, origin: GeodeticOrigin, where: str, convex_hull: bool) -> Region:
    if not isinstance(d, dict):
        raise InputError(f"{where}: region {index + 1} must be an object")
    rname = str(d.get("name", f"region {index + 1}"))
    label = f"{where}: region '{rname}'"
    if "enu_m" in d:
        pts = _points(d["enu_m"], origin, label)
    elif "geometry" in d:
        geom = d["geometry"]
        if not isinstance(geom, dict) or geom.get("type") != "Polygon" or not geom.get("coordinates"):
            raise InputError(f"{label}: 'geometry' must be a GeoJSON Polygon")
        lonlat = _points(geom["coordinates"][0], origin, label)
        pts = origin.to_enu(lonlat[:, 1], lonlat[:, 0])[:, :2]
    else:
        raise InputError(f"{label}: needs 'enu_m' or a GeoJSON 'geometry'")
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(np.unique(pts, axis=0)) < 3:
        raise InputError(f"{label}: degenerate polygon (fewer than 3 distinct vertices)")
    if shapely.MultiPoint(pts).convex_hull.area < _MIN_AREA_M2:
        raise InputError(f"{label}: degenerate polygon (its vertices are collinear)")
    ring = shapely.LinearRing(pts)
    if not ring.is_simple:
        raise InputError(f"{label}: polygon is self-intersecting")
    poly = Polygon(pts)
    if poly.area < _MIN_AREA_M2:
        raise InputError(f"{label}: degenerate polygon (area {poly.area:.3g} m²)")
    hull = poly.convex_hull
    if hull.area - poly.area > 1e-6 * hull.area:
        if not convex_hull:
            raise InputError(
                f"{label}: not convex (the thesis's method assumes convex regions); "
                "pass --convex-hull to cover its convex hull"
            )
        poly = hull
    ccw = shapely.geometry.polygon.orient(poly, sign=1.0)
    vertices = np.asarray(ccw.exterior.coords)[:-1]
    return Region(rname, _drop_collinear(vertices))


def _drop_collinear(v: np.ndarray) -> np.ndarray:
    prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
    cross = (v[:, 0] - prev[:, 0]) * (nxt[:, 1] - v[:, 1]) - (v[:, 1] - prev[:, 1]) * (nxt[:, 0] - v[:, 0])
    return v[np.abs(cross) > 1e-9]


def _check_disjoint(regions: tuple[Region, ...], where: str) -> None:
    for i, a in enumerate(regions):
        for b in regions[i + 1:]:
            overlap = a.polygon.intersection(b.polygon).area
            if overlap > 1e-6:
                raise InputError(f"{where}: regions '{a.name}' and '{b.name}' overlap ({overlap:.1f} m²)")
