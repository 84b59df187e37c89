"""Regression cards: a degraded autopilot setting flown through `harness regress` fails it, naming the flight and
the metric; `--update` takes the new numbers as the baseline and the same setting then passes."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from harness.campaign import FlightSpec, Row
from harness.cli import main
from harness.regress import DEFAULT_MATRIX, compare, load_matrix
from tests.small_field import small_field_scenario

FLIGHT = "small-field-w5-d270-none-s1"
SMALL_FIELD_ENU_M = [[100, 150], [500, 150], [500, 290], [100, 290]]
"""Scenario 1's site with a 400 m × 140 m field (two 400 m segments, a 2.2 km path, two fifths of scenario 1's)
so that four flights are cheap."""
MATRIX = """
baselines = "baselines.json"
[flights]
scenarios = ["small-field.json"]
wind_m_s = [5]
wind_dir_deg = [270]
seeds = [1]
[tolerances]
xte_segments_rms_m = { abs = 0.05, rel = 0.15 }
xte_segments_p95_m = { abs = 0.10, rel = 0.15 }
"coverage_ratio.regions.*" = { abs = 0.005, worse = "lower" }
path_time_s = { abs = 5.0, rel = 0.03 }
"""


def regress(capsys, matrix, *extra):
    code = main(["regress", "--matrix", str(matrix), "--out", str(matrix.parent / "flights"), *extra])
    return code, capsys.readouterr().out


@pytest.mark.timeout(2400)
def test_card_npfg_period_25_s_fails_the_regression_and_update_makes_it_the_baseline(tmp_path, capsys):
    small_field_scenario(tmp_path, SMALL_FIELD_ENU_M)
    matrix = tmp_path / "matrix.toml"
    matrix.write_text(MATRIX)
    code, out = regress(capsys, matrix, "--update")
    assert code == 0, out
    assert f"{FLIGHT}: new baseline" in out
    base = json.loads((tmp_path / "baselines.json").read_text())["flights"][FLIGHT]["metrics"]
    assert set(base) == {"xte_segments_rms_m", "xte_segments_p95_m", "coverage_ratio.regions.field", "path_time_s"}

    junit = tmp_path / "regress.xml"
    code, out = regress(capsys, matrix, "--param", "NPFG_PERIOD=25", "--junit", str(junit))
    assert code == 1, out
    worse = [line for line in out.splitlines() if "WORSE" in line]
    assert any(FLIGHT in line and "xte_segments_rms_m" in line for line in worse), out
    cases = ET.parse(junit).getroot().iter("testcase")
    failed = {(c.get("classname"), c.get("name")) for c in cases if c.find("failure") is not None}
    assert (f"regress.{FLIGHT}", "xte_segments_rms_m") in failed
    assert "xte_segments_rms_m" in (tmp_path / "flights" / "regress.md").read_text()

    code, out = regress(capsys, matrix, "--param", "NPFG_PERIOD=25", "--update")
    assert code == 0, out
    assert f"{FLIGHT} xte_segments_rms_m:" in out
    code, out = regress(capsys, matrix, "--param", "NPFG_PERIOD=25")
    assert code == 0, out


def test_a_flight_that_did_not_complete_fails_whatever_its_metrics():
    m = load_matrix(DEFAULT_MATRIX)
    spec = FlightSpec("scenario1")
    row = Row(spec, False, "the mission did not finish within 900 s of sim time", {"xte_segments_rms_m": 0.1})
    checks = compare(m, [row], {spec.label: {"completed": True, "metrics": {"xte_segments_rms_m": 0.5}}})
    assert [(c.metric, c.ok) for c in checks] == [("completed", False), ("xte_segments_rms_m", True)]
    assert "did not complete" in checks[0].message


def test_coverage_is_worse_when_lower_and_xte_when_higher():
    m = load_matrix(DEFAULT_MATRIX)
    spec = FlightSpec("scenario1")
    base = {spec.label: {"completed": True, "metrics": {"coverage_ratio.regions.field": 1.0,
                                                          "xte_segments_rms_m": 0.5}}}
    better = Row(spec, True, "mission finished", {"coverage_ratio.regions.field": 1.0, "xte_segments_rms_m": 0.2})
    worse = Row(spec, True, "mission finished", {"coverage_ratio.regions.field": 0.98, "xte_segments_rms_m": 0.7})
    assert all(c.ok for c in compare(m, [better], base))
    assert {c.metric for c in compare(m, [worse], base) if not c.ok} == {"coverage_ratio.regions.field",
                                                                         "xte_segments_rms_m"}


def test_the_ci_matrix_flies_the_three_thesis_scenarios_calm_and_in_5_m_s_from_two_directions():
    m = load_matrix(DEFAULT_MATRIX)
    assert {s.scenario for s in m.specs} == {"scenario1", "scenario2", "scenario3"}
    assert {(s.wind_m_s, s.wind_dir_deg) for s in m.specs} == {(0.0, 0.0), (5.0, 270.0), (5.0, 0.0)}
    assert len(m.specs) == 9
