"""Planning at field scale (issue 10): up to 500 segments in total are planned by the descent search, one
combination's Dubins matrix at a time, every segment flown once and never shorter than the lower bounds the
plan reports; small instances stay on the bounded search, whose results they keep."""

import itertools
import math

import numpy as np
import pytest

from harness.bench.planning import scale_scenario
from planner.geometry import Pose
from planner.plan import MAX_SAMPLES, plan_scenario
from planner.scenario import load_scenario, scenario_from_dict
from planner.search import (
    AUTO_BOUNDED_MAX_SEGMENTS,
    MAX_SEGMENTS,
    Problem,
    SolverOptions,
    _HeadingBounds,
    bounded,
    choose_search,
    descent,
    heading_grid,
)


def problem_of(scenario, no_reentry=False):
    return Problem.from_scenario(scenario, no_reentry, SolverOptions(solver="auto"))


@pytest.mark.parametrize(("name", "search"), [("scenario1", "bounded"), ("scenario2", "bounded"),
                                              ("scenario3", "bounded"), ("fields-powerline", "bounded")])
def test_the_thesis_scenarios_and_the_fields_stay_on_the_bounded_search(name, search):
    method, why = choose_search(problem_of(load_scenario(name)), 5.0)
    assert method == search and "small enough for the bounded search" in why


@pytest.mark.parametrize(("segments", "regions", "reason"), [
    (5, 8, "36^8 heading combinations"),
    (50, 1, "segments per combination"),
    (125, 4, "36^4 heading combinations"),
])
def test_instances_too_large_for_the_bounded_search_go_to_the_descent(segments, regions, reason):
    scenario = scenario_from_dict(scale_scenario(segments, regions), "scale")
    method, why = choose_search(problem_of(scenario), 5.0)
    assert method == "descent" and reason in why


def test_the_descents_bounds_hold_below_the_grids_proven_optimum_on_scenario2():
    """On scenario 2's 10° grid the bounded search returns the grid's optimum (Held-Karp, proven): the descent's
    grid-wide bound must lie below it, its own bound below its own plan, and its plan must come close to it."""
    problem = problem_of(load_scenario("scenario2"))
    exact = bounded(problem, 10.0, refine_step_deg=0.0, workers=1)
    assert exact.tour.proven_optimal
    found = descent(problem, 10.0, refine_step_deg=0.0, workers=1)
    assert found.grid_lower_bound_m <= exact.length_m
    assert found.lower_bound_m <= found.length_m
    assert exact.length_m - 1e-6 <= found.length_m <= 1.02 * exact.length_m


def test_every_heading_combinations_bound_lies_below_its_exact_tour_on_scenario3():
    """The separable per-region bound ranks and prunes headings: it must never exceed the optimal tour of a
    combination (Held-Karp on every combination of the 30° grid with at most 12 segments)."""
    problem = problem_of(load_scenario("scenario3"))
    grid = heading_grid(30.0)
    table = _HeadingBounds(problem, grid)
    checked = 0
    for combo in itertools.product(range(len(grid)), repeat=3):
        if table.segments(combo) > 12:
            continue
        length, tour = problem.solve(tuple(float(grid[a]) for a in combo))
        assert tour.proven_optimal
        assert table.bound(combo) <= length + 1e-6, combo
        checked += 1
    assert checked >= 20


@pytest.fixture(scope="module")
def survey():
    """Four square fields of 125 footprints a side (9.4 km) in a row: 500 segments at their best headings."""
    scenario = scenario_from_dict(scale_scenario(125, 4), "scale")
    return scenario, plan_scenario(scenario)


def test_a_500_segment_survey_is_planned_by_the_descent_and_says_why(survey):
    _, plan = survey
    assert plan.search["method"] == "descent"
    assert "above the bounded search's" in plan.search["chosen"]
    assert len(plan.segments) <= MAX_SEGMENTS
    assert len(plan.segments) > AUTO_BOUNDED_MAX_SEGMENTS


def test_the_500_segment_tour_flies_every_segment_of_its_headings_once(survey):
    scenario, plan = survey
    problem = problem_of(scenario)
    expected = {(i, k) for i, h in enumerate(plan.headings) for k in range(problem.region_segments(i, h).count)}
    flown = [(s.region, s.strip) for s in plan.segments]
    assert len(flown) == len(set(flown)) == len(expected) == 500
    assert set(flown) == expected
    assert [s.order for s in plan.segments] == list(range(500))
    assert min(plan.strips["coverage"].values()) >= 0.999


def test_the_500_segment_path_is_continuous_from_start_to_end(survey):
    scenario, plan = survey
    poses = [scenario.start]
    for s in plan.segments:
        poses += [Pose(*s.entry, s.heading), Pose(*s.exit, s.heading)]
    poses.append(scenario.end)
    for i, m in enumerate(plan.maneuvers):
        start, goal = poses[2 * i], poses[2 * i + 1]
        assert math.hypot(m.start.x - start.x, m.start.y - start.y) < 1e-6
        end = m.end
        assert math.hypot(end.x - goal.x, end.y - goal.y) < 1e-3
        assert abs(math.remainder(end.heading - goal.heading, 2 * math.pi)) < 1e-6


def test_the_500_segment_plan_is_never_shorter_than_its_lower_bounds(survey):
    """The endpoint-matching bound is a proof at the plan's headings: a plan below it would be wrong. Above it
    the plan may be (no proof of optimality), and it says by how much; here within 5 %."""
    _, plan = survey
    s = plan.search
    assert plan.coverage_length_m < s["lower_bound_m"] <= plan.total_length_m <= 1.05 * s["lower_bound_m"]
    assert plan.coverage_length_m < s["grid_lower_bound_m"] < math.inf


def test_the_500_segment_plan_json_samples_its_4700_km_path_coarser_to_stay_small(survey):
    _, plan = survey
    d = plan.to_dict()
    assert len(d["samples_enu"]) <= MAX_SAMPLES + len(plan.segments) + len(plan.maneuvers)  # a part rounds up
    assert d["samples_spacing_m"] == pytest.approx(plan.total_length_m / MAX_SAMPLES)
    step = np.hypot(*np.diff(np.asarray(d["samples_enu"])[:, :2], axis=0).T)
    assert step.max() <= d["samples_spacing_m"] + 1e-6
