"""GTSP over cells: LKH (both formulations) and Held-Karp against brute force, and on the thesis
scenarios' own instances against Held-Karp."""

import itertools
import math

import numpy as np
import pytest

from planner.errors import InputError
from planner.geometry import Pose
from planner.gtsp import (
    EXACT_MAX_CLUSTERS,
    Instance,
    build_instance,
    cost_matrix,
    endpoint_tsp,
    noon_bean,
    solve_exact,
    solve_lkh,
    tour_length,
)
from planner.scenario import load_scenario
from planner.segments import region_segments

R = 85.0


def random_instance(seed: int, clusters: int) -> Instance:
    """Parallel-ish segments scattered over a few hundred metres, in up to three regions."""
    rng = np.random.default_rng(seed)
    regions = np.sort(rng.integers(0, 3, clusters))
    p1 = rng.uniform(0, 600, (clusters, 2))
    heading = rng.choice([0.3, 1.2, 2.0], 3)[regions] + rng.normal(0, 0.05, clusters)
    length = rng.uniform(80, 400, clusters)
    p2 = p1 + length[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    entries = np.empty((2 * clusters, 3))
    exits = np.empty((2 * clusters, 3))
    entries[0::2] = np.column_stack([p1, heading])
    exits[0::2] = np.column_stack([p2, heading])
    entries[1::2] = np.column_stack([p2, heading + math.pi])
    exits[1::2] = np.column_stack([p1, heading + math.pi])
    start = Pose(*rng.uniform(0, 600, 2), rng.uniform(0, 2 * math.pi))
    end = Pose(*rng.uniform(0, 600, 2), rng.uniform(0, 2 * math.pi))
    return Instance(entries, exits, regions, length, start, end)


def region_blocks(seq) -> list[int]:
    """The regions in visiting order, one entry per contiguous run."""
    return [r for i, r in enumerate(seq) if i == 0 or seq[i - 1] != r]


def brute_force(d: np.ndarray, regions: np.ndarray, no_reentry: bool) -> float:
    """The shortest turning length over every order and every direction of every cluster."""
    k = len(regions)
    best = math.inf
    for order in itertools.permutations(range(k)):
        blocks = region_blocks(regions[list(order)].tolist())
        if no_reentry and len(blocks) != len(set(blocks)):
            continue
        for flips in itertools.product((0, 1), repeat=k):
            best = min(best, tour_length(d, [2 * c + f for c, f in zip(order, flips, strict=True)]))
    return best


CASES = [(seed, k) for k in (2, 3, 4, 5, 6) for seed in range(4)]


@pytest.mark.parametrize("no_reentry", [False, True], ids=["reentries", "no-reentry"])
@pytest.mark.parametrize(("seed", "clusters"), CASES)
def test_every_solver_finds_the_brute_force_optimum_on_small_instances(seed, clusters, no_reentry):
    inst = random_instance(seed, clusters)
    d = cost_matrix(inst, R)
    optimum = brute_force(d, inst.cluster_region, no_reentry)
    assert solve_exact(d, inst.cluster_region, no_reentry).turn_length == pytest.approx(optimum)
    for formulation in ("noon-bean", "symmetric"):
        tour = solve_lkh(d, inst.cluster_region, no_reentry, formulation=formulation)
        assert tour.turn_length == pytest.approx(optimum), formulation
        assert sorted(tour.order) == list(range(clusters))


def test_no_reentry_tours_cover_each_region_in_one_go():
    for seed in range(6):
        inst = random_instance(100 + seed, 6)
        tour = solve_lkh(cost_matrix(inst, R), inst.cluster_region, no_reentry=True)
        blocks = region_blocks(inst.cluster_region[list(tour.order)].tolist())
        assert len(blocks) == len(set(blocks))


def test_held_karp_refuses_more_segments_than_it_can_hold_as_bad_input():
    """`--solver exact` on a big survey is the user's choice: one line (InputError), not a traceback."""
    inst = random_instance(7, EXACT_MAX_CLUSTERS + 1)
    with pytest.raises(InputError, match=f"at most {EXACT_MAX_CLUSTERS} segments"):
        solve_exact(cost_matrix(inst, R), inst.cluster_region)


def test_transformed_tour_costs_are_the_length_plus_a_constant():
    """Both ATSP/TSP forms charge a cluster-contiguous tour its real turning length plus a constant."""
    inst = random_instance(3, 5)
    d = cost_matrix(inst, R)
    n = d.shape[0] - 1
    cells = [0, 3, 4, 7, 8]
    atsp, offset = noon_bean(d, inst.cluster_region, no_reentry=False)
    nodes = [n, *itertools.chain.from_iterable((c, c ^ 1) for c in cells)]
    cost = sum(atsp[a, b] for a, b in itertools.pairwise([*nodes, n]))
    assert cost == pytest.approx(tour_length(d, cells) + offset)
    sym, offset = endpoint_tsp(d, inst.cluster_region, no_reentry=False)
    walk = [n, *itertools.chain.from_iterable((c, c ^ 1) for c in cells), n + 1]
    cost = sum(sym[a, b] for a, b in itertools.pairwise([*walk, n]))
    assert cost == pytest.approx(tour_length(d, cells) + offset)
    assert np.allclose(sym, sym.T)


def scenario_instances(name: str, step_deg: int, max_clusters: int):
    scenario = load_scenario(name)
    grid = [math.radians(h) for h in range(0, 180, step_deg)]
    for combo in itertools.product(grid, repeat=len(scenario.regions)):
        segs = [region_segments(i, r.vertices, h, scenario.footprint_m)
                for i, (r, h) in enumerate(zip(scenario.regions, combo, strict=True))]
        inst = build_instance(segs, scenario.start, scenario.end)
        if inst.clusters <= max_clusters:
            yield combo, inst, cost_matrix(inst, scenario.turn_radius_m)


@pytest.mark.parametrize(("name", "step_deg"), [("scenario1", 5), ("scenario2", 30)])
def test_default_lkh_matches_held_karp_on_the_thesis_scenarios_own_instances(name, step_deg):
    """The known trap: LKH on these GTSPs is not reliably optimal; the default settings must be."""
    misses = []
    for no_reentry in (False, True):
        for combo, inst, d in scenario_instances(name, step_deg, max_clusters=13):
            exact = solve_exact(d, inst.cluster_region, no_reentry).turn_length
            lkh = solve_lkh(d, inst.cluster_region, no_reentry).turn_length
            assert lkh >= exact - 1e-6
            if lkh > exact + 1e-6:
                misses.append((np.degrees(combo).round(), no_reentry, lkh - exact))
    assert not misses
