"""Upload the harness's fence for scenario 1 with one exclusion polygon to real PX4 SITL (instance 4), download
it back, and ask PX4's navigator how it parsed it (`navigator status` prints Geofence::printStatus):

    HARNESS_PLAN_CACHE=/tmp/plans .venv/bin/python docs/px4/nofly_fence_status.py"""
import asyncio
import subprocess
from pathlib import Path

import numpy as np

from harness.flight.gcs import ground_station
from harness.flight.sitl import Sitl, SitlOptions
from harness.mission import fence_items, mission_for_scenario
from harness.mission.fence import with_no_fly
from harness.sim.server import SimConfig
from planner.plan import plan_scenario
from planner.scenario import load_scenario


class Zone:
    name, margin_m = "test zone", 37.5
    vertices = np.array([-243.0, 107.0]) + 25.0 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])


scenario = load_scenario("scenario1")
plan = plan_scenario(scenario)
_, fence = mission_for_scenario(scenario, plan)
items = fence_items(with_no_fly(fence, [Zone]), plan.origin)
build = Path("/work/px4/build/px4_sitl_default")


async def main(sitl):
    from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync

    async with ground_station(sitl.options.mavsdk_address, 60.0) as system:
        mr = MissionRawAsync(system)
        await mr.upload_geofence([it.to_mavsdk() for it in items])
        print("upload_geofence: accepted (no MissionRawError)", flush=True)
        back = [(i.command, int(i.param1), i.x, i.y) for i in await mr.download_geofence()]
        sent = [(it.command, int(it.param1), it.x, it.y) for it in items]
        print(f"download_geofence: {len(back)} items, identical to the {len(sent)} sent: {back == sent}", flush=True)
        for wait_s in (3.0, 10.0, 20.0):
            await asyncio.sleep(wait_s)
            out = subprocess.run([str(build / "bin" / "px4-navigator"), "--instance", "4", "status"],
                                 cwd=sitl.autopilot.workdir, capture_output=True, text=True, timeout=20)
            print(f"px4-navigator status (sim t {sitl.simulator.sim_time_s:.1f} s):", out.stdout.strip(),
                  out.stderr.strip(), flush=True)


with Sitl(SitlOptions(SimConfig(instance=4), "px4", px4_build=build)) as sitl:
    asyncio.run(main(sitl))
