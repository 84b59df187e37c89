"""GeoJSON (RFC 7946, [lon, lat]) of a mission: regions, planned path, mission waypoints (as points and as
the straight-line path PX4 flies through them), fence and its no-fly zones (exclusion polygons)."""

from __future__ import annotations

from typing import Any

import numpy as np

from harness.mission.build import Mission
from harness.mission.fence import Fence
from planner.geodesy import GeodeticOrigin
from planner.plan import CoveragePlan

PATH_SPACING_M = 5.0


def _lonlat(origin: GeodeticOrigin, xy: np.ndarray) -> list[list[float]]:
    geo = origin.to_geodetic(xy[:, 0], xy[:, 1])
    return [[round(float(lon), 8), round(float(lat), 8)] for lat, lon, _ in geo]


def _ring(origin: GeodeticOrigin, xy: np.ndarray) -> list[list[float]]:
    ring = _lonlat(origin, np.asarray(xy))
    return [*ring, ring[0]]


def to_geojson(plan: CoveragePlan, mission: Mission | None = None, fence: Fence | None = None) -> dict[str, Any]:
    o = plan.origin
    feats: list[dict[str, Any]] = [
        {"type": "Feature", "properties": {"kind": "region", "name": name},
         "geometry": {"type": "Polygon", "coordinates": [_ring(o, v)]}}
        for name, v in plan.regions
    ]
    feats.append({"type": "Feature",
                  "properties": {"kind": "planned_path", "length_m": plan.total_length_m,
                                 "altitude_agl_m": plan.altitude_agl_m},
                  "geometry": {"type": "LineString", "coordinates": _lonlat(o, plan.points(PATH_SPACING_M))}})
    if mission is not None:
        flown = [[it.lon_deg, it.lat_deg] for it in mission.items if it.has_position]
        feats.append({"type": "Feature", "properties": {"kind": "mission_path", "items": len(mission.items)},
                      "geometry": {"type": "LineString", "coordinates": flown}})
        roles = mission.roles or ("",) * len(mission.items)
        for it, role in zip(mission.items, roles, strict=True):
            if it.has_position:
                feats.append({"type": "Feature",
                              "properties": {"kind": "waypoint", "seq": it.seq, "command": it.name, "role": role,
                                             "altitude_rel_m": it.z},
                              "geometry": {"type": "Point", "coordinates": [it.lon_deg, it.lat_deg]}})
    if fence is not None:
        feats.append({"type": "Feature",
                      "properties": {"kind": "fence", "inclusion": True, "max_altitude_m": fence.max_altitude_m,
                                     "source": fence.source},
                      "geometry": {"type": "Polygon", "coordinates": [_ring(o, fence.polygon_enu)]}})
        feats += [{"type": "Feature",
                   "properties": {"kind": "no_fly", "inclusion": False, "name": zone.name, "margin_m": zone.margin_m},
                   "geometry": {"type": "Polygon", "coordinates": [_ring(o, zone.vertices)]}}
                  for zone in fence.exclusions]
    return {"type": "FeatureCollection", "features": feats}
