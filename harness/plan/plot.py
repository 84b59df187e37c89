"""PNG figures: the planned path over its regions (thesis Fig. 6.3a); flights add their tracks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon as PolygonPatch

from planner.plan import CoveragePlan


def plot_plan(plan: CoveragePlan, path: str | Path, title: str | None = None) -> None:
    fig = Figure(figsize=(8, 8), dpi=120)
    ax = fig.subplots()
    draw_plan(ax, plan)
    ax.set_title(title or f"{plan.scenario}: {plan.total_length_m:.0f} m "
                 f"({len(plan.segments)} segments, {plan.reentries} re-entries)")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def draw_plan(ax, plan: CoveragePlan) -> None:
    """Regions, footprint strips, segments, maneuvers, start and end, on ENU axes in metres."""
    for i, (name, vertices) in enumerate(plan.regions):
        ax.add_patch(PolygonPatch(vertices, closed=True, facecolor="#9ecae1", edgecolor="#3182bd", alpha=0.6,
                                  label="regions" if i == 0 else None))
        centre = vertices.mean(axis=0)
        ax.annotate(name, centre, ha="center", fontsize=8, color="#08519c")
    holes = [h for region_holes in plan.holes for h in region_holes]
    for i, h in enumerate(holes):
        ax.add_patch(PolygonPatch(h, closed=True, facecolor="white", edgecolor="#3182bd", ls="--",
                                  label="holes" if i == 0 else None))
    keep_outs = plan.keep_outs()
    for i, part in enumerate(getattr(keep_outs, "geoms", [keep_outs]) if keep_outs is not None else []):
        ax.add_patch(PolygonPatch(np.asarray(part.exterior.coords), closed=True, facecolor="none",
                                  edgecolor="#a50f15", ls=":", label="keep-outs" if i == 0 else None))
    for i, (name, vertices, _) in enumerate(plan.no_fly):
        ax.add_patch(PolygonPatch(vertices, closed=True, facecolor="#fb6a4a", edgecolor="#a50f15", alpha=0.7,
                                  label="no-fly zones" if i == 0 else None))
        ax.annotate(name, vertices.mean(axis=0), ha="center", fontsize=8, color="#67000d")
    half = plan.footprint_m / 2.0
    reach = plan.strips.get("reach_m", 0.0)  # trimmed segments' images reach beyond their ends
    for i, s in enumerate(plan.segments):
        along = (s.exit - s.entry) / max(s.length, 1e-9)
        normal = np.array([-along[1], along[0]]) * half
        entry, exit_ = s.entry - reach * along, s.exit + reach * along
        strip = np.array([entry + normal, exit_ + normal, exit_ - normal, entry - normal])
        ax.add_patch(PolygonPatch(strip, closed=True, facecolor="#fdae6b", alpha=0.25, edgecolor="none",
                                  label="footprint" if i == 0 else None))
    samples = plan.points(1.0)
    ax.plot(samples[:, 0], samples[:, 1], color="#08306b", lw=1.0, label="planned path")
    for i, s in enumerate(plan.segments):
        ax.plot(*np.array([s.entry, s.exit]).T, color="#e6550d", lw=2.0, label="segments" if i == 0 else None)
    for pose, color, label in ((plan.start, "#fec44f", "start"), (plan.end, "#31a354", "end")):
        ax.plot(pose.x, pose.y, "o", color=color, ms=9, mec="k", label=label)
        ax.arrow(pose.x, pose.y, 40 * np.cos(pose.heading), 40 * np.sin(pose.heading), width=3, color=color,
                 length_includes_head=True)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.grid(alpha=0.3)
