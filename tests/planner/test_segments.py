"""Strip placement: ⌈w/f⌉ strips symmetric about the middle of the region's width, prolonged."""

import math

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import Polygon, box

from planner.geometry import union_area
from planner.gtsp import build_instance, cost_matrix, solve_exact
from planner.scenario import load_scenario
from planner.segments import RegionSegments, region_segments, strip_count, width

RECT = np.array([[0, 0], [300, 0], [300, 150], [0, 150]], dtype=float)


def test_rectangle_along_its_length_needs_exactly_width_over_f_strips():
    segs = region_segments(0, RECT, 0.0, 75.0)
    assert segs.count == 2
    assert sorted(segs.p1[:, 1]) == pytest.approx([37.5, 112.5])
    assert segs.lengths == pytest.approx([300, 300])


def test_overhang_is_split_evenly_between_the_boundary_strips():
    segs = region_segments(0, RECT, 0.0, 100.0)  # 150 m wide → 2 strips, 50 m overhang
    y = sorted(segs.p1[:, 1])
    assert y == pytest.approx([25.0, 125.0])
    assert (y[0] - 50.0) - 0.0 == pytest.approx(150.0 - (y[1] + 50.0))


def test_width_and_strip_count_across_headings():
    assert width(RECT, math.pi / 2) == pytest.approx(300.0)
    assert strip_count(RECT, math.pi / 2, 75.0) == 4
    assert strip_count(RECT, math.pi / 2, 74.9) == 5
    assert width(RECT, math.radians(45)) == pytest.approx(450 / math.sqrt(2))


def test_boundary_segments_are_prolonged_to_the_strip_not_the_centreline():
    triangle = np.array([[0, 0], [400, 0], [0, 200]], dtype=float)
    segs = region_segments(0, triangle, 0.0, 100.0)  # strips y ∈ [0, 100] and [100, 200]
    lower = int(np.argmin(segs.p1[:, 1]))
    # the centreline y = 50 crosses the hypotenuse at x = 300, but the strip reaches x = 400 at y = 0
    assert segs.p2[lower, 0] == pytest.approx(400.0)
    assert segs.p1[lower, 0] == pytest.approx(0.0)


@pytest.mark.parametrize("heading_deg", [0, 17, 45, 90, 133])
def test_strips_cover_a_rotated_pentagon(heading_deg):
    region = load_scenario("scenario2").regions[0]
    f = 75.0
    segs = region_segments(0, region.vertices, math.radians(heading_deg), f)
    n = np.array([-math.sin(segs.heading), math.cos(segs.heading)]) * f / 2
    strips = [Polygon([a + n, b + n, b - n, a - n]) for a, b in zip(segs.p1, segs.p2, strict=True)]
    poly = region.polygon
    covered = poly.intersection(union_area(strips)).area
    assert covered / poly.area > 0.9999


def _centroid_centred(region: int, vertices: np.ndarray, rho: float, f: float) -> RegionSegments:
    """The other reading of the thesis: one strip's centreline through the region's centroid."""
    poly = Polygon(vertices)
    u, n = np.array([math.cos(rho), math.sin(rho)]), np.array([-math.sin(rho), math.cos(rho)])
    w = vertices @ n
    wc = np.array(poly.centroid.coords[0]) @ n
    rotated = affinity.rotate(poly, -rho, origin=(0, 0), use_radians=True)
    p1, p2 = [], []
    for i in range(math.floor((w.min() - wc) / f + 0.5), math.ceil((w.max() - wc) / f - 0.5) + 1):
        c = wc + i * f
        part = rotated.intersection(box(-1e6, c - f / 2, 1e6, c + f / 2))
        if not part.is_empty:
            x0, _, x1, _ = part.bounds
            p1.append(c * n + x0 * u)
            p2.append(c * n + x1 * u)
    return RegionSegments(region, rho, np.array(p1), np.array(p2))


def _best_length(scenario, make_segments) -> float:
    best = math.inf
    for deg in range(0, 180, 5):
        rho = math.radians(deg)
        segs = [make_segments(i, r.vertices, rho, scenario.footprint_m) for i, r in enumerate(scenario.regions)]
        inst = build_instance(segs, scenario.start, scenario.end)
        tour = solve_exact(cost_matrix(inst, scenario.turn_radius_m), inst.cluster_region)
        best = min(best, inst.segment_lengths.sum() + tour.turn_length)
    return best


def test_symmetric_strips_reproduce_the_thesis_and_centroid_strips_do_not():
    scenario = load_scenario("scenario1")
    thesis = scenario.reference["length_m"]
    ours = _best_length(scenario, region_segments)
    centroid = _best_length(scenario, _centroid_centred)
    assert abs(ours - thesis) / thesis < 0.005
    assert abs(centroid - thesis) / thesis > 0.05
