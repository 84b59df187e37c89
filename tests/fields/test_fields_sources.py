"""The shipped example fields (missions/sources/) are issue 15's ENU geometry, to the centimetre.

Each source file is read back through `read_fields` and converted to ENU about thesis scenario 3's origin;
every vertex must lie within 0.01 m of the geometry below (written here from the issue, not from the
script that made the files). Then `harness scenario new` assembles each example as missions/README.md says."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.fields import read_fields
from planner.geodesy import GeodeticOrigin
from planner.scenario import load_scenario, scenario_from_dict

SOURCES = Path(__file__).resolve().parents[2] / "missions" / "sources"
ORIGIN = GeodeticOrigin(50.4314, 13.8013, 300.0)
OCTAGON = [[200 + 60 * math.cos((k + 0.5) * math.pi / 4), 250 + 60 * math.sin((k + 0.5) * math.pi / 4)]
           for k in range(8)]
"""The pond: a regular octagon of circumradius 60 m about [200, 250], its flat sides along the axes."""
EXPECTED = {  # file: [(name, exterior, holes)]
    "field-l.kml": [("L field", [[0, 0], [600, 0], [600, 250], [250, 250], [250, 500], [0, 500]], [])],
    "field-pond.geojson": [("meadow", [[0, 0], [700, 0], [700, 450], [0, 450]], [OCTAGON])],
    "farmstead.kmz": [("farmstead", [[480, 150], [580, 150], [580, 260], [480, 260]], [])],
    "fields-powerline.shp": [("west", [[0, 0], [400, 0], [400, 500], [0, 500]], []),
                             ("east", [[550, 0], [950, 0], [950, 500], [550, 500]], [])],
    "power-line.geojson": [("power line", [[460, -100], [490, -100], [490, 700], [460, 700]], [])],
}
EXAMPLES = {  # scenario: (fields, no-fly)
    "field-l": (["field-l.kml"], []),
    "field-pond": (["field-pond.geojson"], ["farmstead.kmz"]),
    "fields-powerline": (["fields-powerline.shp"], ["power-line.geojson"]),
}


def enu(lonlat):
    return ORIGIN.to_enu(lonlat[:, 1], lonlat[:, 0])[:, :2]


def assert_ring_within_1cm(got_enu, want):
    want = np.asarray(want, dtype=float)
    assert len(got_enu) == len(want)
    error = max(np.min(np.hypot(*(got_enu - w).T)) for w in want)
    assert error < 0.01, f"a vertex is {error:.4f} m from the issue's geometry"


@pytest.mark.parametrize("source", list(EXPECTED))
def test_shipped_source_reimports_to_the_issue_geometry_within_1cm(source):
    polygons = read_fields(SOURCES / source)
    assert [p.name for p in polygons] == [name for name, _, _ in EXPECTED[source]]
    for poly, (_name, exterior, holes) in zip(polygons, EXPECTED[source], strict=True):
        assert_ring_within_1cm(enu(poly.exterior), exterior)
        assert len(poly.holes) == len(holes)
        for got, want in zip(poly.holes, holes, strict=True):
            assert_ring_within_1cm(enu(got), want)


def scenario_new(tmp_path, example, frame):
    fields, no_fly = EXAMPLES[example]
    out = tmp_path / f"{example}.json"
    argv = ["scenario", "new", "--fields", *(str(SOURCES / f) for f in fields)]
    if no_fly:
        argv += ["--no-fly", *(str(SOURCES / f) for f in no_fly)]
    argv += ["--origin", "50.4314,13.8013,300", "--start", "enu:-250,-150,90", "--end", "enu:-250,-200,270",
             "--altitude-agl", "100", "--fov-deg", "41.112090439166934", "--turn-radius", "85",
             "--cruise-speed", "15", "--frame", frame, "-o", str(out)]
    return main(argv), out


def written_enu_rings(entry):
    """Exterior and holes in ENU metres, from either form the command writes."""
    if "enu_m" in entry:
        return [np.asarray(entry["enu_m"]), *(np.asarray(h) for h in entry.get("holes", []))]
    return [enu(np.asarray(r)[:-1]) for r in entry["geometry"]["coordinates"]]


@pytest.mark.parametrize("frame", ["enu", "lonlat"])
@pytest.mark.parametrize("example", list(EXAMPLES))
def test_scenario_new_assembles_each_example_as_the_readme_says(tmp_path, example, frame):
    code, out = scenario_new(tmp_path, example, frame)
    assert code == 0
    data = json.loads(out.read_text())
    assert data["origin"] == {"lat_deg": 50.4314, "lon_deg": 13.8013, "alt_amsl_m": 300.0}
    assert data["start"] == {"enu_m": [-250.0, -150.0], "heading_deg": 90.0}
    assert data["end"] == {"enu_m": [-250.0, -200.0], "heading_deg": 270.0}
    assert (data["altitude_agl_m"], data["camera"]["fov_deg"]) == (100.0, 41.112090439166934)
    assert (data["turn_radius_m"], data["cruise_speed_m_s"]) == (85.0, 15.0)
    fields, no_fly = EXAMPLES[example]
    for key, files in (("regions", fields), ("no_fly", no_fly)):
        expected = [e for f in files for e in EXPECTED[f]]
        written = data.get(key, [])
        assert [w["name"] for w in written] == [name for name, _, _ in expected]
        for w, (_name, exterior, holes) in zip(written, expected, strict=True):
            rings = written_enu_rings(w)
            assert_ring_within_1cm(rings[0], exterior)
            assert len(rings) - 1 == len(holes)
            for got, want in zip(rings[1:], holes, strict=True):
                assert_ring_within_1cm(got, want)
    scenario = scenario_from_dict(data)
    assert [r.name for r in scenario.regions] == [name for f in fields for name, _, _ in EXPECTED[f]]


@pytest.mark.parametrize("example", list(EXAMPLES))
def test_the_shipped_scenario_is_what_scenario_new_makes_from_its_sources(tmp_path, example):
    code, out = scenario_new(tmp_path, example, "enu")
    assert code == 0
    made, shipped = load_scenario(out), load_scenario(example)
    assert [r.name for r in made.regions] == [r.name for r in shipped.regions]
    for a, b in zip(made.regions, shipped.regions, strict=True):
        assert a.polygon.symmetric_difference(b.polygon).area < 0.5, f"{a.name}: outline or holes differ"
        assert a.polygon.hausdorff_distance(b.polygon) < 0.002, f"{a.name}: a vertex differs by more than 2 mm"
    assert [z.name for z in made.no_fly] == [z.name for z in shipped.no_fly]
    for a, b in zip(made.no_fly, shipped.no_fly, strict=True):
        assert a.polygon.hausdorff_distance(b.polygon) < 0.002 and a.margin_m == b.margin_m
    assert (made.start, made.end) == (shipped.start, shipped.end)
    assert (made.footprint_m, made.turn_radius_m, made.cruise_speed_m_s, made.altitude_agl_m) == (
        shipped.footprint_m, shipped.turn_radius_m, shipped.cruise_speed_m_s, shipped.altitude_agl_m)
