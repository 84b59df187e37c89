"""Cells, the Dubins distance matrix, and the GTSP over it (thesis §4.1.3-4.1.4).

Every segment gives a cluster of two cells (its two flying directions): cell 2k flies segment k from p1
to p2, cell 2k+1 from p2 to p1. The tour starts at the start pose, visits one cell of every cluster and
ends at the end pose. The thesis closes it with a zero-cost edge end → start; here that edge is
contracted, so start and end are one depot node (the last one) whose out-edges leave the start pose and
whose in-edges reach the end pose — the same tours and costs, and no forbidden edges are needed.

LKH (elkai) solves it in one of two equivalent forms: the thesis's Noon-Bean ATSP, or a symmetric TSP
on segment endpoints that LKH solves faster and more reliably (docs/BENCHMARKS.md has the numbers), with
candidate lists long enough to hold the start and end edges (`_symmetric_settings`). A
second big-M on edges between regions makes the best tour cover each region contiguously
(`no_reentry`). `solve_exact` (Held-Karp over clusters) is the exact reference for small instances.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import lap
import numpy as np
from elkai import _elkai

from planner.dubins import length_matrix
from planner.errors import InputError
from planner.geometry import Pose
from planner.segments import RegionSegments

_LKH_MAX_EDGE = 10_000_000  # LKH multiplies costs by PRECISION (100) in 32-bit ints: stay well below


@dataclass(frozen=True)
class Instance:
    """One heading combination's GTSP: cells of all clusters, their regions, start and end."""

    entries: np.ndarray  # (2K, 3) entry pose of each cell
    exits: np.ndarray  # (2K, 3) exit pose of each cell
    cluster_region: np.ndarray  # (K,) region index of each cluster
    segment_lengths: np.ndarray  # (K,)
    start: Pose
    end: Pose

    @property
    def clusters(self) -> int:
        return len(self.cluster_region)


@dataclass(frozen=True)
class Tour:
    """A GTSP solution: clusters in visiting order and whether each is flown p2 → p1."""

    order: tuple[int, ...]
    reverse: tuple[bool, ...]
    turn_length: float
    proven_optimal: bool | None = None
    """True when an exact solver proved it optimal, False when it ran out of time, None for LKH."""
    gap: float | None = None
    """Relative gap to the proven lower bound (exact solvers)."""

    def cells(self) -> list[int]:
        return [2 * k + int(r) for k, r in zip(self.order, self.reverse, strict=True)]


def cells_of(segments: RegionSegments) -> tuple[np.ndarray, np.ndarray]:
    """Entry and exit poses (2k, 3) of the cells of one region's segments, interleaved per segment."""
    k = segments.count
    rho = segments.heading if segments.segment_headings is None else segments.segment_headings
    entries = np.empty((2 * k, 3))
    exits = np.empty((2 * k, 3))
    entries[0::2, :2], exits[0::2, :2] = segments.p1, segments.p2
    entries[1::2, :2], exits[1::2, :2] = segments.p2, segments.p1
    entries[0::2, 2] = exits[0::2, 2] = rho
    entries[1::2, 2] = exits[1::2, 2] = rho + math.pi
    return entries, exits


def build_instance(region_segments: list[RegionSegments], start: Pose, end: Pose) -> Instance:
    parts = [cells_of(s) for s in region_segments]
    return Instance(
        entries=np.concatenate([p[0] for p in parts]),
        exits=np.concatenate([p[1] for p in parts]),
        cluster_region=np.concatenate([np.full(s.count, s.region) for s in region_segments]),
        segment_lengths=np.concatenate([s.lengths for s in region_segments]),
        start=start,
        end=end,
    )


def cost_matrix(inst: Instance, radius: float) -> np.ndarray:
    """Dubins lengths (2K+1, 2K+1): cell exit → cell entry; the depot (last) row leaves the start pose,
    its column reaches the end pose. Edges inside a cluster and the diagonal are +inf."""
    n = 2 * inst.clusters
    d = np.full((n + 1, n + 1), np.inf)
    d[:n, :n] = length_matrix(inst.exits, inst.entries, radius)
    d[n, :n] = length_matrix(inst.start.as_array()[None], inst.entries, radius)[0]
    d[:n, n] = length_matrix(inst.exits, inst.end.as_array()[None], radius)[:, 0]
    pair = np.arange(n) // 2
    d[:n, :n][pair[:, None] == pair[None, :]] = np.inf
    return d


def tour_length(d: np.ndarray, cells: list[int]) -> float:
    """Turning length of a tour given as cells in visiting order (depot implied at both ends)."""
    depot = d.shape[0] - 1
    path = [depot, *cells, depot]
    return float(sum(d[a, b] for a, b in itertools.pairwise(path)))


def _node_regions(cluster_region: np.ndarray) -> np.ndarray:
    return np.append(np.repeat(cluster_region, 2), -1)


def _region_penalty(cluster_region: np.ndarray) -> np.ndarray:
    """1 on every edge that changes region (the depot is a region of its own), else 0."""
    r = _node_regions(cluster_region)
    return (r[:, None] != r[None, :]).astype(float)


def _feasible_length(d: np.ndarray) -> float:
    """Turning length of one tour that covers each region contiguously: an upper bound for big-M values."""
    return tour_length(d, list(range(0, d.shape[0] - 1, 2)))


def noon_bean(d: np.ndarray, cluster_region: np.ndarray, no_reentry: bool) -> tuple[np.ndarray, float]:
    """The thesis's ATSP: Noon-Bean on the cell matrix. Returns it and the constant every
    cluster-contiguous tour pays on top of its length.

    Within each cluster the two cells are joined by zero-cost edges both ways, and each cell's out-edges
    to other clusters take the other cell's row plus M1: a tour entering a cluster at a cell crosses to
    the twin at no cost and leaves with the first cell's exit cost. Any tour that splits a cluster pays
    M1 once more, and M1 exceeds any saving that could buy.
    """
    n = d.shape[0] - 1
    k = n // 2
    w, transitions = _penalised(d, cluster_region, no_reentry)
    m1 = _feasible_length(d) + 1.0 + transitions
    out = w[_twin(n + 1)] + m1
    out[n] = w[n]
    pair = np.arange(n) // 2
    out[:n, :n][pair[:, None] == pair[None, :]] = 0.0
    np.fill_diagonal(out, 0.0)
    return out, k * m1 + transitions


def endpoint_tsp(d: np.ndarray, cluster_region: np.ndarray, no_reentry: bool) -> tuple[np.ndarray, float]:
    """A symmetric TSP equivalent to the GTSP, on segment endpoints; returns it and its constant.

    Node 2k is segment k's p1, 2k+1 its p2, then start S and end E. Leaving endpoint X means flying out of
    its segment there, entering Y flying in, so the edge X–Y costs the Dubins length from the cell that
    exits at X to the cell that enters at Y — and the same from Y to X, because a Dubins path flown
    backwards is a Dubins path from the reversed goal to the reversed start. A segment's two endpoints
    and S–E (the thesis's zero-cost end → start edge) must be tour edges: all other edges carry M.
    This is the same problem as the Noon-Bean ATSP, but LKH meets it as a symmetric one, where the many
    equal-cost reversed runs of segments are single moves instead of deep asymmetric exchanges.
    """
    n = d.shape[0] - 1
    k = n // 2
    w, transitions = _penalised(d, cluster_region, no_reentry)
    m = _feasible_length(d) + 1.0 + transitions
    sym = _endpoint_costs(w) + m
    sym[_forced(n)] = 0.0
    return np.minimum(sym, sym.T), (k + 1) * m + transitions


def _endpoint_costs(w: np.ndarray) -> np.ndarray:
    """Cost of every edge X–Y between segment endpoints, S and E (see `endpoint_tsp`), before big-Ms."""
    n = w.shape[0] - 1
    sym = np.zeros((n + 2, n + 2))
    twin = _twin(n)
    sym[:n, :n] = w[twin][:, :n]
    sym[n, :n] = sym[:n, n] = w[n, :n]
    sym[n + 1, :n] = sym[:n, n + 1] = w[twin, n]
    return sym


def _forced(n: int) -> np.ndarray:
    """Mask of the edges every endpoint tour takes (each segment, S–E) and of the diagonal."""
    forced = np.eye(n + 2, dtype=bool)
    forced[np.arange(0, n, 2), np.arange(1, n, 2)] = forced[np.arange(1, n, 2), np.arange(0, n, 2)] = True
    forced[n, n + 1] = forced[n + 1, n] = True
    return forced


def matching_bound(d: np.ndarray) -> float:
    """A lower bound on the turning length of every tour (re-entries allowed, so also without them).

    In the endpoint form each endpoint, S and E has exactly one edge besides its forced one, so a tour's
    free edges are a perfect matching; subtours allowed, half the cheapest assignment on the free-edge
    costs bounds that matching from below. It keeps what the cluster-level bounds lose: a segment is
    entered at one end and left at the other.
    """
    n = d.shape[0] - 1
    free = _endpoint_costs(np.where(np.isfinite(d), d, 0.0))
    free = np.minimum(free, free.T)
    free[_forced(n)] = 1e12
    _, cols, _ = lap.lapjv(free, extend_cost=False)
    return float(free[np.arange(n + 2), cols].sum() / 2.0)


def _twin(size: int) -> np.ndarray:
    """Index permutation swapping 2k ↔ 2k+1 below `size` (an odd last index stays in place)."""
    out = np.arange(size)
    top = size - size % 2
    out[0:top:2] += 1
    out[1:top:2] -= 1
    return out


def _penalised(d: np.ndarray, cluster_region: np.ndarray, no_reentry: bool) -> tuple[np.ndarray, float]:
    """The matrix with M2 on every region change when re-entries are prohibited, and what the best tour
    pays for its unavoidable changes (start → first region, between regions, last region → end)."""
    w = np.where(np.isfinite(d), d, 0.0)
    if not no_reentry:
        return w, 0.0
    m2 = _feasible_length(d) + 1.0
    return w + m2 * _region_penalty(cluster_region), (len(set(cluster_region.tolist())) + 1) * m2


FORMULATIONS = ("symmetric", "noon-bean")


def solve_lkh(
    d: np.ndarray,
    cluster_region: np.ndarray,
    no_reentry: bool = False,
    formulation: str = "symmetric",
    runs: int = 3,
    max_trials: int = 300,
    seed: int = 1,
    lkh_defaults: bool = False,
    max_candidates: int | None = None,
    ascent: bool = True,
) -> Tour:
    """GTSP by LKH on either formulation (see `endpoint_tsp` and `noon_bean`). Costs go to LKH as
    integers in decimetres (coarser if a big-M would overflow LKH's 32-bit costs). `lkh_defaults` gives the
    symmetric form LKH's own candidate and move settings instead of `_symmetric_settings`, to measure what
    those buy (`harness bench lkh`). For the descent's large instances: `max_candidates` caps the symmetric
    form's candidate lists (k + 1 candidates make every 3-opt move search hundreds of edges), and `ascent`
    False skips LKH's subgradient ascent (α-candidates from the plain 1-tree), which costs O(n²) per iteration
    on a thousand nodes."""
    n = d.shape[0] - 1
    if n == 2:
        return _single_cluster(d)
    if formulation == "noon-bean":
        matrix, _ = noon_bean(d, cluster_region, no_reentry)
        nodes = _lkh(matrix, "ATSP", runs, max_trials, seed)
        at = nodes.index(n)
        return decode_atsp_tour(d, nodes[at + 1:] + nodes[:at])
    if formulation == "symmetric":
        matrix, _ = endpoint_tsp(d, cluster_region, no_reentry)
        settings = ("" if lkh_defaults else _symmetric_settings(cluster_region, max_candidates)) + (
            "" if ascent else "SUBGRADIENT = NO\n")
        return decode_endpoint_tour(d, _lkh(matrix, "TSP", runs, max_trials, seed, settings))
    raise ValueError(f"unknown formulation {formulation!r}; known: {', '.join(FORMULATIONS)}")


def _symmetric_settings(cluster_region: np.ndarray, max_candidates: int | None = None) -> str:
    """LKH parameters for the endpoint TSP: k + 1 candidate edges per node (k = segments of the largest
    region, at least LKH's default 5), searched with 3-opt moves.

    LKH only adds candidate edges in its moves, and by default keeps the 5 α-nearest. An endpoint's
    α-nearest are its twin, then the same-side ends of its region's other k − 1 segments (the U-turns), and
    only then the start and end: with k = 7 they come 8th. Where the optimal tour starts or ends at a
    segment whose depot edge is not among the depot's own few α-nearest either, LKH stuck 1.5-2.7 % above
    the ILP, and more effort did not cure it (at 10 runs x 1000 trials still on 2 of 8 and 5 of 6 seeds;
    docs/EXPERIMENTS.md). k + 1 candidates make those edges reachable; 3-opt moves keep the longer lists
    affordable (docs/BENCHMARKS.md).
    """
    k = int(np.bincount(cluster_region).max())
    candidates = max(5, k + 1) if max_candidates is None else min(max(5, k + 1), max_candidates)
    return f"MAX_CANDIDATES = {candidates}\nMOVE_TYPE = 3\n"


def _lkh(matrix: np.ndarray, kind: str, runs: int, max_trials: int, seed: int, settings: str = "") -> list[int]:
    scale = min(10.0, _LKH_MAX_EDGE / matrix.max())
    weights = np.rint(matrix * scale).astype(np.int64)
    problem = (
        f"TYPE : {kind}\nDIMENSION : {len(matrix)}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
        "EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n"
        + "\n".join(" ".join(map(str, row)) for row in weights)
        + "\nEOF\n"
    )
    params = f"PROBLEM_FILE = :stdin:\nRUNS = {runs}\nMAX_TRIALS = {max_trials}\nSEED = {seed}\n{settings}"
    return [i - 1 for i in _elkai.solve_problem(params, problem)]


def decode_atsp_tour(d: np.ndarray, nodes: list[int]) -> Tour:
    """Noon-Bean tour (cells after the depot) → GTSP tour: each cluster's first-visited cell is flown."""
    if len(nodes) % 2:
        raise RuntimeError("ATSP tour has an odd number of cells")
    if any(a // 2 != b // 2 for a, b in zip(nodes[0::2], nodes[1::2], strict=True)):
        raise RuntimeError("ATSP tour split a cluster: the big-M of the Noon-Bean transformation is too small")
    return _tour(d, nodes[0::2])


def decode_endpoint_tour(d: np.ndarray, nodes: list[int]) -> Tour:
    """Endpoint tour → GTSP tour: walk from S away from E; each segment is entered at its first endpoint."""
    n = d.shape[0] - 1
    at = nodes.index(n)
    walk = nodes[at:] + nodes[:at]
    if walk[1] == n + 1:
        walk = [walk[0], *walk[:0:-1]]
    inner = walk[1:-1]
    if walk[-1] != n + 1 or any(a // 2 != b // 2 for a, b in zip(inner[0::2], inner[1::2], strict=True)):
        raise RuntimeError("endpoint tour left out a segment or the start-end edge: its big-M is too small")
    return _tour(d, inner[0::2])


def _tour(d: np.ndarray, cells: list[int]) -> Tour:
    return Tour(tuple(c // 2 for c in cells), tuple(bool(c % 2) for c in cells), tour_length(d, cells))


def _single_cluster(d: np.ndarray) -> Tour:
    costs = [tour_length(d, [c]) for c in (0, 1)]
    c = int(np.argmin(costs))
    return Tour((0,), (bool(c),), costs[c])


EXACT_MAX_CLUSTERS = 18
AUTO_EXACT_MAX_CLUSTERS = 14
"""`solve_exact` takes at most 18 segments (its table is 2^K x 2K); the "auto" solver uses it up to 14,
where one solve costs milliseconds, and LKH above."""
_HK_CHUNK = 1 << 21  # elements per vectorised step: bounds the temporary arrays to ~16 MB


@functools.cache
def _subset_steps(k: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Held-Karp's steps for k clusters, by subset size ≥ 2: (set, set without cluster j, j) triples."""
    bits = 1 << np.arange(k)
    masks = np.arange(1 << k)
    member = (masks[:, None] & bits[None, :]) != 0
    size = member.sum(axis=1)
    steps = []
    for n in range(2, k + 1):
        sets = masks[size == n]
        rows, js = np.nonzero(member[sets])
        steps.append((sets[rows], sets[rows] ^ bits[js], js))
    return steps


def solve_exact(d: np.ndarray, cluster_region: np.ndarray, no_reentry: bool = False) -> Tour:
    """Optimal GTSP tour by Held-Karp dynamic programming over subsets of clusters (K ≤ 18).

    The table cost[S, c] (cheapest path from the depot through the clusters of S ending at cell c) is
    filled one subset size at a time, each size in a few whole-array steps: a set S reached at cell c of
    cluster j comes from S minus j at any cell.
    """
    n = d.shape[0] - 1
    k = n // 2
    if k > EXACT_MAX_CLUSTERS:
        raise InputError(f"the exact solver (Held-Karp) is exponential: it takes at most {EXACT_MAX_CLUSTERS} "
                         f"segments, this problem has {k} (use --solver auto or lkh)")
    if k == 1:
        return _single_cluster(d)
    w = d.copy()
    if no_reentry:
        w = w + (_feasible_length(d) + 1.0) * _region_penalty(cluster_region)
    depot = n
    inner = w[:n, :n]
    cost = np.full((1 << k, n), np.inf)
    parent = np.full((1 << k, n), -1, dtype=np.int8)
    bits = 1 << np.arange(k)
    cost[bits, 2 * np.arange(k)] = w[depot, 0:n:2]
    cost[bits, 2 * np.arange(k) + 1] = w[depot, 1:n:2]
    for targets, prev, js in _subset_steps(k):
        step = max(1, _HK_CHUNK // (2 * n))
        for lo in range(0, len(targets), step):
            t, j = targets[lo:lo + step], js[lo:lo + step]
            before = cost[prev[lo:lo + step]]
            for side in (0, 1):
                cell = 2 * j + side
                total = before + inner[:, cell].T
                best_from = total.argmin(axis=1)
                cost[t, cell] = total[np.arange(len(t)), best_from]
                parent[t, cell] = best_from
    full = (1 << k) - 1
    cell = int((cost[full] + w[:n, depot]).argmin())
    cells = []
    mask = full
    while cell >= 0:
        cells.append(cell)
        prev_cell = int(parent[mask, cell])
        mask &= ~(1 << (cell // 2))
        cell = prev_cell
    cells.reverse()
    return Tour(tuple(c // 2 for c in cells), tuple(bool(c % 2) for c in cells), tour_length(d, cells), True, 0.0)
