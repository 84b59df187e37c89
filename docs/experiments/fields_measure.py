"""Measure plan.json files against their scenario's real fields (docs/PLANNER.md, issue 15's table).

    python docs/experiments/fields_measure.py SCENARIO PLAN.json [PLAN.json …]

Per plan: path length, segments, coverage of field − holes − no-fly zones by the segments' swept
footprint, footprint area outside the fields' outlines and over holes, the closest 1 m path sample to a
no-fly zone, the samples deeper than 5 cm in a keep-out, and the detours (chained Dubins maneuvers).
"""

import sys

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.geometry import union_area
from planner.plan import CoveragePlan
from planner.scenario import load_scenario


def main(scenario_ref: str, paths: list[str]) -> None:
    sc = load_scenario(scenario_ref)
    zones = shapely.union_all([z.polygon for z in sc.no_fly]) if sc.no_fly else Polygon()
    keep = shapely.union_all([z.keep_out for z in sc.no_fly]).buffer(-0.05) if sc.no_fly else None
    outline = shapely.union_all([Polygon(r.vertices) for r in sc.regions])
    holes = shapely.union_all([Polygon(h) for r in sc.regions for h in r.holes] or [Polygon()])
    field = shapely.union_all([r.polygon for r in sc.regions]).difference(zones)
    for path in paths:
        plan = CoveragePlan.load(path)
        rects = []
        for s in plan.segments:
            u = (s.exit - s.entry) / s.length
            n = np.array([-u[1], u[0]]) * plan.footprint_m / 2
            rects.append(Polygon([s.entry + n, s.exit + n, s.exit - n, s.entry - n]))
        imaged = union_area(rects)
        pts = plan.points(1.0)[:, :2]
        inside = int(shapely.contains_xy(keep, pts[:, 0], pts[:, 1]).sum()) if keep is not None else 0
        closest = float(shapely.distance(zones, shapely.points(pts)).min()) if sc.no_fly else float("nan")
        print(f"{path}: {plan.total_length_m:.1f} m, {len(plan.segments)} segments, coverage "
              f"{field.intersection(imaged).area / field.area:.4%}, outside the outlines "
              f"{imaged.difference(outline).area:.0f} m², over holes {imaged.intersection(holes).area:.0f} m², "
              f"closest sample to a zone {closest:.2f} m, samples in a keep-out {inside}, "
              f"detours {sum(len(m.word) > 3 for m in plan.maneuvers)}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
