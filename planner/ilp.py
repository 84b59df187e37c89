"""Exact baseline (thesis §4.2): the Noon-Bean ATSP as the DFJ integer program, solved with HiGHS.

Binary x_ij for every ordered pair of nodes, one edge into and one out of every node (4.5-4.7),
the 2-cycle cuts x_ij + x_ji ≤ 1 up front (4.9), and the subtour cuts (4.8) added lazily: solve,
find the cycles of the solution, forbid each, solve again, until the solution is one tour. The
thesis used CPLEX; HiGHS is the open replacement. The constant that every Noon-Bean tour pays is
taken out of the objective, so HiGHS's gaps are in metres of real path.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace

import highspy
import numpy as np

from planner.gtsp import Tour, decode_atsp_tour, noon_bean

_ABS_GAP_M = 1e-3


@dataclass(frozen=True)
class IlpResult:
    tour: Tour | None
    """The best tour found (None if the time ran out before the first one)."""
    proven_optimal: bool
    lower_bound_m: float
    """A proven lower bound on the turning length."""
    iterations: int
    elapsed_s: float

    @property
    def gap(self) -> float:
        """(best − bound) / best: 0 when proven optimal."""
        return float("inf") if self.tour is None or self.tour.gap is None else self.tour.gap


def solve_ilp(
    d: np.ndarray,
    cluster_region: np.ndarray,
    no_reentry: bool = False,
    time_limit_s: float = 60.0,
    warm_start: Tour | None = None,
) -> IlpResult:
    """Optimal GTSP tour via the DFJ ILP on the Noon-Bean matrix, within `time_limit_s` of wall time."""
    t0 = time.perf_counter()
    n = d.shape[0]
    cost, offset = noon_bean(d, cluster_region, no_reentry)
    rows, cols = np.nonzero(~np.eye(n, dtype=bool))
    index = -np.ones((n, n), dtype=np.int64)
    index[rows, cols] = np.arange(len(rows))
    with _stdout_silenced():
        h = highspy.Highs()
    h.silent()
    h.setOptionValue("mip_abs_gap", _ABS_GAP_M)
    h.setOptionValue("mip_rel_gap", 0.0)
    h.setOptionValue("threads", 1)
    inf = highspy.kHighsInf
    h.addCols(len(rows), cost[rows, cols], np.zeros(len(rows)), np.ones(len(rows)), 0, [], [], [])
    h.changeColsIntegrality(len(rows), np.arange(len(rows), dtype=np.int32),
                            np.full(len(rows), highspy.HighsVarType.kInteger))
    h.changeObjectiveOffset(-offset)
    for node in range(n):
        for edges in (index[node][index[node] >= 0], index[:, node][index[:, node] >= 0]):
            h.addRow(1.0, 1.0, len(edges), edges.astype(np.int32), np.ones(len(edges)))
    i, j = np.triu_indices(n, 1)
    for a, b in zip(index[i, j], index[j, i], strict=True):
        h.addRow(-inf, 1.0, 2, np.array([a, b], dtype=np.int32), np.ones(2))
    if warm_start is not None:
        edges = _tour_edges(warm_start, n, index)
        h.setSolution(len(edges), edges, np.ones(len(edges)))
    best: Tour | None = None
    bound = 0.0
    iterations = 0
    while True:
        remaining = time_limit_s - (time.perf_counter() - t0)
        if remaining <= 0:
            break
        h.setOptionValue("time_limit", remaining)
        h.run()
        iterations += 1
        info = h.getInfo()
        bound = max(bound, info.mip_dual_bound)
        status = h.getModelStatus()
        if info.primal_solution_status != 2:  # no feasible solution this round
            break
        x = np.asarray(h.getSolution().col_value)
        successor = np.full(n, -1)
        chosen = x > 0.5
        successor[rows[chosen]] = cols[chosen]
        cycles = _cycles(successor)
        if len(cycles) == 1:
            tour = _decode(d, successor)
            if best is None or tour.turn_length < best.turn_length:
                best = tour
            proven = status == highspy.HighsModelStatus.kOptimal
            bound = tour.turn_length if proven else bound
            return IlpResult(_with_proof(best, proven, bound), proven, bound, iterations, time.perf_counter() - t0)
        for cycle in cycles:
            members = np.array(cycle)
            edges = index[np.ix_(members, members)]
            edges = edges[edges >= 0]
            h.addRow(-inf, len(cycle) - 1.0, len(edges), edges.astype(np.int32), np.ones(len(edges)))
        if status != highspy.HighsModelStatus.kOptimal:
            break
    if best is None and warm_start is not None:
        best = warm_start
    return IlpResult(_with_proof(best, False, bound) if best else None, False, bound, iterations,
                     time.perf_counter() - t0)


def _with_proof(tour: Tour, proven: bool, bound: float) -> Tour:
    gap = max(0.0, (tour.turn_length - bound) / max(tour.turn_length, 1e-9))
    return replace(tour, proven_optimal=proven, gap=0.0 if proven else gap)


@contextlib.contextmanager
def _stdout_silenced() -> Iterator[None]:
    """HiGHS prints its banner on stdout when constructed, before any option can stop it."""
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _cycles(successor: np.ndarray) -> list[list[int]]:
    seen = np.zeros(len(successor), dtype=bool)
    out = []
    for start in range(len(successor)):
        if seen[start]:
            continue
        cycle, node = [], start
        while not seen[node]:
            seen[node] = True
            cycle.append(node)
            node = int(successor[node])
        out.append(cycle)
    return out


def _decode(d: np.ndarray, successor: np.ndarray) -> Tour:
    depot = len(successor) - 1
    nodes, node = [], int(successor[depot])
    while node != depot:
        nodes.append(node)
        node = int(successor[node])
    return decode_atsp_tour(d, nodes)


def _tour_edges(tour: Tour, n: int, index: np.ndarray) -> np.ndarray:
    """Column indices of the Noon-Bean edges a GTSP tour uses (for a warm start)."""
    depot = n - 1
    path = [depot]
    for cell in tour.cells():
        path += [cell, cell ^ 1]
    path.append(depot)
    return np.array([index[a, b] for a, b in itertools.pairwise(path)], dtype=np.int32)
