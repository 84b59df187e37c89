"""Region → coverage segments for one coverage heading (thesis §3, §4.1.2), and for regions beyond the
thesis's: non-convex, with holes, near no-fly zones (`polygon_segments`).

Reading of the thesis taken here (it says strips are placed "from the centre of the region towards its
sides"): for heading ρ, the region's width w across ρ needs k = ⌈w / f⌉ strips of footprint width f; they
are stacked symmetrically about the middle of that width, so the k·f − w overhang is split evenly
between the two boundary strips. Each segment is a strip's centreline and spans the full extent of
region ∩ strip along ρ (the thesis's "prolongation"), so the rectangular footprint swept along it
covers every point of the region inside the strip. This reading reproduces the thesis's path lengths;
centring a strip on the centroid does not.

Non-convex regions, holes and no-fly zones (`polygon_segments`, issue 15). Chosen: the same strips, each
cut into the connected pieces where it meets the area to image, rather than a boustrophedon
decomposition into convex cells. Reasons: a strip piece is exactly the thesis's segment where the region
is convex (one piece per strip), it needs no cell adjacency graph, the GTSP already chooses how to link
the pieces (a cell decomposition fixes a sweep order per cell and the GTSP would then optimise over
cells, not segments), and strips stay aligned across the whole region, so no cell boundary leaves
slivers imaged twice or not at all. The area to image is region − holes − no-fly zones (a hole need not
be imaged; a zone cannot be, from outside its keep-out); each piece spans its extent along ρ, as the
thesis's prolongation does. Then each piece's centreline is cut where it enters a keep-out, and an end
with a keep-out less than `clearance_m` ahead is pulled back until it has that much (about a turning
radius: a segment flown towards a keep-out must leave room to turn away). Contour segments along the
keep-outs' straight edges image the margin around each zone; what is still unimaged is covered by fill
segments: for each uncovered piece, strips along ρ or across it, at the offset (the ends or middle of
their slack, or a centreline on a keep-out's edge) that images the most of it (two rounds).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from planner.geometry import union_area

_EPS = 1e-9
MIN_PIECE_M = 1.0
"""A strip piece shorter than this is dropped (its strip images the rest); fill segments cover what it would."""
FILL_MIN_AREA_M2 = 1.0
MIN_CONTOUR_M = 10.0
"""Keep-out edges at least this long get a contour segment (a round corner's chords are shorter)."""
CONTOUR_OFFSET_M = 0.01
"""A contour segment runs this far outside the keep-out it is given (planner/avoid.py tests a keep-out shrunk
by as much: the segment lies on the true keep-out's edge)."""
FILL_ROUNDS = 2


@dataclass(frozen=True)
class RegionSegments:
    """The segments of one region for one coverage heading ρ; p1 → p2 runs along (cos ρ, sin ρ)."""

    region: int
    heading: float
    p1: np.ndarray
    p2: np.ndarray
    segment_headings: np.ndarray | None = None
    """Each segment's own heading where they differ (fill segments across ρ); None: all are ρ."""

    @property
    def count(self) -> int:
        return len(self.p1)

    @property
    def headings(self) -> np.ndarray:
        return self.segment_headings if self.segment_headings is not None else np.full(self.count, self.heading)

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


def polygon_segments(region: int, target: shapely.Geometry, keep_out: shapely.Geometry | None, heading: float,
                     footprint: float, clearance_m: float) -> RegionSegments:
    """Segments imaging `target` (region − holes − no-fly zones) for heading ρ without entering `keep_out`
    (module docstring). Strips are placed as the thesis's over the target's width."""
    coords = np.asarray(shapely.get_coordinates(target))
    normal = np.array([-math.sin(heading), math.cos(heading)])
    w = coords @ normal
    k = max(1, math.ceil((w.max() - w.min()) / footprint - _EPS))
    centres = 0.5 * (w.max() + w.min()) + (np.arange(k) - 0.5 * (k - 1)) * footprint
    lines = _strip_pieces(target, keep_out, heading, centres, footprint, clearance_m)
    if keep_out is not None:
        lines += _contours(target, lines, keep_out, footprint, clearance_m)
    for _ in range(FILL_ROUNDS):
        rest = target.difference(_swept(lines, footprint)) if lines else target
        pieces = [g for g in getattr(rest, "geoms", [rest]) if g.area > FILL_MIN_AREA_M2]
        if not pieces:
            break
        for piece in pieces:
            lines += _fill(piece, keep_out, heading, footprint, clearance_m)
    p1 = np.array([ln[0] for ln in lines]).reshape(-1, 2)
    p2 = np.array([ln[1] for ln in lines]).reshape(-1, 2)
    d = p2 - p1
    return RegionSegments(region, heading, p1, p2, np.arctan2(d[:, 1], d[:, 0]))


def _strip_pieces(target: shapely.Geometry, keep_out: shapely.Geometry | None, heading: float,
                  centres: np.ndarray, footprint: float, clearance_m: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """For each strip centred at `centres` across ρ: the pieces of its centreline spanning the target's parts
    in the strip (overlapping extents merged), cut by the keep-out, cut ends pulled back."""
    along = np.array([math.cos(heading), math.sin(heading)])
    normal = np.array([-math.sin(heading), math.cos(heading)])
    s = np.asarray(shapely.get_coordinates(target)) @ along
    s_lo, s_hi = s.min() - 1.0, s.max() + 1.0
    out = []
    for c in centres:
        lo, hi = c - 0.5 * footprint, c + 0.5 * footprint
        band = Polygon([lo * normal + s_lo * along, lo * normal + s_hi * along,
                        hi * normal + s_hi * along, hi * normal + s_lo * along])
        inside = target.intersection(band)
        spans = sorted((float((g_s := np.asarray(g.exterior.coords) @ along).min()), float(g_s.max()))
                       for g in getattr(inside, "geoms", [inside]) if isinstance(g, Polygon) and g.area > 0)
        merged: list[list[float]] = []
        for a, b in spans:
            if merged and a <= merged[-1][1] + _EPS:
                merged[-1][1] = max(merged[-1][1], b)
            else:
                merged.append([a, b])
        for a, b in merged:
            out += _free_pieces(c * normal + a * along, c * normal + b * along, keep_out, clearance_m)
    return out


def _free_pieces(p1: np.ndarray, p2: np.ndarray, keep_out: shapely.Geometry | None, clearance_m: float
                 ) -> list[tuple[np.ndarray, np.ndarray]]:
    """The parts of p1 → p2 outside the keep-out, each end pulled back until the keep-out lies at least
    `clearance_m` ahead of it along the line; parts shorter than MIN_PIECE_M dropped."""
    if keep_out is None or not keep_out.intersects(LineString([p1, p2])):
        return [(p1, p2)] if np.hypot(*(p2 - p1)) >= MIN_PIECE_M else []
    rest = LineString([p1, p2]).difference(keep_out)
    u = (p2 - p1) / np.hypot(*(p2 - p1))
    out = []
    for part in getattr(rest, "geoms", [rest]):
        if part.is_empty:
            continue
        a, b = np.asarray(part.coords)[[0, -1]]
        if (b - a) @ u < 0:
            a, b = b, a
        a = a + _short_of(a, -u, keep_out, clearance_m) * u
        b = b - _short_of(b, u, keep_out, clearance_m) * u
        if (b - a) @ u >= MIN_PIECE_M:
            out.append((a, b))
    return out


def _short_of(p: np.ndarray, u: np.ndarray, keep_out: shapely.Geometry, clearance_m: float) -> float:
    """How far to pull end p back (against u) so that the keep-out lies at least `clearance_m` ahead of it
    along u: 0 if it does already."""
    ahead = LineString([p, p + clearance_m * u]).intersection(keep_out)
    if ahead.is_empty:
        return 0.0
    return clearance_m - float(((np.asarray(shapely.get_coordinates(ahead)) - p) @ u).min())


def _fill(piece: Polygon, keep_out: shapely.Geometry | None, heading: float, footprint: float,
          clearance_m: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Segments for one uncovered piece: strips along ρ or across it, the overhang of their slack at its
    low end, middle or high end; whichever images the most of the piece, then has the fewest segments."""
    best: tuple[float, int, list] | None = None
    for h in (heading, heading + 0.5 * math.pi):
        normal = np.array([-math.sin(h), math.cos(h)])
        w = np.asarray(piece.exterior.coords) @ normal
        k = max(1, math.ceil((w.max() - w.min()) / footprint - _EPS))
        slack = k * footprint - (w.max() - w.min())
        layouts = [w.min() - offset + (np.arange(k) + 0.5) * footprint for offset in (0.0, 0.5 * slack, slack)]
        if keep_out is not None:  # strips with a centreline right on a keep-out's edge image up to its zone
            near = keep_out.intersection(piece.buffer(footprint))
            if not near.is_empty:
                kw = np.asarray(shapely.get_coordinates(near)) @ normal
                for edge in (kw.min(), kw.max()):
                    j = np.arange(math.floor((w.min() - edge) / footprint), math.ceil((w.max() - edge) / footprint) + 1)
                    layouts.append(edge + j * footprint)
        for centres in layouts:
            lines = _strip_pieces(piece, keep_out, h, centres, footprint, clearance_m)
            imaged = piece.intersection(_swept(lines, footprint)).area if lines else 0.0
            if best is None or imaged > best[0] + 1e-6 or (imaged > best[0] - 1e-6 and len(lines) < best[1]):
                best = (imaged, len(lines), lines)
    return best[2]


def _contours(target: shapely.Geometry, lines: list[tuple[np.ndarray, np.ndarray]], keep_out: shapely.Geometry,
              footprint: float, clearance_m: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Segments along the keep-outs' straight edges (prolonged over each keep-out's extent, so tangent to
    its round corners), where the strip beside an edge holds target the strips left unimaged: they image
    the margin around a zone that no strip may fly over."""
    rest = target.difference(_swept(lines, footprint)) if lines else target
    out = []
    for part in getattr(keep_out, "geoms", [keep_out]):
        ring = np.asarray(shapely.geometry.polygon.orient(part, 1.0).exterior.coords)
        for a, b in itertools.pairwise(ring):
            length = float(np.hypot(*(b - a)))
            if length < MIN_CONTOUR_M:
                continue
            u = (b - a) / length
            s = (ring - a) @ u
            out_n = np.array([u[1], -u[0]]) * CONTOUR_OFFSET_M  # just outside the (shrunk) keep-out
            p1, p2 = a + s.min() * u + out_n, a + s.max() * u + out_n
            if rest.intersection(_swept([(p1, p2)], footprint)).area > FILL_MIN_AREA_M2:
                out += _free_pieces(p1, p2, keep_out, clearance_m)
    return out


def _swept(lines: list[tuple[np.ndarray, np.ndarray]], footprint: float) -> shapely.Geometry:
    """The union of the rectangles `footprint` wide swept along each segment."""
    rects = []
    for a, b in lines:
        u = (b - a) / np.hypot(*(b - a))
        n = np.array([-u[1], u[0]]) * 0.5 * footprint
        rects.append(Polygon([a + n, b + n, b - n, a - n]))
    return union_area(rects)
