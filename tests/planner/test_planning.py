"""Whole plans: the thesis's three scenarios with its settings (R = 85 m, f = 75 m), every plan checked
independently, and the fast heading search against the exhaustive grid."""

import json

import pytest

from planner.plan import CoveragePlan, plan_scenario
from planner.scenario import load_scenario
from planner.search import Problem, SolverOptions, bounded, exhaustive
from tests.plancheck import check_plan


@pytest.fixture(scope="module")
def plans():
    out = {}
    for name in ("scenario1", "scenario2", "scenario3"):
        scenario = load_scenario(name)
        for no_reentry in (False, True):
            out[name, no_reentry] = (scenario, plan_scenario(scenario, no_reentry=no_reentry))
    return out


@pytest.mark.parametrize("no_reentry", [False, True], ids=["reentries", "no-reentry"])
@pytest.mark.parametrize("name", ["scenario1", "scenario2", "scenario3"])
def test_every_thesis_plan_passes_the_independent_check(plans, name, no_reentry):
    _, plan = plans[name, no_reentry]
    check_plan(json.loads(json.dumps(plan.to_dict())))


@pytest.mark.parametrize("name", ["scenario1", "scenario2"])
def test_single_and_two_field_scenarios_reproduce_the_thesis_length(plans, name):
    scenario, plan = plans[name, False]
    thesis = scenario.reference["length_m"]
    assert plan.total_length_m <= thesis * 1.005
    assert plan.total_length_m >= thesis * 0.99


@pytest.mark.parametrize(("no_reentry", "key", "above"), [(False, "length_m", 0.01),
                                                         (True, "length_no_reentry_m", 0.001)],
                         ids=["reentries", "no-reentry"])
def test_scenario3_on_table_a3s_fields_comes_within_a_percent_of_the_thesis(plans, no_reentry, key, above):
    """6235 m with re-entries (ours 53 m above: the thesis's strip placement, docs/PLANNER.md), 6583 m without."""
    scenario, plan = plans["scenario3", no_reentry]
    thesis = scenario.reference[key]
    assert thesis * 0.99 <= plan.total_length_m <= thesis * (1.0 + above)
    assert plan.search["proven_optimal"]


def test_re_entries_pay_in_scenario3_and_never_cost(plans):
    with_reentry = plans["scenario3", False][1]
    without = plans["scenario3", True][1]
    assert without.reentries == 0
    assert with_reentry.total_length_m < without.total_length_m
    for name in ("scenario1", "scenario2"):
        assert plans[name, False][1].total_length_m <= plans[name, True][1].total_length_m + 1e-6


def test_plan_json_has_what_an_independent_check_needs(plans):
    d = plans["scenario2", False][1].to_dict()
    for key in ("total_length_m", "headings_deg", "turn_radius_m", "footprint_m", "segments", "maneuvers",
                "samples_enu"):
        assert key in d
    assert len(d["headings_deg"]) == 2 and all(0 <= h < 180 for h in d["headings_deg"])
    for s in d["segments"]:
        assert {"region", "p1_enu", "p2_enu", "direction", "order"} <= s.keys()
    for m in d["maneuvers"]:
        assert len(m["word"]) == 3 and len(m["lengths_m"]) == 3
    again = CoveragePlan.from_dict(json.loads(json.dumps(d)))
    assert again.total_length_m == pytest.approx(d["total_length_m"])
    assert again.points(1.0) == pytest.approx(plans["scenario2", False][1].points(1.0))


@pytest.mark.parametrize("no_reentry", [False, True], ids=["reentries", "no-reentry"])
def test_bounded_search_is_never_longer_than_the_exhaustive_grid(no_reentry):
    problem = Problem.from_scenario(load_scenario("scenario2"), no_reentry, SolverOptions())
    grid = exhaustive(problem, 10.0, workers=2)
    fast = bounded(problem, 10.0, refine_step_deg=2.0, workers=2)
    assert fast.length_m <= grid.length_m + 1e-6
    assert fast.solved < grid.solved
