"""The exact baseline: the thesis's DFJ ILP on the Noon-Bean matrix, solved with HiGHS."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_gtsp import brute_force, random_instance, scenario_instances

from planner.gtsp import cost_matrix, solve_lkh
from planner.ilp import solve_ilp

R = 85.0


@pytest.mark.parametrize("no_reentry", [False, True], ids=["reentries", "no-reentry"])
@pytest.mark.parametrize(("seed", "clusters"), [(s, k) for k in (2, 4, 6) for s in range(3)])
def test_ilp_proves_the_brute_force_optimum_on_small_instances(seed, clusters, no_reentry):
    inst = random_instance(seed, clusters)
    d = cost_matrix(inst, R)
    result = solve_ilp(d, inst.cluster_region, no_reentry, time_limit_s=60)
    assert result.proven_optimal and result.gap == 0.0
    assert result.tour.turn_length == pytest.approx(brute_force(d, inst.cluster_region, no_reentry))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 7))
def test_allowing_re_entries_never_lengthens_the_ilp_optimum(seed, clusters):
    inst = random_instance(seed, clusters)
    d = cost_matrix(inst, R)
    free = solve_ilp(d, inst.cluster_region, no_reentry=False, time_limit_s=60)
    contiguous = solve_ilp(d, inst.cluster_region, no_reentry=True, time_limit_s=60)
    assert free.proven_optimal and contiguous.proven_optimal
    assert free.tour.turn_length <= contiguous.tour.turn_length + 1e-6


def test_a_time_limit_that_runs_out_reports_no_proof_and_a_gap():
    inst = random_instance(5, 12)
    d = cost_matrix(inst, R)
    warm = solve_lkh(d, inst.cluster_region)
    result = solve_ilp(d, inst.cluster_region, time_limit_s=1e-3, warm_start=warm)
    assert not result.proven_optimal
    assert result.tour is not None and result.gap > 0.0


def test_lkh_is_within_half_a_percent_of_every_proven_ilp_optimum_on_scenario1():
    for no_reentry in (False, True):
        for _, inst, d in scenario_instances("scenario1", 10, max_clusters=12):
            exact = solve_ilp(d, inst.cluster_region, no_reentry, time_limit_s=60)
            assert exact.proven_optimal
            lkh = solve_lkh(d, inst.cluster_region, no_reentry).turn_length
            coverage = inst.segment_lengths.sum()
            assert coverage + lkh <= (coverage + exact.tour.turn_length) * 1.005
