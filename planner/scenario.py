"""Scenario files (missions/*.json): regions (with holes), no-fly zones, start and end pose, altitude, camera,
turning radius.

The schema is documented in missions/README.md. Positions are ENU metres about the scenario's origin
("enu_m") or lat/lon ("lat_deg"/"lon_deg"; regions and no-fly zones also as GeoJSON Polygon geometries,
[lon, lat], whose interior rings are holes; a MultiPolygon region is one region per polygon). Everything is
checked here, once, so the planner can assume finite, simple, disjoint regions whose holes lie inside them,
something left to image in each, and start and end outside every keep-out.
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
    """A field to cover: exterior vertices (n, 2) in ENU metres, counter-clockwise, not closed, and holes
    (clockwise, not closed) that need not be imaged but may be flown over."""

    name: str
    vertices: np.ndarray
    holes: tuple[np.ndarray, ...] = ()

    @property
    def polygon(self) -> Polygon:
        """The region with its holes."""
        return Polygon(self.vertices, [h for h in self.holes])

    @property
    def convex(self) -> bool:
        """Convex and without holes: the thesis's case, planned by planner/segments.py's reference code."""
        return not self.holes and _is_convex(self.vertices)


@dataclass(frozen=True)
class NoFlyZone:
    """An area the aircraft must not enter: vertices (n, 2) ENU, counter-clockwise, and the margin kept
    from it; the planned path stays outside `keep_out`."""

    name: str
    vertices: np.ndarray
    margin_m: float

    @property
    def polygon(self) -> Polygon:
        return Polygon(self.vertices)

    @property
    def keep_out(self) -> Polygon:
        """The zone grown by its margin (round corners: every point within margin_m of the zone)."""
        return self.polygon.buffer(self.margin_m) if self.margin_m > 0 else self.polygon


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
    no_fly: tuple[NoFlyZone, ...] = ()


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
        r for i, d in enumerate(regions_d) for r in _regions(d, i, origin, name, convex_hull)
    )
    _check_disjoint(regions, name)
    footprint = _footprint(data, altitude, name)
    no_fly = _no_fly(data, origin, name, footprint)
    _check_imageable(regions, no_fly, name)
    start = _pose(_object(data, "start", name), origin, f"{name}: start")
    end = _pose(_object(data, "end", name), origin, f"{name}: end")
    for label, pose in (("start", start), ("end", end)):
        for zone in no_fly:
            if zone.keep_out.intersects(shapely.Point(pose.x, pose.y)):
                raise InputError(f"{name}: {label} ({pose.x:.0f}, {pose.y:.0f}) m lies inside the keep-out of "
                                 f"no-fly zone '{zone.name}' (the zone grown by {zone.margin_m:g} m)")
    return Scenario(
        name=name,
        origin=origin,
        regions=regions,
        start=start,
        end=end,
        altitude_agl_m=altitude,
        footprint_m=footprint,
        turn_radius_m=_positive(data, "turn_radius_m", name, DEFAULT_TURN_RADIUS_M),
        cruise_speed_m_s=_positive(data, "cruise_speed_m_s", name, DEFAULT_CRUISE_SPEED_M_S),
        title=str(data.get("title", "")),
        notes=tuple(str(n) for n in data.get("notes", [])),
        reference=dict(data.get("thesis", {})),
        raw=data,
        no_fly=no_fly,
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


def _points(value: Any, where: str) -> np.ndarray:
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
        x, y = _points([d["enu_m"]], where)[0]
    else:
        lat, lon = _number(d, "lat_deg", where), _number(d, "lon_deg", where)
        x, y = origin.to_enu(lat, lon)[:2]
    return Pose(float(x), float(y), compass_deg_to_enu_rad(_number(d, "heading_deg", where)))


def _regions(d: Any, index: int, origin: GeodeticOrigin, where: str, convex_hull: bool) -> list[Region]:
    """One region, or one per polygon of a GeoJSON MultiPolygon ("<name> 1", "<name> 2", …)."""
    if not isinstance(d, dict):
        raise InputError(f"{where}: region {index + 1} must be an object")
    rname = str(d.get("name", f"region {index + 1}"))
    label = f"{where}: region '{rname}'"
    if "enu_m" in d:
        holes = d.get("holes", [])
        if not isinstance(holes, list):
            raise InputError(f"{label}: 'holes' must be a list of rings")
        rings = [(_points(d["enu_m"], label),
                  [_points(h, f"{label} hole {j + 1}") for j, h in enumerate(holes)])]
        names = [rname]
    elif "geometry" in d:
        polygons = _geojson_polygons(d["geometry"], label, allow_multi=True)
        rings = [(_lonlat_to_enu(p[0], origin, label),
                  [_lonlat_to_enu(h, origin, f"{label} hole {j + 1}") for j, h in enumerate(p[1:])])
                 for p in polygons]
        names = [rname] if len(polygons) == 1 else [f"{rname} {k + 1}" for k in range(len(polygons))]
    else:
        raise InputError(f"{label}: needs 'enu_m' or a GeoJSON 'geometry'")
    return [_region(n, ext, holes, f"{where}: region '{n}'", convex_hull)
            for n, (ext, holes) in zip(names, rings, strict=True)]


def _geojson_polygons(geom: Any, label: str, allow_multi: bool) -> list[list[Any]]:
    """The rings ([exterior, *holes]) of each polygon of a GeoJSON Polygon (or MultiPolygon)."""
    kinds = ("Polygon", "MultiPolygon") if allow_multi else ("Polygon",)
    if not isinstance(geom, dict) or geom.get("type") not in kinds or not geom.get("coordinates"):
        raise InputError(f"{label}: 'geometry' must be a GeoJSON {' or '.join(kinds)}")
    polygons = geom["coordinates"] if geom["type"] == "MultiPolygon" else [geom["coordinates"]]
    if not all(isinstance(p, list) and p for p in polygons):
        raise InputError(f"{label}: 'geometry' has an empty polygon")
    return polygons


def _lonlat_to_enu(ring: Any, origin: GeodeticOrigin, label: str) -> np.ndarray:
    lonlat = _points(ring, label)
    return origin.to_enu(lonlat[:, 1], lonlat[:, 0])[:, :2]


def _ring(pts: np.ndarray, label: str) -> np.ndarray:
    """A checked simple ring: closing vertex dropped, at least 3 distinct vertices, not collinear."""
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(np.unique(pts, axis=0)) < 3:
        raise InputError(f"{label}: degenerate polygon (fewer than 3 distinct vertices)")
    if shapely.MultiPoint(pts).convex_hull.area < _MIN_AREA_M2:
        raise InputError(f"{label}: degenerate polygon (its vertices are collinear)")
    if not shapely.LinearRing(pts).is_simple:
        raise InputError(f"{label}: polygon is self-intersecting")
    if Polygon(pts).area < _MIN_AREA_M2:
        raise InputError(f"{label}: degenerate polygon (area {Polygon(pts).area:.3g} m²)")
    return pts


def _region(rname: str, pts: np.ndarray, holes: list[np.ndarray], label: str, convex_hull: bool) -> Region:
    outer = Polygon(_ring(pts, label))
    inner = [Polygon(_ring(h, f"{label} hole {j + 1}")) for j, h in enumerate(holes)]
    for j, h in enumerate(inner):
        if not outer.contains(h):
            raise InputError(f"{label}: hole {j + 1} is not inside the region")
        for k, other in enumerate(inner[:j]):
            if h.intersects(other):
                raise InputError(f"{label}: holes {k + 1} and {j + 1} overlap or touch")
    if convex_hull and (inner or not _is_convex(np.asarray(outer.exterior.coords))):
        outer, inner = outer.convex_hull, []
    ccw = shapely.geometry.polygon.orient(outer, sign=1.0)
    vertices = _drop_collinear(np.asarray(ccw.exterior.coords)[:-1])
    cw = [_drop_collinear(np.asarray(shapely.geometry.polygon.orient(h, sign=-1.0).exterior.coords)[:-1])
          for h in inner]
    region = Region(rname, vertices, tuple(cw))
    if region.polygon.area < _MIN_AREA_M2:
        raise InputError(f"{label}: its holes leave nothing to image")
    return region


def _is_convex(v: np.ndarray) -> bool:
    hull = shapely.MultiPoint(v).convex_hull
    area = Polygon(v).area
    return hull.area - area <= 1e-6 * hull.area


def _no_fly(data: dict, origin: GeodeticOrigin, where: str, footprint: float) -> tuple[NoFlyZone, ...]:
    """The no-fly zones; a zone's margin is its own "margin_m", else "no_fly_margin_m", else half the
    footprint (a segment along the keep-out's edge then images right up to the zone)."""
    zones = data.get("no_fly", [])
    if not isinstance(zones, list):
        raise InputError(f"{where}: 'no_fly' must be a list of zones")
    default = _number(data, "no_fly_margin_m", where, default=0.5 * footprint)
    if default < 0:
        raise InputError(f"{where}: 'no_fly_margin_m' must be ≥ 0, got {default:g}")
    out = []
    for i, z in enumerate(zones):
        if not isinstance(z, dict):
            raise InputError(f"{where}: no-fly zone {i + 1} must be an object")
        label = f"{where}: no-fly zone '{z.get('name', f'no-fly {i + 1}')}'"
        if "enu_m" in z:
            pts = _points(z["enu_m"], label)
        elif "geometry" in z:
            pts = _lonlat_to_enu(_geojson_polygons(z["geometry"], label, allow_multi=False)[0][0], origin, label)
        elif "latlon_deg" in z:  # the form `harness preflight` has read since before issue 15
            pts = _lonlat_to_enu(_points(z["latlon_deg"], label)[:, ::-1], origin, label)
        else:
            raise InputError(f"{label}: needs 'enu_m', 'latlon_deg' or a GeoJSON 'geometry'")
        margin = _number(z, "margin_m", label, default=default)
        if margin < 0:
            raise InputError(f"{label}: 'margin_m' must be ≥ 0, got {margin:g}")
        ccw = shapely.geometry.polygon.orient(Polygon(_ring(pts, label)), sign=1.0)
        out.append(NoFlyZone(str(z.get("name", f"no-fly {i + 1}")), np.asarray(ccw.exterior.coords)[:-1], margin))
    return tuple(out)


def _check_imageable(regions: tuple[Region, ...], no_fly: tuple[NoFlyZone, ...], where: str) -> None:
    """Refuse a region that the no-fly zones cover entirely: nothing of it could be imaged."""
    if not no_fly:
        return
    zones = shapely.union_all([z.polygon for z in no_fly])
    for r in regions:
        if r.polygon.difference(zones).area < _MIN_AREA_M2:
            raise InputError(f"{where}: region '{r.name}' lies entirely in no-fly zones; nothing is left to image")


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
