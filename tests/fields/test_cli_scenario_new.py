"""`harness scenario new` as a user runs it: a good run writes a scenario the planner loads; every bad
input (file, format, geometry, coordinates, projection) is one line on stderr and exit 2, no file written."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
import shapefile
import shapely

from harness.cli import main
from planner.scenario import load_scenario

SOURCES = Path(__file__).resolve().parents[2] / "missions" / "sources"
SHP = str(SOURCES / "fields-powerline.shp")
POSES = ["--start", "enu:-250,-150,90", "--end", "enu:-250,-200,270"]
UTM33N_PRJ = ('PROJCS["WGS_1984_UTM_Zone_33N",GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",'
              '6378137.0,298.257223563]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],'
              'PROJECTION["Transverse_Mercator"],UNIT["Meter",1.0]]')


def expect_error(capsys, tmp_path, fragment, *argv):
    out = tmp_path / "never.json"
    code = main(["scenario", "new", *argv, "-o", str(out)])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2
    assert len(lines) == 1, err
    assert fragment in lines[0]
    assert not out.exists()


def test_two_fields_and_a_power_line_from_a_shapefile_and_geojson_make_a_scenario_the_planner_loads(tmp_path):
    out = tmp_path / "farm.json"
    proc = subprocess.run(
        [sys.executable, "-m", "harness.cli", "scenario", "new", "--fields", SHP,
         "--no-fly", str(SOURCES / "power-line.geojson"), *POSES, "--footprint", "80", "--no-fly-margin", "10",
         "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "2 regions" in proc.stderr and "1 no-fly zones" in proc.stderr
    scenario = load_scenario(out)
    assert [r.name for r in scenario.regions] == ["west", "east"]
    assert scenario.footprint_m == 80.0
    data = json.loads(out.read_text())
    assert data["no_fly_margin_m"] == 10.0 and data["no_fly"][0]["name"] == "power line"
    # default origin: the fields' south-west corner, so the west field's corner is (0, 0) within centimetres
    west = scenario.regions[0].vertices
    assert min(abs(west[:, 0]).min(), abs(west[:, 1]).min()) < 0.05
    assert (west >= -0.05).all()


def test_without_out_the_scenario_goes_to_stdout(capsys):
    assert main(["scenario", "new", "--fields", SHP, *POSES]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["name"] == "scenario" and len(data["regions"]) == 2


def test_help_names_the_pose_forms_and_formats(capsys):
    with pytest.raises(SystemExit) as done:
        main(["scenario", "new", "--help"])
    assert done.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    for word in ("LAT,LON,HEADING_DEG", "enu:E,N,HEADING_DEG", "KMZ", "shapefile", "QGC", "south-west"):
        assert word in text


def test_missing_file(capsys, tmp_path):
    expect_error(capsys, tmp_path, "no such file", "--fields", str(tmp_path / "nowhere.kml"), *POSES)


def test_unknown_format(capsys, tmp_path):
    path = tmp_path / "fields.txt"
    path.write_text("0 0 1 1")
    expect_error(capsys, tmp_path, "unknown format '.txt'", "--fields", str(path), *POSES)


@pytest.mark.parametrize("suffix, content, fragment", [
    (".kml", b"<kml><Document><Placemark>", "not a readable KML"),
    (".kmz", b"PK not really a zip", "not a zip archive"),
    (".geojson", b"{\"type\": ", "not valid JSON"),
    (".plan", b"{\"fileType\": \"Mission\"}", "not a QGroundControl plan"),
    (".shp", b"\x00" * 40, "not a readable shapefile"),
])
def test_unreadable_file(capsys, tmp_path, suffix, content, fragment):
    path = tmp_path / f"broken{suffix}"
    path.write_bytes(content)
    expect_error(capsys, tmp_path, fragment, "--fields", str(path), *POSES)


@pytest.mark.parametrize("name, content", [
    ("empty.geojson", json.dumps({"type": "FeatureCollection", "features": []})),
    ("empty.kml", '<kml xmlns="http://www.opengis.net/kml/2.2"><Document><name>d</name></Document></kml>'),
    ("simple.plan", json.dumps({"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem"}]}})),
])
def test_file_without_polygons(capsys, tmp_path, name, content):
    (tmp_path / name).write_text(content)
    expect_error(capsys, tmp_path, "holds no polygons", "--fields", str(tmp_path / name), *POSES)


def test_point_and_line_geometries_are_refused(capsys, tmp_path):
    point = tmp_path / "gate.geojson"
    point.write_text(json.dumps({"type": "Feature", "properties": {"name": "gate"},
                                 "geometry": {"type": "Point", "coordinates": [13.8, 50.4]}}))
    expect_error(capsys, tmp_path, "'gate' is a Point", "--fields", str(point), *POSES)
    line = tmp_path / "hedge.kml"
    line.write_text('<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><name>hedge</name><LineString>'
                    "<coordinates>13.80,50.43 13.81,50.44</coordinates></LineString></Placemark></kml>")
    expect_error(capsys, tmp_path, "'hedge' is a LineString", "--no-fly", str(line), "--fields", SHP, *POSES)
    with shapefile.Writer(str(tmp_path / "ditch"), shapeType=shapefile.POLYLINE) as w:
        w.field("name", "C", 10)
        w.line([[(13.80, 50.43), (13.81, 50.44)]])
        w.record("ditch")
    expect_error(capsys, tmp_path, "POLYLINE shapes", "--fields", str(tmp_path / "ditch.shp"), *POSES)


def test_projected_shapefile_is_refused(capsys, tmp_path):
    for suffix in (".shp", ".shx", ".dbf"):
        (tmp_path / f"utm{suffix}").write_bytes((SOURCES / f"fields-powerline{suffix}").read_bytes())
    (tmp_path / "utm.prj").write_text(UTM33N_PRJ)
    expect_error(capsys, tmp_path, "not WGS-84 lon/lat", "--fields", str(tmp_path / "utm.shp"), *POSES)


def test_shapefile_in_metres_without_prj_is_refused(capsys, tmp_path):
    with shapefile.Writer(str(tmp_path / "metres"), shapeType=shapefile.POLYGON) as w:
        w.field("name", "C", 10)
        w.poly([[(400000, 5580000), (400000, 5580500), (400500, 5580500), (400000, 5580000)]])
        w.record("plot")
    expect_error(capsys, tmp_path, "not WGS-84 lon/lat", "--fields", str(tmp_path / "metres.shp"), *POSES)


@pytest.mark.parametrize("flag, value, fragment", [
    ("--start", "north of the barn", "is not LAT,LON,HEADING_DEG"),
    ("--start", "50.43,13.80", "is not LAT,LON,HEADING_DEG"),
    ("--end", "enu:1,2", "is not enu:E,N,HEADING_DEG"),
    ("--end", "95,13.8,90", "latitude must be in [-90, 90]"),
    ("--start", "50.43,13.80,nan", "is not LAT,LON,HEADING_DEG"),
    ("--origin", "50.43", "is not LAT,LON or LAT,LON,ALT_AMSL_M"),
    ("--origin", "50.43,200", "longitude in [-180, 180]"),
])
def test_bad_coordinate_strings(capsys, tmp_path, flag, value, fragment):
    argv = {"--start": "enu:-250,-150,90", "--end": "enu:-250,-200,270", flag: value}
    expect_error(capsys, tmp_path, fragment, "--fields", SHP, *(x for kv in argv.items() for x in kv))


def test_same_field_twice_is_refused_by_name(capsys, tmp_path):
    expect_error(capsys, tmp_path, "field name 'west' appears twice", "--fields", SHP, SHP, *POSES)


def test_a_no_fly_zone_with_a_hole_is_refused(capsys, tmp_path):
    expect_error(capsys, tmp_path, "no-fly zone 'meadow' has a hole", "--fields", SHP,
                 "--no-fly", str(SOURCES / "field-pond.geojson"), *POSES)


@pytest.mark.parametrize("frame", ["enu", "lonlat"])
@pytest.mark.parametrize("source, holes", [("fields-powerline.shp", [0, 0]), ("field-pond.geojson", [1])])
def test_exteriors_are_written_counter_clockwise_and_holes_clockwise(capsys, frame, source, holes):
    # the shapefile's outer rings are clockwise (ESRI), the GeoJSON's exterior counter-clockwise (RFC 7946)
    assert main(["scenario", "new", "--fields", str(SOURCES / source), *POSES, "--frame", frame]) == 0
    regions = json.loads(capsys.readouterr().out)["regions"]
    rings = [[r["enu_m"], *r.get("holes", [])] if frame == "enu" else r["geometry"]["coordinates"] for r in regions]
    assert [len(r) - 1 for r in rings] == holes
    for exterior, *inner in rings:
        assert shapely.LinearRing(exterior).is_ccw
        assert all(not shapely.LinearRing(h).is_ccw for h in inner)
