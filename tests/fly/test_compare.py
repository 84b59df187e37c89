"""How the embedded autopilot's fidelity to PX4 is measured (`harness compare`, `harness campaign --autopilot
embedded,px4`): the whole-flight deviation of one track from another, the metrics compared, and the campaign's
pairing of the two autopilots' flights. The flights themselves are PX4's (tests/fly/test_px4.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from harness.campaign import FlightSpec, Row
from harness.campaign.fidelity import Condition, condition_fidelity, markdown, pairs
from harness.compare import (
    FIDELITY_GOAL,
    FIDELITY_METRICS,
    fidelity,
    track_deviation,
    whole_flight_time_s,
)
from harness.log.reader import Track
from harness.score.match import END_M, PlanReference, ProgressMatcher
from planner.geodesy import GeodeticOrigin
from tests.synthetic_truth import truth_samples

ORIGIN = GeodeticOrigin(47.0, 8.0, 400.0)
WINDOW_M = math.pi * 85.0


def track(enu_m: np.ndarray, rest_s: float = 0.0, speed_m_s: float = 15.0, drift_m_s: float = 0.0) -> Track:
    """A truth track along the polyline at `speed_m_s`, after `rest_s` at its first point at no throttle,
    drifting east at `drift_m_s` meanwhile (an unbraked aircraft in wind)."""
    enu_m = np.asarray(enu_m, dtype=float)
    step = np.hypot(*np.diff(enu_m[:, :2], axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(step)])
    t = np.arange(0.0, s[-1] / speed_m_s, 0.2)
    pts = np.column_stack([np.interp(t * speed_m_s, s, enu_m[:, i]) for i in range(3)])
    throttle = np.full(len(t), 0.5)
    if rest_s:
        still = np.repeat(pts[:1], round(rest_s / 0.2), axis=0)
        still[:, 0] += drift_m_s * (np.arange(len(still)) * 0.2 - rest_s)
        pts, t = np.vstack([still, pts]), np.concatenate([np.arange(len(still)) * 0.2, rest_s + t])
        throttle = np.concatenate([np.zeros(len(still)), throttle])
    return Track.from_truth(truth_samples(ORIGIN, t, pts, throttle=throttle), ORIGIN)


def figure_eight(offset_m: float = 0.0) -> np.ndarray:
    """Two 150 m circles touching at the origin, flown as one path that crosses itself there, with every
    point moved `offset_m` to the path's left."""
    a = np.linspace(0.0, 2 * math.pi, 400)
    right = np.column_stack([150.0 - 150.0 * np.cos(a), 150.0 * np.sin(a)])
    left = np.column_stack([-150.0 + 150.0 * np.cos(a), 150.0 * np.sin(a)])
    xy = np.vstack([right, left[1:]])
    d = np.gradient(xy, axis=0)
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    return np.column_stack([xy + offset_m * normal, np.full(len(xy), 100.0)])


def test_a_track_flown_again_exactly_deviates_zero_over_the_whole_flight():
    ref = track(figure_eight())
    d = track_deviation(ref, ref, WINDOW_M)
    assert d["rms_m"] < 0.05 and d["max_m"] < 0.1
    assert d["matched_ratio"] > 1.0 - (END_M + 5.0) / 1885.0  # the matcher stops END_M before the end


def test_a_track_beside_a_self_crossing_reference_keeps_its_offset_where_the_reference_crosses_itself():
    """A nearest-point match would read ~0 m where the offset track passes over the reference's other pass;
    matched along the reference's progress every sample reads its 3 m."""
    ref, beside = track(figure_eight()), track(figure_eight(3.0))
    matcher = ProgressMatcher(PlanReference.along(ref.enu_m), WINDOW_M)
    xte = np.array([m.xte_m for x, y, _ in beside.enu_m if (m := matcher.update(x, y)) is not None])
    assert xte.min() > 2.8 and xte.max() < 3.2  # + = left of the reference, everywhere
    d = track_deviation(ref, beside, WINDOW_M)
    assert d["rms_m"] == pytest.approx(3.0, abs=0.1)
    assert d["p95_m"] == pytest.approx(3.0, abs=0.15) and d["max_m"] < 3.3
    assert d["matched_ratio"] > 1.0 - (END_M + 5.0) / 1885.0


def test_the_whole_flight_starts_with_the_takeoffs_throttle_not_at_the_first_sample():
    """Time on the ground before arming depends on the ground station, not on how the autopilot flies; and
    in wind the aircraft rolls before it is armed, so moving is not yet flying."""
    line = np.array([[0.0, 0.0, 0.0], [1500.0, 0.0, 0.0]])
    assert whole_flight_time_s(track(line, rest_s=30.0)) == pytest.approx(100.0, abs=0.3)
    assert whole_flight_time_s(track(line, rest_s=30.0, drift_m_s=2.0)) == pytest.approx(100.0, abs=0.3)
    assert whole_flight_time_s(track(line)) == pytest.approx(100.0, abs=0.3)


def test_fidelity_is_the_relative_difference_of_every_tracking_metric_against_the_15_percent_goal():
    assert FIDELITY_GOAL == 0.15
    assert {"xte_segments_rms_m", "xte_segments_p95_m", "xte_turns_rms_m", "xte_turns_p95_m",
            "altitude_error_rms_m", "path_time_s", "whole_flight_time_s"} == set(FIDELITY_METRICS)
    px4 = dict.fromkeys(FIDELITY_METRICS, 2.0)
    rel = fidelity({**px4, "xte_turns_p95_m": 2.5}, px4)
    assert rel["xte_turns_p95_m"] == pytest.approx(0.25) and rel["path_time_s"] == 0.0


def row(spec: FlightSpec, completed: bool = True, **metrics: float) -> Row:
    values = dict.fromkeys(FIDELITY_METRICS, 1.0) | metrics
    values.pop("whole_flight_time_s")
    return Row(spec, completed, "mission finished" if completed else "timed out", values, 5600.0, "x.mcap")


def test_campaign_pairs_each_embedded_flight_with_the_px4_flight_of_the_same_spec_and_averages_the_seeds():
    calm = [FlightSpec("scenario1", seed=s) for s in (1, 2)]
    windy = FlightSpec("scenario1", 5.0, 270.0)
    rows = [row(calm[0], xte_turns_p95_m=1.3), row(dataclasses.replace(calm[0], autopilot="px4")),
            row(calm[1], xte_turns_p95_m=1.1), row(dataclasses.replace(calm[1], autopilot="px4")),
            row(windy), row(dataclasses.replace(windy, autopilot="px4"), completed=False)]
    by_condition = pairs(rows)
    assert list(by_condition) == [Condition.of(calm[0])]  # the windy PX4 flight did not complete: no pair
    same = track(figure_eight())
    c = condition_fidelity(Condition.of(calm[0]), by_condition[Condition.of(calm[0])], lambda r: same, WINDOW_M)
    assert c.seeds == (1, 2)
    assert c.embedded["xte_turns_p95_m"] == pytest.approx(1.2) and c.px4["xte_turns_p95_m"] == 1.0
    assert c.relative["xte_turns_p95_m"] == pytest.approx(0.2)
    assert c.pair_relative["xte_turns_p95_m"] == pytest.approx([0.3, 0.1])
    assert not c.within_goal and c.deviation["rms_m"] < 0.05
    table = markdown([c])
    assert "| scenario1, calm | 1,2 |" in table and "**1.20 / 1.00 m (+20 %)**" in table
    assert "0 of 1 conditions within the goal" in table
