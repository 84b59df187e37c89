"""No-fly cards on a real flight log (the session's scenario 1 SITL flight, embedded autopilot): a zone laid
across its track and one away from it; the score's no-fly section must count the truth samples inside, the
closest approach and the margin, as counted here independently on axis-aligned boxes; and the zones must come
back from a log's fence."""

from __future__ import annotations

import io

import numpy as np
from rich.console import Console

from harness.log import FlightLogWriter, read_log
from harness.mission import Home, build_mission, default_fence
from harness.mission.fence import with_no_fly
from harness.score import score_track
from harness.score.console import print_score
from tests.handmade_plans import two_strip_plan

HALF_M = 20.0


class Box:
    """An axis-aligned square no-fly zone, 2·HALF_M wide, with what it takes to count samples in it by hand."""

    def __init__(self, name: str, centre: np.ndarray, margin_m: float):
        self.name, self.centre, self.margin_m = name, np.asarray(centre, dtype=float), margin_m
        self.vertices = self.centre + HALF_M * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])

    def inside(self, xy: np.ndarray) -> np.ndarray:
        return (np.abs(xy - self.centre) <= HALF_M).all(axis=1)

    def distance(self, xy: np.ndarray) -> np.ndarray:
        return np.hypot(*np.maximum(np.abs(xy - self.centre) - HALF_M, 0.0).T)


def test_card_scenario1s_flight_is_scored_inside_a_zone_across_its_track_and_clear_of_one_away(scenario1_calm):
    _, result = scenario1_calm
    log = read_log(result.log_path)
    plan, mission, track = log.plan, log.mission, log.truth
    xy = track.enu_m[:, :2]
    first = plan.segments[0]
    across = Box("across", (np.asarray(first.entry) + np.asarray(first.exit)) / 2.0, 37.5)
    # away: 80 m in from the fence vertex farthest from every flown sample
    vertex = max(log.fence.polygon_enu, key=lambda v: np.hypot(*(xy - v).T).min())
    inward = np.asarray(log.fence.polygon.centroid.coords[0]) - vertex
    away = Box("away", vertex + 80.0 * inward / np.hypot(*inward), 37.5)
    assert away.distance(xy).min() > 2 * away.margin_m, "the away zone is not clear of the track"

    fence = with_no_fly(log.fence, [across, away])
    score = score_track(plan, track, fence, None, log.events, mission.path_end_seq, mission.path_start_seq)

    inside = across.inside(xy)
    entries = int(np.count_nonzero(inside[1:] & ~inside[:-1]))
    assert score.no_fly["across"]["samples_inside"] == np.count_nonzero(inside) > 0
    assert score.no_fly["across"]["min_distance_m"] == 0.0 and not score.no_fly["across"]["margin_kept"]
    assert entries == 1 and score.fence_breaches == result.score.fence_breaches + entries
    assert score.no_fly["away"]["samples_inside"] == 0 and score.no_fly["away"]["margin_kept"]
    step_m = np.hypot(*np.diff(xy, axis=0).T).max()  # the track between samples may pass a little closer
    nearest = away.distance(xy).min()
    assert nearest - step_m <= score.no_fly["away"]["min_distance_m"] <= nearest + 1e-6
    assert score.no_fly["away"]["margin_m"] == 37.5
    assert result.score.no_fly == {} and score.coverage_ratio == result.score.coverage_ratio

    out = io.StringIO()
    print_score(Console(file=out, width=200), "scenario1", score)
    row = next(line for line in out.getvalue().splitlines() if "no-fly zone across" in line)
    assert f"{np.count_nonzero(inside)} samples inside, closest 0.0 m (margin 37.5 m NOT kept)" in row


def test_the_no_fly_zones_come_back_from_the_logs_fence(tmp_path):
    plan = two_strip_plan()
    zone = Box("pond", (150.0, 300.0), 30.0)
    fence = with_no_fly(default_fence(plan), [zone])
    path = tmp_path / "zone.mcap"
    with FlightLogWriter(path) as log:
        log.write_plan(0.0, plan, build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading), fence), fence)
    (back,) = read_log(path).fence.exclusions
    assert (back.name, back.margin_m) == ("pond", 30.0)
    assert np.allclose(back.vertices, zone.vertices, atol=0.01)
