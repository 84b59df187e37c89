"""MAVSDK (unmodified, 4.x) against the autopilot with its simulator link idle: discovery, params,
MissionRaw mission and fence round trips, and arming refused without a position."""

from __future__ import annotations

import math

import pytest

from harness.gcs import ground_station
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
