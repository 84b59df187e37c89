"""Coverage-heading search (thesis §4.1.1, Algorithm 1): one GTSP per combination of region headings.

`exhaustive` is the thesis's method and the reference: every combination on a grid of step Δρ, so
(180/Δρ)^n GTSPs. `bounded` reaches the same grid optimum while solving a small fraction of them: a
lower bound on every combination's length is computed at once from precomputed Dubins blocks, the
combinations are solved in order of that bound, and the search stops when the next bound cannot beat
the best tour found; then it refines the best combination on a finer grid by coordinate descent, so
its result is never longer than the grid's. Both spread the LKH solves over worker processes.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from planner.dubins import length_matrix
from planner.geometry import Pose
from planner.gtsp import (
    FORMULATIONS,
    Instance,
    Tour,
    build_instance,
    cells_of,
    cost_matrix,
    solve_exact,
    solve_lkh,
)
from planner.ilp import solve_ilp
from planner.scenario import Scenario
from planner.segments import RegionSegments, region_segments
from planner.strips import optimized_segments

Progress = Callable[[int, int], None]
_MAX_BOUND_COMBINATIONS = 3_000_000
SCREEN_MARGIN = 0.02


@dataclass(frozen=True)
class SolverOptions:
    """How each combination's GTSP is solved: LKH on one of its formulations, Held-Karp ("exact",
    small K), or the thesis's DFJ ILP with HiGHS ("ilp", warm-started from LKH, with a time limit)."""

    solver: str = "lkh"
    formulation: str = "symmetric"
    runs: int = 3
    max_trials: int = 300
    seed: int = 1
    ilp_time_limit_s: float = 60.0
    final_runs: int = 10
    final_trials: int = 1000
    """The winning combination is solved once more with this LKH effort, in both formulations: a cheap
    safeguard for the one tour the plan keeps (LKH is a heuristic, and its two formulations get stuck on
    different instances; docs/EXPERIMENTS.md)."""
    optimize_strips: bool = False
    """Segments from planner/strips.py (strip offsets chosen, ends trimmed to the camera's reach) instead
    of the thesis's centred, prolonged ones."""


@dataclass(frozen=True)
class Problem:
    """Everything a combination's GTSP needs, small enough to ship to worker processes."""

    regions: tuple[np.ndarray, ...]
    start: np.ndarray
    end: np.ndarray
    footprint_m: float
    turn_radius_m: float
    no_reentry: bool
    options: SolverOptions = field(default_factory=SolverOptions)
    strip_fractions: tuple[float, ...] = ()
    """With `optimize_strips`: each region's strip offset fixed as a fraction of its slack (0.5 = the
    thesis's centring); empty = the coverage-optimal offset (planner/strips.py)."""

    @classmethod
    def from_scenario(cls, scenario: Scenario, no_reentry: bool, options: SolverOptions) -> Problem:
        return cls(
            tuple(r.vertices for r in scenario.regions), scenario.start.as_array(), scenario.end.as_array(),
            scenario.footprint_m, scenario.turn_radius_m, no_reentry, options,
        )

    def segments(self, headings: Iterable[float]) -> list[RegionSegments]:
        return [self.region_segments(i, h) for i, h in enumerate(headings)]

    def region_segments(self, region: int, heading: float) -> RegionSegments:
        """One region's segments for heading ρ: the thesis's, or planner/strips.py's with `optimize_strips`."""
        if self.options.optimize_strips:
            fraction = self.strip_fractions[region] if self.strip_fractions else None
            return optimized_segments(region, self.regions[region], heading, self.footprint_m, fraction=fraction)
        return region_segments(region, self.regions[region], heading, self.footprint_m)

    def instance(self, headings: Iterable[float]) -> tuple[Instance, np.ndarray]:
        inst = build_instance(self.segments(headings), Pose(*self.start), Pose(*self.end))
        return inst, cost_matrix(inst, self.turn_radius_m)

    def final(self, best: tuple[float, Tour, tuple[float, ...]]) -> tuple[float, Tour, tuple[float, ...]]:
        """The winning combination re-solved with the final LKH effort, if that finds a shorter tour."""
        o = self.options
        if o.solver != "lkh":
            return best
        inst, d = self.instance(best[2])
        for formulation in FORMULATIONS:
            tour = solve_lkh(d, inst.cluster_region, self.no_reentry, formulation, o.final_runs, o.final_trials,
                             o.seed)
            length = float(inst.segment_lengths.sum() + tour.turn_length)
            if length < best[0] - 1e-9:
                best = (length, tour, best[2])
        return best

    def solve(self, headings: tuple[float, ...], screen: bool = False) -> tuple[float, Tour]:
        """Total length (coverage + turns) and tour of one heading combination; `screen` asks LKH for
        one short run only (a quick upper bound, see `bounded`)."""
        inst, d = self.instance(headings)
        o = self.options
        if o.solver == "exact":
            tour = solve_exact(d, inst.cluster_region, self.no_reentry)
        elif o.solver == "ilp":
            warm = solve_lkh(d, inst.cluster_region, self.no_reentry, o.formulation, o.runs, o.max_trials, o.seed)
            result = solve_ilp(d, inst.cluster_region, self.no_reentry, o.ilp_time_limit_s, warm)
            tour = result.tour if result.tour is not None else warm
        elif screen:
            tour = solve_lkh(d, inst.cluster_region, self.no_reentry, o.formulation, 1, len(d), o.seed)
        else:
            tour = solve_lkh(d, inst.cluster_region, self.no_reentry, o.formulation, o.runs, o.max_trials, o.seed)
        return float(inst.segment_lengths.sum() + tour.turn_length), tour


@dataclass(frozen=True)
class SearchResult:
    headings: tuple[float, ...]
    tour: Tour
    length_m: float
    method: str
    step_deg: float
    combinations: int
    solved: int
    elapsed_s: float

    def as_dict(self) -> dict:
        out = {
            "method": self.method, "step_deg": self.step_deg, "combinations": self.combinations,
            "solved": self.solved, "elapsed_s": round(self.elapsed_s, 3),
        }
        if self.tour.proven_optimal is not None:
            out["proven_optimal"] = self.tour.proven_optimal
            out["gap"] = self.tour.gap
        return out


def heading_grid(step_deg: float) -> np.ndarray:
    """ρ ∈ [0, π) every `step_deg` degrees (a segment is flown both ways, so ρ and ρ + π are the same)."""
    return np.radians(np.arange(0.0, 180.0 - 1e-9, step_deg))


_worker_problem: Problem | None = None


def _init_worker(problem: Problem) -> None:
    global _worker_problem
    _worker_problem = problem


def _solve_in_worker(job: tuple[tuple[float, ...], bool]) -> tuple[float, Tour]:
    assert _worker_problem is not None
    return _worker_problem.solve(*job)


class _Pool:
    """The LKH solves in worker processes (or inline with one worker), results in submission order."""

    def __init__(self, problem: Problem, workers: int):
        self.problem = problem
        self.executor = (
            ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(problem,)) if workers > 1 else None
        )

    def map(self, combos: list[tuple[float, ...]], screen: bool = False) -> list[tuple[float, Tour]]:
        if self.executor is None:
            return [self.problem.solve(c, screen) for c in combos]
        jobs = [(c, screen) for c in combos]
        return list(self.executor.map(_solve_in_worker, jobs, chunksize=max(1, len(combos) // 64)))

    def __enter__(self) -> _Pool:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.executor is not None:
            self.executor.shutdown(cancel_futures=True)


def evaluate(
    problem: Problem, combos: list[tuple[float, ...]], workers: int = 2, progress: Progress | None = None,
    final: bool = False,
) -> list[tuple[float, Tour]]:
    """Length and tour of every heading combination, solved over `workers` processes; with `final` the
    shortest is re-solved by `Problem.final`, as the searches do for the combination they return."""
    out: list[tuple[float, Tour]] = []
    batch = 256
    with _Pool(problem, workers) as pool:
        for lo in range(0, len(combos), batch):
            out += pool.map(combos[lo:lo + batch])
            if progress:
                progress(len(out), len(combos))
    if final:
        best = min(range(len(combos)), key=lambda i: out[i][0])
        length, tour, _ = problem.final((*out[best], combos[best]))
        out[best] = (length, tour)
    return out


def exhaustive(
    problem: Problem, step_deg: float, workers: int = 2, progress: Progress | None = None
) -> SearchResult:
    """The thesis's search: solve every combination on the grid, keep the shortest."""
    t0 = time.perf_counter()
    grid = heading_grid(step_deg)
    combos = list(itertools.product(grid.tolist(), repeat=len(problem.regions)))
    results = evaluate(problem, combos, workers, progress, final=True)
    best = min(range(len(combos)), key=lambda i: results[i][0])
    length, tour = results[best]
    return SearchResult(combos[best], tour, length, "exhaustive", step_deg, len(combos), len(combos),
                        time.perf_counter() - t0)


def bounded(
    problem: Problem,
    step_deg: float = 5.0,
    refine_step_deg: float = 1.0,
    workers: int = 2,
    progress: Progress | None = None,
) -> SearchResult:
    """Best-first over the grid by lower bounds, then coordinate descent on a finer grid.

    Combinations are taken in order of the cheap bound; each is first checked against the tighter
    assignment bound and solved only if that can still beat the best tour found. Solving is in two
    stages: one short LKH run screens the combination, and only those whose screened length comes
    within `SCREEN_MARGIN` of the best are solved with the full LKH effort (a short run rarely misses
    the optimum by more than 0.5 %, docs/BENCHMARKS.md). The incumbent is always a full solve.
    """
    t0 = time.perf_counter()
    grid = heading_grid(step_deg)
    blocks = _Blocks(problem, grid)
    bounds = blocks.entry_bounds()
    order = np.argsort(bounds, axis=None)
    shape = bounds.shape
    best: tuple[float, Tour, tuple[float, ...]] | None = None
    solved = 0
    batch = 2 * max(1, workers)
    pending: list[tuple[int, ...]] = []
    with _Pool(problem, workers) as pool:

        def flush() -> None:
            nonlocal best, solved
            combos = [tuple(grid[list(ix)].tolist()) for ix in pending]
            if best is not None:
                screened = pool.map(combos, screen=True)
                combos = [c for c, (length, _) in zip(combos, screened, strict=True)
                          if length < best[0] * (1.0 + SCREEN_MARGIN)]
            for combo, (length, tour) in zip(combos, pool.map(combos), strict=True):
                if best is None or length < best[0]:
                    best = (length, tour, combo)
            solved += len(pending)
            pending.clear()

        for rank, flat in enumerate(order):
            if best is not None and bounds.flat[flat] >= best[0]:
                break
            ix = np.unravel_index(flat, shape)
            if best is not None and blocks.assignment_bound(ix) >= best[0]:
                continue
            pending.append(ix)
            if len(pending) == batch:
                flush()
                if progress:
                    progress(rank + 1, order.size)
        if pending:
            flush()
        assert best is not None
        best, refined = _refine(pool, best, step_deg, refine_step_deg)
        best = problem.final(best)
    if progress:
        progress(order.size, order.size)
    return SearchResult(best[2], best[1], best[0], "bounded", step_deg, order.size, solved + refined,
                        time.perf_counter() - t0)


def _refine(pool: _Pool, best, step_deg: float, fine_deg: float):
    """Coordinate descent: move one region's heading by multiples of `fine_deg` within ±step/2."""
    if fine_deg <= 0 or fine_deg >= step_deg:
        return best, 0
    offsets = [k * fine_deg for k in range(1, int(step_deg / 2 / fine_deg) + 1)]
    deltas = np.radians([s * o for o in offsets for s in (1, -1)])
    solved = 0
    improved = True
    while improved:
        improved = False
        for region in range(len(best[2])):
            combos = []
            for dlt in deltas:
                h = list(best[2])
                h[region] = float(np.mod(h[region] + dlt, math.pi))
                combos.append(tuple(h))
            results = pool.map(combos)
            solved += len(combos)
            for combo, (length, tour) in zip(combos, results, strict=True):
                if length < best[0] - 1e-6:
                    best, improved = (length, tour, combo), True
    return best, solved


class _Blocks:
    """Cluster-level Dubins costs for every pair of (region, grid heading): the raw material of bounds.

    A cluster-level cost is the cheapest of the four maneuvers between the two cells of one segment and
    the two cells of another, so any tour's maneuvers cost at least the cluster-level costs of the
    same cluster sequence. One Dubins matrix per pair of regions covers all their grid headings.
    """

    def __init__(self, problem: Problem, grid: np.ndarray):
        n = len(problem.regions)
        g = len(grid)
        if g**n > _MAX_BOUND_COMBINATIONS:
            raise ValueError(f"{g}^{n} heading combinations is too many for the bounded search; use a larger step")
        radius = problem.turn_radius_m
        self.n, self.g = n, g
        segs = [[problem.region_segments(i, h) for h in grid] for i in range(n)]
        self.sizes = [np.array([s.count for s in per]) for per in segs]
        self.offsets = [np.concatenate([[0], np.cumsum(sz)]) for sz in self.sizes]
        self.coverage = [np.array([s.lengths.sum() for s in per]) for per in segs]
        entries, exits = [], []
        for per in segs:
            e, x = zip(*(cells_of(s) for s in per), strict=True)
            entries.append(np.concatenate(e))
            exits.append(np.concatenate(x))
        self.start = [length_matrix(problem.start[None], e, radius)[0].reshape(-1, 2).min(axis=1) for e in entries]
        self.end = [length_matrix(x, problem.end[None], radius)[:, 0].reshape(-1, 2).min(axis=1) for x in exits]
        self.pair = {}
        for i in range(n):
            for j in range(n):
                m = length_matrix(exits[i], entries[j], radius)
                self.pair[i, j] = m.reshape(len(m) // 2, 2, -1, 2).min(axis=(1, 3))
            own = self.pair[i, i]
            np.fill_diagonal(own, np.inf)

    def _cluster_slice(self, region: int, heading: int) -> slice:
        o = self.offsets[region]
        return slice(o[heading], o[heading + 1])

    def entry_bounds(self) -> np.ndarray:
        """Coverage + each cluster's cheapest entry + the cheapest exit to the end pose, for every
        combination at once: shape (g,) * n."""
        n, g = self.n, self.g
        total = np.zeros((g,) * n)
        end_cost = np.full((g,) * n, np.inf)
        for i in range(n):
            shape_i = [1] * n
            shape_i[i] = g
            total = total + self.coverage[i].reshape(shape_i)
            ends = np.array([self.end[i][self._cluster_slice(i, a)].min() for a in range(g)])
            end_cost = np.minimum(end_cost, ends.reshape(shape_i))
            others = [j for j in range(n) if j != i]
            for a in range(g):
                cols = self._cluster_slice(i, a)
                own = self.pair[i, i][cols, cols].min(axis=0)
                per_cluster = np.minimum(self.start[i][cols], own)
                per_cluster = np.broadcast_to(per_cluster, (g,) * (n - 1) + (len(per_cluster),)).copy()
                for pos, j in enumerate(others):
                    block = self.pair[j, i][:, cols]
                    from_j = np.minimum.reduceat(block, self.offsets[j][:-1], axis=0)
                    shape = [1] * (n - 1) + [block.shape[1]]
                    shape[pos] = g
                    per_cluster = np.minimum(per_cluster, from_j.reshape(shape))
                index = [slice(None)] * n
                index[i] = a
                total[tuple(index)] += per_cluster.sum(axis=-1)
        return total + end_cost

    def assignment_bound(self, combo: tuple[int, ...]) -> float:
        """Coverage + the assignment relaxation of the cluster-level tour: every cluster and the depot
        get exactly one predecessor and one successor, subtours allowed."""
        slices = [self._cluster_slice(i, a) for i, a in enumerate(combo)]
        rows = [np.concatenate([self.pair[i, j][si, sj] for j, sj in enumerate(slices)], axis=1)
                for i, si in enumerate(slices)]
        k = sum(s.stop - s.start for s in slices)
        m = np.empty((k + 1, k + 1))
        m[:k, :k] = np.concatenate(rows, axis=0)
        m[k, :k] = np.concatenate([self.start[i][s] for i, s in enumerate(slices)])
        m[:k, k] = np.concatenate([self.end[i][s] for i, s in enumerate(slices)])
        m[k, k] = np.inf
        m[~np.isfinite(m)] = 1e12
        r, c = linear_sum_assignment(m)
        return float(m[r, c].sum() + sum(self.coverage[i][a] for i, a in enumerate(combo)))
