"""The Dubins blocks a search keeps between heading combinations (planner/blocks.py, issue 10's Scale): a matrix
assembled from kept blocks is bit for bit the matrix computed afresh, the cache never holds more than its byte
limit, the cheap bound that answers first never lies above the matching bound it stands in for, and eight fields
of 50 segments are planned as before."""

import math
import pickle

import numpy as np
import pytest

from harness.bench.planning import scale_scenario
from planner.blocks import DubinsBlocks, LruBytes, nbytes
from planner.dubins import length_matrix
from planner.geometry import Pose
from planner.gtsp import build_instance, cost_matrix, matching_bound
from planner.plan import plan_scenario
from planner.scenario import load_scenario, scenario_from_dict
from planner.search import Problem, SolverOptions, heading_grid


def problem_of(scenario):
    return Problem.from_scenario(scenario, False, SolverOptions(solver="auto"))


def afresh(problem, headings):
    """The combination's cost matrix computed whole, as before the blocks."""
    inst = build_instance(problem.segments(headings), Pose(*problem.start), Pose(*problem.end))
    return cost_matrix(inst, problem.turn_radius_m)


def moves(regions, seed, count=12):
    """A descent's walk: one region's heading moved at a time (grid headings, and ±1°, ±2° off the grid)."""
    rng = np.random.default_rng(seed)
    grid = heading_grid(5.0)
    headings = [0.0] * regions
    for _ in range(count):
        region = int(rng.integers(regions))
        headings[region] = float(grid[rng.integers(len(grid))]) + math.radians(int(rng.integers(-2, 3)))
        yield tuple(headings)


@pytest.mark.parametrize("scenario", [scale_scenario(12, 4), "scenario3"], ids=["4 fields of 12", "scenario 3"])
def test_a_matrix_from_kept_blocks_is_the_matrix_computed_afresh_bit_for_bit(scenario):
    scenario = scenario_from_dict(scenario, "scale") if isinstance(scenario, dict) else load_scenario(scenario)
    problem = problem_of(scenario)
    for headings in moves(len(scenario.regions), seed=1):
        _, d = problem.instance(headings)
        assert np.array_equal(d, afresh(problem, headings))


def test_a_move_of_one_region_reuses_every_block_that_does_not_touch_it():
    problem = problem_of(scenario_from_dict(scale_scenario(12, 4), "scale"))
    before = (0.0, 0.0, 0.0, 0.0)
    after = (0.0, math.radians(30.0), 0.0, 0.0)
    problem.instance(before)
    untouched = [("between", (i, 0.0), (j, 0.0)) for i in (0, 2, 3) for j in (0, 2, 3) if i != j]
    kept = [problem.blocks.cache.find(key) for key in untouched]
    problem.instance(after)
    for key, value in zip(untouched, kept, strict=True):
        assert value is not None and problem.blocks.cache.find(key) is value  # the very array: not recomputed
    moved = problem.blocks.cache.find(("between", (0, 0.0), (1, after[1])))
    own = problem.blocks.own((0, 0.0), problem.region_segments(0, 0.0))
    other = problem.blocks.own((1, after[1]), problem.region_segments(1, after[1]))
    assert np.array_equal(moved, length_matrix(own.exits, other.entries, problem.turn_radius_m))


def test_the_cache_never_holds_more_than_its_byte_limit_and_the_matrices_stay_exact():
    problem = problem_of(scenario_from_dict(scale_scenario(12, 4), "scale"))
    limit = 100_000  # a few combinations' blocks (one 4 × 12-segment matrix is 77 kB)
    blocks = DubinsBlocks(problem.start, problem.end, problem.turn_radius_m, limit_bytes=limit)
    evicted = False
    for headings in moves(4, seed=2, count=30):
        segments = problem.segments(headings)
        seen = len(blocks.cache)
        d = blocks.matrix(list(enumerate(headings)), segments)
        assert np.array_equal(d, afresh(problem, headings))
        assert blocks.cache.nbytes == sum(nbytes(v) for v in blocks.cache.values()) <= limit
        evicted |= len(blocks.cache) < seen
    assert evicted


def test_a_value_larger_than_the_limit_is_returned_but_not_kept():
    cache = LruBytes(limit_bytes=1000)
    big = cache.get("big", lambda: np.zeros(200))  # 1600 bytes
    assert big.shape == (200,) and cache.find("big") is None and cache.nbytes == 0
    small = cache.put("small", np.zeros(100))
    assert cache.find("small") is small and cache.nbytes == 800


def test_a_problem_ships_to_its_workers_without_its_blocks():
    problem = problem_of(load_scenario("scenario3"))
    problem.instance((0.0, 0.0, 0.0))
    assert len(problem.blocks.cache) > 0
    shipped = pickle.loads(pickle.dumps(problem))
    assert len(shipped.blocks.cache) == 0 and shipped.blocks.cache.limit_bytes == problem.blocks.cache.limit_bytes
    assert np.array_equal(shipped.instance((0.0, 0.0, 0.0))[1], problem.instance((0.0, 0.0, 0.0))[1])


@pytest.mark.parametrize("scenario", [scale_scenario(12, 4), scale_scenario(5, 8), "scenario3"],
                         ids=["4 fields of 12", "8 fields of 5", "scenario 3"])
def test_the_bound_without_blocks_between_regions_never_lies_above_the_matching_bound(scenario):
    """The descent asks this bound first and solves nothing it rejects: it must be below the matching bound,
    whose rejection it stands in for, so that the descent rejects exactly what it rejected before."""
    scenario = scenario_from_dict(scenario, "scale") if isinstance(scenario, dict) else load_scenario(scenario)
    problem = problem_of(scenario)
    for headings in moves(len(scenario.regions), seed=3):
        segments = problem.segments(headings)
        cheap = problem.blocks.endpoint_bound(list(enumerate(headings)), segments)
        assert cheap <= matching_bound(problem.instance(headings)[1]) * (1 + 1e-12)


def test_eight_fields_of_50_segments_are_planned_by_the_descent_as_before_the_blocks():
    """400 segments in 8 regions: the case that took 57 s of CPU before the blocks were kept (issue 10). The
    plan is the one the descent made then: the same headings, length and solve count."""
    scenario = scenario_from_dict(scale_scenario(50, 8), "scale")
    plan = plan_scenario(scenario)
    assert plan.search["method"] == "descent" and len(plan.segments) == 400
    assert plan.headings == (0.0,) * 8
    assert plan.total_length_m == pytest.approx(1_587_308.7126, abs=1e-3)
    assert plan.search["solved"] == 65
    assert plan.search["lower_bound_m"] <= plan.total_length_m
