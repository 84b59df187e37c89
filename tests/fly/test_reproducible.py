"""One seed, one flight: `harness fly` with the embedded autopilot, the same command three times — as fast as
the loop goes, paced at 10× real time, and with both cores busy — gives the same truth, record for record, and
the same score.json but for wall time and real-time factor.

A small field (one 150 m × 300 m region, two strips) in 4 m/s of wind with light turbulence keeps each flight
to a few minutes of sim time while still exercising the seeded turbulence, GPS wander and sensor noise.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from mcap.reader import make_reader

from harness.cli import main
from tests.autopilot.sitl import free_instance, stop_process

SMALL_FIELD = {
    "schema": "coverage-harness/scenario/1", "name": "small-field", "title": "one 150 m x 300 m field, two strips",
    "origin": {"lat_deg": 50.432, "lon_deg": 13.807, "alt_amsl_m": 300.0},
    "start": {"enu_m": [0, -150], "heading_deg": 0.0}, "end": {"enu_m": [-100, -200], "heading_deg": 180.0},
    "altitude_agl_m": 100.0, "footprint_m": 75.0,
    "regions": [{"name": "field", "enu_m": [[0, 0], [150, 0], [150, 300], [0, 300]]}],
}
WALL_FIELDS = {"wall_time_s", "real_time_factor"}


def fly(tmp_path, label: str, *extra: str) -> tuple[list[tuple[int, bytes]], dict]:
    """`harness fly small-field.json --wind 4 --turbulence light --seed 3 …`: its truth records and score."""
    scenario = tmp_path / "small-field.json"
    if not scenario.exists():
        scenario.write_text(json.dumps(SMALL_FIELD))
    out = tmp_path / label
    assert main(["fly", str(scenario), "--wind", "4", "--wind-dir", "250", "--turbulence", "light", "--seed", "3",
                 "--instance", str(free_instance()), "--out", str(out), *extra]) == 0
    (log,) = out.glob("*.mcap")
    with log.open("rb") as f:
        truth = [(m.log_time, m.data) for _, _, m in make_reader(f).iter_messages(topics=["/sim/truth"])]
    return truth, json.loads(log.with_suffix(".score.json").read_text())


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    return fly(tmp_path_factory.mktemp("repro"), "max")


def assert_same_flight(a, b) -> None:
    (truth_a, score_a), (truth_b, score_b) = a, b
    assert len(truth_a) == len(truth_b), "the flight ends at the same sim time"
    same = sum(x == y for x, y in zip(truth_a, truth_b, strict=True))
    assert same == len(truth_a), f"{len(truth_a) - same} of {len(truth_a)} truth records differ"
    differ = sorted(k for k in score_a if k not in WALL_FIELDS and score_a[k] != score_b[k])
    assert differ == [], f"score fields differ: {differ}"


def test_card_the_small_field_flight_is_a_whole_flight(first):
    truth, score = first
    assert score["completed"] and score["mission_finished"], score["notes"]
    assert score["coverage_ratio"]["overall"] >= 0.99
    assert len(truth) == pytest.approx(score["flight_time_s"] * 25, abs=2), "every 25 Hz step is logged"


def test_card_the_same_command_paced_at_10x_flies_the_same_flight(first, tmp_path):
    assert_same_flight(first, fly(tmp_path, "x10", "--speed-factor", "10"))


def test_card_the_same_command_with_both_cores_busy_flies_the_same_flight(first, tmp_path):
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        again = fly(tmp_path, "loaded")
    finally:
        for hog in hogs:
            stop_process(hog)
    assert_same_flight(first, again)
