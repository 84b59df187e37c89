"""Camera footprint on the ground from position, height and attitude; coverage of regions.

Model: a camera fixed to the airframe looking straight down the body z axis (no gimbal), so a banked or
pitched aircraft images off to the side. Across-track field of view α from the plan: f = 2·z·tan(α/2)
at the plan altitude z; along-track field of view β with tan(β/2) = 0.75·tan(α/2), the assumption of a
4:3 sensor with its long side across track (the mission's trigger distance uses the same ratio). The
four corner rays are rotated by the body attitude and intersected with flat ground at the aircraft's
height above it; a sample whose corner rays do not all point at least 3° below the horizon images no
usable ground and is skipped. Coverage is the area of region ∩ (union of footprints while the camera
triggers) over the region's area, computed with shapely; footprints are taken every FOOTPRINT_SPACING_M
of flown distance, well below the ≈ 56 m along-track footprint, so the union is the swept area.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from planner.geometry import union_area
from planner.strips import ALONG_TRACK_RATIO

FOOTPRINT_SPACING_M = 2.0
_MIN_DOWN = math.sin(math.radians(3.0))


def half_angle_tangents(footprint_m: float, altitude_m: float) -> tuple[float, float]:
    """tan of the across-track and along-track half fields of view."""
    across = footprint_m / (2.0 * altitude_m)
    return across, ALONG_TRACK_RATIO * across


def footprints(enu_m: np.ndarray, quat_wxyz: np.ndarray, tan_across: float, tan_along: float) -> np.ndarray:
    """(n, 4, 2) ENU ground corners of the footprints (NaN rows where the camera sees no ground)."""
    enu_m = np.atleast_2d(enu_m)
    q = np.atleast_2d(quat_wxyz)
    rot = Rotation.from_quat(q[:, [1, 2, 3, 0]])
    corners_frd = np.array([[tan_along, tan_across, 1.0], [tan_along, -tan_across, 1.0],
                            [-tan_along, -tan_across, 1.0], [-tan_along, tan_across, 1.0]])
    rays = np.stack([rot.apply(c) for c in corners_frd], axis=1)  # (n, 4, 3) NED
    norm = np.linalg.norm(rays, axis=2)
    down = rays[:, :, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = enu_m[:, 2:3] / down
    east = enu_m[:, 0:1] + rays[:, :, 1] * t
    north = enu_m[:, 1:2] + rays[:, :, 0] * t
    out = np.stack([east, north], axis=2)
    bad = (down / norm < _MIN_DOWN).any(axis=1) | (enu_m[:, 2] <= 0)
    out[bad] = np.nan
    return out


def spaced(xy: np.ndarray, spacing_m: float = FOOTPRINT_SPACING_M) -> np.ndarray:
    """Indices of samples at least `spacing_m` of flown distance apart (first and last included)."""
    if len(xy) == 0:
        return np.zeros(0, dtype=int)
    dist = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    keep = np.flatnonzero(np.diff(np.floor(dist / spacing_m), prepend=-1.0) > 0)
    return np.unique(np.r_[keep, len(xy) - 1])


def imaged_area(quads: np.ndarray):
    """Union of the footprint quadrilaterals (NaN ones skipped) as a shapely geometry."""
    ok = ~np.isnan(quads).any(axis=(1, 2))
    polys = [Polygon(qd) for qd in quads[ok]]
    return union_area([p if p.is_valid else p.buffer(0) for p in polys]) if polys else Polygon()


def coverage(regions: list[tuple[str, np.ndarray | BaseGeometry]], imaged) -> tuple[float, dict[str, float]]:
    """Area-weighted fraction of all regions (vertices, or what to image: `CoveragePlan.image_areas`, the
    region less holes and no-fly zones) inside the imaged area, and the fraction of each region."""
    out, total, hit = {}, 0.0, 0.0
    for name, vertices in regions:
        poly = vertices if isinstance(vertices, BaseGeometry) else Polygon(vertices)
        covered = poly.intersection(imaged).area
        out[name] = covered / poly.area
        total += poly.area
        hit += covered
    return (hit / total if total else 0.0), out
