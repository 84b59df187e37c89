"""A heading combination's Dubins cost matrix assembled from blocks kept between combinations (issue 10, Scale).

A combination's matrix (`gtsp.cost_matrix`) is made of blocks: each region's own block (its cells against one
another, with its start row and end column) and, for each ordered pair of regions, the block from the first's
cells to the second's. A block depends only on its regions' headings, so a search that moves one region's
heading at a time (the descent) computes afresh only the blocks that touch that region: 15 of 64 at 8 regions.
`length_matrix` is elementwise, so a block is bit for bit the same part of the whole matrix
(tests/planner/test_blocks.py), and plans do not change. (The bounded search's `search._Blocks` holds every
region at every grid heading at once, for its bounds over all combinations; these are for combinations visited
one at a time.)
"""

from __future__ import annotations

import dataclasses
from collections import Counter, OrderedDict
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from scipy.spatial import cKDTree

from planner.dubins import length_matrix
from planner.gtsp import cells_of
from planner.segments import RegionSegments

BLOCK_CACHE_BYTES = 64 << 20
"""Memory each process gives to kept blocks: eight times the 8 MB matrix of a 500-segment combination, so the
blocks of the descent's current combination stay while it tries one region's moves."""

T = TypeVar("T")


def nbytes(value: object) -> int:
    """The bytes of a value's arrays (those of a dataclass's fields, a k-d tree's points and index); small Python
    objects count 0."""
    if isinstance(value, np.ndarray):
        return value.nbytes
    if isinstance(value, cKDTree):
        return value.data.nbytes + value.indices.nbytes
    if dataclasses.is_dataclass(value):
        return sum(nbytes(getattr(value, f.name)) for f in dataclasses.fields(value))
    return 0


class LruBytes:
    """A least-recently-used cache bounded by the bytes of its values (`nbytes`): it never holds more than
    `limit_bytes`; a value larger than that is returned without being kept."""

    def __init__(self, limit_bytes: int):
        self.limit_bytes = limit_bytes
        self.nbytes = 0
        self._items: OrderedDict[Hashable, tuple[object, int]] = OrderedDict()

    def __len__(self) -> int:
        return len(self._items)

    def values(self) -> list[object]:
        return [value for value, _ in self._items.values()]

    def find(self, key: Hashable) -> object | None:
        """The value kept under `key` (now the most recently used), or None."""
        if key not in self._items:
            return None
        self._items.move_to_end(key)
        return self._items[key][0]

    def put(self, key: Hashable, value: T) -> T:
        """Keep `value` under `key` if it fits, the least recently used values leaving to make room; returns it."""
        size = nbytes(value)
        if size <= self.limit_bytes:
            self.nbytes += size
            self._items[key] = (value, size)
            while self.nbytes > self.limit_bytes:
                _, (_, dropped) = self._items.popitem(last=False)
                self.nbytes -= dropped
        return value

    def get(self, key: Hashable, make: Callable[[], T]) -> T:
        """The value kept under `key`, or `make()`'s, kept if it fits."""
        found = self.find(key)
        return found if found is not None else self.put(key, make())  # type: ignore[return-value]


@dataclass(frozen=True)
class Own:
    """One region's cells at one heading and the blocks that involve no other region."""

    entries: np.ndarray  # (2k, 3)
    exits: np.ndarray  # (2k, 3)
    block: np.ndarray  # (2k, 2k) exit → entry, +inf inside a cluster
    start: np.ndarray  # (2k,) the start pose → each entry
    end: np.ndarray  # (2k,) each exit → the end pose
    cheapest: np.ndarray  # (2k,) each endpoint's cheapest free edge inside the region or to S or E
    endpoints: cKDTree  # the segment endpoints, in cell order (cell c enters at endpoint c)


class DubinsBlocks:
    """The blocks of one problem's cost matrices (one start, end and turning radius), kept by bytes (`cache`).

    Keys name a region at a heading (the search's `(region, heading)`); the caller sees to it that one key always
    means the same segments. Pickled empty, so a problem ships to worker processes without its blocks.
    """

    def __init__(self, start: np.ndarray, end: np.ndarray, radius: float, limit_bytes: int = BLOCK_CACHE_BYTES):
        self.start, self.end, self.radius = start, end, radius
        self.cache = LruBytes(limit_bytes)

    def __getstate__(self) -> dict:
        return {"start": self.start, "end": self.end, "radius": self.radius, "limit": self.cache.limit_bytes}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["start"], state["end"], state["radius"], state["limit"])  # type: ignore[misc]

    def own(self, key: Hashable, segments: RegionSegments) -> Own:
        def make() -> Own:
            entries, exits = cells_of(segments)
            m = len(entries)
            # one call: the block, the start row (last row) and the end column (last column)
            full = length_matrix(np.vstack([exits, self.start]), np.vstack([entries, self.end]), self.radius)
            block, start, end = full[:m, :m], full[m, :m].copy(), full[:m, m].copy()
            pair = np.arange(m) // 2
            block[pair[:, None] == pair[None, :]] = np.inf
            twin = np.arange(m) ^ 1
            # endpoint X is left through the cell that exits there (its twin's row) or entered (its own column)
            cheapest = np.minimum.reduce([block.min(axis=1)[twin], end[twin], block.min(axis=0), start])
            return Own(entries, exits, block.copy(), start, end, cheapest, cKDTree(entries[:, :2]))

        return self.cache.get(("own", key), make)

    def _between(self, keys: Sequence[Hashable], owns: Sequence[Own]) -> dict[tuple[int, int], np.ndarray]:
        """Every block between two of the regions, region i's exits to region j's entries, at (i, j). The missing
        ones are computed a row or a column of blocks per `length_matrix` call, the fullest first: after a move
        of one region, its row and its column."""
        blocks: dict[tuple[int, int], np.ndarray] = {}
        missing = set()
        for i, j in ((i, j) for i in range(len(keys)) for j in range(len(keys)) if i != j):
            found = self.cache.find(("between", keys[i], keys[j]))
            if found is None:
                missing.add((i, j))
            else:
                blocks[i, j] = found  # type: ignore[assignment]
        while missing:
            (i, rows), (j, cols) = (Counter(p[0] for p in missing).most_common(1)[0],
                                    Counter(p[1] for p in missing).most_common(1)[0])
            group = sorted(p for p in missing if (p[0] == i if rows >= cols else p[1] == j))
            if rows >= cols:
                parts = np.split(length_matrix(owns[i].exits, np.vstack([owns[b].entries for _, b in group]),
                                               self.radius), np.cumsum([len(owns[b].entries) for _, b in group])[:-1],
                                 axis=1)
            else:
                parts = np.split(length_matrix(np.vstack([owns[a].exits for a, _ in group]), owns[j].entries,
                                               self.radius), np.cumsum([len(owns[a].exits) for a, _ in group])[:-1],
                                 axis=0)
            for (a, b), part in zip(group, parts, strict=True):
                blocks[a, b] = self.cache.put(("between", keys[a], keys[b]), part.copy())
            missing.difference_update(group)
        return blocks

    def _near(self, key_a: Hashable, a: Own, key_b: Hashable, b: Own) -> np.ndarray:
        """Per endpoint of region a, the straight-line distance to region b's nearest endpoint."""
        return self.cache.get(("near", key_a, key_b), lambda: b.endpoints.query(a.entries[:, :2])[0])

    def endpoint_bound(self, keys: Sequence[Hashable], segments: Sequence[RegionSegments]) -> float:
        """A lower bound on the combination's endpoint-matching bound (`gtsp.matching_bound`) that computes no
        block between two regions: half of every endpoint's cheapest free edge (a matching takes one per
        endpoint, S and E), an edge to another region costing its straight-line length, never more than its
        Dubins length. A combination it shows cannot win needs only its regions' own blocks."""
        owns = [self.own(k, s) for k, s in zip(keys, segments, strict=True)]
        total = min(o.start.min() for o in owns) + min(o.end.min() for o in owns)
        for i, (ki, oi) in enumerate(zip(keys, owns, strict=True)):
            cheapest = oi.cheapest
            for j, (kj, oj) in enumerate(zip(keys, owns, strict=True)):
                if j != i:
                    cheapest = np.minimum(cheapest, self._near(ki, oi, kj, oj))
            total += cheapest.sum()
        return 0.5 * float(total)

    def matrix(self, keys: Sequence[Hashable], segments: Sequence[RegionSegments]) -> np.ndarray:
        """The combination's cost matrix, equal to `cost_matrix(build_instance(segments, start, end), radius)`."""
        owns = [self.own(k, s) for k, s in zip(keys, segments, strict=True)]
        between = self._between(keys, owns)
        edges = np.concatenate([[0], np.cumsum([len(o.entries) for o in owns])])
        n = int(edges[-1])
        d = np.empty((n + 1, n + 1))
        for i, oi in enumerate(owns):
            rows = slice(edges[i], edges[i + 1])
            for j in range(len(owns)):
                d[rows, edges[j]:edges[j + 1]] = oi.block if i == j else between[i, j]
            d[n, rows] = oi.start
            d[rows, n] = oi.end
        d[n, n] = np.inf
        return d

