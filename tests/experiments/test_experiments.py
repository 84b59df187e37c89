"""The chapter-5 study's machinery on a coarse grid: two squares, contours per solver, the Markdown table."""

import numpy as np
import pytest

from harness.cli import main
from harness.experiments.chapter5 import heading_contour, sweep, two_squares
from planner.search import Problem, SolverOptions


def test_two_squares_keep_start_and_end_at_the_same_distance_from_the_regions():
    for d in (50.0, 250.0):
        s = two_squares(d)
        east, west = s.regions[1].vertices, s.regions[0].vertices
        assert east[:, 0].min() - west[:, 0].max() == pytest.approx(d)
        assert (s.start.y, s.end.y) == (-200.0, -200.0)
        assert s.end.x - s.start.x == pytest.approx(100.0)
        assert (s.start.x + s.end.x) / 2 == pytest.approx(500.0 + d / 2)


@pytest.fixture(scope="module")
def coarse():
    s = two_squares(50.0)
    return {(solver, nr): heading_contour(s, SolverOptions(solver=solver), nr, 45.0, workers=2)
            for solver in ("lkh", "ilp") for nr in (False, True)}


def test_the_ilp_is_never_longer_than_lkh_and_re_entries_never_lengthen_the_ilp(coarse):
    for nr in (False, True):
        assert (coarse["ilp", nr].lengths <= coarse["lkh", nr].lengths + 1e-6).all()
    assert (coarse["ilp", False].lengths <= coarse["ilp", True].lengths + 1e-6).all()


def test_lkh_is_within_half_a_percent_of_the_ilp_on_every_coarse_heading_pair(coarse):
    for nr in (False, True):
        gap = coarse["lkh", nr].lengths / coarse["ilp", nr].lengths - 1.0
        assert gap.max() <= 0.005


def test_solver_table_writes_markdown_and_contour_plots(tmp_path, capsys):
    assert main(["experiment", "solver-table", "--step", "45", "--solver", "lkh", "--out", str(tmp_path)]) == 0
    table = (tmp_path / "solver-table.md").read_text()
    assert "| LKH R |" in table and "| LKH |" in table
    for name in ("contour-lkh-reentry.png", "contour-lkh-no-reentry.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    rows = [line for line in table.splitlines() if line.startswith("| LKH")]
    best = [float(r.split("|")[2]) for r in rows]
    assert best[0] <= best[1] and np.isfinite(best).all()


def test_bad_experiment_parameters_are_one_line_errors(capsys):
    assert main(["experiment", "solver-table", "--step", "0"]) == 2
    assert "--step must be > 0" in capsys.readouterr().err


@pytest.mark.parametrize(("distance", "radius", "no_reentry"), [(120.0, 85.0, True), (250.0, 35.0, False),
                                                              (250.0, 35.0, True)],
                         ids=["distance-120m-no-reentry", "radius-35m-reentries", "radius-35m-no-reentry"])
def test_sweep_lkh_is_within_half_a_percent_of_the_proven_ilp_where_it_used_to_stick(distance, radius, no_reentry):
    """The sweep points where LKH stuck 1.5 % and 2.7 % above the ILP (headings (90°, 90°) compass): LKH's
    default candidate lists left out the depot edges of the optimal tour (planner.gtsp._symmetric_settings).
    Both the sweep's LKH (the planner's procedure) and the search's own solve now reach the optimum."""
    scenario = two_squares(distance, radius)
    exact = sweep([scenario], (0.0, 0.0), SolverOptions(solver="ilp"), no_reentry)
    assert exact.proven.all()
    lkh = sweep([scenario], (0.0, 0.0), SolverOptions(), no_reentry)
    assert lkh.lengths[0] <= exact.lengths[0] * 1.005
    searched, _ = Problem.from_scenario(scenario, no_reentry, SolverOptions()).solve((0.0, 0.0))
    assert searched <= exact.lengths[0] * 1.005


@pytest.mark.parametrize("no_reentry", [False, True], ids=["reentries", "no-reentry"])
def test_the_planners_heading_search_matches_the_exhaustive_contour_on_two_squares(no_reentry):
    from planner.plan import plan_scenario

    scenario = two_squares(50.0)
    grid = heading_contour(scenario, SolverOptions(), no_reentry, 10.0, workers=2)
    a, b, best = grid.best()
    plan = plan_scenario(scenario, no_reentry, "bounded", 5.0)
    assert plan.total_length_m <= best + 1e-6
    assert plan.headings == pytest.approx((a, b), abs=1e-9)
