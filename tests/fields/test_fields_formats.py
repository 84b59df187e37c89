"""Fields as farm tools hand them over: each format written by its own library, read back polygon by polygon.

Each card writes a real file (fastkml, pyshp, json, a QGC plan) with named fields, holes and multi-part
fields, and checks that `read_fields` gives every polygon with its name, exterior and holes in lon/lat."""

import json
import zipfile
from pathlib import Path

import numpy as np
import pygeoif.geometry as pg
import pytest
import shapefile
import shapely
from fastkml import Document, Folder, Placemark, kml

from harness.fields import read_fields
from planner.geodesy import GeodeticOrigin

ORIGIN = GeodeticOrigin(50.0, 14.0)


def ring(enu, ccw=True):
    """A closed [lon, lat] ring from ENU metres about ORIGIN."""
    e = np.asarray(enu, dtype=float)
    if shapely.LinearRing(e).is_ccw != ccw:
        e = e[::-1]
    ll = ORIGIN.to_geodetic(e[:, 0], e[:, 1])[:, [1, 0]]
    return [tuple(p) for p in ll] + [tuple(ll[0])]


FIELD = [[0, 0], [300, 0], [300, 200], [0, 200]]
POND = [[100, 50], [150, 50], [150, 100], [100, 100]]
PART_A = [[400, 0], [500, 0], [500, 100], [400, 100]]
PART_B = [[400, 200], [500, 200], [500, 300], [400, 300]]


def same_ring(got, closed_ring):
    """Same vertices (any start, either direction), ignoring the closing vertex."""
    want = np.asarray(closed_ring[:-1])
    assert len(got) == len(want)
    assert all(np.min(np.abs(want - p).max(axis=1)) < 1e-12 for p in got)


def check_field_with_pond_and_two_parts(polys, field_name="field", parts_name="parts"):
    by_name = {p.name: p for p in polys}
    assert sorted(by_name) == [field_name, f"{parts_name} 1", f"{parts_name} 2"]
    same_ring(by_name[field_name].exterior, ring(FIELD))
    assert len(by_name[field_name].holes) == 1
    same_ring(by_name[field_name].holes[0], ring(POND))
    same_ring(by_name[f"{parts_name} 1"].exterior, ring(PART_A))
    same_ring(by_name[f"{parts_name} 2"].exterior, ring(PART_B))
    assert by_name[f"{parts_name} 1"].holes == ()


def kml_text():
    field = pg.Polygon(ring(FIELD), [ring(POND, ccw=False)])
    parts = pg.MultiPolygon.from_polygons(pg.Polygon(ring(PART_A)), pg.Polygon(ring(PART_B)))
    folder = Folder(name="north", features=[Placemark(name="parts", geometry=parts)])
    doc = Document(name="farm", features=[Placemark(name="field", geometry=field), folder])
    return kml.KML(features=[doc]).to_string(prettyprint=True)


def test_kml_placemarks_give_a_field_with_its_pond_and_a_multigeometry_in_a_folder_in_two_parts(tmp_path):
    path = tmp_path / "farm.kml"
    path.write_text(kml_text())
    check_field_with_pond_and_two_parts(read_fields(path))


def test_kmz_is_the_zipped_kml_document(tmp_path):
    path = tmp_path / "farm.kmz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("doc.kml", kml_text())
        z.writestr("files/overlay.kml", kml.KML(features=[Document(name="empty")]).to_string())
    check_field_with_pond_and_two_parts(read_fields(path))


def test_geojson_feature_collection_polygon_with_hole_and_multipolygon(tmp_path):
    fc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "field"},
         "geometry": {"type": "Polygon", "coordinates": [ring(FIELD), ring(POND, ccw=False)]}},
        {"type": "Feature", "properties": {"name": "parts"},
         "geometry": {"type": "MultiPolygon", "coordinates": [[ring(PART_A)], [ring(PART_B)]]}},
    ]}
    path = tmp_path / "farm.geojson"
    path.write_text(json.dumps(fc))
    check_field_with_pond_and_two_parts(read_fields(path))


def test_geojson_bare_geometry_and_unnamed_feature_are_named_after_the_file(tmp_path):
    bare = tmp_path / "north.geojson"
    bare.write_text(json.dumps({"type": "Polygon", "coordinates": [ring(FIELD)]}))
    feature = tmp_path / "south.json"
    feature.write_text(json.dumps({"type": "Feature", "properties": None,
                                   "geometry": {"type": "Polygon", "coordinates": [ring(PART_A)]}}))
    assert [p.name for p in read_fields(bare)] == ["north"]
    assert [p.name for p in read_fields(feature)] == ["south"]


def test_shapefile_rings_winding_tells_outer_from_hole_and_names_come_from_NAME(tmp_path):
    with shapefile.Writer(str(tmp_path / "farm"), shapeType=shapefile.POLYGON) as w:
        w.field("NAME", "C", 20)
        w.poly([ring(FIELD, ccw=False), ring(POND, ccw=True)])  # ESRI: outer clockwise, hole counter-clockwise
        w.record("field")
        w.poly([ring(PART_A, ccw=False), ring(PART_B, ccw=False)])
        w.record("parts")
    check_field_with_pond_and_two_parts(read_fields(tmp_path / "farm.shp"))


def test_shapefile_without_name_attribute_or_prj_names_shapes_after_the_file(tmp_path):
    with shapefile.Writer(str(tmp_path / "plots"), shapeType=shapefile.POLYGON) as w:
        w.field("AREA", "N", 10)
        for enu in (FIELD, PART_A):
            w.poly([ring(enu, ccw=False)])
            w.record(1)
    assert [p.name for p in read_fields(tmp_path / "plots.shp")] == ["plots 1", "plots 2"]


def test_qgc_survey_polygon_is_read_in_lat_lon_order():
    path = Path(__file__).parents[1] / "data" / "preflight" / "qgc_survey.plan"
    items = json.loads(path.read_text())["mission"]["items"]
    survey = next(i for i in items if i.get("complexItemType") == "survey")
    (poly,) = read_fields(path)
    assert poly.name == "qgc_survey"
    np.testing.assert_array_equal(poly.exterior, np.asarray(survey["polygon"])[:, ::-1])


def test_qgc_corridor_scan_is_its_polyline_widened_by_the_corridor_width(tmp_path):
    line_enu = np.array([[0.0, 0.0], [400.0, 0.0], [400.0, 300.0]])
    latlon = ORIGIN.to_geodetic(line_enu[:, 0], line_enu[:, 1])[:, :2]
    corridor = {"type": "ComplexItem", "complexItemType": "CorridorScan", "version": 2, "CorridorWidth": 60,
                "EntryPoint": 0, "polyline": latlon.tolist()}
    plan = {"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 22}, corridor]}}
    path = tmp_path / "line.plan"
    path.write_text(json.dumps(plan))
    (poly,) = read_fields(path)
    area = shapely.Polygon(ORIGIN.to_enu(poly.exterior[:, 1], poly.exterior[:, 0])[:, :2])
    centreline = shapely.LineString(line_enu)
    assert area.area == pytest.approx(centreline.length * 60, rel=0.01)
    assert area.exterior.hausdorff_distance(centreline) == pytest.approx(np.hypot(30, 30), abs=0.05)
    assert area.buffer(0.05).contains(centreline.buffer(29.9, cap_style="flat"))
