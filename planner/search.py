"""Coverage-heading search (thesis §4.1.1, Algorithm 1): one GTSP per combination of region headings.

`exhaustive` is the thesis's method and the reference: every combination on a grid of step Δρ, so
(180/Δρ)^n GTSPs. `bounded` reaches the same grid optimum while solving a small fraction of them: a
lower bound on every combination's length is computed at once from precomputed Dubins blocks, the
combinations are solved in order of that bound, and the search stops when the next bound cannot beat
the best tour found; then it refines the best combination on a finer grid by coordinate descent, so
its result is never longer than the grid's. `descent` is for instances too large for that (hundreds of
segments, many regions): per-region bounds rank each region's headings, and a coordinate descent over the
regions' headings solves one combination's GTSP at a time, with a bounded LKH effort and no proof of
optimality (it reports how far from a lower bound it is); `choose_search` picks between the two for "auto".
All spread the LKH solves over worker processes.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
import shapely
from scipy.spatial import cKDTree
from shapely.geometry.base import BaseGeometry

from planner.avoid import KeepOuts
from planner.blocks import DubinsBlocks
from planner.dubins import length_matrix, pair_lengths
from planner.errors import InputError
from planner.geometry import Pose
from planner.gtsp import (
    AUTO_EXACT_MAX_CLUSTERS,
    FORMULATIONS,
    Instance,
    Tour,
    build_instance,
    cells_of,
    matching_bound,
    solve_exact,
    solve_lkh,
    tour_length,
)
from planner.ilp import solve_ilp
from planner.scenario import Scenario
from planner.segments import RegionSegments, polygon_segments, region_segments, strip_count
from planner.strips import optimized_segments

Progress = Callable[[int, int], None]


class Solver(StrEnum):
    """How each combination's GTSP is solved (`SolverOptions.solver`); `_SOLVE` maps each to its function."""

    AUTO = "auto"
    LKH = "lkh"
    EXACT = "exact"
    ILP = "ilp"

    @property
    def heuristic(self) -> bool:
        """May end on an LKH tour, which the final, harder LKH solve can still shorten."""
        return self in (Solver.AUTO, Solver.LKH)

    @property
    def cheap(self) -> bool:
        """Fast enough on the bounded search's small instances to run inline, from the precomputed blocks."""
        return self in (Solver.AUTO, Solver.EXACT)


SOLVERS = tuple(Solver)
MAX_COMBINATIONS = {"bounded": 3_000_000, "exhaustive": 50_000}
"""Heading combinations a search takes on: the bounded search keeps a bound per combination in memory (24 MB
at the limit); the exhaustive one solves every combination (50,000 LKH solves is about half an hour here)."""
MAX_SEGMENTS = 500
"""Segments in one GTSP: LKH's endpoint TSP then has 1002 nodes and a dense 8 MB matrix, solved in seconds."""
MAX_BLOCK_BYTES = 1 << 30
"""Memory for the bounded search's Dubins blocks (every cell at every grid heading against every other)."""


@dataclass(frozen=True)
class SolverOptions:
    """How each combination's GTSP is solved: LKH on one of its formulations, Held-Karp ("exact",
    small K), "auto" (Held-Karp up to `AUTO_EXACT_MAX_CLUSTERS` segments, LKH above; the planner's
    default), or the thesis's DFJ ILP with HiGHS ("ilp", warm-started from LKH, with a time limit)."""

    solver: Solver = Solver.LKH
    formulation: str = "symmetric"
    runs: int = 3
    max_trials: int = 300
    seed: int = 1
    ilp_time_limit_s: float = 60.0
    final_runs: int = 10
    final_trials: int = 1000
    """The winning combination is solved once more with this LKH effort, in both formulations: a cheap
    safeguard for the one tour the plan keeps (LKH is a heuristic, and its two formulations get stuck on
    different instances; docs/EXPERIMENTS.md). 0: none."""
    max_candidates: int | None = None
    """A cap on LKH's candidate edges per node in the symmetric form (None: k + 1, `gtsp._symmetric_settings`)."""
    ascent: bool = True
    """LKH's subgradient ascent before its α-candidates (`solve_lkh`)."""
    optimize_strips: bool = False
    """Segments from planner/strips.py (strip offsets chosen, ends trimmed to the camera's reach) instead
    of the thesis's centred, prolonged ones."""

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise InputError(f"unknown solver {self.solver!r}; known: {', '.join(SOLVERS)}")
        object.__setattr__(self, "solver", Solver(self.solver))


@dataclass(frozen=True)
class Incumbent:
    """The shortest heading combination found so far: its total length (coverage + turns), tour and headings."""

    length_m: float
    tour: Tour
    headings: tuple[float, ...]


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
    targets: tuple[BaseGeometry | None, ...] = ()
    """Per region, the area to image (region − holes − no-fly zones) where the region is not convex, has
    holes or meets a keep-out (segments by `polygon_segments`); None where the thesis's segments serve."""
    keep_outs: KeepOuts | None = None
    blocks: DubinsBlocks = field(init=False, compare=False, repr=False)
    """The Dubins blocks of this problem's combinations, kept between them (`instance`); a copy made by
    `dataclasses.replace` starts empty, since its segments may differ."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "blocks", DubinsBlocks(self.start, self.end, self.turn_radius_m))

    @classmethod
    def from_scenario(cls, scenario: Scenario, no_reentry: bool, options: SolverOptions) -> Problem:
        keep = (KeepOuts([z.keep_out for z in scenario.no_fly], scenario.turn_radius_m)
                if scenario.no_fly else None)
        zones = shapely.union_all([z.polygon for z in scenario.no_fly]) if scenario.no_fly else None
        targets = tuple(
            None if r.convex and (keep is None or not r.polygon.intersects(keep.area))
            else (r.polygon.difference(zones) if zones is not None else r.polygon)
            for r in scenario.regions
        )
        if options.optimize_strips and any(t is not None for t in targets):
            raise InputError("--optimize-strips takes only convex regions without holes and away from no-fly "
                             "zones; plan this scenario without it")
        return cls(
            tuple(r.vertices for r in scenario.regions), scenario.start.as_array(), scenario.end.as_array(),
            scenario.footprint_m, scenario.turn_radius_m, no_reentry, options,
            targets=targets if any(t is not None for t in targets) else (), keep_outs=keep,
        )

    def segments(self, headings: Iterable[float]) -> list[RegionSegments]:
        return [self.region_segments(i, h) for i, h in enumerate(headings)]

    def region_segments(self, region: int, heading: float) -> RegionSegments:
        """One region's segments for heading ρ: the thesis's, planner/strips.py's with `optimize_strips`, or
        `polygon_segments` for a region with a target. Kept with the blocks: a search asks for the same region
        and heading many times."""
        return self.blocks.cache.get(("segments", region, heading), lambda: self._region_segments(region, heading))

    def _region_segments(self, region: int, heading: float) -> RegionSegments:
        if self.targets and self.targets[region] is not None:
            keep = self.keep_outs.tested if self.keep_outs is not None else None
            segs = _polygon_segments(region, self.targets[region], keep, heading, self.footprint_m,
                                     CLEARANCE_TURN_RADII * self.turn_radius_m)
            if segs.count == 0:
                raise InputError(f"region {region + 1} cannot be imaged at coverage heading "
                                 f"{math.degrees(heading):.0f}°: every strip of it lies in a keep-out")
            return segs
        if self.options.optimize_strips:
            fraction = self.strip_fractions[region] if self.strip_fractions else None
            return optimized_segments(region, self.regions[region], heading, self.footprint_m, fraction=fraction)
        return region_segments(region, self.regions[region], heading, self.footprint_m)

    def instance(self, headings: Iterable[float]) -> tuple[Instance, np.ndarray]:
        """A combination's GTSP and its cost matrix (`gtsp.cost_matrix`, from the blocks this problem keeps:
        a combination that shares headings with one before reuses their blocks); with keep-outs each connection
        avoids them (+inf where none can)."""
        headings = tuple(headings)
        segments = self.segments(headings)
        inst = build_instance(segments, Pose(*self.start), Pose(*self.end))
        d = self.blocks.matrix(list(enumerate(headings)), segments)
        if self.keep_outs is not None:
            d = self.keep_outs.costs(np.vstack([inst.exits, inst.start.as_array()]),
                                     np.vstack([inst.entries, inst.end.as_array()]), d)
        return inst, d

    def final(self, best: Incumbent) -> Incumbent:
        """The winning combination re-solved with the final LKH effort, if that finds a shorter tour."""
        o = self.options
        if not o.solver.heuristic or best.tour.proven_optimal or o.final_runs == 0:
            return best
        inst, d = self.instance(best.headings)
        solvable = _penalised_infeasible(d)
        for formulation in FORMULATIONS:
            tour = solve_lkh(solvable, inst.cluster_region, self.no_reentry, formulation, o.final_runs,
                             o.final_trials, o.seed, max_candidates=o.max_candidates, ascent=o.ascent)
            if solvable is not d:
                tour = _true_length(d, tour)
            length = float(inst.segment_lengths.sum() + tour.turn_length)
            if length < best.length_m - 1e-9:
                best = Incumbent(length, tour, best.headings)
        return best

    def solve(self, headings: tuple[float, ...]) -> tuple[float, Tour]:
        """Total length (coverage + turns) and tour of one heading combination."""
        inst, d = self.instance(headings)
        return self.solve_matrix(d, inst.cluster_region, float(inst.segment_lengths.sum()))

    def solve_below(self, headings: tuple[float, ...], below: float) -> tuple[float, Tour] | None:
        """`solve`, or None without solving when the combination's endpoint-matching bound shows it cannot be
        shorter than `below` (the matrix and the bound cost a fraction of an LKH solve). A cheaper bound below
        that one (`DubinsBlocks.endpoint_bound`: no block between regions) answers first where it can, so the
        answer is the same; not with keep-outs, whose +inf connections the matching bound counts as 0."""
        if self.keep_outs is None:
            segments = self.segments(headings)
            coverage = float(np.concatenate([s.lengths for s in segments]).sum())
            if (coverage + self.blocks.endpoint_bound(list(enumerate(headings)), segments)) * (1 - ROUNDING) >= below:
                return None
        inst, d = self.instance(headings)
        coverage = float(inst.segment_lengths.sum())
        if coverage + matching_bound(d) >= below:
            return None
        return self.solve_matrix(d, inst.cluster_region, coverage)

    def solve_matrix(self, d: np.ndarray, cluster_region: np.ndarray, coverage_m: float) -> tuple[float, Tour]:
        """Total length and tour of one combination's GTSP, given its cost matrix, by the chosen solver; a
        tour that needs an impossible connection (+inf, see `instance`) has infinite length."""
        solvable = _penalised_infeasible(d)
        if solvable is not d:
            tour = _true_length(d, self._solve(solvable, cluster_region, coverage_m)[1])
            return coverage_m + tour.turn_length, tour
        return self._solve(d, cluster_region, coverage_m)

    def _solve(self, d: np.ndarray, cluster_region: np.ndarray, coverage_m: float) -> tuple[float, Tour]:
        tour = _SOLVE[self.options.solver](self, d, cluster_region)
        return coverage_m + tour.turn_length, tour


def _lkh(problem: Problem, d: np.ndarray, cluster_region: np.ndarray) -> Tour:
    o = problem.options
    return solve_lkh(d, cluster_region, problem.no_reentry, o.formulation, o.runs, o.max_trials, o.seed,
                     max_candidates=o.max_candidates, ascent=o.ascent)


def _held_karp(problem: Problem, d: np.ndarray, cluster_region: np.ndarray) -> Tour:
    return solve_exact(d, cluster_region, problem.no_reentry)


def _auto(problem: Problem, d: np.ndarray, cluster_region: np.ndarray) -> Tour:
    small = len(cluster_region) <= AUTO_EXACT_MAX_CLUSTERS
    return (_held_karp if small else _lkh)(problem, d, cluster_region)


def _ilp(problem: Problem, d: np.ndarray, cluster_region: np.ndarray) -> Tour:
    """The thesis's DFJ ILP, warm-started from LKH; LKH's tour where HiGHS found none in its time limit."""
    warm = _lkh(problem, d, cluster_region)
    result = solve_ilp(d, cluster_region, problem.no_reentry, problem.options.ilp_time_limit_s, warm)
    return result.tour if result.tour is not None else warm


_SOLVE: dict[Solver, Callable[[Problem, np.ndarray, np.ndarray], Tour]] = {
    Solver.AUTO: _auto, Solver.LKH: _lkh, Solver.EXACT: _held_karp, Solver.ILP: _ilp,
}


ROUNDING = 1e-9
"""Relative slack for bounds compared across different sums of the same lengths (another order, a Dubins path
that is a straight line): far above float rounding over a thousand terms, far below any length that matters."""

CLEARANCE_TURN_RADII = 1.1
"""How far a segment cut by a keep-out ends before it, in turning radii: a 90° turn away takes one."""


@functools.lru_cache(maxsize=4096)
def _cached_polygon_segments(region: int, target_wkb: bytes, keep_wkb: bytes | None, heading: float,
                             footprint: float, clearance_m: float) -> RegionSegments:
    keep = shapely.from_wkb(keep_wkb) if keep_wkb is not None else None
    return polygon_segments(region, shapely.from_wkb(target_wkb), keep, heading, footprint, clearance_m)


def _polygon_segments(region: int, target: BaseGeometry, keep: BaseGeometry | None, heading: float,
                      footprint: float, clearance_m: float) -> RegionSegments:
    """`polygon_segments`, cached: a heading search asks for the same region and heading many times."""
    return _cached_polygon_segments(region, target.wkb, keep.wkb if keep is not None else None, heading,
                                    footprint, clearance_m)


def _structural(d: np.ndarray) -> np.ndarray:
    """The +inf entries every cost matrix has: the diagonal, inside a cluster, depot to depot."""
    n = d.shape[0] - 1
    pair = np.arange(n) // 2
    mask = np.zeros(d.shape, dtype=bool)
    mask[:n, :n] = pair[:, None] == pair[None, :]
    mask[n, n] = True
    return mask


def _penalised_infeasible(d: np.ndarray) -> np.ndarray:
    """The matrix the solvers take: impossible connections (+inf off the structural entries) cost more than
    any tour of possible ones, so a solver uses one only when it must. `d` itself when there are none."""
    bad = ~np.isfinite(d) & ~_structural(d)
    if not bad.any():
        return d
    finite = d[np.isfinite(d)]
    out = d.copy()
    out[bad] = (d.shape[0] // 2 + 1) * (finite.max() if finite.size else 1.0) + 1.0
    return out


def _true_length(d: np.ndarray, tour: Tour) -> Tour:
    """The tour with its turning length on the true costs (+inf if it takes an impossible connection)."""
    return dataclasses.replace(tour, turn_length=tour_length(d, tour.cells()))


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
    lower_bound_m: float | None = None
    """No tour at the result's headings is shorter (the descent's endpoint-matching bound)."""
    grid_lower_bound_m: float | None = None
    """No tour at any combination of grid headings is shorter (the descent's separable bound)."""

    def as_dict(self) -> dict:
        out = {
            "method": self.method, "step_deg": self.step_deg, "combinations": self.combinations,
            "solved": self.solved, "elapsed_s": round(self.elapsed_s, 3),
        }
        if self.lower_bound_m is not None:
            out["lower_bound_m"] = self.lower_bound_m
            out["grid_lower_bound_m"] = self.grid_lower_bound_m
        if self.tour.proven_optimal is not None:
            out["proven_optimal"] = self.tour.proven_optimal
            out["gap"] = self.tour.gap
        return out


def check_limits(problem: Problem, search: str, step_deg: float) -> None:
    """Refuse, before any work, what the search cannot do in bounded time and memory (one line naming the
    limit): too many heading combinations, too many segments, or Dubins blocks too big for memory. The
    descent has only the segment limit: it holds one combination's matrices at a time."""
    grid = heading_grid(step_deg)
    n, g = len(problem.regions), len(grid)
    if search in MAX_COMBINATIONS and g**n > MAX_COMBINATIONS[search]:
        raise InputError(f"{n} regions on a {step_deg:g}° heading grid are {g}^{n} = {g**n:,} heading "
                         f"combinations; the {search} search takes at most {MAX_COMBINATIONS[search]:,} "
                         "(use a larger --heading-step)")
    counts = _grid_counts(problem, grid)
    fewest = int(counts.min(axis=1).sum())
    if fewest > MAX_SEGMENTS:
        raise InputError(f"the regions need at least {fewest:,} segments of {problem.footprint_m:g} m footprint; "
                         f"the planner takes at most {MAX_SEGMENTS} (split the survey into smaller scenarios)")
    block_bytes = _block_bytes(counts)
    if search == "bounded" and block_bytes > MAX_BLOCK_BYTES:
        raise InputError(f"the bounded search would need {block_bytes / 2**30:.1f} GiB of Dubins blocks for "
                         f"{int(counts.sum()):,} segments over the {step_deg:g}° grid; its limit is "
                         f"{MAX_BLOCK_BYTES / 2**30:g} GiB (use a larger --heading-step)")


AUTO_BOUNDED_MAX_COMBINATIONS = 50_000
"""The "auto" search runs `bounded` up to this many heading combinations (scenario 3's 36^3 = 46,656 at 5°)..."""
AUTO_BOUNDED_MAX_SEGMENTS = 36
"""... and up to this many segments in the largest combination (the regions' most-segment headings summed);
`descent` above either, or where the bounded search's Dubins blocks would pass `MAX_BLOCK_BYTES`."""


def choose_search(problem: Problem, step_deg: float) -> tuple[str, str]:
    """The search "auto" runs, and why, in a phrase for the plan's report: `bounded` (the grid's optimum, with
    proofs) where its cost stays small, `descent` on instances too large for it."""
    grid = heading_grid(step_deg)
    n, g = len(problem.regions), len(grid)
    counts = _grid_counts(problem, grid)
    largest = int(counts.max(axis=1).sum())
    if g**n > AUTO_BOUNDED_MAX_COMBINATIONS:
        return "descent", (f"{g}^{n} heading combinations, above the bounded search's "
                           f"{AUTO_BOUNDED_MAX_COMBINATIONS:,}")
    if largest > AUTO_BOUNDED_MAX_SEGMENTS:
        return "descent", (f"up to {largest:,} segments per combination, above the bounded search's "
                           f"{AUTO_BOUNDED_MAX_SEGMENTS}")
    if _block_bytes(counts) > MAX_BLOCK_BYTES:
        return "descent", (f"{_block_bytes(counts) / 2**30:.1f} GiB of Dubins blocks, above the bounded "
                           f"search's {MAX_BLOCK_BYTES / 2**30:g} GiB")
    return "bounded", (f"{g**n:,} heading combinations of at most {largest} segments: small enough for the "
                       "bounded search")


def _grid_counts(problem: Problem, grid: np.ndarray) -> np.ndarray:
    """Segments of every region (rows) at every grid heading (columns), by the thesis's strip count."""
    return np.array([[strip_count(v, h, problem.footprint_m) for h in grid] for v in problem.regions])


def _block_bytes(counts: np.ndarray) -> int:
    """Memory of the bounded search's Dubins blocks: the cell matrix, its endpoint form, a temporary."""
    return 3 * 8 * (2 * int(counts.sum())) ** 2


def heading_grid(step_deg: float) -> np.ndarray:
    """ρ ∈ [0, π) every `step_deg` degrees (a segment is flown both ways, so ρ and ρ + π are the same)."""
    return np.radians(np.arange(0.0, 180.0 - 1e-9, step_deg))


_worker_problem: Problem | None = None


def _init_worker(problem: Problem) -> None:
    global _worker_problem
    _worker_problem = problem


def _solve_in_worker(headings: tuple[float, ...]) -> tuple[float, Tour]:
    assert _worker_problem is not None
    return _worker_problem.solve(headings)


def _solve_below_in_worker(job: tuple[tuple[float, ...], float]) -> tuple[float, Tour] | None:
    assert _worker_problem is not None
    return _worker_problem.solve_below(*job)


class _Pool:
    """The LKH solves in worker processes (or inline with one worker), results in submission order."""

    def __init__(self, problem: Problem, workers: int):
        self.problem = problem
        self.executor = (
            ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(problem,)) if workers > 1 else None
        )

    def map(self, combos: list[tuple[float, ...]]) -> list[tuple[float, Tour]]:
        if self.executor is None:
            return [self.problem.solve(c) for c in combos]
        return list(self.executor.map(_solve_in_worker, combos, chunksize=max(1, len(combos) // 64)))

    def map_below(self, combos: list[tuple[float, ...]], below: float) -> list[tuple[float, Tour] | None]:
        """`Problem.solve_below` of every combination."""
        if self.executor is None:
            return [self.problem.solve_below(c, below) for c in combos]
        return list(self.executor.map(_solve_below_in_worker, [(c, below) for c in combos]))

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
        winner = problem.final(Incumbent(*out[best], combos[best]))
        out[best] = (winner.length_m, winner.tour)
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

    Combinations are taken in order of the cheap endpoint-degree bound (all at once, `_Blocks.endpoint_bounds`)
    until it cannot beat the best tour found; each is then checked against the endpoint-matching bound
    (`matching_bound`, its cost matrix cut from the precomputed Dubins blocks) and solved only if that can
    still win. With Held-Karp ("auto" on small instances) the grid stage returns the grid's proven optimum.
    """
    t0 = time.perf_counter()
    grid = heading_grid(step_deg)
    blocks = _Blocks(problem, grid)
    bounds = blocks.endpoint_bounds()
    order = np.argsort(bounds, axis=None)
    shape = bounds.shape
    inline = problem.options.solver.cheap and problem.keep_outs is None
    best: Incumbent | None = None
    solved = 0
    batch = 1 if inline else 2 * max(1, workers)
    pending: list[tuple[tuple[float, ...], tuple]] = []
    with _Pool(problem, 1 if inline else workers) as pool:

        def flush() -> None:
            nonlocal best, solved
            if inline:
                results = [problem.solve_matrix(*instance) for _, instance in pending]
            else:
                results = pool.map([combo for combo, _ in pending])
            for (combo, _), (length, tour) in zip(pending, results, strict=True):
                if best is None or length < best.length_m:
                    best = Incumbent(length, tour, combo)
            solved += len(pending)
            pending.clear()

        for rank, flat in enumerate(order):
            if best is not None and bounds.flat[flat] >= best.length_m:
                break
            ix = np.unravel_index(flat, shape)
            d, cluster_region, coverage = blocks.instance(ix)
            if best is not None and coverage + matching_bound(d) >= best.length_m:
                continue
            pending.append((tuple(grid[list(ix)].tolist()), (d, cluster_region, coverage)))
            if len(pending) == batch:
                flush()
            if progress and rank % 256 == 0:
                progress(rank + 1, order.size)
        if pending:
            flush()
        assert best is not None
        best, refined = _refine(pool, best, step_deg, refine_step_deg)
        best = problem.final(best)
    if progress:
        progress(order.size, order.size)
    return SearchResult(best.headings, best.tour, best.length_m, "bounded", step_deg, order.size, solved + refined,
                        time.perf_counter() - t0)


Moves = Callable[[int, float], list[float]]
"""The headings a coordinate descent tries for one region, given its current heading."""


def _refine(pool: _Pool, best: Incumbent, step_deg: float, fine_deg: float, gate: _Gate | None = None
            ) -> tuple[Incumbent, int]:
    """Coordinate descent: move one region's heading by multiples of `fine_deg` within ±step/2."""
    if fine_deg <= 0 or fine_deg >= step_deg:
        return best, 0
    offsets = [k * fine_deg for k in range(1, int(step_deg / 2 / fine_deg) + 1)]
    deltas = np.radians([s * o for o in offsets for s in (1, -1)])
    return _descend(pool, best, lambda _, heading: [float(np.mod(heading + dlt, math.pi)) for dlt in deltas], gate)


def _descend(pool: _Pool, best: Incumbent, moves: Moves, gate: _Gate | None = None) -> tuple[Incumbent, int]:
    """Coordinate descent over the regions' headings: one region at a time, every heading `moves` offers solved
    with the others fixed, improvements kept, until a pass improves nothing. With a `gate` (the descent's), only
    the combinations it admits, each skipped unsolved where its bound shows it cannot win."""
    solved = 0
    improved = True
    while improved:
        improved = False
        for region in range(len(best.headings)):
            combos = []
            for heading in moves(region, best.headings[region]):
                h = list(best.headings)
                h[region] = heading
                combos.append(tuple(h))
            if gate is None:
                results: list[tuple[float, Tour] | None] = list(pool.map(combos))
            else:
                combos = gate.admit(combos, best)
                if not combos:
                    continue
                results = pool.map_below(combos, best.length_m)
                gate.settle(combos, results)
            solved += len(combos)
            for combo, result in zip(combos, results, strict=True):
                if result is not None and result[0] < best.length_m - 1e-6:
                    best, improved = Incumbent(*result, combo), True
    return best, solved


DESCENT_TRIES = 4
"""Grid headings per region and pass the descent tries besides the current one: the lowest-bound ones that can
still beat the best tour."""
DESCENT_BUDGET = 16.0
"""The descent's effort in solves of 500 segments (`_solve_cost`): deterministic, never a clock, so that a plan
does not depend on the machine's load. 16 solves at 500 segments, 60 at 250, 370 at 50, more where the
endpoint-matching bound spares the LKH solve."""
DESCENT_LKH = {"runs": 1, "max_trials": 30, "max_candidates": 6, "ascent": False, "final_runs": 0}
"""LKH's effort per descent solve (`SolverOptions`), bounded for thousand-node TSPs: one run of 30 trials, 6
candidates, no ascent, no final re-solve (docs/BENCHMARKS.md has what each costs and buys)."""


def _solve_cost(segments: int) -> float:
    """What one GTSP of `segments` costs, in solves of 500: the Dubins matrix, the TSP's text and LKH's moves
    grow as the square of the segments; a small solve costs about 3 % of a 500-segment one in fixed work."""
    return 0.03 + (segments / 500.0) ** 2


def _bound_cost(segments: int) -> float:
    """What a combination costs when its matrix and endpoint-matching bound spare the LKH solve (about a
    quarter of `_solve_cost`)."""
    return 0.01 + 0.25 * (segments / 500.0) ** 2


def descent_options(options: SolverOptions) -> SolverOptions:
    """The options the descent solves with: LKH's effort bounded (`DESCENT_LKH`), the rest as given."""
    return dataclasses.replace(options, **DESCENT_LKH)


class _Gate:
    """Which combinations the descent solves: not solved before, within `MAX_SEGMENTS`, able to win by the
    grid bound where there is one (`bound`), at most `limit` per region and pass, paid from `DESCENT_BUDGET`
    (a combination that its matching bound spares costs only `_bound_cost`). Reports progress in solves."""

    def __init__(self, problem: Problem, first: tuple[float, ...], progress: Progress | None):
        self.problem = problem
        self.progress = progress
        self.seen = {first}
        self.segments = {first: self.count(first)}
        self.budget = DESCENT_BUDGET - _solve_cost(self.segments[first])
        self.planned = max(1, math.floor(DESCENT_BUDGET / _solve_cost(self.segments[first])))
        self.solved = 1
        self.bound: Callable[[tuple[float, ...]], float] | None = None
        self.limit = math.inf

    def count(self, combo: tuple[float, ...]) -> int:
        return sum(self.problem.region_segments(i, h).count for i, h in enumerate(combo))

    def admit(self, combos: list[tuple[float, ...]], best: Incumbent) -> list[tuple[float, ...]]:
        out: list[tuple[float, ...]] = []
        for combo in combos:
            if len(out) >= self.limit:
                break
            if combo in self.seen or (self.bound is not None and self.bound(combo) >= best.length_m):
                continue
            k = self.count(combo)
            if k > MAX_SEGMENTS or _solve_cost(k) > self.budget:
                continue
            self.seen.add(combo)
            self.segments[combo] = k
            self.budget -= _solve_cost(k)
            out.append(combo)
        return out

    def settle(self, combos: list[tuple[float, ...]], results: list[tuple[float, Tour] | None]) -> None:
        for combo, result in zip(combos, results, strict=True):
            if result is None:
                k = self.segments[combo]
                self.budget += _solve_cost(k) - _bound_cost(k)
        self.solved += len(combos)
        self.report()

    def report(self, done: bool = False) -> None:
        if self.progress:
            self.progress(self.planned if done else min(self.solved, self.planned), self.planned)


def descent(
    problem: Problem,
    step_deg: float = 5.0,
    refine_step_deg: float = 1.0,
    workers: int = 2,
    progress: Progress | None = None,
) -> SearchResult:
    """The search for instances too large for `bounded` (`choose_search`): lazily, one combination's GTSP at a
    time, never all headings' Dubins blocks at once.

    A separable lower bound (`_HeadingBounds`) ranks each region's grid headings on its own. The descent
    starts from every region's best-bound heading and moves one region's heading at a time among its
    `DESCENT_TRIES` best-bound grid headings that can still win, then refines on the finer grid as `bounded`
    does. Each combination is solved with LKH at a bounded effort (`descent_options`) unless its
    endpoint-matching bound shows it cannot win, all within `DESCENT_BUDGET` (`_Gate`). No proof of
    optimality: the result records the endpoint-matching bound at its headings and the grid's lower bound.
    """
    t0 = time.perf_counter()
    problem = dataclasses.replace(problem, options=descent_options(problem.options))
    grid = heading_grid(step_deg)
    table = _HeadingBounds(problem, grid)
    index = {h: a for a, h in enumerate(grid.tolist())}
    first = tuple(float(grid[a]) for a in table.start_headings(MAX_SEGMENTS))
    gate = _Gate(problem, first, progress)

    def grid_moves(region: int, heading: float) -> list[float]:
        return [float(grid[a]) for a in table.ranked[region] if grid[a] != heading]

    with _Pool(problem, workers) as pool:
        best = Incumbent(*pool.map([first])[0], first)
        gate.report()
        gate.bound, gate.limit = (lambda combo: table.bound(tuple(index[h] for h in combo))), DESCENT_TRIES
        best, _ = _descend(pool, best, grid_moves, gate)
        gate.bound, gate.limit = None, math.inf
        best, _ = _refine(pool, best, step_deg, refine_step_deg, gate)
    inst, d = problem.instance(best.headings)
    matching = float(inst.segment_lengths.sum()) + matching_bound(d)
    gate.report(done=True)
    return SearchResult(best.headings, best.tour, best.length_m, "descent", step_deg, len(grid) ** len(first),
                        gate.solved, time.perf_counter() - t0, lower_bound_m=matching,
                        grid_lower_bound_m=table.lowest())


class _HeadingBounds:
    """Per region and grid heading, a lower bound on what the region adds to any tour that flies it at that
    heading: its coverage, plus half the cheapest free edge of each of its segment endpoints (in the endpoint
    form every endpoint has one edge besides its own segment; `matching_bound`).

    An endpoint's free edge goes to another endpoint of its region (Dubins lengths to its `_NEIGHBOURS`
    nearest, the straight-line distance to the next nearest standing in for the rest: no Dubins path is
    shorter than the straight line), to S or E (Dubins), or to another region, for which the straight-line
    distance to the hull of that region's endpoints over all grid headings stands in. A combination's bound
    is the sum over its regions plus half S's and E's cheapest edges: separable, so each region's headings are
    ranked on their own and the best combination by the bound is every region's best. Costs stay O(segments)
    per region and heading.
    """

    _NEIGHBOURS = 8

    def __init__(self, problem: Problem, grid: np.ndarray):
        n, g = len(problem.regions), len(grid)
        radius = problem.turn_radius_m
        segs = [[problem.region_segments(i, h) for h in grid] for i in range(n)]
        self.counts = np.array([[s.count for s in per] for per in segs])
        hulls = [shapely.MultiPoint(np.vstack([np.vstack([s.p1, s.p2]) for s in per])).convex_hull for per in segs]
        self.region = np.zeros((n, g))
        s_min = e_min = math.inf
        for i in range(n):
            for a in range(g):
                entries, exits = cells_of(segs[i][a])
                twin = np.arange(len(entries)) ^ 1
                leave = exits[twin]  # the pose flying out of the segment at each endpoint
                xy = entries[:, :2]
                to_s = length_matrix(problem.start[None], entries, radius)[0]
                to_e = length_matrix(leave, problem.end[None], radius)[:, 0]
                cheapest = np.minimum(np.minimum(to_s, to_e), self._own(xy, leave, entries, twin, radius))
                for j in range(n):
                    if j != i:
                        cheapest = np.minimum(cheapest, shapely.distance(hulls[j], shapely.points(xy)))
                self.region[i, a] = segs[i][a].lengths.sum() + 0.5 * cheapest.sum()
                s_min, e_min = min(s_min, to_s.min()), min(e_min, to_e.min())
        self.constant = 0.5 * (s_min + e_min)
        self.ranked = np.argsort(self.region, axis=1, kind="stable")

    def _own(self, xy: np.ndarray, leave: np.ndarray, entries: np.ndarray, twin: np.ndarray, radius: float
             ) -> np.ndarray:
        """Each endpoint's cheapest free edge to another endpoint of its own region (a lower bound)."""
        m = len(xy)
        if m <= 2:
            return np.full(m, np.inf)
        k = min(m, self._NEIGHBOURS + 2)
        dist, near = cKDTree(xy).query(xy, k=k)
        me = np.arange(m)[:, None]
        other = (near != me) & (near != twin[:, None])
        x, y = np.broadcast_to(me, near.shape)[other], near[other]
        free = np.minimum(pair_lengths(leave[x], entries[y], radius), pair_lengths(leave[y], entries[x], radius))
        own = np.full(m, np.inf)
        np.minimum.at(own, x, free)
        return own if k == m else np.minimum(own, dist[:, -1])

    def bound(self, combo: tuple[int, ...]) -> float:
        """Lower bound on the length of every tour of the grid combination (heading indices)."""
        return float(self.region[np.arange(len(combo)), combo].sum() + self.constant)

    def lowest(self) -> float:
        """Lower bound on the length of every tour of every grid combination."""
        return float(self.region.min(axis=1).sum() + self.constant)

    def segments(self, combo: tuple[int, ...]) -> int:
        return int(self.counts[np.arange(len(combo)), combo].sum())

    def start_headings(self, max_segments: int) -> np.ndarray:
        """Every region's best-bound heading; each region's fewest-segment one instead if those are too many."""
        best = self.ranked[:, 0]
        if self.segments(tuple(best)) <= max_segments:
            return best
        return np.lexsort((self.region, self.counts), axis=1)[:, 0]


class _Blocks:
    """Dubins costs between all cells of all (region, grid heading) pairs: the raw material of the bounds
    and of every grid combination's cost matrix, computed once per search.

    Cells are numbered region by region, heading by heading, two per segment (so a cell's twin is c ^ 1).
    A combination's cost matrix is cut out of one big matrix, not recomputed. The bounds work on the
    endpoint form (`matching_bound`): every segment endpoint, S and E has one free edge in a tour.
    """

    def __init__(self, problem: Problem, grid: np.ndarray):
        n = len(problem.regions)
        g = len(grid)
        radius = problem.turn_radius_m
        self.n, self.g = n, g
        segs = [[problem.region_segments(i, h) for h in grid] for i in range(n)]
        self.sizes = [np.array([s.count for s in per]) for per in segs]
        self.coverage = [np.array([s.lengths.sum() for s in per]) for per in segs]
        counts = np.concatenate(self.sizes)
        first = 2 * np.concatenate([[0], np.cumsum(counts)])
        self.first = first.reshape(-1)  # first cell of (region i, heading a) at index i * g + a
        entries, exits = zip(*(cells_of(s) for per in segs for s in per), strict=True)
        entries, exits = np.concatenate(entries), np.concatenate(exits)
        cells = len(entries)
        d = length_matrix(exits, entries, radius)
        same = np.arange(cells) // 2
        d[same[:, None] == same[None, :]] = np.inf
        self.d = d
        self.start = length_matrix(problem.start[None], entries, radius)[0]
        self.end = length_matrix(exits, problem.end[None], radius)[:, 0]
        twin = np.arange(cells) ^ 1
        free = d[twin]
        self.free = np.minimum(free, free.T)  # endpoint X–Y: exit at X (cell twin X), enter at Y (cell Y)
        self.free_end = self.end[twin]

    def _cells(self, region: int, heading: int) -> np.ndarray:
        k = region * self.g + heading
        return np.arange(self.first[k], self.first[k + 1])

    def _region_cells(self, region: int) -> slice:
        return slice(self.first[region * self.g], self.first[(region + 1) * self.g])

    def instance(self, combo: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, float]:
        """Cost matrix (as `cost_matrix`), cluster regions and coverage length of a grid combination."""
        idx = np.concatenate([self._cells(i, a) for i, a in enumerate(combo)])
        n = len(idx)
        d = np.empty((n + 1, n + 1))
        d[:n, :n] = self.d[np.ix_(idx, idx)]
        d[n, :n] = self.start[idx]
        d[:n, n] = self.end[idx]
        d[n, n] = np.inf
        cluster_region = np.concatenate([np.full(self.sizes[i][a], i) for i, a in enumerate(combo)])
        coverage = float(sum(self.coverage[i][a] for i, a in enumerate(combo)))
        return d, cluster_region, coverage

    def endpoint_bounds(self) -> np.ndarray:
        """Coverage + half of every endpoint's (and S's and E's) cheapest free edge, for every combination
        at once: shape (g,) * n."""
        n, g = self.n, self.g
        total = np.zeros((g,) * n)
        s_cost = np.full((g,) * n, np.inf)
        e_cost = np.full((g,) * n, np.inf)
        for i in range(n):
            shape_i = [1] * n
            shape_i[i] = g
            total = total + self.coverage[i].reshape(shape_i)
            s_i = np.array([self.start[self._cells(i, a)].min() for a in range(g)])
            e_i = np.array([self.free_end[self._cells(i, a)].min() for a in range(g)])
            s_cost = np.minimum(s_cost, s_i.reshape(shape_i))
            e_cost = np.minimum(e_cost, e_i.reshape(shape_i))
            others = [j for j in range(n) if j != i]
            for a in range(g):
                cols = self._cells(i, a)
                own = self.free[np.ix_(cols, cols)].copy()
                own[np.arange(len(cols)), cols - cols[0]] = np.inf
                own[np.arange(len(cols)), (cols ^ 1) - cols[0]] = np.inf
                per = np.minimum(own.min(axis=0), np.minimum(self.start[cols], self.free_end[cols]))
                per = np.broadcast_to(per, (g,) * (n - 1) + (len(per),)).copy()
                for pos, j in enumerate(others):
                    rows = self._region_cells(j)
                    block = self.free[rows, cols[0]:cols[-1] + 1]
                    starts = self.first[j * g:(j + 1) * g] - self.first[j * g]
                    from_j = np.minimum.reduceat(block, starts, axis=0)
                    shape = [1] * (n - 1) + [block.shape[1]]
                    shape[pos] = g
                    per = np.minimum(per, from_j.reshape(shape))
                index = [slice(None)] * n
                index[i] = a
                total[tuple(index)] += 0.5 * per.sum(axis=-1)
        return total + 0.5 * (s_cost + e_cost)
