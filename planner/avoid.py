"""Connections that stay out of no-fly keep-outs (issue 15).

A connection (start → segment, segment → segment, segment → end) is the shortest Dubins path unless
that path enters a keep-out (a no-fly zone grown by its margin). Then the other Dubins words are tried,
shortest first; when none is free, a detour through one intermediate pose: poses around each keep-out's
convex hull (simplified), grown by a quarter and by a whole turning radius (corners and edge middles,
heading along the hull both ways), each leg the shortest free Dubins word. A connection none of these make is
impossible: infinite cost, which the GTSP then avoids (planner/search.py) or reports. Avoidance only
lengthens connections, so the plain Dubins lengths the heading search bounds with stay lower bounds.

Paths are tested on samples `CHECK_SPACING_M` apart against the keep-outs shrunk by `TOLERANCE_M` (a
segment may run along a keep-out's edge, where its images just reach the zone). Results are cached per
pair of poses: a heading search meets the same cells in many combinations.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.dubins import DubinsPath, candidate_paths, chain, length_matrix, shortest_path
from planner.geometry import Pose

CHECK_SPACING_M = 0.5
"""Sample spacing of the keep-out test: a path cutting a keep-out's round corner (radius = its margin,
≥ 10 m) between two samples goes at most (0.25 m)²/(2·10 m) ≈ 3 mm deep."""
COARSE_SPACING_M = 8.0
TOLERANCE_M = 0.01
VIA_DISTANCES = (0.25, 1.0)
"""How far outside a keep-out's hull the detour poses sit, in turning radii."""
ESCAPE_TURNS_DEG = (30.0, 60.0, 90.0, 135.0, 180.0)
VIA_SIMPLIFY_RADII = 0.1
"""The hull is simplified to this tolerance (in turning radii) first: a round corner gives a few via poses."""


class KeepOuts:
    """The union of a scenario's keep-outs and the connections around them, for one turning radius."""

    def __init__(self, polygons: list[Polygon], radius: float):
        self.area = shapely.union_all(polygons)
        self.radius = radius
        self.tested = self.area.buffer(-TOLERANCE_M)
        """The keep-outs as tested: shrunk by TOLERANCE_M, so a line along an edge stays out."""
        shapely.prepare(self.tested)
        self._grown = self.area.buffer(0.5 * COARSE_SPACING_M)
        shapely.prepare(self._grown)
        shapely.prepare(self.area)
        self.vias = _via_poses(self.area, radius)
        self._via_array = np.array([v.as_array() for v in self.vias])
        self._cache: dict[bytes, DubinsPath | None] = {}
        self._trapped: dict[bytes, bool] = {}

    def __getstate__(self) -> dict:
        return {"area": self.area, "radius": self.radius}

    def __setstate__(self, state: dict) -> None:
        self.__init__([state["area"]], state["radius"])

    def hits(self, xy: np.ndarray) -> np.ndarray:
        """Which points (n, 2) lie inside a keep-out (by more than TOLERANCE_M)."""
        xy = np.atleast_2d(xy)
        return shapely.contains_xy(self.tested, xy[:, 0], xy[:, 1])

    def free(self, path: DubinsPath) -> bool:
        """Whether the path stays out. Coarse samples first: one inside is a hit; none within half their
        spacing of a keep-out (a path is never farther than that from its nearest sample) is free; only
        the rest are sampled every CHECK_SPACING_M."""
        n = max(1, math.ceil(path.length / COARSE_SPACING_M))
        coarse = path.poses_at(np.linspace(0.0, path.length, n + 1))[:, :2]
        if self.hits(coarse).any():
            return False
        if not shapely.contains_xy(self._grown, coarse[:, 0], coarse[:, 1]).any():
            return True
        n = max(1, math.ceil(path.length / CHECK_SPACING_M))
        return not self.hits(path.poses_at(np.linspace(0.0, path.length, n + 1))[:, :2]).any()

    def distances(self, poses: np.ndarray) -> np.ndarray:
        """Distance (m) of each pose's position (n, ≥2) to the keep-outs."""
        return shapely.distance(self.area, shapely.points(np.atleast_2d(poses)[:, :2]))

    def direct(self, a: Pose, b: Pose) -> DubinsPath | None:
        """The shortest Dubins path from a to b that stays out, of all six words; None if none does."""
        key = np.array([a.x, a.y, a.heading, b.x, b.y, b.heading, -1.0]).tobytes()
        if key not in self._cache:
            self._cache[key] = next((p for p in candidate_paths(a, b, self.radius) if self.free(p)), None)
        return self._cache[key]

    def connect(self, a: Pose, b: Pose, clear: bool = False) -> DubinsPath | None:
        """The connection from a to b: the shortest Dubins path when `clear` (known not to reach a keep-out)
        or free, else another free word, else the shortest free detour through one via pose; None if
        nothing is free."""
        if clear:
            return shortest_path(a, b, self.radius)
        key = np.array([a.x, a.y, a.heading, b.x, b.y, b.heading, 1.0]).tobytes()
        if key in self._cache:
            return self._cache[key]
        if self.trapped(a) or self.trapped(Pose(b.x, b.y, b.heading + math.pi)):
            self._cache[key] = None
            return None
        best = self.direct(a, b)
        if best is None:  # vias by their plain Dubins lengths, a lower bound on each detour
            bound = (length_matrix(a.as_array()[None], self._via_array, self.radius)[0]
                     + length_matrix(self._via_array, b.as_array()[None], self.radius)[:, 0])
            for k in np.argsort(bound):
                if best is not None and bound[k] >= best.length:
                    break
                first = self.direct(a, self.vias[k])
                second = self.direct(self.vias[k], b) if first is not None else None
                if second is not None and (best is None or first.length + second.length < best.length):
                    best = chain([first, second])
        self._cache[key] = best
        return best

    def trapped(self, a: Pose) -> bool:
        """Whether no way out of pose a is free: each escape probe (a left or right turn of 30°–180°, then
        2R straight; or 3R straight on) enters a keep-out; for the reversed pose, no way in. A cheap
        heuristic that spares a hopeless connection its detour search (a pose facing a keep-out closer than
        R, the usual case, is truly trapped); a pose that only a wiggle could leave is taken as trapped,
        which can cost length, never safety."""
        key = np.array([a.x, a.y, a.heading]).tobytes()
        if key not in self._trapped:
            r = self.radius
            probes = [DubinsPath(a, "LSL", (0.0, 3.0 * r, 0.0), r)]
            probes += [DubinsPath(a, turn + "S" + turn, (r * math.radians(deg), 2.0 * r, 0.0), r)
                       for deg in ESCAPE_TURNS_DEG for turn in "LR"]
            self._trapped[key] = not any(self.free(p) for p in probes)
        return self._trapped[key]

    def costs(self, froms: np.ndarray, tos: np.ndarray, plain: np.ndarray) -> np.ndarray:
        """Connection lengths from poses `froms` (N, 3) to `tos` (M, 3) given their plain Dubins lengths
        (N, M; +inf entries are left alone): the plain length where no path that long can reach a keep-out
        (a path of length L from p to q stays within the ellipse |x − p| + |x − q| ≤ L), else
        `connect`'s length, +inf where no connection is free."""
        out = plain.copy()
        near = self.distances(froms)[:, None] + self.distances(tos)[None, :] <= plain
        for i, j in zip(*np.nonzero(near & np.isfinite(plain)), strict=True):
            path = self.connect(Pose(*froms[i]), Pose(*tos[j]))
            out[i, j] = path.length if path is not None else np.inf
        return out

    def clear(self, a: Pose, b: Pose) -> bool:
        """Whether the plain shortest path from a to b cannot reach a keep-out (the test `costs` uses)."""
        d = self.distances(np.array([[a.x, a.y], [b.x, b.y]]))
        return bool(d.sum() > shortest_path(a, b, self.radius).length)


def _via_poses(area: shapely.Geometry, radius: float) -> list[Pose]:
    """Detour poses around every keep-out: corners and edge middles of its convex hull grown (mitred) by
    each of VIA_DISTANCES turning radii, heading along the hull, both ways round."""
    out = []
    for part in getattr(area, "geoms", [area]):
        hull = part.convex_hull.simplify(VIA_SIMPLIFY_RADII * radius)
        for k in VIA_DISTANCES:
            ring = shapely.geometry.polygon.orient(hull.buffer(k * radius, join_style="mitre"), 1.0)
            v = np.asarray(ring.exterior.coords)[:-1]
            nxt, prv = np.roll(v, -1, axis=0), np.roll(v, 1, axis=0)
            mids = 0.5 * (v + nxt)
            for p, d in ((v, nxt - prv), (mids, nxt - v)):
                for xy, t in zip(p, d, strict=True):
                    h = math.atan2(t[1], t[0])
                    out += [Pose(float(xy[0]), float(xy[1]), h), Pose(float(xy[0]), float(xy[1]), h + math.pi)]
    return out
