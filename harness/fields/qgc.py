"""The survey areas of a QGroundControl `.plan`: Survey polygons and Corridor Scan corridors, [lat, lon].

A survey complex item stores its area as `polygon` ([lat, lon] vertices). A Corridor Scan stores a
`polyline` and `CorridorWidth`; QGC's area is that line offset by half the width to each side, rebuilt
here with shapely in a local ENU frame (flat ends, mitred corners). Simple items, fences and rally points
are not fields and are ignored; the mission itself is harness/mission/qgc.py's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import shapely

from harness.fields.polygon import FieldPolygon, polygons_from_geometry, read_json
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin

SURVEY, CORRIDOR = "survey", "CorridorScan"


def _latlon(value: Any, where: str) -> np.ndarray:
    try:
        pts = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: vertices must be [lat, lon] numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"{where}: vertices must be [lat, lon] pairs")
    return pts


def _corridor_lonlat(item: dict[str, Any], where: str) -> np.ndarray:
    line = _latlon(item.get("polyline"), f"{where}: polyline")
    width = item.get("CorridorWidth")
    if len(line) < 2 or not isinstance(width, int | float) or not width > 0:
        raise InputError(f"{where}: a Corridor Scan needs a polyline of 2+ vertices and CorridorWidth > 0")
    origin = GeodeticOrigin(float(line[0, 0]), float(line[0, 1]))
    enu = origin.to_enu(line[:, 0], line[:, 1])[:, :2]
    area = shapely.LineString(enu).buffer(width / 2.0, cap_style="flat", join_style="mitre")
    ring = np.asarray(area.exterior.coords)[:-1]
    latlon = origin.to_geodetic(ring[:, 0], ring[:, 1])
    return latlon[:, [1, 0]]


def read_qgc_plan(path: Path) -> list[FieldPolygon]:
    where = f"{path} (QGC .plan)"
    data = read_json(path, where)
    if not isinstance(data, dict) or data.get("fileType") != "Plan":
        raise InputError(f"{where}: not a QGroundControl plan (fileType is not 'Plan')")
    items = (data.get("mission") or {}).get("items") or []
    areas: list[tuple[int, np.ndarray]] = []
    for k, item in enumerate(items):
        if not isinstance(item, dict) or item.get("type") != "ComplexItem":
            continue
        label = f"{where}: mission item {k + 1}"
        kind = item.get("complexItemType")
        if kind == SURVEY:
            areas.append((k, _latlon(item.get("polygon"), f"{label}: polygon")[:, ::-1]))
        elif kind == CORRIDOR:
            areas.append((k, _corridor_lonlat(item, label)))
    out: list[FieldPolygon] = []
    for n, (_k, lonlat) in enumerate(areas):
        name = f"{path.stem} {n + 1}" if len(areas) > 1 else path.stem
        out += polygons_from_geometry({"type": "Polygon", "coordinates": [lonlat.tolist()]}, name, where)
    return out
