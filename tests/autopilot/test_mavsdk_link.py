"""MAVSDK (unmodified, 4.x) against the autopilot with its simulator link idle: discovery, params,
MissionRaw mission and fence round trips, and arming refused without a position."""

from __future__ import annotations

import math

import pytest

from harness.flight.gcs import ground_station
from tests.autopilot.sitl import GCS_BASE_PORT


async def test_card_mavsdk_talks_to_the_autopilot_without_a_simulator(instance, autopilot):
    from mavsdk.asyncio.plugins.action.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.param.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
    from mavsdk.plugins.action import ActionError
    from mavsdk.plugins.mission_raw import MissionItem

    async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 15.0) as system:
        assert (await system.autopilot_type()).name == "PX4"
        assert (await system.vehicle_type()).name == "FIXED_WING"
        par = ParamAsync(system)
        assert await par.get_param_float("FW_AIRSPD_TRIM") == 15.0
        await par.set_param_float("NAV_LOITER_RAD", 90.0)
        assert await par.get_param_float("NAV_LOITER_RAD") == 90.0
        await par.set_param_int("GF_ACTION", 5)
        assert await par.get_param_int("GF_ACTION") == 5

        mr = MissionRawAsync(system)
        lat, lon = 504320000, 138070000
        items = [MissionItem(0, 6, 22, 1, 1, 0, 0, 0, math.nan, lat, lon, 100.0, 0)]
        for k in range(4):
            items.append(
                MissionItem(k + 1, 6, 16, 0, 1, 0, 0, 0, math.nan, lat + 40000 * k, lon + 30000, 100.0, 0)
            )
        items.append(MissionItem(5, 6, 21, 0, 1, 0, 0, 0, math.nan, lat, lon, 0.0, 0))
        await mr.upload_mission(items)
        assert [(i.command, i.x, i.y, i.z) for i in await mr.download_mission()] == [
            (i.command, i.x, i.y, i.z) for i in items
        ]
        fence = [
            MissionItem(k, 0, 5001, 0, 1, 3, 0, 0, 0, lat + d, lon + e, 0.0, 1)
            for k, (d, e) in enumerate([(-9000, -9000), (9000, -9000), (0, 9000)])
        ]
        await mr.upload_geofence(fence)
        assert [(i.x, i.y) for i in await mr.download_geofence()] == [(i.x, i.y) for i in fence]

        tel = TelemetryAsync(system)
        assert (await tel.flight_mode()).name == "HOLD"
        assert not (await tel.health()).is_armable
        with pytest.raises(ActionError, match="DENIED"):
            await ActionAsync(system).arm()


async def test_card_mavsdk_can_set_telemetry_rates_the_autopilot_streams(instance, autopilot):
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

    async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 15.0) as system:
        tel = TelemetryAsync(system)
        for set_rate in (
            tel.set_rate_position,
            tel.set_rate_attitude_euler,
            tel.set_rate_in_air,
            tel.set_rate_battery,
            tel.set_rate_position_velocity_ned,
        ):
            await set_rate(10.0)


async def test_card_mavsdk_uploads_an_exclusion_polygon_and_reads_it_back(instance, autopilot):
    """The harness's fence upload with a no-fly zone (inclusion polygon, then the zone's
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION vertices) is accepted and comes back item for item."""
    import numpy as np
    from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync

    from harness.mission import Fence, MissionItem, fence_items
    from planner.geodesy import GeodeticOrigin
    from planner.scenario import NoFlyZone

    square = np.array([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)])
    fence = Fence(500.0 * square, 150.0, "card", (NoFlyZone("pond", np.array([200.0, 0.0]) + 40.0 * square, 30.0),))
    items = fence_items(fence, GeodeticOrigin(50.432, 13.807, 300.0))
    async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 15.0) as system:
        mr = MissionRawAsync(system)
        await mr.upload_geofence([it.to_mavsdk() for it in items])
        back = tuple(MissionItem.from_mavsdk(it) for it in await mr.download_geofence())
    assert [it.command for it in back] == [5001] * 4 + [5002] * 4
    assert [(it.command, it.param1, it.x, it.y) for it in back] == [(it.command, it.param1, it.x, it.y) for it in items]
