"""An independent validity check of a plan.json: it reads only the JSON and the region polygons and
re-derives everything from them (it does not call the planner's code)."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.geometry import union_area

TURN = {"L": 1.0, "R": -1.0}


def integrate(pose: tuple[float, float, float], word: str, lengths: list[float], radius: float) -> np.ndarray:
    """End pose of a Dubins word, integrated numerically in 0.05 m steps (no closed forms)."""
    x, y, th = pose
    for kind, length in zip(word, lengths, strict=True):
        steps = max(1, math.ceil(length / 0.05))
        ds = length / steps
        curvature = 0.0 if kind == "S" else TURN[kind] / radius
        for _ in range(steps):
            mid = th + 0.5 * curvature * ds
            x += ds * math.cos(mid) * (1.0 if curvature == 0 else _sinc(0.5 * curvature * ds))
            y += ds * math.sin(mid) * (1.0 if curvature == 0 else _sinc(0.5 * curvature * ds))
            th += curvature * ds
    return np.array([x, y, th])


def _sinc(a: float) -> float:
    return math.sin(a) / a if a else 1.0


def angle_diff(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2.0 * math.pi))


def check_plan(plan: dict, min_coverage: float = 0.999) -> None:
    """Raise AssertionError naming the first property of a valid coverage plan that does not hold."""
    radius = plan["turn_radius_m"]
    f = plan["footprint_m"]
    segs = sorted(plan["segments"], key=lambda s: s["order"])
    mans = plan["maneuvers"]
    assert [s["order"] for s in segs] == list(range(len(segs))), "visit orders are not 0..K-1"
    assert len({(s["region"], s["strip"]) for s in segs}) == len(segs), "a segment is flown twice"
    assert len(mans) == len(segs) + 1, "maneuvers must alternate with segments"
    start = plan["start"]
    end = plan["end"]
    pose = (start["x_m"], start["y_m"], start["heading_rad"])
    total = 0.0
    for i, m in enumerate(mans):
        words = [m["word"][k:k + 3] for k in range(0, len(m["word"]), 3)]  # a detour chains Dubins paths
        assert len(m["word"]) % 3 == 0 and len(m["lengths_m"]) == len(m["word"]), f"maneuver {i}: {m['word']}"
        assert all(w in ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL") for w in words), f"maneuver {i}: {m['word']}"
        assert min(m["lengths_m"]) >= -1e-9, f"maneuver {i}: negative part length"
        assert math.isclose(sum(m["lengths_m"]), m["length_m"], rel_tol=1e-9, abs_tol=1e-9)
        ms = m["start"]
        assert math.hypot(ms["x_m"] - pose[0], ms["y_m"] - pose[1]) < 1e-6, f"maneuver {i} starts off the path"
        assert angle_diff(ms["heading_rad"], pose[2]) < 1e-6, f"maneuver {i} starts with a heading jump"
        arrival = integrate(pose, m["word"], m["lengths_m"], radius)
        total += m["length_m"]
        if i < len(segs):
            s = segs[i]
            assert s["direction"] in (1, -1), f"segment {i}: direction {s['direction']}"
            p1, p2 = np.array(s["p1_enu"]), np.array(s["p2_enu"])
            entry, exit_ = (p1, p2) if s["direction"] == 1 else (p2, p1)
            heading = math.atan2(*(exit_ - entry)[::-1])
            assert np.hypot(*(arrival[:2] - entry)) < 1e-3, f"maneuver {i} does not reach segment {i}'s entry"
            assert angle_diff(arrival[2], heading) < 1e-5, f"maneuver {i} reaches segment {i} at the wrong heading"
            total += float(np.hypot(*(exit_ - entry)))
            pose = (float(exit_[0]), float(exit_[1]), heading)
        else:
            assert math.hypot(arrival[0] - end["x_m"], arrival[1] - end["y_m"]) < 1e-3, "path misses the end pose"
            assert angle_diff(arrival[2], end["heading_rad"]) < 1e-5, "path reaches the end at the wrong heading"
    assert math.isclose(total, plan["total_length_m"], rel_tol=1e-9), "total_length_m is not the sum of parts"
    _check_samples(plan, segs, radius)
    _check_keep_outs(plan)
    _check_coverage(plan, segs, f, min_coverage)


KEEP_OUT_TOLERANCE_M = 0.05
"""A sample counts as inside a keep-out when it is more than this deep (segments may run along its edge)."""


def keep_outs(plan: dict):
    """The plan's no-fly zones grown by their margins, shrunk by KEEP_OUT_TOLERANCE_M (None without zones)."""
    zones = [Polygon(z["vertices_enu"]).buffer(z["margin_m"]) for z in plan.get("no_fly", [])]
    return union_area(zones).buffer(-KEEP_OUT_TOLERANCE_M) if zones else None


def _check_keep_outs(plan: dict) -> None:
    area = keep_outs(plan)
    if area is None:
        return
    pts = np.asarray(plan["samples_enu"])
    inside = shapely.contains_xy(area, pts[:, 0], pts[:, 1])
    assert not inside.any(), f"{inside.sum()} path samples inside a no-fly keep-out, first at {pts[inside][0, :2]}"


def image_area(plan: dict, region: dict):
    """What a region asks to image: its polygon less its holes and the no-fly zones."""
    poly = Polygon(region["vertices_enu"], region.get("holes_enu"))
    for z in plan.get("no_fly", []):
        poly = poly.difference(Polygon(z["vertices_enu"]))
    return poly


def _check_samples(plan: dict, segs: list[dict], radius: float) -> None:
    pts = np.asarray(plan["samples_enu"])
    step = np.hypot(*np.diff(pts[:, :2], axis=0).T)
    assert step.max() <= 1.0 + 1e-3, f"samples up to {step.max():.3f} m apart (> 1 m)"
    assert math.isclose(step.sum(), plan["total_length_m"], rel_tol=1e-4), "sampled length ≠ total_length_m"
    dth = np.remainder(np.diff(pts[:, 2]) + math.pi, 2 * math.pi) - math.pi
    assert (np.abs(dth) <= step / radius * (1 + 1e-3) + 1e-6).all(), "path turns tighter than the turning radius"
    travel = np.arctan2(np.diff(pts[:, 1]), np.diff(pts[:, 0]))
    mid_heading = pts[:-1, 2] + 0.5 * dth  # an arc's chord points along the heading at its middle
    ok = np.abs(np.remainder(travel - mid_heading + math.pi, 2 * math.pi) - math.pi) < 1e-2
    assert ok[step > 1e-6].all(), "sample headings do not match the direction of travel"
    for name, pose in (("start", plan["start"]), ("end", plan["end"])):
        p = pts[0] if name == "start" else pts[-1]
        assert math.hypot(p[0] - pose["x_m"], p[1] - pose["y_m"]) < 1e-3, f"samples miss the {name} pose"
        assert angle_diff(p[2], pose["heading_rad"]) < 1e-3, f"samples have the wrong {name} heading"
    for s in segs:
        p1, p2 = np.array(s["p1_enu"]), np.array(s["p2_enu"])
        along = (p2 - p1) / np.hypot(*(p2 - p1))
        rel = pts[:, :2] - p1
        on_line = np.abs(rel[:, 0] * along[1] - rel[:, 1] * along[0]) < 1e-3
        t = rel @ along
        inside = on_line & (t >= -1e-3) & (t <= np.hypot(*(p2 - p1)) + 1e-3)
        covered = np.sort(t[inside])
        assert covered.size and covered[0] < 1e-2 and covered[-1] > np.hypot(*(p2 - p1)) - 1e-2, \
            f"segment {s['order']} is not flown end to end"
        assert np.diff(covered).max(initial=0.0) <= 1.0 + 1e-3, f"segment {s['order']} is not flown straight"


def image_reach_m(plan: dict) -> float:
    """How far beyond a segment's ends its images reach: 0 for the thesis's prolonged segments; for trimmed
    ones half the camera's along-track footprint less the margin before the exit where the last image may be
    taken (both read from the plan)."""
    strips = plan.get("strips", {})
    if not strips.get("optimized"):
        return 0.0
    return max(0.0, 0.5 * strips["along_track_m"] - strips["end_margin_m"])


def _check_coverage(plan: dict, segs: list[dict], f: float, min_coverage: float) -> None:
    reach = image_reach_m(plan)
    strips = []
    for s in segs:
        p1, p2 = np.array(s["p1_enu"]), np.array(s["p2_enu"])
        along = (p2 - p1) / np.hypot(*(p2 - p1))
        n = np.array([-along[1], along[0]]) * f / 2.0
        p1, p2 = p1 - reach * along, p2 + reach * along
        strips.append(Polygon([p1 + n, p2 + n, p2 - n, p1 - n]))
    swept = union_area(strips)
    for region in plan["regions"]:
        poly = image_area(plan, region)
        ratio = poly.intersection(swept).area / poly.area
        assert ratio >= min_coverage, f"region {region['name']}: footprint covers only {ratio:.4%}"
