"""The plan as a table on the console: what `harness plan` prints, and every command that flies a plan before
it flies."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Console
from rich.table import Table

if TYPE_CHECKING:
    from planner.plan import CoveragePlan
    from planner.scenario import Scenario


def print_plan(console: Console, scenario: Scenario, plan: CoveragePlan) -> None:
    table = Table(title=f"{scenario.name}: coverage plan", show_header=False)
    table.add_column("", style="bold")
    table.add_column("")
    heads = ", ".join(f"{name} {h:.0f}°" for (name, _), h in zip(plan.regions, plan.to_dict(ds=1e9)["headings_deg"],
                                                                      strict=True))
    table.add_row("coverage headings (compass)", heads)
    table.add_row("segments", f"{len(plan.segments)}  (re-entries: {plan.reentries})")
    table.add_row("coverage length", f"{plan.coverage_length_m:.1f} m")
    table.add_row("turning length", f"{plan.turning_length_m:.1f} m")
    table.add_row("total length", f"{plan.total_length_m:.1f} m")
    table.add_row("flight time", f"{plan.flight_time_s / 60:.1f} min at {plan.cruise_speed_m_s:g} m/s")
    table.add_row("turn radius / footprint", f"{plan.turn_radius_m:g} m / {plan.footprint_m:.1f} m")
    strips = plan.strips
    if strips:
        how = (f"optimised: offsets chosen, ends trimmed (images reach {strips['reach_m']:.1f} m beyond)"
               if strips["optimized"] else "the thesis's: centred, prolonged to the region's edge")
        table.add_row("strips", how)
        table.add_row("footprint coverage", ", ".join(f"{name} {c:.2%}" for name, c in strips["coverage"].items()))
    s = plan.search
    if "step_deg" in s:
        table.add_row("search", f"{s['method']}, {s['step_deg']:g}° grid, {s['solved']} of {_count(s['combinations'])} "
                                f"combinations solved, {s['elapsed_s']:.1f} s")
    elif "method" in s:
        table.add_row("made by", s["method"])
    if "chosen" in s:
        table.add_row("search chosen", s["chosen"])
    if "lower_bound_m" in s:
        above = plan.total_length_m / s["lower_bound_m"] - 1.0
        above_grid = plan.total_length_m / s["grid_lower_bound_m"] - 1.0
        table.add_row("lower bounds", f"the plan is {above:.2%} above {s['lower_bound_m']:.0f} m (no tour at its "
                                      f"headings is shorter) and {above_grid:.2%} above "
                                      f"{s['grid_lower_bound_m']:.0f} m (none on the grid is); no proof of optimality")
    if "proven_optimal" in s:
        table.add_row("tour optimality", "proven for these headings" if s["proven_optimal"]
                      else f"not proven, gap {s['gap']:.2%}")
    key = "length_no_reentry_m" if plan.no_reentry else "length_m"
    reference = scenario.reference.get(key)
    if reference and scenario.turn_radius_m == 85.0 and abs(scenario.footprint_m - 75.0) < 1e-6:
        diff = 100.0 * (plan.total_length_m - reference) / reference
        table.add_row("thesis", f"{reference:g} m ({diff:+.1f} %)")
    console.print(table)


def _count(n: int) -> str:
    """A count as digits up to a trillion, as a power of ten above (8 regions on a 5° grid have 36^8)."""
    return str(n) if n < 10**12 else f"~10^{len(str(n)) - 1}"
