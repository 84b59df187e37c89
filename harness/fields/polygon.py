"""The typed edge of every field format: a named polygon in WGS-84 lon/lat with its holes.

Each reader turns its file into GeoJSON-like geometry mappings (the `__geo_interface__` that fastkml's
pygeoif shapes and pyshp's shapes give, or GeoJSON itself) and hands them to `polygons_from_geometry`,
so Polygon/MultiPolygon handling, naming and the checks live here once.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from planner.errors import InputError

POLYGON_TYPES = ("Polygon", "MultiPolygon", "GeometryCollection")


@dataclass(frozen=True)
class FieldPolygon:
    """A field or no-fly polygon as read: rings (n, 2) of [lon_deg, lat_deg], not closed, wound as in the file."""

    name: str
    exterior: np.ndarray
    holes: tuple[np.ndarray, ...] = ()
    source: str = ""
    """The file (and format) it came from, for notes and error messages."""


def _ring(coords: Any, where: str) -> np.ndarray:
    try:
        ring = np.asarray([tuple(p)[:2] for p in coords], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: a ring's positions must be [lon, lat] numbers") from None
    if ring.ndim != 2 or ring.shape[1] != 2:
        raise InputError(f"{where}: a ring's positions must be [lon, lat] pairs")
    if not np.isfinite(ring).all():
        raise InputError(f"{where}: coordinates contain NaN or infinity")
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    if len(np.unique(ring, axis=0)) < 3:
        raise InputError(f"{where}: a ring needs at least 3 distinct vertices, has {len(np.unique(ring, axis=0))}")
    lon, lat = ring[:, 0], ring[:, 1]
    if (np.abs(lon) > 180).any() or (np.abs(lat) > 90).any():
        raise InputError(f"{where}: coordinates are not WGS-84 lon/lat degrees (e.g. {lon[0]:g}, {lat[0]:g})")
    return ring


def polygons_from_geometry(geom: Mapping[str, Any] | None, name: str, where: str) -> list[FieldPolygon]:
    """The polygons of one geometry mapping; a MultiPolygon's parts are named "<name> 1", "<name> 2", …."""
    if not isinstance(geom, Mapping) or "type" not in geom:
        raise InputError(f"{where}: '{name}' has no geometry")
    kind = geom["type"]
    if kind == "Polygon":
        rings = geom.get("coordinates") or []
        if not rings:
            raise InputError(f"{where}: polygon '{name}' has no coordinates")
        label = f"{where}: polygon '{name}'"
        return [FieldPolygon(name, _ring(rings[0], label), tuple(_ring(r, label) for r in rings[1:]), where)]
    if kind in ("MultiPolygon", "GeometryCollection"):
        parts = (
            [{"type": "Polygon", "coordinates": c} for c in geom.get("coordinates") or []]
            if kind == "MultiPolygon" else list(geom.get("geometries") or [])
        )
        if len(parts) == 1:
            return polygons_from_geometry(parts[0], name, where)
        return [p for k, part in enumerate(parts) for p in polygons_from_geometry(part, f"{name} {k + 1}", where)]
    raise InputError(f"{where}: '{name}' is a {kind}; only polygons (Polygon, MultiPolygon) can be fields or "
                     "no-fly zones")


def read_json(path: Path, where: str) -> Any:
    """A JSON file's content (GeoJSON, QGC .plan), or a one-line InputError naming the file."""
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{where}: not valid JSON ({exc})") from None
