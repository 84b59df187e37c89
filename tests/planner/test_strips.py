"""`--optimize-strips`: strips slid within their slack and segment ends trimmed to the camera's reach.

What must hold: every region stays imaged (≥ 99.9 % of its area, shapely), an optimised path is never
longer than the thesis's for the same headings, and the Appendix A scenarios come out no longer than the
lengths the thesis prints (read from the thesis text itself)."""

import json
import math
import re

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from harness.cli import main
from harness.mission.build import ACCEPTANCE_RADIUS_M
from planner.plan import plan_scenario
from planner.scenario import load_scenario
from planner.search import Incumbent, Problem, SolverOptions
from planner.segments import region_segments
from planner.strips import StripSettings, coverage, layout, optimized_segments, polish_offsets
from tests.plancheck import check_plan
from tests.thesis import thesis_text

F = 75.0
CAMERA = StripSettings.for_footprint(F)  # 56.25 m along track, last image ≤ 10 m before the exit
RECT = np.array([[0, 0], [300, 0], [300, 150], [0, 150]], dtype=float)


THESIS_SENTENCES = {
    ("scenario1", False): r"length of the computed coverage path is (\d+) m",
    ("scenario2", False): r"length of the final coverage path is (\d+) m",
    ("scenario3", False): r"containing the re-entries, depicted in Figure 6\.7a is (\d+) m long",
    ("scenario3", True): r"without the re-entries, depicted in Figure 6\.7b is (\d+) m",
}
"""The four path lengths of §6 (Appendix A's scenarios): the sentences that print them."""


def thesis_lengths() -> dict[tuple[str, bool], float]:
    """The four lengths as the thesis text prints them."""
    text = " ".join(thesis_text().split())
    out = {}
    for key, pattern in THESIS_SENTENCES.items():
        found = re.findall(pattern, text)
        assert len(found) == 1, f"{pattern!r} found {len(found)} times in the thesis"
        out[key] = float(found[0])
    return out


def test_rectangle_strips_lose_the_images_reach_at_both_ends_and_still_cover_it_all():
    segs = optimized_segments(0, RECT, 0.0, F)  # 150 m = 2 footprints: no slack to place
    assert CAMERA.reach_m == pytest.approx(56.25 / 2 - 10.0)
    assert segs.count == 2
    assert segs.lengths == pytest.approx([300 - 2 * CAMERA.reach_m] * 2)
    assert sorted(segs.p1[:, 1]) == pytest.approx([37.5, 112.5])
    assert coverage([RECT], segs.p1, segs.p2, F, CAMERA.reach_m)[0] == pytest.approx(1.0)
    # without the images beyond the ends (the thesis's flat-capped strips) the trimmed ends are missed
    assert coverage([RECT], segs.p1, segs.p2, F, 0.0)[0] == pytest.approx(1 - 2 * CAMERA.reach_m / 300)


def test_slack_goes_where_the_strips_get_shortest():
    # 110 m wide triangle → 2 strips, 40 m of slack; the upper strip is shortest with all of it above
    triangle = np.array([[0, 0], [400, 0], [0, 110]], dtype=float)
    strips = layout(triangle, 0.0, F, CAMERA)
    assert (strips.count, strips.slack_m) == (2, pytest.approx(40.0))
    assert strips.offset_m == pytest.approx(0.0)
    segs = optimized_segments(0, triangle, 0.0, F)
    upper_extent = 400 * (1 - 75 / 110)
    assert sorted(segs.lengths) == pytest.approx(sorted([400 - 2 * CAMERA.reach_m, upper_extent - 2 * CAMERA.reach_m]))
    thesis = region_segments(0, triangle, 0.0, F)  # centred: 20 m overhang on each side
    assert sorted(thesis.lengths) == pytest.approx(sorted([400.0, 400 * (1 - 55 / 110)]))


def test_a_strip_shorter_than_the_images_keeps_a_short_segment_never_longer_than_the_thesis():
    sliver = np.array([[0, 0], [30, 0], [30, 60], [0, 60]], dtype=float)  # 30 m along, one strip
    segs = optimized_segments(0, sliver, 0.0, F)
    assert segs.lengths == pytest.approx([CAMERA.min_segment_m])
    tiny = np.array([[0, 0], [6, 0], [6, 60], [0, 60]], dtype=float)
    assert optimized_segments(0, tiny, 0.0, F).lengths == pytest.approx([6.0])


def test_the_margin_before_the_exit_covers_the_acceptance_radius_of_the_mission():
    # PX4 accepts the exit waypoint up to the acceptance radius early; the mission's last image is taken then
    assert CAMERA.end_margin_m >= ACCEPTANCE_RADIUS_M


def convex_regions():
    points = st.lists(st.tuples(st.floats(-400, 400), st.floats(-400, 400)), min_size=3, max_size=9)

    def hull(pts):
        poly = shapely.MultiPoint(pts).convex_hull
        if poly.geom_type != "Polygon" or poly.area < 2000.0:
            return None
        poly = shapely.geometry.polygon.orient(poly.simplify(0.5), 1.0)
        return np.asarray(poly.exterior.coords)[:-1]

    return points.map(hull).filter(lambda v: v is not None)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(vertices=convex_regions(), heading=st.floats(0.0, math.pi, exclude_max=True),
       fraction=st.none() | st.floats(0.0, 1.0))
@example(vertices=np.array([[-303.0, 0.0], [0.0, 0.0], [342.0, 1.0], [117.0, 135.0]]), heading=1.25, fraction=None)
def test_optimised_strips_image_every_random_convex_region(vertices, heading, fraction):
    segs = optimized_segments(0, vertices, heading, F, fraction=fraction)
    thesis = region_segments(0, vertices, heading, F)
    assert segs.count == thesis.count
    assert coverage([vertices], segs.p1, segs.p2, F, CAMERA.reach_m)[0] >= 0.999
    if fraction is None:
        assert segs.lengths.sum() <= thesis.lengths.sum() + 1e-9


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(vertices=convex_regions().filter(lambda v: region_segments(0, v, 0.5, F).count <= 7),
       heading=st.floats(0.0, math.pi, exclude_max=True))
def test_optimised_path_is_never_longer_than_the_thesis_for_the_same_heading(vertices, heading):
    base = dict(regions=(vertices,), start=np.array([-600.0, -500.0, 0.3]), end=np.array([-640.0, -520.0, 0.3]),
                footprint_m=F, turn_radius_m=85.0, no_reentry=False)
    thesis = Problem(**base, options=SolverOptions(solver="exact"))
    optimised = Problem(**base, options=SolverOptions(solver="exact", optimize_strips=True))
    thesis_length, _ = thesis.solve((heading,))
    length, tour = optimised.solve((heading,))
    _, polished, _, _ = polish_offsets(optimised, (heading,), length, tour)
    assert polished <= thesis_length + 1e-6


@pytest.fixture(scope="module")
def optimised_plans():
    """The four plans as `harness plan --optimize-strips` makes them (its default solver, "auto")."""
    options = SolverOptions(solver="auto", optimize_strips=True)
    return {(name, no_reentry): plan_scenario(load_scenario(name), no_reentry, options=options)
            for name, no_reentry in thesis_lengths()}


def test_scenario_files_hold_the_lengths_the_thesis_prints():
    for (name, no_reentry), length in thesis_lengths().items():
        key = "length_no_reentry_m" if no_reentry else "length_m"
        assert load_scenario(name).reference[key] == length


@pytest.mark.parametrize("key", list(THESIS_SENTENCES), ids=lambda k: f"{k[0]}{'-no-reentry' if k[1] else ''}")
def test_appendix_a_optimised_is_no_longer_than_the_thesis_and_images_every_region(optimised_plans, key):
    plan = optimised_plans[key]
    d = json.loads(json.dumps(plan.to_dict()))
    check_plan(d, min_coverage=0.999)  # independent: rebuilds the images' rectangles from the JSON
    assert min(d["strips"]["coverage"].values()) >= 0.999
    assert plan.total_length_m <= thesis_lengths()[key]
    if key[1]:
        assert plan.reentries == 0


@pytest.mark.parametrize("key", list(THESIS_SENTENCES), ids=lambda k: f"{k[0]}{'-no-reentry' if k[1] else ''}")
def test_appendix_a_optimised_is_never_longer_than_the_thesis_strips_at_its_headings(optimised_plans, key):
    plan = optimised_plans[key]
    thesis = Problem.from_scenario(load_scenario(key[0]), key[1], SolverOptions())
    thesis_length = thesis.final(Incumbent(*thesis.solve(plan.headings), plan.headings)).length_m
    assert plan.total_length_m <= thesis_length + 1e-6


def test_plan_command_optimises_strips_and_says_so(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert main(["plan", "scenario2", "--optimize-strips", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "ends trimmed" in printed and "footprint coverage" in printed
    d = json.loads(out.read_text())
    assert d["strips"]["optimized"] is True
    assert d["strips"]["reach_m"] == pytest.approx(CAMERA.reach_m)
    assert d["total_length_m"] <= thesis_lengths()["scenario2", False]
