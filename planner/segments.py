"""Region → coverage segments for one coverage heading (thesis §3, §4.1.2).

Reading of the thesis taken here (it says strips are placed "from the centre of the region towards its
sides"): for heading ρ, the region's width w across ρ needs k = ⌈w / f⌉ strips of footprint width f; they
are stacked symmetrically about the middle of that width, so the k·f − w overhang is split evenly
between the two boundary strips. Each segment is a strip's centreline and spans the full extent of
region ∩ strip along ρ (the thesis's "prolongation"), so the rectangular footprint swept along it
covers every point of the region inside the strip. This reading reproduces the thesis's path lengths;
centring a strip on the centroid does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_EPS = 1e-9


@dataclass(frozen=True)
class RegionSegments:
    """The segments of one region for one coverage heading ρ; p1 → p2 runs along (cos ρ, sin ρ)."""

    region: int
    heading: float
    p1: np.ndarray
    p2: np.ndarray

    @property
    def count(self) -> int:
        return len(self.p1)

    @property
    def lengths(self) -> np.ndarray:
        return np.hypot(*(self.p2 - self.p1).T)


def width(vertices: np.ndarray, heading: float) -> float:
    """Width of a polygon across the coverage heading (the thesis's diameter function d(ρ, r))."""
    normal = np.array([-math.sin(heading), math.cos(heading)])
    w = vertices @ normal
    return float(w.max() - w.min())


def strip_count(vertices: np.ndarray, heading: float, footprint: float) -> int:
    """k = ⌈w / f⌉, with a tolerance so a width of exactly n footprints needs n strips, not n + 1."""
    return max(1, math.ceil(width(vertices, heading) / footprint - _EPS))


def region_segments(region: int, vertices: np.ndarray, heading: float, footprint: float) -> RegionSegments:
    """Segments covering a convex polygon (vertices (n, 2), ENU) with strips of width `footprint` along ρ."""
    along = np.array([math.cos(heading), math.sin(heading)])
    normal = np.array([-math.sin(heading), math.cos(heading)])
    s = vertices @ along
    w = vertices @ normal
    k = strip_count(vertices, heading, footprint)
    middle = 0.5 * (w.max() + w.min())
    centres = middle + (np.arange(k) - 0.5 * (k - 1)) * footprint
    s_lo, s_hi = extent_in_band(s, w, centres - 0.5 * footprint, centres + 0.5 * footprint)
    p1 = centres[:, None] * normal + s_lo[:, None] * along
    p2 = centres[:, None] * normal + s_hi[:, None] * along
    return RegionSegments(region, heading, p1, p2)


def extent_in_band(s: np.ndarray, w: np.ndarray, lo: np.ndarray | float, hi: np.ndarray | float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Min and max of s over a convex polygon (vertex coordinates s, w) clipped to lo ≤ w ≤ hi, for every
    band (lo, hi) at once.

    The extremes of a linear function over a convex polygon cut by a band lie at vertices inside the
    band or where edges cross the band's two lines.
    """
    lo, hi = np.atleast_1d(lo)[:, None], np.atleast_1d(hi)[:, None]
    inside = (w >= lo - _EPS) & (w <= hi + _EPS)
    s_min = np.where(inside, s, np.inf).min(axis=1)
    s_max = np.where(inside, s, -np.inf).max(axis=1)
    s_next, w_next = np.roll(s, -1), np.roll(w, -1)
    dw = w_next - w
    for line in (lo, hi):
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t = (line - w) / dw
            at = s + t * (s_next - s)
        crossing = (dw != 0.0) & (t >= 0.0) & (t <= 1.0)
        s_min = np.minimum(s_min, np.where(crossing, at, np.inf).min(axis=1))
        s_max = np.maximum(s_max, np.where(crossing, at, -np.inf).max(axis=1))
    return s_min, s_max
