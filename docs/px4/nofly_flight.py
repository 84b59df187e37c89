"""Scenario 1 flown with a 50 m square no-fly zone (a fence exclusion polygon): by default where the fence is
farthest from the route; with `across`, on the middle of the second coverage segment (no waypoint in it).

    HARNESS_PLAN_CACHE=/tmp/plans .venv/bin/python docs/px4/nofly_flight.py px4|embedded OUT_DIR [across]

Real PX4 comes from /work/px4/build/px4_sitl_default; instance 4. Prints the fence items, the flight's mode,
breach and ground-station events and the score's fence breaches and no-fly section (docs/PX4.md)."""
import sys
from pathlib import Path

import numpy as np
from shapely.geometry import LineString, Point

from harness.flight.orchestrator import Flight, FlightOptions
from harness.flight.sitl import AutopilotChoice
from harness.mission import build_mission, home_from_scenario, mission_for_scenario
from harness.mission.fence import with_no_fly
from harness.sim.wind import WindSettings
from planner.plan import plan_scenario
from planner.scenario import load_scenario


class Zone:
    def __init__(self, name, vertices, margin_m):
        self.name, self.vertices, self.margin_m = name, vertices, margin_m


autopilot = sys.argv[1] if len(sys.argv) > 1 else "px4"
out = Path(sys.argv[2])
scenario = load_scenario("scenario1")
plan = plan_scenario(scenario)
mission, fence = mission_for_scenario(scenario, plan)
route = LineString(np.vstack([plan.points(5.0)[:, :2], mission.positions_enu(plan.origin)[:, :2]]))
inner = fence.polygon.buffer(-40.0)
xs, ys = np.meshgrid(np.linspace(*inner.bounds[0::2], 80), np.linspace(*inner.bounds[1::2], 80))
cands = [Point(x, y) for x, y in zip(xs.ravel(), ys.ravel(), strict=True) if inner.contains(Point(x, y))]
best = max(cands, key=route.distance)
c = np.array([best.x, best.y])
if "across" in sys.argv[3:]:
    seg = plan.segments[1]
    c = (np.asarray(seg.entry) + np.asarray(seg.exit)) / 2.0
    print(f"segment 1 length {seg.length:.0f} m", flush=True)
square = c + 25.0 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
zone = Zone("test zone", square, 37.5)
fence = with_no_fly(fence, [zone])
print(f"zone centre E {c[0]:.0f} N {c[1]:.0f}, {route.distance(Point(c)) - 25:.0f} m from the route", flush=True)
mission = build_mission(plan, home_from_scenario(scenario), fence)
print("fence items:", [(it.command, int(it.param1)) for it in mission.fence_items], flush=True)
choice = AutopilotChoice(autopilot, 4, Path("/work/px4/build/px4_sitl_default") if autopilot == "px4" else None)
flight = Flight(scenario, plan, mission, fence, out, FlightOptions(
    WindSettings(0.0, 270.0, seed=1), 1, choice, sim_timeout_s=300.0 if "across" in sys.argv[3:] else None))
result = flight.run()
print("completed", result.completed, result.reason, flush=True)
for e in flight.events:
    if e["name"] in ("mode", "fence_breach", "error", "gcs", "timeout"):
        print(f"  t={e['t']:.1f} {e['name']}: {e['message']}", flush=True)
if result.score:
    print("fence_breaches", result.score.fence_breaches, "no_fly", result.score.no_fly, flush=True)
print("log", result.log_path)
