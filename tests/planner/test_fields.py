"""Issue 15: fields beyond the thesis's convex ones — non-convex, with holes, beside no-fly zones.

Cards: bad scenarios are refused with one line (exit 2 from the CLI); random non-convex fields with holes
are imaged completely by their segments; nothing planned enters a keep-out; the three shipped examples
plan with every segment and connection outside the keep-outs and ≥ 99.5 % of field − holes − zones imaged.
"""

import copy
import functools
import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon

from harness.cli import main
from planner.avoid import KeepOuts
from planner.errors import InputError
from planner.geometry import Pose
from planner.plan import plan_scenario
from planner.scenario import load_scenario, scenario_from_dict
from planner.segments import polygon_segments
from planner.strips import coverage
from tests.plancheck import check_plan, keep_outs

F = 75.0
R = 85.0
SQUARE = [[0, 0], [500, 0], [500, 400], [0, 400]]
BASE = {
    "name": "bad",
    "origin": {"lat_deg": 50.4314, "lon_deg": 13.8013, "alt_amsl_m": 300.0},
    "start": {"enu_m": [-250, -150], "heading_deg": 90},
    "end": {"enu_m": [-250, -200], "heading_deg": 270},
    "altitude_agl_m": 100.0,
    "footprint_m": F,
    "regions": [{"name": "field", "enu_m": SQUARE}],
}


def with_(**changes) -> dict:
    data = copy.deepcopy(BASE)
    data.update(changes)
    return data


BAD = {
    "self-intersecting exterior": (with_(regions=[{"name": "bow", "enu_m": [[0, 0], [400, 300], [400, 0], [0, 300]]}]),
                                   "self-intersecting"),
    "self-intersecting hole": (with_(regions=[{"name": "f", "enu_m": SQUARE,
                                               "holes": [[[100, 100], [200, 200], [200, 100], [100, 200]]]}]),
                               "hole 1: polygon is self-intersecting"),
    "hole outside its region": (with_(regions=[{"name": "f", "enu_m": SQUARE,
                                                "holes": [[[450, 100], [600, 100], [600, 200], [450, 200]]]}]),
                                "hole 1 is not inside the region"),
    "holes overlapping": (with_(regions=[{"name": "f", "enu_m": SQUARE,
                                          "holes": [[[100, 100], [200, 100], [200, 200], [100, 200]],
                                                    [[150, 150], [250, 150], [250, 250], [150, 250]]]}]),
                          "holes 1 and 2 overlap"),
    "no-fly zone over the whole region": (with_(no_fly=[{"name": "base", "enu_m": [[-10, -10], [510, -10],
                                                                                   [510, 410], [-10, 410]]}]),
                                          "lies entirely in no-fly zones"),
    "start inside a keep-out": (with_(no_fly=[{"name": "mast", "enu_m": [[-240, -140], [-230, -140], [-230, -130]]}]),
                                "start (-250, -150) m lies inside the keep-out of no-fly zone 'mast'"),
    "end inside a keep-out": (with_(no_fly=[{"name": "mast", "enu_m": [[-255, -205], [-245, -205], [-245, -195]],
                                             "margin_m": 5.0}]),
                              "end (-250, -200) m lies inside the keep-out"),
    "regions overlapping": (with_(regions=[{"name": "a", "enu_m": SQUARE},
                                           {"name": "b", "enu_m": [[400, 300], [700, 300], [700, 600], [400, 600]]}]),
                            "regions 'a' and 'b' overlap"),
    "negative margin": (with_(no_fly=[{"name": "z", "enu_m": [[600, 0], [700, 0], [700, 100]], "margin_m": -1}]),
                        "'margin_m' must be ≥ 0"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_scenario_is_refused_with_one_line_naming_the_problem(case):
    data, fragment = BAD[case]
    with pytest.raises(InputError) as err:
        scenario_from_dict(data)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_the_cli_exits_2_on_a_hole_outside_its_region(tmp_path, capsys):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(BAD["hole outside its region"][0]))
    assert main(["plan", str(path)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and "hole 1 is not inside the region" in err[0]


def test_a_geojson_multipolygon_region_is_one_region_per_polygon_with_its_holes():
    o = BASE["origin"]
    deg = 1.0 / 111_320.0  # about a metre of latitude; the polygons only need to be disjoint and valid
    lon = deg / math.cos(math.radians(o["lat_deg"]))

    def ring(x0, y0, x1, y1):
        return [[o["lon_deg"] + x * lon, o["lat_deg"] + y * deg] for x, y in ((x0, y0), (x1, y0), (x1, y1),
                                                                              (x0, y1), (x0, y0))]
    geom = {"type": "MultiPolygon", "coordinates": [[ring(0, 0, 300, 300), ring(100, 100, 150, 150)],
                                                    [ring(400, 0, 600, 300)]]}
    sc = scenario_from_dict(with_(regions=[{"name": "farm", "geometry": geom}]))
    assert [r.name for r in sc.regions] == ["farm 1", "farm 2"]
    assert len(sc.regions[0].holes) == 1 and not sc.regions[1].holes
    assert sc.regions[0].polygon.area == pytest.approx(300 * 300 - 50 * 50, rel=1e-2)


@st.composite
def fields_with_holes(draw):
    """A star-shaped field about (0, 0) (non-convex for most draws) with a hole around its centre."""
    n = draw(st.integers(5, 9))
    jitter = np.array(draw(st.lists(st.floats(0.0, 0.6), min_size=n, max_size=n)))
    angles = (np.arange(n) + jitter) * 2 * math.pi / n
    radii = np.array(draw(st.lists(st.floats(150.0, 450.0), min_size=n, max_size=n)))
    outer = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
    hole_r = draw(st.floats(20.0, 0.3 * radii.min()))
    hole = shapely.Point(draw(st.floats(-20, 20)), draw(st.floats(-20, 20))).buffer(hole_r, quad_segs=2)
    field = outer.difference(hole)
    return field if field.is_valid and isinstance(field, Polygon) and field.area > 1e4 else None


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(field=fields_with_holes().filter(lambda f: f is not None), heading=st.floats(0.0, math.pi, exclude_max=True))
def test_random_non_convex_fields_with_holes_are_imaged_completely(field, heading):
    segs = polygon_segments(0, field, None, heading, F, 1.1 * R)
    assert coverage([field], segs.p1, segs.p2, F, 0.0)[0] >= 1.0 - 1e-6
    for a, b in zip(segs.p1, segs.p2, strict=True):  # each segment is a strip's centreline over the field
        assert field.distance(LineString([a, b])) <= 0.5 * F + 1e-6


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(field=fields_with_holes().filter(lambda f: f is not None), heading=st.floats(0.0, math.pi, exclude_max=True),
       zone_xy=st.tuples(st.floats(-150, 150), st.floats(-150, 150)), zone_size=st.floats(20.0, 120.0))
def test_nothing_planned_beside_a_random_no_fly_zone_enters_its_keep_out(field, heading, zone_xy, zone_size):
    zone = shapely.box(zone_xy[0], zone_xy[1], zone_xy[0] + zone_size, zone_xy[1] + 0.6 * zone_size)
    keep = KeepOuts([zone.buffer(0.5 * F)], R)
    target = field.difference(zone)
    segs = polygon_segments(0, target, keep.tested, heading, F, 1.1 * R)
    inner = zone.buffer(0.5 * F - 0.05)
    for a, b in zip(segs.p1, segs.p2, strict=True):
        assert not LineString([a, b]).intersects(inner), "a segment enters the keep-out"
    # what is left unimaged lies where no strip may go: within a turn of the keep-out
    rest = target.difference(shapely.union_all([LineString([a, b]).buffer(0.5 * F, cap_style="flat")
                                                for a, b in zip(segs.p1, segs.p2, strict=True)]))
    assert rest.difference(zone.buffer(0.5 * F + 2.0 * R)).area < 1.0
    poses = [Pose(*p, h) for p, h in zip(segs.p2, segs.headings, strict=True)]
    entries = [Pose(*p, h) for p, h in zip(segs.p1, segs.headings, strict=True)]
    for a, b in list(zip(poses, entries[1:] + entries[:1], strict=True))[:6]:
        path = keep.connect(a, b)
        if path is not None:
            xy = path.sample(1.0)[:, :2]
            assert not shapely.contains_xy(inner, xy[:, 0], xy[:, 1]).any(), "a connection enters the keep-out"


@functools.cache
def planned(name: str):
    """An example planned at headings 0° and 90° only, unrefined (the properties must hold at any heading)."""
    scenario = load_scenario(name)
    return scenario, plan_scenario(scenario, step_deg=90.0, refine_step_deg=0.0, workers=1)


@pytest.mark.parametrize("name", ["field-l", "field-pond", "fields-powerline"])
def test_an_example_plans_with_its_field_imaged_and_its_keep_outs_left_alone(name):
    """Valid Dubins path, ≥ 99.5 % of field − holes − no-fly zones under the footprint, no 1 m sample of the
    path deeper than 5 cm into a keep-out (the zone grown by its margin, default half the footprint)."""
    _, plan = planned(name)
    d = plan.to_dict()
    check_plan(d, min_coverage=0.995)
    area = keep_outs(d)
    if area is not None:
        for s in plan.segments:
            assert not LineString([s.entry, s.exit]).intersects(area), f"segment {s.order} enters a keep-out"


def test_the_power_line_is_flown_round_its_ends():
    """fields-powerline: the line separates the fields, so the path crosses x = 475 m only beyond its ends,
    through detours (chained Dubins paths) where no single Dubins path is free."""
    scenario, plan = planned("fields-powerline")
    xy = plan.points(1.0)[:, :2]
    crossing = np.flatnonzero(np.diff(np.sign(xy[:, 0] - 475.0)) != 0)
    assert crossing.size >= 2
    beyond = 0.5 * scenario.footprint_m
    assert ((xy[crossing, 1] > 700.0 + beyond) | (xy[crossing, 1] < -100.0 - beyond)).all()
