"""Flight-test cards: real MAVSDK against the embedded autopilot flying the JSBSim Maja.

The simulator is the other side of the wire, run as its own process (it is never imported by the
autopilot): this repository's `harness/sim`, or another checkout named by HARNESS_SIM_CHECKOUT
(HARNESS_SIM_PYTHON: an interpreter with jsbsim for it). All waits are on the simulator's clock (the
recorded truth), each bounded by a wall-clock guard.

HARNESS_PX4_BUILD=<PX4 build folder> flies the same cards with real PX4 SITL (airframe
1033_jsbsim_rascal via PX4_SIM_MODEL=jsbsim_rascal) in place of the embedded autopilot.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pymap3d
import pytest

from harness.flight.gcs import ground_station
from harness.flight.sitl import AutopilotProcess
from tests.autopilot.sitl import GCS_BASE_PORT, REPO, free_instance, start_autopilot, stop_process

CHECKOUT = os.environ.get("HARNESS_SIM_CHECKOUT") or str(REPO)
HOME = (50.432, 13.807, 300.0)  # the simulator's default home (thesis airfield)
BOX_ENU = [(400.0, 300.0), (800.0, 300.0), (800.0, -200.0), (400.0, -200.0)]  # inside GF_MAX_HOR_DIST (maja.params)
ALT_M = 100.0
PX4_BUILD = os.environ.get("HARNESS_PX4_BUILD")
EXCHANGE_HZ = int(os.environ.get("HARNESS_SIM_EXCHANGE_HZ", "250" if PX4_BUILD else "50"))
WIND = os.environ.get("HARNESS_SIM_WIND", "").split(",") if os.environ.get("HARNESS_SIM_WIND") else []
"""Optional `speed_m_s,from_deg,turbulence` for hand runs; the cards' bounds are for calm air."""


class Truth:
    """The simulator's ground truth, read incrementally from the peer's JSONL file."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: list[list] = []
        self.events: list[dict] = []
        self._pos = 0

    def poll(self) -> float:
        if self.path.exists():
            with self.path.open() as f:
                f.seek(self._pos)
                while True:
                    line = f.readline()
                    if not line.endswith("\n"):
                        break
                    self._pos = f.tell()
                    rec = json.loads(line)
                    (self.events if isinstance(rec, dict) else self.rows).append(rec)
        return self.rows[-1][0] if self.rows else 0.0


async def wait_sim(truth: Truth, cond, sim_timeout_s: float, wall_guard_s: float = 120.0) -> bool:
    """Wait until cond() holds, at most sim_timeout_s of simulator time (and a wall guard)."""
    t_end = truth.poll() + sim_timeout_s
    wall_end = time.monotonic() + wall_guard_s
    while time.monotonic() < wall_end:
        now = truth.poll()
        if await cond():
            return True
        if now > t_end:
            return False
        await asyncio.sleep(0.05)
    return False


def lat_lon_e7(east: float, north: float) -> tuple[int, int]:
    lat, lon, _ = pymap3d.enu2geodetic(east, north, 0.0, *HOME)
    return round(float(lat) * 1e7), round(float(lon) * 1e7)


async def fly_sortie(instance: int, truth: Truth) -> dict:
    from mavsdk.asyncio.plugins.action.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.param.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
    from mavsdk.plugins.mission_raw import MissionItem

    res: dict = {"modes": [], "texts": [], "progress": []}
    async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 20.0) as system:
        res["autopilot"] = (await system.autopilot_type()).name
        res["vehicle"] = (await system.vehicle_type()).name
        tel, act, mr, par = (
            TelemetryAsync(system),
            ActionAsync(system),
            MissionRawAsync(system),
            ParamAsync(system),
        )

        res["FW_R_LIM"] = await par.get_param_float("FW_R_LIM")
        res["FW_P_LIM_MAX"] = await par.get_param_float("FW_P_LIM_MAX")
        res["FW_P_LIM_MIN"] = await par.get_param_float("FW_P_LIM_MIN")
        await par.set_param_float("FW_AIRSPD_TRIM", 15.0)
        await par.set_param_int("GF_ACTION", 3)
        res["GF_ACTION"] = await par.get_param_int("GF_ACTION")

        heading = math.radians(68.0)
        items = [
            MissionItem(
                0,
                6,
                22,
                1,
                1,
                0,
                0,
                0,
                math.nan,
                *lat_lon_e7(300 * math.sin(heading), 300 * math.cos(heading)),
                ALT_M,
                0,
            )
        ]
        for e, n in [*BOX_ENU, BOX_ENU[0]]:
            items.append(MissionItem(len(items), 6, 16, 0, 1, 0, 0, 0, math.nan, *lat_lon_e7(e, n), ALT_M, 0))
        items.append(
            MissionItem(len(items), 6, 17, 0, 1, 0, 0, 80.0, math.nan, *lat_lon_e7(*BOX_ENU[0]), ALT_M, 0)
        )
        await mr.upload_mission(items)
        down = await mr.download_mission()
        res["mission_roundtrip"] = [(i.command, i.x, i.y, i.z) for i in down] == [
            (i.command, i.x, i.y, i.z) for i in items
        ]
        big = [(-1500, -1500), (2500, -1500), (2500, 1500), (-1500, 1500)]
        fence = [
            MissionItem(k, 0, 5001, 0, 1, 4, 0, 0, 0, *lat_lon_e7(e, n), 0.0, 1)
            for k, (e, n) in enumerate(big)
        ]
        await mr.upload_geofence(fence)
        res["fence_roundtrip"] = [(i.x, i.y) for i in await mr.download_geofence()] == [
            (i.x, i.y) for i in fence
        ]

        async def watch_modes():
            async for mode in tel.subscribe_flight_mode():
                if not res["modes"] or res["modes"][-1][1] != mode.name:
                    res["modes"].append((truth.poll(), mode.name))

        async def watch_texts():
            async for st in tel.subscribe_status_text():
                res["texts"].append((truth.poll(), st.text))

        async def watch_progress():
            async for p in mr.subscribe_mission_progress():
                res["progress"].append((truth.poll(), p.current))

        watchers = [asyncio.ensure_future(w()) for w in (watch_modes, watch_texts, watch_progress)]

        async def armable():
            return (await tel.health()).is_armable

        assert await wait_sim(truth, armable, 120.0), "never armable"
        await act.arm()
        await mr.start_mission()
        res["t_start"] = truth.poll()
        wall_start = time.monotonic()

        async def finished():
            return await mr.is_mission_finished()

        res["finished"] = await wait_sim(truth, finished, 600.0, wall_guard_s=180.0)
        res["t_finished"] = truth.poll()
        res["mission_rtf"] = (res["t_finished"] - res["t_start"]) / (time.monotonic() - wall_start)

        await act.return_to_launch()
        res["t_rtl"] = truth.poll()

        async def home_reached():
            r = truth.rows[-1]
            return math.hypot(r[1], r[2]) < 80.0 + 30.0

        res["home_reached"] = await wait_sim(truth, home_reached, 200.0)
        res["t_home"] = truth.poll()

        # A fence that excludes where the aircraft is now: the breach must trigger GF_ACTION (Hold).
        await par.set_param_int("GF_ACTION", 2)
        far = [(3000, 3000), (4000, 3000), (4000, 4000), (3000, 4000)]
        await mr.upload_geofence(
            [
                MissionItem(k, 0, 5001, 0, 1, 4, 0, 0, 0, *lat_lon_e7(e, n), 0.0, 1)
                for k, (e, n) in enumerate(far)
            ]
        )
        res["t_fence"] = truth.poll()

        async def holding():
            return res["modes"][-1][1] == "HOLD"

        res["fence_hold"] = await wait_sim(truth, holding, 30.0)
        await wait_sim(truth, lambda: asyncio.sleep(0, False), 5.0)
        for w in watchers:
            w.cancel()
    return res


def start_px4(instance: int, rundir: Path) -> AutopilotProcess:
    """Real PX4 SITL as the autopilot, launched as the harness launches it (airframe, Maja parameters, fresh
    working directory): it connects out to 4560+N and serves MAVSDK on 14540+N."""
    px4 = AutopilotProcess("px4", instance, px4_build=Path(PX4_BUILD), console_log=rundir / "px4.log",
                           ulog_path=rundir / "flight.ulg")
    px4.start()
    return px4


def fly_with_simulator(tmp_path_factory, flight) -> dict:
    """Start the simulator peer and the autopilot for one flight; every process stopped by PID."""
    instance = free_instance(px4=bool(PX4_BUILD))
    out = tmp_path_factory.mktemp("flight") / "truth.jsonl"
    py = os.environ.get("HARNESS_SIM_PYTHON") or sys.executable
    sim = subprocess.Popen(
        [
            py,
            str(REPO / "tests" / "autopilot" / "sim_peer.py"),
            CHECKOUT,
            str(instance),
            str(EXCHANGE_HZ),
            str(out),
            *WIND,
        ],
        cwd=CHECKOUT,
        env={**os.environ, "PYTHONPATH": CHECKOUT},
    )
    ap = None
    try:
        time.sleep(1.0)
        params = Path(CHECKOUT) / "aircraft" / "maja" / "maja.params"
        extra = ["--params", str(params)] if params.exists() else []
        ap = start_px4(instance, out.parent) if PX4_BUILD else start_autopilot(instance, *extra)
        truth = Truth(out)
        t0 = time.monotonic()
        res = asyncio.run(flight(instance, truth))
        res["wall_s"] = time.monotonic() - t0
        truth.poll()
        res["truth"] = truth
        return res
    finally:
        if isinstance(ap, AutopilotProcess):
            ap.stop()
        elif ap is not None:
            stop_process(ap)
        stop_process(sim)


@pytest.fixture(scope="module")
def sortie(tmp_path_factory):
    """One flight: box mission, RTL, then a fence breach."""
    return fly_with_simulator(tmp_path_factory, fly_sortie)


GOTO_ENU = (-300.0, 200.0)
GOTO_ALT_M = 45.0


async def fly_takeoff_and_land(instance: int, truth: Truth) -> dict:
    from mavsdk.asyncio.plugins.action.action import ActionAsync
    from mavsdk.asyncio.plugins.param.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

    res: dict = {"modes": [], "landed": []}
    async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 20.0) as system:
        tel, act, par = TelemetryAsync(system), ActionAsync(system), ParamAsync(system)
        res["MIS_TAKEOFF_ALT"] = await par.get_param_float("MIS_TAKEOFF_ALT")

        async def watch_modes():
            async for mode in tel.subscribe_flight_mode():
                if not res["modes"] or res["modes"][-1][1] != mode.name:
                    res["modes"].append((truth.poll(), mode.name))

        async def watch_landed():
            async for state in tel.subscribe_landed_state():
                if not res["landed"] or res["landed"][-1][1] != state.name:
                    res["landed"].append((truth.poll(), state.name))

        watchers = [asyncio.ensure_future(w()) for w in (watch_modes, watch_landed)]

        async def armable():
            return (await tel.health()).is_armable

        assert await wait_sim(truth, armable, 120.0), "never armable"
        await act.arm()
        await act.takeoff()

        async def holding():
            return bool(res["modes"]) and res["modes"][-1][1] == "HOLD" and truth.rows[-1][3] > 10.0

        res["held"] = await wait_sim(truth, holding, 120.0)
        t_hold = truth.poll()
        await wait_sim(truth, lambda: asyncio.sleep(0, truth.poll() > t_hold + 40.0), 60.0)
        res["hold_alt"] = [r[3] for r in truth.rows if r[0] >= t_hold + 20.0]

        lat, lon, _ = pymap3d.enu2geodetic(*GOTO_ENU, 0.0, *HOME)
        await act.goto_location(
            float(lat), float(lon), HOME[2] + GOTO_ALT_M, 0.0
        )  # DO_REPOSITION (COMMAND_INT)

        async def near_goto():
            r = truth.rows[-1]
            return math.hypot(r[1] - GOTO_ENU[0], r[2] - GOTO_ENU[1]) < 120.0 and abs(r[3] - GOTO_ALT_M) < 5.0

        res["goto_reached"] = await wait_sim(truth, near_goto, 200.0)
        res["goto_mode"] = res["modes"][-1][1]
        await act.land()
        res["t_land"] = truth.poll()

        async def disarmed():
            return not await tel.armed()

        res["disarmed"] = await wait_sim(truth, disarmed, 300.0)
        for w in watchers:
            w.cancel()
    return res


@pytest.fixture(scope="module")
def takeoff_and_land(tmp_path_factory):
    """Takeoff mode to MIS_TAKEOFF_ALT, Hold, then Land mode to touchdown and auto-disarm."""
    return fly_with_simulator(tmp_path_factory, fly_takeoff_and_land)


def straight_leg_errors(rows: list[list], a: tuple[float, float], b: tuple[float, float]) -> list[float]:
    """Cross-track errors on the middle of leg a->b (from 25 % to 90 % of its length: established)."""
    ux, uy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(ux, uy)
    ux, uy = ux / length, uy / length
    out = []
    for r in rows:
        along = (r[1] - a[0]) * ux + (r[2] - a[1]) * uy
        cross = (r[2] - a[1]) * ux - (r[1] - a[0]) * uy
        if 0.25 * length <= along <= 0.9 * length and abs(cross) < 100.0:
            out.append(cross)
    return out


def test_card_mavsdk_sees_a_px4_fixed_wing_and_round_trips_mission_and_fence(sortie):
    assert sortie["autopilot"] == "PX4"
    assert sortie["vehicle"] == "FIXED_WING"
    assert sortie["mission_roundtrip"] and sortie["fence_roundtrip"]
    assert sortie["FW_R_LIM"] == 30.0 and sortie["GF_ACTION"] == 3


def test_card_modes_are_reported_as_px4s(sortie):
    modes = [m for _, m in sortie["modes"]]
    assert "MISSION" in modes
    assert modes.index("MISSION") < modes.index("RETURN_TO_LAUNCH")
    assert modes[-1] == "HOLD"


def test_card_box_mission_finishes(sortie):
    assert sortie["finished"], "mission not finished within 600 s of sim time"


def test_card_straight_legs_stay_in_the_corridor(sortie):
    rows = sortie["truth"].rows
    progress = sortie["progress"]
    rms = []
    for k, (a, b) in enumerate(zip(BOX_ENU, [*BOX_ENU[1:], BOX_ENU[0]], strict=True)):
        target = k + 2  # mission item seq of b: 0 takeoff, 1..4 box, 5 back to the first corner
        t0 = next(t for t, cur in progress if cur == target)
        t1 = next(t for t, cur in progress if cur > target)
        errs = straight_leg_errors([r for r in rows if t0 <= r[0] <= t1], a, b)
        assert len(errs) > 100, f"leg {a}->{b} not flown"
        rms.append(math.sqrt(sum(e * e for e in errs) / len(errs)))
    print("straight-leg cross-track RMS [m]:", [round(x, 2) for x in rms])
    assert max(rms) <= 2.0


def test_card_bank_pitch_and_airspeed_stay_in_limits(sortie):
    truth = sortie["truth"]
    air = [r for r in truth.rows if not r[9] and r[3] > 5.0 and r[0] >= sortie["t_start"]]
    max_bank = max(abs(math.degrees(r[4])) for r in air)
    pitches = [math.degrees(r[5]) for r in air]
    assert max_bank <= sortie["FW_R_LIM"] + 2.0, f"bank {max_bank:.1f} deg"
    assert sortie["FW_P_LIM_MIN"] <= min(pitches) and max(pitches) <= sortie["FW_P_LIM_MAX"]
    level = [r[7] for r in air if abs(r[3] - ALT_M) < 3.0 and abs(math.degrees(r[4])) < 5.0]
    assert len(level) > 500
    assert all(13.0 <= v <= 17.0 for v in level), f"airspeed {min(level):.1f}..{max(level):.1f} m/s"
    print(
        f"max bank {max_bank:.1f} deg, pitch {min(pitches):.1f}..{max(pitches):.1f} deg, "
        f"level airspeed {min(level):.2f}..{max(level):.2f} m/s, mission real-time factor "
        f"{sortie['mission_rtf']:.0f}x with MAVSDK attached, wall {sortie['wall_s']:.1f} s "
        f"for {truth.rows[-1][0]:.0f} s sim"
    )


def test_card_rtl_returns_home(sortie):
    assert sortie["home_reached"], "RTL did not bring the aircraft within 110 m of home"
    modes = dict((m, t) for t, m in sortie["modes"])
    assert modes["RETURN_TO_LAUNCH"] <= sortie["t_home"]


def test_card_fence_breach_triggers_gf_action(sortie):
    assert sortie["fence_hold"], "no Hold after the breach with GF_ACTION=2"
    assert any("Geofence breached" in text for _, text in sortie["texts"])


def test_card_takeoff_mode_climbs_to_mis_takeoff_alt_then_holds(takeoff_and_land):
    res = takeoff_and_land
    modes = [m for _, m in res["modes"]]
    assert modes[modes.index("TAKEOFF") :] == ["TAKEOFF", "HOLD", "LAND"]
    assert res["held"]
    alt = res["MIS_TAKEOFF_ALT"]
    assert all(abs(z - alt) < 3.0 for z in res["hold_alt"]), (
        f"hold altitude {min(res['hold_alt']):.1f}..{max(res['hold_alt']):.1f} m for MIS_TAKEOFF_ALT {alt} m"
    )


def test_card_land_mode_touches_down_and_disarms(takeoff_and_land):
    res = takeoff_and_land
    assert res["disarmed"], "not disarmed within 300 s of sim time after Land"
    states = [s for _, s in res["landed"]]
    assert "LANDING" in states and states[-1] == "ON_GROUND"
    after = [r for r in res["truth"].rows if r[0] >= res["t_land"]]
    assert after[-1][9], "the simulator does not report the aircraft on the ground"
    assert max(abs(math.degrees(r[4])) for r in after) <= 32.0


RUNWAY_DEG = 68.0  # the simulator starts the aircraft on its gear facing 68 deg (the thesis's heading)


CLIMB_M = 30.0
"""The survey card's NAV_LOITER_TO_ALT climbs this far above the mission altitude."""


async def fly_survey_items(instance: int, truth: Truth) -> dict:
    from mavsdk.asyncio.plugins.action.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
    from mavsdk.plugins.mission_raw import MissionItem

    res: dict = {"texts": [], "progress": []}
    async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 20.0) as system:
        tel, act, mr = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        rw = math.radians(RUNWAY_DEG)
        alt = 60.0

        def nav(cmd, e, n, z, p1=0.0, p2=0.0, p3=0.0):
            return MissionItem(0, 6, cmd, 0, 1, p1, p2, p3, math.nan, *lat_lon_e7(e, n), z, 0)

        def do(cmd, p1=0.0, p2=0.0):
            return MissionItem(0, 2, cmd, 0, 1, p1, p2, 0, 0, 0, 0, 0.0, 0)

        approach = 700.0
        items = [
            nav(22, 300 * math.sin(rw), 300 * math.cos(rw), alt),
            do(178, 0, 18.0),  # DO_CHANGE_SPEED 18 m/s airspeed
            do(206, 75.0),  # DO_SET_CAM_TRIGG_DIST 75 m
            nav(16, 400, 300, alt),
            nav(16, 800, 300, alt),
            do(206, 0.0),
            do(178, 0, 15.0),
            nav(31, 700, 0, alt + CLIMB_M, p2=85.0),  # NAV_LOITER_TO_ALT: circle (radius in param2) up 30 m
            nav(19, 300, 0, alt, p1=30.0, p3=-85.0),  # NAV_LOITER_TIME: 30 s, counter-clockwise
            nav(16, -approach * math.sin(rw), -approach * math.cos(rw), alt),
            nav(21, 0.0, 0.0, 0.0),  # NAV_LAND on the runway, at home
        ]
        for seq, it in enumerate(items):
            it.seq = seq
        items[0].current = 1
        await mr.upload_mission(items)

        async def watch_texts():
            async for st in tel.subscribe_status_text():
                res["texts"].append((truth.poll(), st.text))

        async def watch_progress():
            async for p in mr.subscribe_mission_progress():
                res["progress"].append((truth.poll(), p.current))

        watchers = [asyncio.ensure_future(w()) for w in (watch_texts, watch_progress)]

        async def armable():
            return (await tel.health()).is_armable

        assert await wait_sim(truth, armable, 120.0), "never armable"
        await act.arm()
        await mr.start_mission()

        async def finished_and_disarmed():
            return await mr.is_mission_finished() and not await tel.armed()

        res["done"] = await wait_sim(truth, finished_and_disarmed, 900.0, wall_guard_s=240.0)
        res["landed_state"] = (await tel.landed_state()).name
        for w in watchers:
            w.cancel()
    return res


@pytest.fixture(scope="module")
def survey_items(tmp_path_factory):
    """A mission with speed changes, camera triggering, loiter to altitude and loiter time, and a runway landing."""
    return fly_with_simulator(tmp_path_factory, fly_survey_items)


def _window(progress, seq):
    t0 = next(t for t, cur in progress if cur == seq)
    t1 = next(t for t, cur in progress if cur > seq)
    return t0, t1


def test_card_survey_mission_runs_every_item_and_lands(survey_items):
    res = survey_items
    assert res["done"], "mission not finished and disarmed within 900 s of sim time"
    assert res["landed_state"] == "ON_GROUND"
    last = res["truth"].rows[-1]
    assert last[9] and math.hypot(last[1], last[2]) < 250.0, f"stopped at ({last[1]:.0f}, {last[2]:.0f}) m"


def test_card_do_change_speed_sets_the_airspeed(survey_items):
    t0, t1 = _window(survey_items["progress"], 4)
    tas = [r[7] for r in survey_items["truth"].rows if t0 + 10.0 <= r[0] <= t1]
    assert abs(sum(tas) / len(tas) - 18.0) < 1.0


def test_card_camera_trigger_distance_is_recorded(survey_items):
    texts = [t for _, t in survey_items["texts"]]
    assert "Camera trigger distance 75.0 m" in texts and "Camera trigger distance 0.0 m" in texts


def test_card_loiter_to_alt_climbs_and_loiter_time_lasts_as_long_as_asked(survey_items):
    progress = survey_items["progress"]
    t0, t1 = _window(progress, 7)
    climbed = max(r[3] for r in survey_items["truth"].rows if t0 <= r[0] <= t1)
    assert climbed >= 60.0 + CLIMB_M - 10.0  # within NAV_FW_ALT_RAD of the item's altitude before it is left
    t0, t1 = _window(progress, 8)
    assert t1 - t0 >= 30.0


UTURN_R = 85.0
UTURN_C = (700.0, 85.0)


async def fly_uturn(instance: int, truth: Truth) -> dict:
    from mavsdk.asyncio.plugins.action.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.param.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
    from mavsdk.plugins.mission_raw import MissionItem

    pts = [(200.0, 0.0), (700.0, 0.0)]
    pts += [
        (UTURN_C[0] + UTURN_R * math.sin(math.radians(a)), UTURN_C[1] - UTURN_R * math.cos(math.radians(a)))
        for a in range(15, 180, 15)
    ]
    pts += [(700.0, 170.0), (200.0, 170.0)]
    res: dict = {}
    async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 20.0) as system:
        tel, act, mr = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        res["NPFG_PERIOD"] = await ParamAsync(system).get_param_float("NPFG_PERIOD")
        items = [MissionItem(0, 6, 22, 1, 1, 0, 0, 0, math.nan, *lat_lon_e7(100.0, 0.0), ALT_M, 0)]
        for e, n in pts:
            items.append(MissionItem(len(items), 6, 16, 0, 1, 0, 0, 0, math.nan, *lat_lon_e7(e, n), ALT_M, 0))
        await mr.upload_mission(items)

        async def armable():
            return (await tel.health()).is_armable

        assert await wait_sim(truth, armable, 120.0), "never armable"
        await act.arm()
        await mr.start_mission()

        async def finished():
            return await mr.is_mission_finished()

        res["finished"] = await wait_sim(truth, finished, 600.0)
    return res


@pytest.fixture(scope="module")
def uturn(tmp_path_factory):
    """A U-turn flown as waypoints every 15 deg on an 85 m arc (how a Dubins turn becomes a mission)."""
    return fly_with_simulator(tmp_path_factory, fly_uturn)


def test_card_uturn_on_a_sampled_arc_lags_no_more_than_the_guidance_predicts(uturn):
    """Each chord is followed as a line (as PX4 does), so a sampled arc is flown outside it by up
    to the steady-state lag V^2 / (R w^2), w = 2 pi / NPFG_PERIOD; the leg after it is tracked again."""
    assert uturn["finished"]
    rows = [r for r in uturn["truth"].rows if r[3] > ALT_M - 10.0]
    arc = [math.hypot(r[1] - UTURN_C[0], r[2] - UTURN_C[1]) - UTURN_R for r in rows if r[1] > UTURN_C[0]]
    rms = math.sqrt(sum(e * e for e in arc) / len(arc))
    omega = 2 * math.pi / uturn["NPFG_PERIOD"]
    bound = 15.0**2 / (UTURN_R * omega**2)
    back = [r[2] - 170.0 for r in rows if 250.0 < r[1] < 600.0 and r[2] > 100.0]
    back_rms = math.sqrt(sum(e * e for e in back) / len(back))
    print(f"U-turn: radial RMS {rms:.1f} m (bound {bound:.1f} m), return leg RMS {back_rms:.2f} m")
    assert len(arc) > 100 and rms <= bound
    assert back_rms <= 2.0


def test_card_goto_location_repositions_the_hold(takeoff_and_land):
    assert takeoff_and_land["goto_reached"], "not circling the goto point within 200 s of sim time"
    assert takeoff_and_land["goto_mode"] == "HOLD"
