"""Failsafe cards with a hand-set state (no simulator): each NAV_DLL_ACT and COM_LOW_BAT_ACT against PX4's
commander (failsafe.cpp, framework.cpp), the COM_FAIL_ACT_T hold first, what a returning link does, and the
failure detector's attitude check (FailureDetector.cpp) before and after arming."""

from __future__ import annotations

import math

import pytest

from harness.autopilot.failsafe import Failsafe
from harness.autopilot.modes import NavMode
from harness.autopilot.navigator import Navigator
from harness.autopilot.params import ParamStore

LAT, LON, ALT = 50.432, 13.807, 300.0


def flying(tmp_path, **params: float) -> tuple[Navigator, Failsafe, list[str]]:
    """Armed and in the air over home in Hold, with these parameters over the autopilot's defaults."""
    f = tmp_path / "p.params"
    f.write_text("".join(f"1\t1\t{k}\t{v}\t{6 if isinstance(v, int) else 9}\n" for k, v in params.items()))
    texts: list[str] = []
    store = ParamStore(f)
    nav = Navigator(store, lambda sev, t: texts.append(t), lambda seq: None, lambda seq: None)
    nav.set_origin(LAT, LON, ALT)
    s = nav.state
    s.valid, s.airspeed, s.ve, s.z = True, 15.0, 15.0, 100.0
    s.lat_deg, s.lon_deg, s.alt_m = LAT, LON, ALT + 100.0
    nav.step(s)  # a flying start
    nav.home, nav.ground_z, nav.landed = (0.0, 0.0, 0.0), 0.0, False
    nav.armed = True
    return nav, Failsafe(store, lambda sev, t: texts.append(t)), texts


def parked(tmp_path, **params: float) -> tuple[Navigator, Failsafe, list[str]]:
    """Disarmed on its gear at home in Hold (as PX4 boots), with these parameters over the defaults."""
    nav, fs, texts = flying(tmp_path, **params)
    nav.armed, nav.landed = False, True
    s = nav.state
    s.airspeed = s.ve = s.z = 0.0
    s.alt_m = ALT
    texts.clear()
    return nav, fs, texts


def tilted(nav: Navigator, fs: Failsafe, t0: float, t1: float, roll_deg: float, pitch_deg: float = 0.0,
           dt: float = 0.04) -> None:
    """Step the failsafe and the navigator from t0 to t1 with the aircraft held at this roll and pitch."""
    s, t = nav.state, t0
    while t < t1 - 1e-9:
        s.t, s.roll, s.pitch = t, math.radians(roll_deg), math.radians(pitch_deg)
        fs.update(t, 0.0, nav)
        nav.step(s)
        t += dt


def test_card_a_maja_turned_over_on_its_gear_is_refused_arming_until_it_is_upright(tmp_path):
    """PX4's failure detector runs while disarmed (Hold controls the attitude): roll beyond FD_FAIL_R (60°) for
    FD_FAIL_R_TTRI (0.3 s) fails the health check, said once as "Preflight Fail: Attitude failure (roll)"."""
    nav, fs, texts = parked(tmp_path)
    tilted(nav, fs, 0.0, 0.2, 180.0)
    assert nav.prearm_ok(True) is None, "flagged before FD_FAIL_R_TTRI"
    tilted(nav, fs, 0.2, 2.0, 180.0)
    assert nav.prearm_ok(True) == "Attitude failure (roll)"
    assert nav.arm(True) == "Attitude failure (roll)" and not nav.armed
    assert texts == ["Preflight Fail: Attitude failure (roll)"]
    tilted(nav, fs, 2.0, 2.1, 0.0)
    assert nav.prearm_ok(True) is None, "the flag falls at once with the attitude back within the limit"
    tilted(nav, fs, 2.1, 3.0, 5.0, pitch_deg=-75.0)
    assert nav.prearm_ok(True) == "Attitude failure (pitch)"


def test_card_an_attitude_failure_right_after_arming_disarms_later_it_only_warns_or_terminates(tmp_path):
    """fd_critical_failure (failsafe.cpp): within COM_LKDOWN_TKO + COM_SPOOLUP_TIME (3 + 1 s) of arming it
    disarms; later the flight-termination circuit breaker CBRK_FLIGHTTERM (121212: PX4's default) leaves a
    warning, and with it cleared the flight is terminated."""
    nav, fs, texts = parked(tmp_path)
    tilted(nav, fs, 10.0, 10.2, 0.0)
    assert nav.arm(True) is None and nav.armed_t == pytest.approx(10.16)
    tilted(nav, fs, 12.0, 13.0, 70.0)
    assert not nav.armed and texts[-2:] == ["Failsafe activated", "Disarmed by failsafe"]
    for breaker, terminated in ((121212, False), (0, True)):
        nav, fs, texts = flying(tmp_path, CBRK_FLIGHTTERM=breaker)
        nav.armed_t = 0.0
        tilted(nav, fs, 20.0, 21.0, -70.0)
        assert nav.armed and nav.terminated == terminated
        assert texts.count("Failsafe activated") == 1


def run(nav: Navigator, fs: Failsafe, t0: float, t1: float, quiet_from: float | None, battery: float = 1.0,
        dt: float = 0.04) -> list[tuple[float, NavMode]]:
    """Step from t0 to t1; the ground station silent since `quiet_from` (None: heard every step). The modes
    entered, with their times."""
    modes, t = [], t0
    while t < t1:
        fs.update(t, 0.0 if quiet_from is None or t < quiet_from else t - quiet_from, nav, battery)
        if not modes or modes[-1][1] != nav.mode:
            modes.append((t, nav.mode))
        t += dt
    return modes


@pytest.mark.parametrize(("act", "final"), [(2, NavMode.RTL), (3, NavMode.LAND)])
def test_card_datalink_lost_holds_com_fail_act_t_then_acts(tmp_path, act, final):
    nav, fs, texts = flying(tmp_path, NAV_DLL_ACT=act)
    nav.set_mode(NavMode.HOLD)
    modes = run(nav, fs, 0.0, 30.0, quiet_from=5.0)
    assert [m for _, m in modes] == [NavMode.HOLD, final]
    assert modes[1][0] == pytest.approx(5.0 + 10.0 + 5.0, abs=0.1)  # COM_DL_LOSS_T, then COM_FAIL_ACT_T
    lost = texts.index("Connection to ground station lost")
    assert texts[lost + 1] == "Failsafe activated, entering Hold for 5 seconds"


def test_card_nav_dll_act_0_only_reports_the_loss(tmp_path):
    nav, fs, texts = flying(tmp_path, NAV_DLL_ACT=0)
    nav.set_mode(NavMode.RTL)
    assert [m for _, m in run(nav, fs, 0.0, 30.0, quiet_from=1.0)] == [NavMode.RTL]
    assert "Connection to ground station lost" in texts


def test_card_a_link_back_during_the_hold_resumes_the_mode_flown_but_a_return_stays(tmp_path):
    nav, fs, texts = flying(tmp_path, NAV_DLL_ACT=2)
    nav.set_mode(NavMode.RTL)
    nav.set_mode(NavMode.HOLD)
    run(nav, fs, 0.0, 12.0, quiet_from=0.0)  # lost at 10 s, holding
    assert nav.mode == NavMode.HOLD and fs.gcs_lost
    run(nav, fs, 12.0, 13.0, quiet_from=None)
    assert "GCS connection regained" in texts and nav.mode == NavMode.HOLD and fs.action is None
    nav2, fs2, _ = flying(tmp_path, NAV_DLL_ACT=2)
    run(nav2, fs2, 0.0, 20.0, quiet_from=0.0)
    assert nav2.mode == NavMode.RTL
    run(nav2, fs2, 20.0, 25.0, quiet_from=None)
    assert nav2.mode == NavMode.RTL  # ClearCondition OnModeChangeOrDisarm: the return goes on


@pytest.mark.parametrize(("act", "critical", "emergency"), [
    (0, NavMode.MISSION, NavMode.MISSION), (2, NavMode.LAND, NavMode.LAND), (3, NavMode.RTL, NavMode.LAND)])
def test_card_battery_warnings_and_com_low_bat_act(tmp_path, act, critical, emergency):
    nav, fs, texts = flying(tmp_path, COM_LOW_BAT_ACT=act, COM_FAIL_ACT_T=0.0)
    nav.mode = NavMode.MISSION  # as flown; the mode itself is not stepped here
    run(nav, fs, 0.0, 1.0, None, battery=0.10)  # below BAT_LOW_THR 0.15: warns only
    assert nav.mode == NavMode.MISSION and texts[-1] == "Low battery level, return advised"
    run(nav, fs, 1.0, 2.0, None, battery=0.06)  # below BAT_CRIT_THR 0.07
    assert nav.mode == critical and "Critical battery level, land now" in texts
    run(nav, fs, 2.0, 3.0, None, battery=0.04)  # below BAT_EMERGEN_THR 0.05
    assert nav.mode == emergency and "Emergency battery level, land immediately" in texts
    run(nav, fs, 3.0, 4.0, None, battery=0.5)
    assert fs.battery_warning == 3  # warnings never fall while armed


@pytest.mark.parametrize(("gf_action", "flying_in", "modes", "delayed"), [
    (3, NavMode.HOLD, [NavMode.HOLD, NavMode.RTL], True),
    (5, NavMode.RTL, [NavMode.HOLD, NavMode.LAND], True),
    (2, NavMode.RTL, [NavMode.HOLD], False),
])
def test_card_a_geofence_breach_holds_com_fail_act_t_before_return_or_land_and_holds_at_once(
        tmp_path, gf_action, flying_in, modes, delayed):
    nav, fs, texts = flying(tmp_path, GF_ACTION=gf_action)
    nav.set_mode(flying_in)
    fs.update(0.0, 0.0, nav)
    assert nav.mode == flying_in
    nav.fence_action = {3: NavMode.RTL, 5: NavMode.LAND, 2: NavMode.HOLD}[gf_action]  # the navigator's breach
    seen = run(nav, fs, 1.0, 20.0, quiet_from=None)
    assert [m for _, m in seen] == modes
    assert seen[0][0] == 1.0, "the failsafe takes the breach in the step it is reported"
    if delayed:
        assert seen[1][0] == pytest.approx(1.0 + 5.0, abs=0.05)  # COM_FAIL_ACT_T in Hold first
    assert ("Failsafe activated, entering Hold for 5 seconds" in texts) == delayed


def test_card_a_dead_reckoned_position_past_com_pos_low_eph_returns_from_hold_and_resumes_when_it_clears(tmp_path):
    """PX4 (estimatorCheck.cpp, failsafe.cpp): eph above COM_POS_LOW_EPH in Mission or Hold → Return after
    COM_FAIL_ACT_T in Hold; cleared (WhenConditionClears) the mode flown
    comes back. Near 2.5 × COM_POS_FS_EPH the approaching-threshold warning, once."""
    nav, fs, texts = flying(tmp_path)
    nav.set_mode(NavMode.HOLD)
    low, fs_eph = fs.p["COM_POS_LOW_EPH"], fs.p["COM_POS_FS_EPH"]
    modes, t = [], 0.0
    for eph in [low - 1.0] * 25 + [low + 1.0] * 250 + [None] * 25:
        fs.update(t, 0.0, nav, 1.0, eph)
        if not modes or modes[-1][1] != nav.mode:
            modes.append((t, nav.mode))
        t += 0.04
    assert [m for _, m in modes] == [NavMode.HOLD, NavMode.RTL, NavMode.HOLD]
    assert modes[1][0] == pytest.approx(1.0 + fs.p["COM_FAIL_ACT_T"], abs=0.05)
    assert modes[2][0] == pytest.approx(11.0, abs=0.05)  # the GPS back: failsafe cleared
    assert texts.count("Failsafe activated, entering Hold for 5 seconds") == 1
    fs.update(t, 0.0, nav, 1.0, 2.5 * fs_eph - 5.0)
    fs.update(t + 0.04, 0.0, nav, 1.0, 2.5 * fs_eph - 4.0)
    assert texts.count("Estimated position error is approaching the failsafe threshold") == 1
