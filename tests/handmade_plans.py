"""Hand-made plans for the mission, log and score tests: segments placed by hand, Dubins turns between."""

from __future__ import annotations

import math

import numpy as np

from planner.dubins import shortest_path
from planner.geodesy import GeodeticOrigin
from planner.geometry import Pose
from planner.plan import CoveragePlan, PlannedSegment

ORIGIN = GeodeticOrigin(50.432, 13.807, 300.0)


def make_plan(segments: list[tuple[tuple[float, float], tuple[float, float]]], start: Pose, end: Pose,
              regions: list[tuple[str, list[tuple[float, float]]]], radius: float = 85.0, footprint: float = 75.0,
              altitude: float = 100.0, region_of: list[int] | None = None) -> CoveragePlan:
    """A plan flying the given (entry, exit) segments in order, with shortest Dubins turns between."""
    segs = tuple(PlannedSegment(region_of[i] if region_of else 0, i, tuple(map(float, a)), tuple(map(float, b)),
                                1, i)
                 for i, (a, b) in enumerate(segments))
    poses = [start]
    for s in segs:
        poses += [Pose(*s.entry, s.heading), Pose(*s.exit, s.heading)]
    poses.append(end)
    maneuvers = tuple(shortest_path(a, b, radius) for a, b in zip(poses[0::2], poses[1::2], strict=True))
    return CoveragePlan("handmade", ORIGIN, tuple((n, np.asarray(v, dtype=float)) for n, v in regions),
                        (0.0,), radius, footprint, altitude, 15.0, start, end, segs, maneuvers, False)


def two_strip_plan() -> CoveragePlan:
    """A 300 m × 150 m field east of the origin covered by two east-west strips 75 m apart (a U-turn)."""
    field = [(0.0, 0.0), (300.0, 0.0), (300.0, 150.0), (0.0, 150.0)]
    return make_plan([((0.0, 37.5), (300.0, 37.5)), ((300.0, 112.5), (0.0, 112.5))],
                     Pose(-250.0, -150.0, math.pi / 2), Pose(-250.0, -200.0, -math.pi / 2), [("field", field)])


def crossing_plan() -> CoveragePlan:
    """Two 400 m segments crossing at right angles at (200, 0): a path that crosses itself."""
    return make_plan([((0.0, 0.0), (400.0, 0.0)), ((200.0, 200.0), (200.0, -200.0))],
                     Pose(-200.0, 0.0, 0.0), Pose(200.0, -400.0, -math.pi / 2),
                     [("a", [(0, -40), (400, -40), (400, 40), (0, 40)])])
