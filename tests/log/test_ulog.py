"""Scoring a PX4 ULog like an MCAP: the kept fixture is real PX4 SITL (v1.14-era main, airframe
1033_jsbsim_rascal with the Maja's parameters) flying scenario 1 in calm air through `harness fly
--autopilot px4`, trimmed to the topics the reader uses (tests/data/px4/trim_ulog.py).

What must hold: PX4's own estimate of the flight scores as a completed mission that images the field,
within the corridor, and agrees with the simulator's truth of the same flight (kept beside it)."""

import json
import math
import shutil
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.log.ulog import _mission_events, read_ulog
from planner.errors import InputError
from planner.plan import CoveragePlan
from planner.scenario import load_scenario

DATA = Path(__file__).resolve().parents[1] / "data" / "px4"
ULOG = DATA / "scenario1-px4.ulg"
PLAN = DATA / "scenario1-px4.plan.json"
TRUTH = json.loads((DATA / "scenario1-px4.truth-score.json").read_text())


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    """`harness score FLIGHT.ulg --plan plan.json`, on a copy so the outputs land in a temp folder."""
    folder = tmp_path_factory.mktemp("ulog")
    ulog = folder / ULOG.name
    shutil.copyfile(ULOG, ulog)
    assert main(["score", str(ulog), "--plan", str(PLAN)]) == 0
    return folder, json.loads((folder / "scenario1-px4.ulog.score.json").read_text())


def test_px4_ulog_of_scenario1_scores_as_a_finished_mission_that_images_the_field(scored):
    folder, s = scored
    assert s["completed"] and s["mission_finished"] and s["fence_breaches"] == 0
    assert s["mission_items_reached"] == 119  # every item up to "end"; PX4 never completes the final loiter
    assert s["coverage_ratio"]["overall"] >= 0.995
    assert s["xte_segments_rms_m"] <= 1.0 and s["xte_segments_p95_m"] <= 2.0 and s["xte_turns_rms_m"] <= 3.0
    assert 14.5 <= s["airspeed_mean_m_s"] <= 16.0 and s["bank_max_deg"] <= 35.0
    assert (folder / "scenario1-px4.ulog.png").stat().st_size > 10_000


def test_px4_estimate_and_simulator_truth_of_the_same_flight_agree(scored):
    _, s = scored
    assert s["path_time_s"] == pytest.approx(TRUTH["path_time_s"], abs=3.0)
    assert s["distance_m"] == pytest.approx(TRUTH["distance_m"], rel=0.01)
    assert s["coverage_ratio"]["overall"] == pytest.approx(TRUTH["coverage_ratio"]["overall"], abs=0.005)
    # the estimate cannot see its own GPS error: it tracks itself more closely than the truth shows
    assert s["xte_segments_rms_m"] < TRUTH["xte_segments_rms_m"]


def test_px4_sitl_battery_measures_no_current_so_energy_is_unknown_not_zero():
    flight = read_ulog(ULOG, CoveragePlan.load(PLAN).origin)
    assert math.isnan(flight.track.energy_used_j[-1]) and np.isnan(flight.track.electrical_power_w).all()
    assert np.isfinite(flight.track.airspeed_m_s).all() and flight.items_total == 120


def test_mission_result_gives_one_item_reached_per_item_and_restarts_with_a_new_mission():
    result = {"timestamp": np.array([1e6, 2e6, 3e6, 4e6, 5e6]), "seq_reached": np.array([-1, 0, 2, -1, 1]),
              "seq_total": np.array([3, 3, 3, 5, 5])}
    events, total = _mission_events(result)
    assert [e["data"]["seq"] for e in events] == [0, 1] and events[-1]["t"] == 5.0 and total == 5


def test_ulog_without_a_plan_or_of_another_mission_is_refused_in_one_line(tmp_path, capsys):
    assert main(["score", str(ULOG)]) == 2
    assert "a ULog carries no plan" in capsys.readouterr().err
    other = tmp_path / "other.plan.json"
    plan = json.loads(PLAN.read_text())
    plan["scenario"] = "scenario3"  # rebuilds scenario 3's mission: not what this log flew
    plan["origin"] = asdict(load_scenario("scenario3").origin)  # its frame, or it is refused as stale first
    other.write_text(json.dumps(plan))
    copy = tmp_path / ULOG.name
    shutil.copyfile(ULOG, copy)
    assert main(["score", str(copy), "--plan", str(other), "--no-plot"]) == 2
    assert "PX4 flew a mission of 120 items, the plan's has 119" in capsys.readouterr().err


def test_a_file_that_is_not_a_ulog_is_refused(tmp_path):
    bad = tmp_path / "bad.ulg"
    bad.write_bytes(b"not a ulog at all")
    with pytest.raises(InputError, match="not a readable ULog"):
        read_ulog(bad, CoveragePlan.load(PLAN).origin)
