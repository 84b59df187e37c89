"""Write the example fields' source files from their ENU geometry, each with its format's own library.

    .venv/bin/python missions/sources/make_sources.py

The geometry is issue 15's (ENU metres about thesis scenario 3's origin), converted to lon/lat with the
project's `GeodeticOrigin`; tests/fields/test_sources.py reads the files back and checks them against it.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pygeoif.geometry as pg
import shapefile
import shapely
from fastkml import Document, Placemark, kml

from planner.geodesy import GeodeticOrigin

HERE = Path(__file__).resolve().parent
ORIGIN = GeodeticOrigin(50.4314, 13.8013, 300.0)
WGS84_PRJ = ('GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",6378137.0,298.257223563]],'
             'PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]]')

L_FIELD = [[0, 0], [600, 0], [600, 250], [250, 250], [250, 500], [0, 500]]
MEADOW = [[0, 0], [700, 0], [700, 450], [0, 450]]
POND = [[200 + 60 * math.cos((k + 0.5) * math.pi / 4), 250 + 60 * math.sin((k + 0.5) * math.pi / 4)] for k in range(8)]
FARMSTEAD = [[480, 150], [580, 150], [580, 260], [480, 260]]
WEST = [[0, 0], [400, 0], [400, 500], [0, 500]]
EAST = [[550, 0], [950, 0], [950, 500], [550, 500]]
POWER_LINE = [[460, -100], [490, -100], [490, 700], [460, 700]]


def lonlat(enu: list[list[float]], ccw: bool = True) -> list[tuple[float, float]]:
    """The ring in [lon, lat], closed, wound counter-clockwise (or clockwise)."""
    e = np.asarray(enu, dtype=float)
    if shapely.LinearRing(e).is_ccw != ccw:
        e = e[::-1]
    lat_lon = ORIGIN.to_geodetic(e[:, 0], e[:, 1])
    ring = [(float(lon), float(lat)) for lat, lon, _ in lat_lon]
    return [*ring, ring[0]]


def write_kml(path: Path, name: str, geometry: pg.Polygon) -> None:
    doc = kml.KML(features=[Document(name=path.stem, features=[Placemark(name=name, geometry=geometry)])])
    text = doc.to_string(prettyprint=True)
    if path.suffix == ".kmz":
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(zipfile.ZipInfo("doc.kml", date_time=(2026, 1, 1, 0, 0, 0)), text)  # same bytes each run
    else:
        path.write_text(text)


def write_geojson(path: Path, features: list[tuple[str, list]]) -> None:
    fc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": name}, "geometry": {"type": "Polygon", "coordinates": rings}}
        for name, rings in features]}
    path.write_text(json.dumps(fc, indent=1) + "\n")


def write_shapefile(path: Path, features: list[tuple[str, list[list[float]]]]) -> None:
    """ESRI winding: outer rings clockwise. pyshp appends to files that exist, so they go first."""
    for suffix in (".shp", ".shx", ".dbf"):
        path.with_suffix(suffix).unlink(missing_ok=True)
    with shapefile.Writer(str(path.with_suffix("")), shapeType=shapefile.POLYGON) as w:
        w.field("name", "C", 40)
        for name, enu in features:
            w.poly([lonlat(enu, ccw=False)])
            w.record(name)
    path.with_suffix(".prj").write_text(WGS84_PRJ)


def main() -> None:
    write_kml(HERE / "field-l.kml", "L field", pg.Polygon(lonlat(L_FIELD)))
    write_geojson(HERE / "field-pond.geojson", [("meadow", [lonlat(MEADOW), lonlat(POND, ccw=False)])])
    write_kml(HERE / "farmstead.kmz", "farmstead", pg.Polygon(lonlat(FARMSTEAD)))
    write_shapefile(HERE / "fields-powerline.shp", [("west", WEST), ("east", EAST)])
    write_geojson(HERE / "power-line.geojson", [("power line", [lonlat(POWER_LINE)])])


if __name__ == "__main__":
    main()
