"""Mission conversion: item layout, camera switching, chord error, .plan round trip, fence, export CLI."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point

from harness.cli import main
from harness.mission import (
    Fence,
    Home,
    MissionOptions,
    build_mission,
    default_fence,
    from_qgc_plan,
    lead_length_m,
    mission_for_scenario,
    read_qgc_plan,
    require_inside,
    to_geojson,
    to_qgc_plan,
    trigger_distance_m,
    write_qgc_plan,
)
from harness.mission.build import fence_items
from harness.mission.fence import require_legs_clear
from harness.mission.items import (
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL_RELATIVE_ALT,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
)
from harness.mission.source import load_plan_json, read_plan_json
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.scenario import NoFlyZone, load_scenario, scenario_from_dict
from tests.handmade_plans import two_strip_plan

ORIGIN = GeodeticOrigin(50.4314, 13.8013, 300.0)

TOL = 2.0


@pytest.fixture(scope="module")
def plan():
    return two_strip_plan()


@pytest.fixture(scope="module")
def mission(plan):
    return build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading),
                         default_fence(plan, np.array([[plan.end.x, plan.end.y]])))


def path_polyline(plan, mission):
    """The mission's waypoints from the start pose to the end pose (what PX4 flies), ENU."""
    enu = mission.positions_enu(plan.origin)
    roles = [r for r, it in zip(mission.roles, mission.items, strict=True) if it.has_position]
    return enu[roles.index("start"):roles.index("end") + 1, :2]


def two_way_error(flown: LineString, planned: LineString, step: float = 0.2) -> float:
    """Hausdorff distance of two polylines, both densified to `step` (vectorised, fast on 5 km paths)."""
    a = shapely.points(np.asarray(shapely.segmentize(flown, step).coords))
    b = shapely.points(np.asarray(shapely.segmentize(planned, step).coords))
    return float(max(shapely.distance(a, planned).max(), shapely.distance(b, flown).max()))


def test_mission_flies_takeoff_start_segments_end_then_loiters_at_home(plan, mission):
    items, roles = mission.items, mission.roles
    assert [it.seq for it in items] == list(range(len(items)))
    assert items[0].current == 1 and all(it.current == 0 for it in items[1:])
    assert items[0].command == NAV_TAKEOFF and items[-1].command == NAV_LOITER_UNLIM
    assert items[-1].param3 == plan.turn_radius_m
    n_approach = roles.count("approach")
    assert roles[1:1 + n_approach] == ("approach",) * n_approach and n_approach > 0
    assert roles[1 + n_approach:3 + n_approach] == ("start_lead_in", "start") and roles[-2:] == ("end", "loiter")
    assert mission.path_end_seq == items[-2].seq  # flown once "end" is reached: PX4 never completes the loiter
    per_segment = [r for r in roles if r in ("lead_in", "entry", "camera_on", "exit", "camera_off", "lead_out")]
    assert per_segment == ["lead_in", "entry", "camera_on", "exit", "camera_off", "lead_out"] * 2
    turns = roles.count("turn")
    assert len(items) == 5 + n_approach + turns + 6 * len(plan.segments)
    positioned = [it for it in items if it.has_position]
    assert all(it.frame == FRAME_GLOBAL_RELATIVE_ALT and it.z == plan.altitude_agl_m for it in positioned)


def test_camera_switches_on_at_every_entry_and_off_at_every_exit(plan, mission):
    cams = [(i, it) for i, it in enumerate(mission.items) if it.command == DO_SET_CAM_TRIGG_DIST]
    assert len(cams) == 2 * len(plan.segments)
    for k, ((i_on, on), (i_off, off)) in enumerate(zip(cams[0::2], cams[1::2], strict=True)):
        assert mission.roles[i_on - 1] == "entry" and mission.segment[i_on - 1] == k
        assert on.param1 == pytest.approx(trigger_distance_m(plan.footprint_m)) and on.param1 > 0
        assert mission.roles[i_off - 1] == "exit" and mission.segment[i_off - 1] == k
        assert off.param1 == 0.0


def test_entry_and_exit_waypoints_sit_on_the_segment_ends_with_collinear_lead_in_and_out(plan, mission):
    enu = {}
    for it, role, seg in zip(mission.items, mission.roles, mission.segment, strict=True):
        if it.has_position and seg >= 0:
            p = plan.origin.to_enu(it.lat_deg, it.lon_deg)[:2]
            enu[(role, seg)] = p
    lead = lead_length_m(plan.turn_radius_m, TOL)
    for k, s in enumerate(plan.segments):
        u = (s.exit - s.entry) / s.length
        assert np.allclose(enu[("entry", k)], s.entry, atol=0.02)
        assert np.allclose(enu[("exit", k)], s.exit, atol=0.02)
        assert np.allclose(enu[("lead_in", k)], s.entry - lead * u, atol=0.02)
        assert np.allclose(enu[("lead_out", k)], s.exit + lead * u, atol=0.02)


def test_every_waypoint_lies_within_the_chord_tolerance_of_the_planned_path(plan, mission):
    path = LineString(plan.points(0.1)[:, :2])
    for p in path_polyline(plan, mission):
        assert path.distance(Point(p)) <= TOL + 0.02


def test_flown_chords_stay_within_the_chord_tolerance_of_the_arcs(plan, mission):
    """Both ways: no point of the straight-line mission is farther than tol from the Dubins path, and no
    point of the Dubins path farther than tol from the mission's straight lines."""
    flown = LineString(path_polyline(plan, mission))
    planned = LineString(plan.points(0.1)[:, :2])
    error = two_way_error(flown, planned)
    assert error <= TOL + 0.05
    assert error > 0.5 * TOL  # the arcs are really approximated, not sampled far more densely than needed


def test_acceptance_radius_is_ten_metres_clipped_to_half_the_shorter_leg(plan, mission):
    wps = [it for it in mission.items if it.command == NAV_WAYPOINT]
    enu = plan.origin.to_enu([it.lat_deg for it in wps], [it.lon_deg for it in wps])[:, :2]
    legs = np.hypot(*np.diff(enu, axis=0).T)
    assert all(0 < it.param2 <= 10.0 for it in wps)
    assert all(it.param2 <= 0.5 * leg + 0.01 for it, leg in zip(wps[1:], legs, strict=True))
    assert legs.min() >= 5.0 - 0.01


def test_the_approach_flies_a_dubins_path_from_the_climb_out_into_the_start_heading(plan, mission):
    from planner.dubins import shortest_path
    from planner.geometry import Pose

    enu = mission.positions_enu(plan.origin)[:, :2]
    roles = [r for r, it in zip(mission.roles, mission.items, strict=True) if it.has_position]
    home = Home(plan.end.x, plan.end.y, plan.end.heading)
    takeoff = np.array([home.x + 300 * math.cos(home.heading), home.y + 300 * math.sin(home.heading)])
    assert enu[0] == pytest.approx(takeoff, abs=0.05)
    # exact takeoff point, not the 1e-7° one: this U-turn's LSL and RSR tie, a centimetre picks the side
    approach = shortest_path(Pose(*takeoff, home.heading), plan.start, plan.turn_radius_m)
    line = LineString(approach.sample(0.1)[:, :2])
    i_start = roles.index("start")
    for p in enu[1:i_start + 1]:
        assert line.distance(Point(p)) <= TOL + 0.02
    last_leg = enu[i_start] - enu[i_start - 1]
    assert math.atan2(last_leg[1], last_leg[0]) == pytest.approx(plan.start.heading, abs=1e-3)


def test_rtl_finish_ends_with_return_to_launch(plan):
    m = build_mission(plan, Home(0.0, 0.0, 0.0), options=MissionOptions(finish="rtl"))
    assert m.items[-1].command == NAV_RETURN_TO_LAUNCH and m.roles[-1] == "rtl"


def test_qgc_plan_round_trip_gives_the_same_items(plan, mission, tmp_path):
    path = tmp_path / "m.plan"
    write_qgc_plan(mission, path)
    d = json.loads(path.read_text())
    assert d["fileType"] == "Plan" and d["version"] == 1
    assert d["mission"]["firmwareType"] == 12 and d["mission"]["vehicleType"] == 1
    assert d["mission"]["cruiseSpeed"] == plan.cruise_speed_m_s
    assert d["geoFence"]["polygons"][0]["inclusion"] is True
    assert [j["doJumpId"] for j in d["mission"]["items"]] == list(range(1, len(mission.items) + 1))
    back = read_qgc_plan(path)
    assert back.items == mission.items
    assert back.fence_items == mission.fence_items
    assert back.home_deg == pytest.approx(mission.home_deg)
    assert back == mission


def test_qgc_plan_with_complex_items_other_than_surveys_is_refused(mission):
    d = to_qgc_plan(mission)
    d["mission"]["items"][3] = {"type": "ComplexItem", "complexItemType": "CorridorScan"}
    with pytest.raises(InputError, match="only SimpleItem and survey"):
        from_qgc_plan(d)


def test_qgc_survey_without_its_generated_items_is_refused(mission):
    d = to_qgc_plan(mission)
    d["mission"]["items"][3] = {"type": "ComplexItem", "complexItemType": "survey", "polygon": [[0, 0]] * 3,
                                "TransectStyleComplexItem": {"VisualTransectPoints": [[0, 0], [0, 1]]}}
    with pytest.raises(InputError, match="no generated 'Items'"):
        from_qgc_plan(d)


def test_geojson_has_regions_path_waypoints_and_fence_in_lon_lat(plan, mission):
    fence = default_fence(plan)
    g = to_geojson(plan, mission, fence)
    kinds = [f["properties"]["kind"] for f in g["features"]]
    assert kinds.count("region") == 1 and kinds.count("planned_path") == 1 and kinds.count("fence") == 1
    assert kinds.count("mission_path") == 1
    assert kinds.count("waypoint") == sum(it.has_position for it in mission.items)
    lon, lat = g["features"][1]["geometry"]["coordinates"][0]
    assert abs(lat - plan.origin.lat_deg) < 0.05 and abs(lon - plan.origin.lon_deg) < 0.05


def test_default_fence_contains_the_plan_with_two_turn_radii_and_fifty_metres_to_spare(plan):
    fence = default_fence(plan)
    path = LineString(plan.points(1.0)[:, :2])
    margin = fence.polygon.exterior.distance(path)
    assert margin >= 0.97 * (2 * plan.turn_radius_m + 50.0)
    assert fence.max_altitude_m == plan.altitude_agl_m + 50.0
    assert fence.first_outside(plan.points(1.0)[:, :2]) is None


def test_fence_that_cuts_the_plan_is_refused_naming_the_offending_point(plan):
    fence = Fence(np.array([[-100.0, -100.0], [400.0, -100.0], [400.0, 300.0], [-100.0, 300.0]]), 150.0, "test")
    path = plan.points(1.0)
    with pytest.raises(InputError, match=r"does not contain the planned path: point 0 at E -250\.0 m N -150\.0 m"):
        require_inside(fence, path[:, :2], plan.origin, "planned path")


def test_a_ceiling_below_the_altitude_is_refused(plan):
    fence = default_fence(plan)
    low = Fence(fence.polygon_enu, 80.0, "low")
    pts = np.column_stack([plan.points(5.0)[:, :2], np.full(len(plan.points(5.0)), 100.0)])
    with pytest.raises(InputError, match="above the ceiling, 100 m > 80 m"):
        require_inside(low, pts, plan.origin, "planned path")


SCENARIO = {
    "name": "tiny", "origin": {"lat_deg": 50.432, "lon_deg": 13.807, "alt_amsl_m": 300.0},
    "start": {"enu_m": [-250, -150], "heading_deg": 0.0}, "end": {"enu_m": [-250, -200], "heading_deg": 180.0},
    "altitude_agl_m": 100.0, "footprint_m": 75.0,
    "regions": [{"name": "field", "enu_m": [[0, 0], [300, 0], [300, 150], [0, 150]]}],
}


def test_scenario_fence_and_home_are_used_and_a_fence_too_small_is_refused(tmp_path):
    from planner.plan import plan_scenario

    d = dict(SCENARIO, home={"enu_m": [-300, -250], "heading_deg": 90.0},
             fence={"enu_m": [[-900, -900], [900, -900], [900, 900], [-900, 900]], "max_altitude_m": 160})
    scenario = scenario_from_dict(d)
    plan = plan_scenario(scenario, workers=1)
    mission, fence = mission_for_scenario(scenario, plan)
    assert fence.source == "scenario" and fence.max_altitude_m == 160
    takeoff = plan.origin.to_enu(mission.items[0].lat_deg, mission.items[0].lon_deg)
    assert takeoff[:2] == pytest.approx([-300 + 3 * plan.altitude_agl_m, -250], abs=0.05)  # 1:3 climb, east
    assert len(mission.fence_items) == 4
    small = scenario_from_dict(dict(d, fence={"enu_m": [[-100, -100], [400, -100], [400, 300], [-100, 300]],
                                             "max_altitude_m": 160}))
    with pytest.raises(InputError, match="does not contain the planned path"):
        mission_for_scenario(small, plan)


def test_export_writes_a_qgc_plan_and_geojson(tmp_path, capsys):
    scenario = tmp_path / "tiny.json"
    scenario.write_text(json.dumps(SCENARIO))
    out = tmp_path / "tiny.plan"
    assert main(["export", str(scenario), "--format", "qgc", "--out", str(out), "--workers", "1"]) == 0
    mission = read_qgc_plan(out)
    assert mission.items[0].command == NAV_TAKEOFF and len(mission.fence_items) > 3
    gj = tmp_path / "tiny.geojson"
    assert main(["export", str(scenario), "--format", "geojson", "--out", str(gj), "--workers", "1"]) == 0
    assert json.loads(gj.read_text())["type"] == "FeatureCollection"


def test_export_of_an_unknown_scenario_exits_2(capsys):
    assert main(["export", "no-such-scenario", "--format", "qgc"]) == 2
    assert "unknown scenario" in capsys.readouterr().err


def test_lead_length_is_the_tangent_that_stays_within_tolerance():
    lead = lead_length_m(85.0, 2.0)
    assert lead == pytest.approx(18.55, abs=0.01)
    assert math.hypot(85.0, lead) - 85.0 == pytest.approx(2.0)


def _free_udp_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


IMPORTER = """
import asyncio, json, sys, threading
from dataclasses import asdict
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from pymavlink import mavutil
from harness.mission import MissionItem

async def main(path, port):
    drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    await drone.add_any_connection(f"udpin://127.0.0.1:{port}")
    stop = threading.Event()

    def heartbeats():
        link = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1)
        while not stop.wait(0.2):
            link.mav.heartbeat_send(1, 12, 0, 0, 0)  # fixed wing, PX4
        link.close()

    thread = threading.Thread(target=heartbeats, daemon=True)
    thread.start()
    try:
        system = await asyncio.wait_for(drone.first_autopilot(10.0), 15.0)
        plugin = MissionRawAsync(system)
        data = await plugin.import_qgroundcontrol_mission(path)
        print(json.dumps({k: [asdict(MissionItem.from_mavsdk(it)) for it in getattr(data, k)]
                          for k in ("mission_items", "geofence_items", "rally_items")}), flush=True)
        plugin.destroy()
    finally:
        stop.set()
        thread.join(2.0)
        drone.destroy()

asyncio.run(main(sys.argv[1], int(sys.argv[2])))
"""


def _mavsdk_import(path) -> dict[str, tuple]:
    """MAVSDK's `.plan` importer run on `path` in a subprocess (IMPORTER): its mission, geofence and rally items
    as our MissionItems."""
    import subprocess
    import sys
    import warnings

    from harness.mission import MissionItem

    proc = subprocess.run([sys.executable, "-c", IMPORTER, str(path), str(_free_udp_port())], capture_output=True,
                          text=True, timeout=60)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    assert lines, f"MAVSDK import produced nothing (exit {proc.returncode}): {proc.stderr[-500:]}"
    if proc.returncode != 0:
        warnings.warn(f"MAVSDK importer process exited {proc.returncode} after importing", stacklevel=2)
    return {k: tuple(MissionItem(**d) for d in v) for k, v in json.loads(lines[-1]).items()}


def test_mavsdk_imports_the_exported_plan_as_the_same_items(plan, mission, tmp_path):
    """MAVSDK's own `.plan` importer (it needs a System: a pymavlink heartbeat plays the vehicle, nothing is
    uploaded) gives exactly our items. In a subprocess: MAVSDK 4.1's C++ core was seen to crash the
    interpreter once (SIGSEGV) in a dozen runs, and it must not take the test session with it."""
    path = tmp_path / "m.plan"
    write_qgc_plan(mission, path)
    data = _mavsdk_import(path)
    assert data["mission_items"] == mission.items
    assert data["geofence_items"] == mission.fence_items
    assert data["rally_items"] == ()


def test_mavsdk_items_convert_both_ways_unchanged(mission):
    from harness.mission import MissionItem

    assert tuple(MissionItem.from_mavsdk(it) for it in mission.mavsdk_items()) == mission.items
    assert tuple(MissionItem.from_mavsdk(it) for it in mission.mavsdk_fence_items()) == mission.fence_items
    assert type(mission.mavsdk_items()[0]).__module__.startswith("mavsdk.")


def test_the_fence_feeds_the_simulators_geofence_monitor(plan):
    from harness.sim.geofence import GeofenceMonitor

    fence = default_fence(plan)
    o = plan.origin
    monitor = GeofenceMonitor.from_latlon(fence.vertices_deg(o), fence.max_altitude_m, o)
    path = plan.points(5.0)
    assert not any(monitor.check_enu(0.0, x, y, plan.altitude_agl_m) for x, y, _ in path)
    far = fence.polygon_enu[:, 0].max() + 10.0
    assert [b.limit for b in monitor.check_enu(1.0, far, 0.0, plan.altitude_agl_m)] == ["polygon"]


@pytest.mark.parametrize("name", ["scenario1", "scenario2"])
def test_thesis_scenario_missions_keep_the_chord_tolerance_and_usable_acceptance_radii(name):
    from planner.plan import plan_scenario
    from planner.scenario import load_scenario

    scenario = load_scenario(name)
    plan = plan_scenario(scenario, workers=1)
    mission, fence = mission_for_scenario(scenario, plan)
    error = two_way_error(LineString(path_polyline(plan, mission)), LineString(plan.points(0.5)[:, :2]))
    assert error <= TOL + 0.01  # + lat/lon quantisation of 1e-7°
    assert min(it.param2 for it in mission.items if it.command == NAV_WAYPOINT) >= 4.5
    assert len(mission.items) < 150
    assert fence.first_outside(plan.points(1.0)[:, :2]) is None


def fence_with_a_zone(plan):
    """The default fence of the two-strip plan with a 60 m square no-fly zone north of the field, 110 m clear
    of the path (as the planner would leave one)."""
    from harness.mission.fence import with_no_fly

    class Zone:
        name, margin_m = "farmstead", 37.5
        vertices = np.array([[120.0, 270.0], [120.0, 330.0], [180.0, 330.0], [180.0, 270.0]])  # clockwise

    path = LineString(plan.points(1.0)[:, :2])
    assert shapely.Polygon(Zone.vertices).distance(path) > 2 * Zone.margin_m
    return with_no_fly(default_fence(plan, np.array([[plan.end.x, plan.end.y]])), [Zone])


def test_a_no_fly_zone_goes_up_as_exclusion_vertices_after_the_inclusion_polygon(plan):
    fence = fence_with_a_zone(plan)
    (zone,) = fence.exclusions
    assert shapely.Polygon(zone.vertices).exterior.is_ccw
    m = build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading), fence)
    n = len(fence.polygon_enu)
    assert [(it.command, it.param1) for it in m.fence_items] == [(5001, n)] * n + [(5002, 4)] * 4
    back = plan.origin.to_enu(np.array([it.lat_deg for it in m.fence_items[n:]]),
                              np.array([it.lon_deg for it in m.fence_items[n:]]))[:, :2]
    assert np.allclose(back, zone.vertices, atol=0.02)


def test_qgc_plan_round_trip_keeps_the_no_fly_zone_as_an_exclusion_polygon(plan, tmp_path):
    m = build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading), fence_with_a_zone(plan))
    path = tmp_path / "zone.plan"
    write_qgc_plan(m, path)
    polygons = json.loads(path.read_text())["geoFence"]["polygons"]
    assert [(p["inclusion"], len(p["polygon"])) for p in polygons] == [(True, len(m.fence_items) - 4), (False, 4)]
    assert read_qgc_plan(path).fence_items == m.fence_items


def test_mavsdk_imports_the_exclusion_polygon_of_an_exported_plan_as_the_same_items(plan, tmp_path):
    m = build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading), fence_with_a_zone(plan))
    path = tmp_path / "zone.plan"
    write_qgc_plan(m, path)
    assert _mavsdk_import(path)["geofence_items"] == m.fence_items


def test_a_waypoint_inside_a_no_fly_zone_is_refused_naming_the_zone(plan):
    fence = fence_with_a_zone(plan)
    require_inside(fence, plan.points(1.0)[:, :2], plan.origin, "planned path")
    with pytest.raises(InputError, match=r"mission waypoints: point 1 at E 150\.0 m N 300\.0 m .* is inside the "
                                         r"no-fly zone 'farmstead'"):
        require_inside(fence, np.array([[-250.0, -150.0, 100.0], [150.0, 300.0, 100.0]]), plan.origin,
                       "mission waypoints")


def test_the_no_fly_zone_reaches_the_geojson_and_the_simulators_truth_monitor(plan):
    from harness.sim.geofence import GeofenceMonitor

    fence = fence_with_a_zone(plan)
    zones = [f for f in to_geojson(plan, None, fence)["features"] if f["properties"]["kind"] == "no_fly"]
    assert [(f["properties"]["name"], f["properties"]["margin_m"], f["properties"]["inclusion"]) for f in zones] == [
        ("farmstead", 37.5, False)]
    o = plan.origin
    monitor = GeofenceMonitor.from_latlon(fence.vertices_deg(o), fence.max_altitude_m, o, fence.exclusions_deg(o))
    assert not monitor.check_enu(0.0, 110.0, 300.0, 100.0)  # 10 m west of the zone
    assert [b.limit for b in monitor.check_enu(1.0, 125.0, 300.0, 100.0)] == ["no-fly zone farmstead"]
    assert not monitor.check_enu(2.0, 150.0, 300.0, 100.0)  # still inside: one breach per entry
    assert not monitor.check_enu(3.0, 190.0, 300.0, 100.0) and not monitor.outside


def test_a_fence_beyond_px4s_63_items_is_refused_before_any_upload():
    """PX4 holds 63 fence items (MAX_COUNT, DM_KEY_FENCE_POINTS_MAX − 1) and answers more with NO_SPACE."""
    square = np.array([[-2000.0, -2000.0], [2000.0, -2000.0], [2000.0, 2000.0], [-2000.0, 2000.0]])
    angles = np.linspace(0.0, 2.0 * np.pi, 30, endpoint=False)
    round_zone = np.column_stack([300.0 + 50.0 * np.cos(angles), 50.0 * np.sin(angles)])
    fits = Fence(square, 120.0, "test", exclusions=(NoFlyZone("pond", round_zone, 0.0),))
    assert len(fence_items(fits, ORIGIN)) == 34
    zones = (NoFlyZone("pond", round_zone, 0.0), NoFlyZone("wood", round_zone + 400.0, 0.0))
    with pytest.raises(InputError, match=r"the fence has 64 vertices .* PX4 holds 63"):
        fence_items(replace(fits, exclusions=zones), ORIGIN)


def test_a_mission_leg_across_a_no_fly_zone_is_refused_naming_the_leg_and_the_zone():
    """The autopilot flies straight legs between waypoints: a leg that cuts a zone is refused even when both
    its waypoints are outside it."""
    square = np.array([[-2000.0, -2000.0], [2000.0, -2000.0], [2000.0, 2000.0], [-2000.0, 2000.0]])
    farm = np.array([[100.0, -50.0], [200.0, -50.0], [200.0, 50.0], [100.0, 50.0]])
    fence = Fence(square, 120.0, "test", exclusions=(NoFlyZone("farm", farm, 37.5),))
    around = np.array([[0.0, 0.0, 60.0], [0.0, 100.0, 60.0], [300.0, 100.0, 60.0], [300.0, 0.0, 60.0]])
    require_legs_clear(fence, around)
    across = np.array([[0.0, 100.0, 60.0], [0.0, 0.0, 60.0], [300.0, 0.0, 60.0]])
    with pytest.raises(InputError, match=r"leg from waypoint 1 to 2 crosses the no-fly zone 'farm'"):
        require_legs_clear(fence, across)


def test_a_plan_json_whose_scenario_has_moved_since_planning_is_refused_as_stale(plan, tmp_path):
    path = tmp_path / "scenario1.plan.json"
    replace(plan, scenario="scenario1", origin=load_scenario("scenario1").origin).save(path)
    assert read_plan_json(path)[1].name == "scenario1" and load_plan_json(path).mission.items
    doc = json.loads(path.read_text())
    doc["origin"]["lat_deg"] += 0.001  # the scenario now sits 111 m north of where it was planned
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"origin 111 m from where missions/scenario1.json has it now; re-plan"):
        read_plan_json(path)
