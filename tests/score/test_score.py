"""Scoring with analytic answers: known offsets, exact flights, a left-out strip, a self-crossing path, a bank."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from shapely.geometry import LineString

from harness.cli import main
from harness.log import FlightLogWriter, read_log
from harness.log.reader import Track
from harness.mission import Home, build_mission, default_fence
from harness.score import PlanReference, footprints, half_angle_tangents, score_log, score_track
from harness.score.footprint import coverage, imaged_area
from harness.score.match import CAPTURE_M, END_M
from harness.score.score import match_track
from planner.geometry import Pose
from tests.handmade_plans import crossing_plan, make_plan, two_strip_plan
from tests.synthetic_truth import truth_samples

SPEED = 15.0
ALT = 100.0


def fly(plan, offset_m: float = 0.0, roll_rad: float = 0.0, lead_m: float = 0.0, until_m: float | None = None):
    """A track along the plan shifted `offset_m` to its left, at 15 m/s and 100 m, starting `lead_m` before
    the start pose and stopping after `until_m` of the plan."""
    p = plan.points(0.5)
    if until_m is not None:
        p = p[: int(until_m / 0.5)]
    if lead_m:
        back = np.arange(lead_m, 0.0, -0.5)[:, None] * np.array([math.cos(plan.start.heading),
                                                                  math.sin(plan.start.heading)])
        p = np.vstack([np.column_stack([plan.start.x - back[:, 0], plan.start.y - back[:, 1],
                                        np.full(len(back), plan.start.heading)]), p])
    xy = p[:, :2] + offset_m * np.column_stack([-np.sin(p[:, 2]), np.cos(p[:, 2])])
    t = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))] / SPEED
    return Track.from_truth(truth_samples(plan.origin, t, np.column_stack([xy, np.full(len(xy), ALT)]), roll_rad),
                            plan.origin)


def test_a_track_parallel_to_the_plan_at_10_m_scores_10_m_cross_track_error():
    plan = two_strip_plan()
    score = score_track(plan, fly(plan, offset_m=10.0))
    assert score.completed
    assert score.xte_segments_rms_m == pytest.approx(10.0, abs=1e-6)
    assert score.xte_segments_p95_m == pytest.approx(10.0, abs=1e-6)
    assert score.xte_segments_max_m == pytest.approx(10.0, abs=1e-6)
    assert score.xte_turns_rms_m == pytest.approx(10.0, abs=0.01)
    assert score.altitude_error_rms_m == pytest.approx(0.0, abs=1e-9)
    # both strips shift left of their direction (they are flown opposite ways): 10 m of each outer edge is lost
    assert score.coverage_ratio["overall"] == pytest.approx(1.0 - 2 * 10.0 / 150.0, abs=1e-4)


def test_the_cross_track_error_is_signed_left_positive():
    plan = two_strip_plan()
    _, matches, _ = match_track(plan, fly(plan, offset_m=-7.0))
    on_segments = [m.xte_m for m in matches if m.segment >= 0]
    assert np.allclose(on_segments, -7.0, atol=1e-6)


def test_flying_exactly_the_plan_wings_level_images_100_percent_and_completes():
    plan = two_strip_plan()
    score = score_track(plan, fly(plan, lead_m=100.0))
    assert score.completed  # matching stops END_M before the end, where the autopilot switches to the next item
    assert score.progress_ratio == pytest.approx(1.0 - END_M / plan.total_length_m, abs=0.001)
    assert score.xte_segments_max_m < 1e-6 and score.xte_turns_max_m < 0.01
    assert score.coverage_ratio["overall"] >= 0.9999 and score.coverage_ratio["regions"]["field"] >= 0.9999
    assert score.heading_error_segments_rms_deg < 0.1
    # scoring runs from capture, CAPTURE_M before the start pose, to END_M before the end (track: 0.5 m steps)
    assert score.path_time_s == pytest.approx((plan.total_length_m + CAPTURE_M - END_M) / SPEED, abs=0.05)
    assert score.distance_m == pytest.approx(plan.total_length_m + CAPTURE_M - END_M, abs=0.6)  # ± one sample
    assert score.energy_wh == pytest.approx(60.0 * (plan.total_length_m + 100.0) / SPEED / 3600.0, rel=0.01)


def test_leaving_out_one_segment_drops_coverage_by_that_strips_share():
    plan = two_strip_plan()
    track = fly(plan)
    used, matches, _ = match_track(plan, track)
    tan_across, tan_along = half_angle_tangents(plan.footprint_m, ALT)
    both = [i for i, m in zip(used, matches, strict=True) if m.segment >= 0]
    first = [i for i, m in zip(used, matches, strict=True) if m.segment == 0]
    full, _ = coverage(list(plan.regions), imaged_area(footprints(track.enu_m[both], track.quat_wxyz[both],
                                                                  tan_across, tan_along)))
    one, _ = coverage(list(plan.regions), imaged_area(footprints(track.enu_m[first], track.quat_wxyz[first],
                                                                 tan_across, tan_along)))
    strip_share = 75.0 * 300.0 / (150.0 * 300.0)
    assert full == pytest.approx(1.0, abs=1e-4)
    assert full - one == pytest.approx(strip_share, abs=1e-3)


def test_a_flight_that_stops_after_the_first_segment_is_incomplete_with_half_the_field_imaged():
    plan = two_strip_plan()
    first_turn = plan.maneuvers[0].length + plan.segments[0].length + 5.0
    score = score_track(plan, fly(plan, until_m=first_turn))
    assert not score.completed and score.progress_ratio < 0.5
    assert score.coverage_ratio["overall"] == pytest.approx(0.5, abs=1e-3)


def test_a_self_crossing_plan_is_matched_by_progress_not_by_nearest_point():
    plan = crossing_plan()
    track = fly(plan, offset_m=10.0)
    # a naive global nearest-point matcher is fooled where the path crosses itself
    ref = PlanReference.from_plan(plan)
    d = np.linalg.norm(track.enu_m[:, None, :2] - ref.xy_m[None, ::4], axis=2).min(axis=1)
    assert d.min() < 1.0
    score = score_track(plan, track)
    assert score.completed
    assert score.xte_segments_rms_m == pytest.approx(10.0, abs=1e-6)
    assert score.xte_segments_max_m == pytest.approx(10.0, abs=1e-6)
    _, matches, _ = match_track(plan, track)
    progress = [m.s_m for m in matches]
    assert np.all(np.diff(progress) >= 0)
    assert {m.segment for m in matches} == {-1, 0, 1}


def test_a_30_degree_bank_shifts_the_footprint_sideways_by_z_tan_30():
    tan_across, tan_along = half_angle_tangents(75.0, ALT)
    roll = math.radians(30.0)
    from harness.sim.fdm import euler_to_quat_wxyz

    level = footprints(np.array([[0.0, 0.0, ALT]]), np.array([euler_to_quat_wxyz(0.0, 0.0, 0.0)]), tan_across,
                       tan_along)[0]
    banked = footprints(np.array([[0.0, 0.0, ALT]]), np.array([euler_to_quat_wxyz(roll, 0.0, 0.0)]), tan_across,
                        tan_along)[0]
    # heading north, right wing down: the camera looks left (west); the centre ray lands z·tan 30° west
    assert level[:, 0].min() == pytest.approx(-37.5) and level[:, 0].max() == pytest.approx(37.5)
    half = math.atan(tan_across)
    near, far = -ALT * math.tan(roll - half), -ALT * math.tan(roll + half)
    xs = np.sort(banked[:, 0])
    assert xs[[0, 1]] == pytest.approx([far, far], abs=1e-6) and xs[[2, 3]] == pytest.approx([near, near], abs=1e-6)
    centre = -ALT * math.tan(roll)
    assert far < centre < near and centre == pytest.approx(-57.735, abs=1e-3)


def test_a_30_degree_bank_on_a_strip_lowers_its_coverage_to_the_overlap_that_is_left():
    field = [(0.0, -37.5), (300.0, -37.5), (300.0, 37.5), (0.0, 37.5)]
    plan = make_plan([((0.0, 0.0), (300.0, 0.0))], Pose(-200.0, 0.0, 0.0), Pose(500.0, 0.0, 0.0), [("strip", field)])
    roll = math.radians(30.0)
    level = score_track(plan, fly(plan))
    banked = score_track(plan, fly(plan, roll_rad=roll))
    assert level.coverage_ratio["overall"] >= 0.9999
    near = ALT * math.tan(roll - math.atan(37.5 / ALT))  # the inner footprint edge, left of the line
    expected = (37.5 - near) / 75.0
    assert banked.coverage_ratio["overall"] == pytest.approx(expected, abs=0.01)
    assert banked.xte_segments_max_m < 1e-6  # same track: only the footprint moved
    assert banked.bank_max_deg == pytest.approx(30.0) and level.bank_max_deg == pytest.approx(0.0)
    assert banked.airspeed_mean_m_s == pytest.approx(15.0)


def test_fence_breaches_count_each_exit():
    plan = two_strip_plan()
    fence = default_fence(plan)
    track = fly(plan)
    assert score_track(plan, track, fence).fence_breaches == 0
    from harness.mission import Fence

    tight = Fence(np.array([[-400.0, -300.0], [150.0, -300.0], [150.0, 400.0], [-400.0, 400.0]]), 150.0, "tight")
    assert score_track(plan, track, tight).fence_breaches == 1  # out east of x = 150 m, over the U-turn, back
    low = Fence(fence.polygon_enu, 90.0, "low ceiling")
    assert score_track(plan, track, low).fence_breaches == 1  # above it from the first sample on


def test_score_command_rescores_a_log_and_writes_json_and_png(tmp_path, capsys):
    plan = two_strip_plan()
    fence = default_fence(plan)
    mission = build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading), fence)
    path = tmp_path / "flight.mcap"
    track_samples = None
    p = plan.points(0.5)
    t = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p[:, :2], axis=0).T))] / SPEED
    track_samples = truth_samples(plan.origin, t, np.column_stack([p[:, :2], np.full(len(p), ALT)]))
    with FlightLogWriter(path) as log:
        log.write_plan(0.0, plan, mission, fence)
        for s in track_samples:
            log.write_truth(s)
        log.write_score(t[-1], {"wall_time_s": 10.0})
    score = score_log(read_log(path))
    assert score.completed and score.wall_time_s == 10.0
    assert score.real_time_factor == pytest.approx(t[-1] / 10.0)
    assert main(["score", str(path)]) == 0
    out = capsys.readouterr().out
    assert "coverage" in out and "XTE" in out
    d = json.loads((tmp_path / "flight.score.json").read_text())
    for key in ("completed", "xte_segments_rms_m", "xte_segments_p95_m", "xte_segments_max_m", "xte_turns_rms_m",
                "coverage_ratio", "flight_time_s", "energy_wh", "fence_breaches", "wall_time_s", "real_time_factor"):
        assert key in d
    assert d["completed"] is True and d["coverage_ratio"]["overall"] >= 0.9999
    assert (tmp_path / "flight.png").stat().st_size > 10_000


def test_score_of_a_missing_log_exits_2(tmp_path, capsys):
    assert main(["score", str(tmp_path / "nope.mcap")]) == 2
    assert "no such log" in capsys.readouterr().err


def test_a_track_joining_the_path_just_after_its_start_is_captured_there():
    plan = two_strip_plan()
    full = fly(plan, offset_m=15.0)
    joined = Track(*(a[60:] for a in (full.t_s, full.enu_m, full.vel_ned_m_s, full.quat_wxyz, full.roll_rad,
                                     full.pitch_rad, full.heading_rad, full.airspeed_m_s, full.ground_speed_m_s,
                                     full.throttle, full.electrical_power_w, full.energy_used_j, full.alt_agl_m)))
    _, matches, _ = match_track(plan, joined)
    assert matches[0].s_m == pytest.approx(60 * 0.5, abs=0.5)  # the track's sample i is offset from plan sample i
    assert score_track(plan, joined).xte_segments_rms_m == pytest.approx(15.0, abs=1e-6)


def test_a_climb_out_below_three_quarters_of_the_altitude_is_not_matched():
    """And the path's end, flown back past its start the other way, is not taken for its start."""
    plan = two_strip_plan()
    track = fly(plan)
    low = track.enu_m.copy()
    low[:40, 2] = np.linspace(0.0, 70.0, 40)  # still climbing over the first 20 m of the path
    climbing = Track(track.t_s, low, *(getattr(track, k) for k in ("vel_ned_m_s", "quat_wxyz", "roll_rad",
                                                                    "pitch_rad", "heading_rad", "airspeed_m_s",
                                                                    "ground_speed_m_s", "throttle",
                                                                    "electrical_power_w", "energy_used_j",
                                                                    "alt_agl_m")))
    used, _, _ = match_track(plan, climbing)
    assert used.size and used[0] >= 40 and low[used[0], 2] >= 0.75 * ALT


def test_mission_finished_comes_from_the_path_end_item_reached_event():
    plan = two_strip_plan()
    track = fly(plan)
    events = [{"name": "item_reached", "data": {"seq": k}} for k in range(5)]
    assert score_track(plan, track, events=events, end_item_seq=4).mission_finished is True
    assert score_track(plan, track, events=events[:-1], end_item_seq=4).mission_finished is False
    assert score_track(plan, track).mission_finished is None


def test_flying_the_mission_waypoints_as_straight_lines_keeps_the_plan_within_the_chord_tolerance():
    """Mission → track → score, without an autopilot: the aircraft flies exactly PX4's straight legs
    through the waypoints; the score against the Dubins plan then sees the conversion's own error."""
    plan = two_strip_plan()
    mission = build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading))
    enu = mission.positions_enu(plan.origin)[:, :2]
    roles = [r for r, it in zip(mission.roles, mission.items, strict=True) if it.has_position]
    legs = enu[roles.index("start_lead_in"):roles.index("end") + 1]
    line = LineString(legs)
    xy = np.array([line.interpolate(d).coords[0] for d in np.arange(0.0, line.length, 0.5)])
    t = np.arange(len(xy)) * 0.5 / SPEED
    track = Track.from_truth(truth_samples(plan.origin, t, np.column_stack([xy, np.full(len(xy), ALT)])),
                             plan.origin)
    score = score_track(plan, track)
    assert score.completed
    assert score.xte_segments_max_m < 0.05  # segments are flown on their own lines
    assert score.xte_turns_max_m <= 2.0 + 0.05  # the chord tolerance
    assert score.coverage_ratio["overall"] >= 0.9999
