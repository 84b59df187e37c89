"""Campaign cards: the matrix, parameter overrides, a real two-flight campaign on the local engine (rows, CSV,
JSON, plots, logs; resumed without flying again), flights that fail becoming rows while the campaign goes on,
and Ray's absence or presence."""

from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path

import pytest

from harness.autopilot.params import ParamStore, write_with_overrides
from harness.campaign import FlightSpec, matrix, parse_values, plan_once, run_campaign
from harness.campaign.campaign import row_path
from harness.campaign.report import summary
from harness.campaign.row import Row, flatten
from harness.cli import main
from harness.flight.sitl import MAJA_PARAMS
from planner.errors import InputError
from tests.small_field import SMALL_FIELD, small_field_scenario


def expect_error(capsys, fragment, *argv):
    code = main(list(argv))
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1, err
    assert fragment in lines[0]


def test_matrix_is_the_cartesian_product_with_calm_flown_once():
    dirs = parse_values("0:360:45", "wind-dir", wrap=360.0)
    seeds = parse_values("1:5", "seeds", integer=True)
    assert dirs == [0, 45, 90, 135, 180, 225, 270, 315]
    assert seeds == [1, 2, 3, 4, 5]
    specs = matrix(["scenario1", "scenario2"], [0, 3, 5, 7], dirs, ["none", "light"], seeds)
    # per scenario: calm once per turbulence and seed (1 × 2 × 5) + 3 speeds × 8 directions × 2 × 5
    assert len(specs) == 2 * (10 + 3 * 8 * 10)
    assert len({s.key for s in specs}) == len(specs)
    assert {s.wind_dir_deg for s in specs if s.wind_m_s == 0} == {0.0}


def test_both_autopilots_fly_every_flight_of_the_matrix_when_the_campaign_compares_them():
    specs = matrix(["scenario1"], [0, 5], [135, 270], autopilots=("embedded", "px4"))
    assert [s.label for s in specs] == ["scenario1-w0-d0-none-s1", "scenario1-w0-d0-none-s1-px4",
                                        "scenario1-w5-d135-none-s1", "scenario1-w5-d135-none-s1-px4",
                                        "scenario1-w5-d270-none-s1", "scenario1-w5-d270-none-s1-px4"]


def test_a_spec_survives_its_row_file_and_overrides_change_its_key_not_its_label():
    plain = FlightSpec("scenario1", 5, 270, seed=3)
    tuned = FlightSpec("scenario1", 5, 270, seed=3, params=(("NPFG_PERIOD", 25.0),))
    assert FlightSpec.from_dict(tuned.to_dict()) == tuned
    assert tuned.label == plain.label == "scenario1-w5-d270-none-s3"
    assert tuned.key != plain.key


def test_a_fault_is_an_axis_of_the_matrix_and_part_of_the_flights_name():
    specs = matrix(["scenario1"], [5], [90], faults=["none", "datalink-loss@farthest", "packet-loss=0.2@30+60"])
    assert [s.label for s in specs] == ["scenario1-w5-d90-none-s1", "scenario1-w5-d90-none-fdatalink-lossatfarthest-s1",
                                        "scenario1-w5-d90-none-fpacket-loss0.2at30for60-s1"]
    assert all(FlightSpec.from_dict(s.to_dict()) == s for s in specs)
    assert FlightSpec.from_dict({**specs[0].to_dict()} | {"fault": "none"}) == specs[0]


def test_a_fault_flight_that_returns_home_is_a_failsafe_row_not_a_failed_one():
    spec = FlightSpec("scenario1", 5, 90, fault="datalink-loss@farthest")
    metrics = flatten({"failsafe": [{"reaction_mode": "RETURN_TO_LAUNCH", "reaction_modes": [
        {"mode": "HOLD", "after_s": 10.0}, {"mode": "RETURN_TO_LAUNCH", "after_s": 15.0}]}], "notes": ["a", "b"]})
    assert metrics == {"failsafe.0.reaction_mode": "RETURN_TO_LAUNCH", "failsafe.0.reaction_modes.0.mode": "HOLD",
                       "failsafe.0.reaction_modes.0.after_s": 10.0, "failsafe.0.reaction_modes.1.mode":
                       "RETURN_TO_LAUNCH", "failsafe.0.reaction_modes.1.after_s": 15.0, "notes": "a; b"}
    home = Row(spec, False, "the aircraft returned home after the fault", metrics, 5000.0, "x.mcap", "home")
    lost = Row(spec, False, "timed out", metrics, 5000.0, "y.mcap")
    assert (home.status, home.failed, lost.status, lost.failed) == ("failsafe", False, "failed", True)
    assert Row.from_dict(home.to_dict()) == home
    s = summary([home, lost])
    assert s["failed"] == {spec.key: "timed out"} and s["faults"][spec.key]["reaction_mode"] == "RETURN_TO_LAUNCH"


def test_bad_matrix_values_are_one_line_errors(capsys):
    expect_error(capsys, "--seeds", "campaign", "scenario1", "--seeds", "1:x")
    expect_error(capsys, "turbulence must be one of", "campaign", "scenario1", "--turbulence", "stormy")
    expect_error(capsys, "--param takes NAME=VALUE", "campaign", "scenario1", "--param", "NPFG_PERIOD")
    expect_error(capsys, "beyond what the Maja can fly", "campaign", "scenario1", "--wind", "5,13")
    expect_error(capsys, "--param NO_SUCH_PARAM: no such parameter", "campaign", "scenario1", "--param",
                 "NO_SUCH_PARAM=1")
    expect_error(capsys, "unknown fault kind 'engine-fire'", "campaign", "scenario1", "--fault", "none,engine-fire@9")
    expect_error(capsys, "autopilots are embedded, px4 (comma-separated), not 'embedded,ardupilot'", "campaign",
                 "scenario1", "--autopilot", "embedded,ardupilot")
    expect_error(capsys, "is beyond the flight", "campaign", "scenario1", "--heading-step", "15", "--no-plan-cache",
                 "--fault",
                 "datalink-loss@99999", "--out", "/nonexistent/never-written")


def test_without_ray_the_ray_engine_says_how_to_install_it(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    expect_error(capsys, "pip install -e '.[ray]'", "campaign", "scenario1", "--engine", "ray")


def test_a_param_override_reaches_the_embedded_autopilots_parameter_table(tmp_path):
    path = write_with_overrides(MAJA_PARAMS, {"NPFG_PERIOD": 25.0, "NAV_ACC_RAD": 3.0}, tmp_path / "f.params")
    store = ParamStore(path)
    assert store["NPFG_PERIOD"] == 25.0 and store["NAV_ACC_RAD"] == 3.0
    assert store["FW_AIRSPD_TRIM"] == ParamStore(MAJA_PARAMS)["FW_AIRSPD_TRIM"]
    with pytest.raises(InputError, match="NO_SUCH_PARAM"):
        write_with_overrides(MAJA_PARAMS, {"NO_SUCH_PARAM": 1.0}, tmp_path / "g.params")


@pytest.fixture(scope="module")
def small_field(tmp_path_factory) -> Path:
    """Whole flights, short ones (a 1.9 km mission instead of scenario 1's)."""
    return small_field_scenario(tmp_path_factory.mktemp("scenario"), SMALL_FIELD)


@pytest.fixture(scope="module")
def two_flights(tmp_path_factory, small_field):
    """The small field in 3 m/s from two directions, flown by two worker processes at once."""
    out = tmp_path_factory.mktemp("campaign")
    planned = plan_once(str(small_field))
    specs = matrix([planned.scenario.name], [3.0], [0.0, 90.0])
    plans = {planned.scenario.name: planned}
    rows = run_campaign(specs, out_dir=out, workers=2, plans=plans)
    return out, specs, plans, rows


def test_card_two_flights_at_once_each_complete_with_a_row_a_log_and_a_score(two_flights):
    out, specs, _, rows = two_flights
    assert [r.spec for r in rows] == specs
    for r in rows:
        assert r.completed, r.reason
        assert (out / r.log).is_file()
        assert r.metrics["coverage_ratio.overall"] > 0.95
        assert r.metrics["xte_segments_rms_m"] < 3.0
    with open(out / "campaign.csv") as f:
        table = list(csv.DictReader(f))
    assert [t["key"] for t in table] == [s.key for s in specs]
    assert all(t["status"] == "completed" and float(t["xte_segments_p95_m"]) > 0 for t in table)


def test_card_the_same_campaign_again_flies_nothing_and_returns_the_same_rows(two_flights):
    out, specs, plans, rows = two_flights
    stamps = [row_path(out, s).stat().st_mtime_ns for s in specs]
    again = run_campaign(specs, out_dir=out, workers=2, plans=plans)
    assert again == rows
    assert [row_path(out, s).stat().st_mtime_ns for s in specs] == stamps


def test_card_flights_stopped_by_the_wall_time_guard_are_failed_rows_and_the_campaign_goes_on(tmp_path):
    specs = matrix(["scenario1"], [0.0], seeds=[1, 2])
    rows = run_campaign(specs, out_dir=tmp_path, workers=1, wall_timeout_s=2.0)
    assert [r.spec for r in rows] == specs
    for r in rows:
        assert not r.completed
        assert "wall-time guard" in r.reason
        assert json.loads(row_path(tmp_path, r.spec).read_text())["completed"] is False


def test_the_campaign_command_writes_csv_json_and_plots(two_flights, small_field, capsys):
    out = two_flights[0]
    code = main(["campaign", str(small_field), "--wind", "3", "--wind-dir", "0,90", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    assert "0 flown, 2 already done" in text
    doc = json.loads((out / "campaign.json").read_text())
    assert doc["summary"]["flights"] == 2 and doc["summary"]["completed"] == 2
    assert doc["versions"]["coverage-harness"]
    for png in ("polar-small-field.png", "wind.png"):
        assert (out / png).stat().st_size > 10_000


@pytest.mark.skipif(os.environ.get("HARNESS_SKIP_RAY") == "1", reason="HARNESS_SKIP_RAY=1")
def test_card_ray_tasks_fly_the_same_rows_as_local_processes(two_flights, tmp_path):
    pytest.importorskip("ray", reason="the Ray engine is an optional extra: pip install -e '.[ray]'")
    _, specs, plans, local_rows = two_flights
    ray_rows = run_campaign(specs, out_dir=tmp_path, workers=2, plans=plans, engine="ray")
    assert [r.comparable() for r in ray_rows] == [r.comparable() for r in local_rows]
