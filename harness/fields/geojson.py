"""GeoJSON (RFC 7946): a FeatureCollection, a Feature or a bare geometry; names from properties.name."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from harness.fields.polygon import FieldPolygon, polygons_from_geometry, read_json
from planner.errors import InputError


def _name(feature: dict[str, Any], default: str) -> str:
    props = feature.get("properties") or {}
    name = props.get("name", props.get("NAME")) if isinstance(props, dict) else None
    return str(name) if name not in (None, "") else default


def read_geojson(path: Path) -> list[FieldPolygon]:
    where = f"{path} (GeoJSON)"
    data = read_json(path, where)
    if not isinstance(data, dict) or "type" not in data:
        raise InputError(f"{where}: not a GeoJSON object (no 'type')")
    if data["type"] == "FeatureCollection":
        features = data.get("features") or []
    elif data["type"] == "Feature":
        features = [data]
    else:
        features = [{"type": "Feature", "geometry": data}]
    several = len(features) > 1
    out: list[FieldPolygon] = []
    for k, feature in enumerate(features):
        if not isinstance(feature, dict):
            raise InputError(f"{where}: feature {k + 1} is not an object")
        default = f"{path.stem} {k + 1}" if several else path.stem
        out += polygons_from_geometry(feature.get("geometry"), _name(feature, default), where)
    return out
