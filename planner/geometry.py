"""Poses and angle conventions (ENU metres and radians inside; compass degrees only at the edges), and the one
union of areas every coverage measure uses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Pose:
    """A planar pose: position in ENU metres, heading in radians counter-clockwise from east."""

    x: float
    y: float
    heading: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.heading], dtype=float)


def wrap_2pi(angle: np.ndarray | float) -> np.ndarray | float:
    """Angle in [0, 2π)."""
    return np.mod(angle, TWO_PI)


def wrap_pi(angle: np.ndarray | float) -> np.ndarray | float:
    """Angle in [-π, π)."""
    return np.mod(np.asarray(angle) + math.pi, TWO_PI) - math.pi


def compass_deg_to_enu_rad(bearing_deg: float) -> float:
    """Compass bearing (0° north, clockwise) → ENU heading (0 east, counter-clockwise), in [0, 2π)."""
    return float(wrap_2pi(math.radians(90.0 - bearing_deg)))


def enu_rad_to_compass_deg(heading: float) -> float:
    """ENU heading → compass bearing in [0°, 360°)."""
    return float(np.mod(90.0 - math.degrees(heading), 360.0))


def coverage_heading_to_compass_deg(rho: float) -> float:
    """Coverage heading ρ ∈ [0, π) (a line, both directions) → compass bearing of that line in [0°, 180°)."""
    return float(np.mod(90.0 - math.degrees(rho), 180.0))


UNION_GRID_M = 1e-6
"""Precision of `union_area`: a micrometre, far below any footprint, coarse enough to snap abutting edges."""


def union_area(geoms: list[shapely.Geometry]) -> shapely.Geometry:
    """The union of polygons, snapped to `UNION_GRID_M`. GEOS's floating overlay can drop a whole polygon
    from a union of strips whose long sides abut (GEOS 3.14: nine abutting image rectangles, one lost, the
    region measured 77 % imaged instead of 100 %); the snapped overlay does not."""
    return shapely.union_all(geoms, grid_size=UNION_GRID_M)
