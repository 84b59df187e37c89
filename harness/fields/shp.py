"""ESRI shapefiles through pyshp: polygon shapes, names from a "name"/"NAME" attribute, WGS-84 only.

A shapefile polygon is a list of rings; clockwise rings are outer boundaries and counter-clockwise ones
holes (the ESRI rule), which pyshp's `__geo_interface__` applies in turning a shape into a GeoJSON
Polygon or MultiPolygon. Coordinates are taken as lon/lat only when the .prj says WGS-84 geographic (or
there is no .prj and they fit lon/lat); anything projected is refused rather than reprojected by hand.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import shapefile

from harness.fields.polygon import FieldPolygon, polygons_from_geometry
from planner.errors import InputError

POLYGON_SHAPE_TYPES = (shapefile.POLYGON, shapefile.POLYGONZ, shapefile.POLYGONM)
_WGS84_DATUM = re.compile(r'DATUM\["(D_)?WGS[ _]?(19)?84', re.IGNORECASE)


def _check_prj(path: Path, where: str) -> None:
    prj = path.with_suffix(".prj")
    if not prj.exists():
        return
    wkt = prj.read_text(errors="replace").strip()
    head = wkt.split("[", 1)[0].strip().upper()
    if head not in ("GEOGCS", "GEOGCRS", "GEODCRS") or not _WGS84_DATUM.search(wkt):
        first = wkt[:60] + ("…" if len(wkt) > 60 else "")
        raise InputError(f"{where}: its .prj is not WGS-84 lon/lat ({first}); export the layer as EPSG:4326")


def read_shapefile(path: Path) -> list[FieldPolygon]:
    where = f"{path} (shapefile)"
    _check_prj(path, where)
    try:
        with shapefile.Reader(str(path)) as reader:
            shape_type, type_name = reader.shapeType, reader.shapeTypeName
            fields = [f[0] for f in reader.fields[1:]]
            records = list(reader.iterShapeRecords())
    except (shapefile.ShapefileException, struct.error, OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{where}: not a readable shapefile ({exc})") from None
    if shape_type not in (*POLYGON_SHAPE_TYPES, shapefile.NULL):
        raise InputError(f"{where}: holds {type_name} shapes; only polygons can be fields or no-fly zones")
    name_field = next((f for f in ("name", "NAME", "Name") if f in fields), None)
    out: list[FieldPolygon] = []
    for k, sr in enumerate(records):
        if sr.shape.shapeType == shapefile.NULL:
            continue
        default = f"{path.stem} {k + 1}" if len(records) > 1 else path.stem
        value = sr.record[name_field] if name_field else None
        name = str(value).strip() if value not in (None, "") else default
        out += polygons_from_geometry(sr.shape.__geo_interface__, name, where)
    return out
