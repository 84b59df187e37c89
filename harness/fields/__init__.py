"""Fields as they come: polygons from KML/KMZ, GeoJSON, ESRI shapefiles and QGC `.plan` surveys.

`read_fields(path)` picks the reader by the file's suffix and returns `FieldPolygon`s in WGS-84
lon/lat; `harness.fields.scenario` assembles them into a scenario dict (missions/README.md).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from harness.fields.geojson import read_geojson
from harness.fields.kml import read_kml
from harness.fields.polygon import FieldPolygon
from harness.fields.qgc import read_qgc_plan
from harness.fields.shp import read_shapefile
from planner.errors import InputError

READERS: dict[str, Callable[[Path], list[FieldPolygon]]] = {
    ".kml": read_kml, ".kmz": read_kml,
    ".geojson": read_geojson, ".json": read_geojson,
    ".shp": read_shapefile,
    ".plan": read_qgc_plan,
}
FORMAT_NAMES = "KML (.kml), KMZ (.kmz), GeoJSON (.geojson, .json), ESRI shapefile (.shp), QGC plan (.plan)"


def read_fields(path: str | Path) -> list[FieldPolygon]:
    """Every polygon in the file (in file order, but for KML see harness/fields/kml.py); none is an error."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise InputError(f"{path}: unknown format '{path.suffix or '(no suffix)'}'; known: {FORMAT_NAMES}")
    try:
        polygons = reader(path)
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not polygons:
        raise InputError(f"{path}: holds no polygons")
    return polygons


__all__ = ["FORMAT_NAMES", "FieldPolygon", "read_fields"]
