"""`harness preflight` cards: go on the thesis scenarios, and no-go — with the right item named first — for each
thing that must stop a real Maja flight. Static no-go cards do not fly (the static checks already fail);
the go cards fly real SITL flights (JSBSim Maja, embedded autopilot, MAVSDK)."""

import base64
import json
import re
from pathlib import Path

import pytest

from harness.autopilot.params import param_values
from harness.campaign import FlightSpec, Row
from harness.cli import main
from harness.flight.sitl import MAJA_PARAMS
from harness.mission import read_qgc_plan
from harness.mission.source import load_qgc_mission, mission_kind
from harness.preflight import load_limits
from harness.preflight.checks import needed_bank_deg
from harness.preflight.flights import PreflightFlight, failsafe_checks

REPO = Path(__file__).resolve().parents[2]
SURVEY_PLAN = REPO / "tests" / "data" / "preflight" / "qgc_survey.plan"
FAST_PLANNING = ["--heading-step", "15"]


def preflight(capsys, *args) -> tuple[int, list[str], dict]:
    """Run the CLI; exit code, stdout lines and preflight.json (if written)."""
    code = main(["preflight", *map(str, args)])
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.strip()]
    out = Path(args[args.index("--out") + 1])
    report = json.loads((out / "preflight.json").read_text()) if (out / "preflight.json").exists() else {}
    return code, lines, report


def verdict(lines: list[str]) -> str:
    return next(ln for ln in lines if ln.startswith(("GO", "NO-GO")))


@pytest.fixture(scope="module")
def plan1(tmp_path_factory) -> Path:
    """Scenario 1 planned once (plan.json), for the static cards that vary wind, battery and parameters."""
    path = tmp_path_factory.mktemp("plan") / "scenario1.plan.json"
    assert main(["plan", "scenario1", *FAST_PLANNING, "--out", str(path)]) == 0
    return path


def assert_static_no_go(code: int, lines: list[str], report: dict, item: str, out: Path) -> None:
    assert code == 1
    assert verdict(lines).startswith(f"NO-GO: {item}"), verdict(lines)
    assert report["verdict"] == "no-go" and f"{item.split(': ', 1)[1]}" == report["failing"][0]
    assert report["flights"] == [] and "not flown" in report["flights_note"]
    assert not (out / "flights").exists()


def test_card_scenario1_in_calm_air_is_go_with_a_self_contained_report_and_failsafes_that_return_home(
        tmp_path, capsys):
    out = tmp_path / "s1"
    code, lines, report = preflight(capsys, "scenario1", "--out", out)
    assert code == 0, lines
    assert verdict(lines) == "GO"
    checks = {c["name"]: c for c in report["checks"]}
    assert checks["turn radius"]["verdict"] == "go" and checks["turn radius"]["value"] == "85 m"
    assert checks["FW_R_LIM"]["verdict"] == "caution" and "35" in checks["FW_R_LIM"]["threshold"]
    assert checks["PX4 accepts the upload"]["verdict"] == "go"
    flown = [f for f in report["flights"] if f["fault"] == "none"]
    assert len(flown) == 1 and flown[0]["completed"]
    score = flown[0]["score"]
    assert score["fence_breaches"] == 0 and score["xte_segments_p95_m"] <= 5.0
    assert score["coverage_ratio.regions.field"] >= 0.99
    energy = float(re.match(r"[\d.]+", checks["energy in still air"]["value"]).group())
    assert energy == pytest.approx(score["energy_wh"], rel=0.15), "static estimate vs the flown energy"
    html = (out / "preflight.html").read_text()
    assert html.count("data:image/png;base64,") == 2 and "<img" in html and "src='preflight" not in html
    png = base64.b64decode(html.split("data:image/png;base64,")[1].split("'")[0])
    assert png.startswith(b"\x89PNG")
    assert "| GO | flights: all flights complete" in (out / "preflight.md").read_text()
    assert read_qgc_plan(out / "preflight.plan").items, "the .plan to load into QGroundControl"
    # datalink loss and critical battery at the farthest point: Hold, then Return, home inside the fence; a GPS loss
    # there: dead reckoning, the mission flown out, or once the position accuracy passes COM_POS_LOW_EPH a Return
    # home, inside the fence either way
    faults = {f["fault"]: f for f in report["flights"] if f["fault"] != "none"}
    assert set(faults) == {"datalink-loss@farthest", "battery-critical@farthest", "gps-off@farthest"}
    gps = faults.pop("gps-off@farthest")
    assert gps["completed"] or gps["score"]["failsafe.0.reached_home"], gps["reason"]
    assert gps["score"]["failsafe.0.reaction_mode"] in (None, "RETURN_TO_LAUNCH")
    assert gps["score"]["failsafe.0.fence_breaches_after_fault"] == 0
    for fault, f in faults.items():
        assert f["status"] == "failsafe", f["reason"]
        fs = {k.removeprefix("failsafe.0."): v for k, v in f["score"].items() if k.startswith("failsafe.0.")}
        assert fs["reaction_mode"] == "RETURN_TO_LAUNCH" and fs["first_reaction_mode"] == "HOLD", fault
        assert fs["reached_home"] and fs["fence_breaches_after_fault"] == 0 and fs["log_complete"]
    checks = {c["name"]: c for c in report["checks"] if c["group"] == "failsafes"}
    assert set(checks) == {f"{fault} (wind from 270°)" for fault in [*faults, "gps-off@farthest"]}
    assert all(c["verdict"] == "go" for c in checks.values()), checks
    print("GPS loss at the farthest point:", checks["gps-off@farthest (wind from 270°)"]["value"])
    datalink = checks["datalink-loss@farthest (wind from 270°)"]["value"]
    assert float(re.search(r"(\d+) % battery left", datalink)[1]) >= 30, "the reserve is left after the return"


@pytest.mark.timeout(1800)  # planning scenario 3 and two flights: ~1 min alone, over 10 min on a loaded 2-core box
def test_card_scenario3_in_5_m_s_wind_is_go_from_every_direction_flown(tmp_path, capsys):
    out = tmp_path / "s3"
    code, lines, report = preflight(capsys, "scenario3", "--wind", "5", "--directions", "2", "--no-failsafes",
                                    "--out", out)
    assert code == 0, lines
    assert [(f["wind_from_deg"], f["fault"]) for f in report["flights"]] == [(270.0, "none"), (90.0, "none")]
    assert not [c for c in report["checks"] if c["group"] == "failsafes"]
    for f in report["flights"]:
        s = f["score"]
        assert f["completed"] and s["fence_breaches"] == 0 and s["xte_segments_p95_m"] <= 5.0
        regions = [v for k, v in s.items() if k.startswith("coverage_ratio.regions.")]
        assert len(regions) == 3 and min(regions) >= 0.99


def test_card_mission_longer_than_the_battery_allows_is_no_go(plan1, tmp_path, capsys):
    out = tmp_path / "battery"
    code, lines, report = preflight(capsys, plan1, "--battery-wh", "15", "--out", out)
    assert_static_no_go(code, lines, report, "energy: energy in still air", out)


def test_card_fence_that_cuts_the_path_is_a_no_go_item_not_a_refusal(tmp_path, capsys):
    scenario = json.loads((REPO / "missions" / "scenario1.json").read_text())
    scenario["fence"] = {"enu_m": [[-200, -100], [450, -100], [450, 800], [-200, 800]], "max_altitude_m": 120}
    path = tmp_path / "scenario1_fenced.json"
    path.write_text(json.dumps(scenario))
    out = tmp_path / "fence"
    code, lines, report = preflight(capsys, path, *FAST_PLANNING, "--out", out)
    assert_static_no_go(code, lines, report, "mission: path inside the fence", out)
    assert "leaves the fence by up to" in report["checks"][0]["value"]


def test_card_waypoint_over_a_no_fly_area_is_no_go(tmp_path, capsys):
    scenario = json.loads((REPO / "missions" / "scenario1.json").read_text())
    scenario["no_fly"] = [{"name": "farmhouse", "enu_m": [[150, 250], [250, 250], [250, 350], [150, 350]]}]
    path = tmp_path / "scenario1_no_fly.json"
    path.write_text(json.dumps(scenario))
    out = tmp_path / "nofly"
    code, lines, report = preflight(capsys, path, *FAST_PLANNING, "--out", out)
    assert_static_no_go(code, lines, report, "mission: no waypoint over a no-fly area", out)
    assert report["checks"][0]["value"].startswith("farmhouse: ")


def test_card_wind_the_maja_cannot_hold_the_track_in_is_no_go(plan1, tmp_path, capsys):
    out = tmp_path / "wind"
    code, lines, report = preflight(capsys, plan1, "--wind", "9", "--out", out)
    assert_static_no_go(code, lines, report, "aircraft: bank in the downwind turns", out)
    assert report["checks"][0]["value"].startswith(f"{needed_bank_deg(24.0, 85.0):.1f}°")


def test_card_turn_radius_under_the_maja_minimum_is_no_go(tmp_path, capsys):
    out = tmp_path / "radius"
    code, lines, report = preflight(capsys, "scenario1", "--turn-radius", "40", *FAST_PLANNING, "--out", out)
    assert_static_no_go(code, lines, report, "aircraft: turn radius", out)


def test_card_plan_px4_would_reject_at_upload_is_no_go(tmp_path, capsys):
    plan = json.loads(SURVEY_PLAN.read_text())
    survey = plan["mission"]["items"][1]["TransectStyleComplexItem"]["Items"]
    survey[3]["frame"] = 1  # MAV_FRAME_LOCAL_NED: PX4 takes mission positions only in global frames
    path = tmp_path / "bad_frame.plan"
    path.write_text(json.dumps(plan))
    out = tmp_path / "upload"
    code, lines, report = preflight(capsys, path, "--out", out)
    assert_static_no_go(code, lines, report, "mission: PX4 accepts the upload", out)
    assert "MAV_MISSION_UNSUPPORTED_FRAME at mission item 4" in report["checks"][0]["value"]


def test_card_mission_longer_than_a_flight_controller_holds_is_no_go(tmp_path, capsys):
    """PX4 SITL takes 65534 mission items, PX4 on a flight controller 500: preflight judges the flight controller."""
    plan = json.loads(SURVEY_PLAN.read_text())
    survey = plan["mission"]["items"][1]["TransectStyleComplexItem"]["Items"]
    survey[3:3] = [dict(survey[3]) for _ in range(500 - len(survey) + 2)]
    path = tmp_path / "long.plan"
    path.write_text(json.dumps(plan))
    out = tmp_path / "long"
    code, lines, report = preflight(capsys, path, "--out", out)
    assert_static_no_go(code, lines, report, "mission: fits a flight controller", out)


@pytest.mark.parametrize(("name", "value", "item"), [("GF_ACTION", "0", "GF_ACTION"),
                                                      ("RTL_RETURN_ALT", "200.0", "RTL_RETURN_ALT")])
def test_card_parameter_file_with_unsafe_geofence_or_rtl_action_is_no_go(plan1, tmp_path, capsys, name, value,
                                                                       item):
    params = tmp_path / "unsafe.params"
    params.write_text(re.sub(rf"(\t{name}\t)[^\t]+", rf"\g<1>{value}", MAJA_PARAMS.read_text()))
    assert params.read_text() != MAJA_PARAMS.read_text()
    out = tmp_path / "params"
    code, lines, report = preflight(capsys, plan1, "--params", params, "--out", out)
    assert_static_no_go(code, lines, report, f"parameters: {item}", out)


def test_qgc_survey_plan_reads_as_regions_transects_and_the_u_turn_radius_it_asks():
    m = load_qgc_mission(SURVEY_PLAN, param_values(MAJA_PARAMS))
    assert m.kind == ".plan" and [name for name, _ in m.plan.regions] == ["survey 1"]
    assert len(m.plan.segments) == 3
    assert [round(s.length) for s in m.plan.segments] == [250, 250, 250]
    assert m.plan.turn_radius_m == pytest.approx(75.0)  # transects 150 m apart: U-turns of radius 75 m
    assert m.plan.footprint_m == pytest.approx(166.7) and m.plan.altitude_agl_m == 100.0
    assert len(m.mission.items) == 1 + 18 + 1  # takeoff, the survey's generated items, RTL
    assert m.mission.path_start_seq == 1 and m.mission.path_end_seq == 18
    assert m.fence.source.startswith("the plan's geofence") and m.fence.max_altitude_m == 120.0


def test_card_qgc_survey_plan_is_preflighted_end_to_end(tmp_path, capsys):
    out = tmp_path / "survey"
    code, lines, report = preflight(capsys, SURVEY_PLAN, "--out", out)
    assert code == 0, lines
    assert (out / "preflight.plan").read_bytes() == SURVEY_PLAN.read_bytes(), "the file given is the file uploaded"
    checks = {c["name"]: c for c in report["checks"]}
    assert checks["turn radius"]["value"] == "75 m" and checks["turn radius"]["verdict"] == "go"
    (flight,) = [f for f in report["flights"] if f["fault"] == "none"]
    assert flight["completed"] and flight["score"]["coverage_ratio.regions.survey 1"] >= 0.99
    # its farthest item is near its end: the mission ends before a return could come, which is said, not passed;
    # the GPS loss is flown out on dead reckoning, which is what it asks
    failsafes = {c["name"].split(" ")[0]: c for c in report["checks"] if c["group"] == "failsafes"}
    assert len(failsafes) == 3
    assert all(failsafes[f]["verdict"] == "n/a" and "ended" in failsafes[f]["value"]
               for f in ("datalink-loss@farthest", "battery-critical@farthest"))
    assert failsafes["gps-off@farthest"]["verdict"] == "go"


def test_thresholds_file_with_a_missing_key_is_bad_input(plan1, tmp_path, capsys):
    bad = tmp_path / "limits.toml"
    bad.write_text(load_limits().path.read_text().replace("coverage_min = 0.99", ""))
    code = main(["preflight", str(plan1), "--thresholds", str(bad), "--out", str(tmp_path / "x")])
    assert code == 2
    assert "[flights] missing coverage_min" in capsys.readouterr().err


def test_mission_argument_is_told_apart_by_suffix_and_plan_schema(plan1):
    assert mission_kind("scenario3") == "scenario"
    assert mission_kind(REPO / "missions" / "scenario1.json") == "scenario"
    assert mission_kind(plan1) == "plan.json"
    assert mission_kind(SURVEY_PLAN) == ".plan"


def test_a_qgc_plans_exclusion_polygon_is_its_fences_no_fly_zone(tmp_path):
    d = json.loads(SURVEY_PLAN.read_text())
    pond = [[50.4400, 13.8100], [50.4400, 13.8110], [50.4406, 13.8110], [50.4406, 13.8100]]
    d["geoFence"]["polygons"].append({"inclusion": False, "polygon": pond, "version": 1})
    path = tmp_path / "survey_with_pond.plan"
    path.write_text(json.dumps(d))
    m = load_qgc_mission(path, param_values(MAJA_PARAMS))
    (zone,) = m.fence.exclusions
    assert (zone.name, zone.margin_m) == ("exclusion polygon 1", 0.0)  # a .plan states no margin
    assert zone.polygon.area == pytest.approx(71.1 * 66.7, rel=0.01)  # 0.001° of longitude by 0.0006° of latitude
    assert [it.command for it in m.mission.fence_items].count(5002) == 4


def test_a_failsafe_flight_that_breaches_the_fence_or_does_not_get_home_is_no_go(tmp_path):
    def flight(fault: str, outcome: str | None, completed: bool = False, **reaction) -> PreflightFlight:
        metrics = {f"failsafe.0.{k}": v for k, v in {"reaction_mode": "RETURN_TO_LAUNCH", "time_to_reaction_s": 15.0,
                                                     "reached_home": True, "fence_breaches_after_fault": 0,
                                                     "battery_left_pct": 80.0, **reaction}.items()}
        row = Row(FlightSpec("scenario1", 5, 270, fault=fault), completed, "ended", metrics, 1.0, "x.mcap", outcome)
        return PreflightFlight(row, tmp_path / "x.mcap")

    def gps_loss(completed: bool, **reaction) -> PreflightFlight:
        """No reaction (PX4 flies on, dead reckoning); completed: the mission flown out."""
        return flight("gps-off@farthest", None, completed, reaction_mode=None, time_to_reaction_s=None,
                      reached_home=False, **reaction)

    checks = failsafe_checks([flight("datalink-loss@farthest", "home"),
                              flight("datalink-loss@item=3", "home", fence_breaches_after_fault=2),
                              flight("datalink-loss@item=4", None, reached_home=False),
                              flight("datalink-loss@item=5", "home", battery_left_pct=12.0),
                              flight("battery-critical@farthest", "home", battery_left_pct=9.0),
                              gps_loss(True), gps_loss(True, fence_breaches_after_fault=1), gps_loss(False)],
                             reserve=0.3)
    assert [(c.verdict, c.note) for c in checks] == [
        ("go", ""), ("no-go", "it crossed the fence after the fault"), ("no-go", "the aircraft did not get home"),
        ("no-go", "it came home below the reserve"), ("go", ""),
        ("go", ""), ("no-go", "it crossed the fence after the fault"), ("no-go", "the aircraft did not get home")]
