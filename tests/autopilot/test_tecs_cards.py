"""Cards for the port of PX4's TECS (harness/autopilot/tecs.py) on a test stand: the aircraft's state is what each
card says it is, TECS runs at 50 Hz on it, and the cards read its reference, set-points and outputs. Parameters are
default.params' (PX4's defaults, FW_T_CLMB_MAX 3, FW_T_SINK_MAX 4, FW_THR_TRIM 0.5, FW_AIRSPD_MIN/TRIM 10/15)."""

from __future__ import annotations

import math

import pytest

from harness.autopilot.navigator import TecsCall
from harness.autopilot.params import ParamStore
from harness.autopilot.tecs import Tecs

DT = 0.02
TRIM = 0.5


def stand(alt: float = 100.0, eas: float = 15.0, eas2tas: float = 1.0) -> Tecs:
    """TECS initialised at t = 0 on an aircraft at alt (m) and eas (m/s), level."""
    tecs = Tecs(ParamStore())
    tecs.initialize(0.0, alt, 0.0, eas, eas2tas)
    return tecs


def fly(tecs: Tecs, seconds: float, alt: float = 100.0, alt_sp: float = 100.0, eas: float = 15.0,
        eas_sp: float = 15.0, eas2tas: float = 1.0, climb: float = 3.0, sink: float = 2.0, t0: float = 0.0,
        rate: float = math.nan) -> float:
    """Update TECS every DT for `seconds` after t0 with the aircraft held where the arguments say (`rate`: a
    height-rate set-point instead of alt_sp); the end time."""
    n = round(seconds / DT)
    for k in range(1, n + 1):
        tecs.update(t0 + k * DT, alt, alt_sp, eas_sp, eas, eas2tas, 0.0, 1.0, TRIM, TRIM, math.radians(-25.0),
                    math.radians(25.0), climb, sink, 0.0, rate)
    return t0 + n * DT


def test_card_level_at_the_set_point_and_trim_airspeed_is_trim_throttle_and_zero_pitch():
    tecs = stand()
    fly(tecs, 2.0)
    assert tecs.throttle_setpoint == pytest.approx(TRIM, abs=1e-12)
    assert tecs.pitch_setpoint == pytest.approx(0.0, abs=1e-12)
    assert tecs.control.ratio_undersped == 0.0


def test_card_an_altitude_step_is_followed_at_the_reference_models_climb_then_sink_rate():
    """100 -> 150 m: the reference climbs at FW_T_CLMB_R_SP (3 m/s), reached at FW_T_VERT_ACC (7 m/s^2) in 0.43 s, so
    5 s on it is 100 + 3 x 5 - 3^2 / (2 x 7) = 114.36 m; it brakes onto 150 m without passing it. Back down to 100 m
    at FW_T_SINK_R_SP (2 m/s). The aircraft held below the reference is asked to climb: throttle and pitch up."""
    tecs = stand()
    t = fly(tecs, 1.0, alt_sp=150.0)
    assert tecs.throttle_setpoint > TRIM and tecs.pitch_setpoint > 0.0
    t = fly(tecs, 4.0, alt_sp=150.0, t0=t)
    ref = tecs.reference
    assert ref.alt_rate == pytest.approx(3.0, abs=1e-9)
    assert ref.alt == pytest.approx(100.0 + 15.0 - 9.0 / 14.0, abs=0.02)
    highest = ref.alt
    for _ in range(20):
        t = fly(tecs, 1.0, alt_sp=150.0, t0=t)
        highest = max(highest, ref.alt)
    assert highest <= 150.0 + 1e-6 and ref.alt == pytest.approx(150.0, abs=1e-3)
    assert ref.alt_rate == pytest.approx(0.0, abs=1e-6)
    t = fly(tecs, 5.0, alt=150.0, alt_sp=100.0, t0=t)
    assert ref.alt_rate == pytest.approx(-2.0, abs=1e-9)
    assert tecs.throttle_setpoint < TRIM and tecs.pitch_setpoint < 0.0


def test_card_target_rates_are_capped_by_fw_t_clmb_max_and_fw_t_sink_max():
    tecs = stand()
    fly(tecs, 3.0, alt_sp=300.0, climb=10.0)
    assert tecs.reference.alt_rate == pytest.approx(3.0, abs=1e-9)
    tecs = stand()
    fly(tecs, 3.0, alt_sp=-100.0, sink=10.0)
    assert tecs.reference.alt_rate == pytest.approx(-4.0, abs=1e-9)


def test_card_a_height_rate_set_point_is_flown_directly_reached_at_fw_t_vert_acc():
    """PX4's circular landing commands a sink rate: it is smoothed at FW_T_VERT_ACC and flown as the height-rate
    set-point, whatever the altitude set-point says. ManualVelocitySmoothingZ advances before it takes the new
    set-point, so 5 steps (0.1 s) in it has moved 4: 0.08 s x 7 m/s^2 less the 7 ms jerk ramp's 0.5 x 7 x 0.007."""
    tecs = stand()
    t = fly(tecs, 0.1, alt_sp=200.0, rate=-1.5)
    assert tecs.reference.rate_direct == pytest.approx(-(0.08 * 7.0 - 0.5 * 7.0 * 0.007), abs=1e-6)
    t = fly(tecs, 0.4, alt_sp=200.0, rate=-1.5, t0=t)
    assert tecs.reference.rate_direct == pytest.approx(-1.5, abs=1e-9)
    assert tecs.control.alt_rate_sp == tecs.reference.rate_direct
    assert tecs.throttle_setpoint < TRIM and tecs.pitch_setpoint < 0.0
    fly(tecs, 2.0, rate=-10.0, t0=t)
    assert tecs.reference.rate_direct == pytest.approx(-4.0, abs=1e-9), "within FW_T_SINK_MAX"


def test_card_a_zero_height_rate_once_settled_locks_the_height_and_the_altitude_loop_takes_over():
    tecs = stand()
    t = fly(tecs, 1.0, rate=-1.5)
    t = fly(tecs, 1.0, rate=0.0, t0=t)
    ref = tecs.reference
    assert math.isnan(ref.rate_direct) and ref.rate_traj.lock_active
    assert ref.alt == pytest.approx(100.0, abs=0.05) and ref.alt_rate == pytest.approx(0.0, abs=1e-6)
    fly(tecs, 0.5, rate=-1.5, t0=t)
    assert not ref.rate_traj.lock_active and ref.rate_direct < 0.0


@pytest.mark.parametrize(("eas", "ratio"), [(8.0, 0.0), (7.75, 0.0), (6.625, 0.5), (5.5, 1.0), (5.0, 1.0)])
def test_card_underspeed_ramps_in_between_15_and_30_percent_of_trim_below_the_minimum_airspeed(eas, ratio):
    """Underspeed begins 0.15 x 15 = 2.25 m/s below FW_AIRSPD_MIN (7.75 m/s) and is full 2.25 m/s further down
    (5.5 m/s); the throttle is ramped to FW_THR_MAX by the same ratio."""
    tecs = stand(eas=eas)
    fly(tecs, 0.1, eas=eas)
    c = tecs.control
    assert c.ratio_undersped == pytest.approx(ratio, abs=1e-9)
    if ratio == 1.0:
        assert tecs.throttle_setpoint == 1.0
    else:
        assert tecs.throttle_setpoint >= ratio * 1.0 + (1.0 - ratio) * 0.0


def test_card_fully_undersped_it_flies_for_the_minimum_airspeed_with_the_nose_and_forgets_the_altitude():
    """At 5 m/s, 20 m below the set-point: the airspeed set-point slides from 15 to FW_AIRSPD_MIN, so the speed loop
    asks (10 - 5) / FW_T_TAS_TC = 1 m/s^2 (not 2), and with the speed weight 2 the pitch trades height for it: nose
    down although the aircraft is low; the throttle integrator does not move."""
    tecs = stand(alt=80.0, eas=5.0)
    fly(tecs, 1.0, alt=80.0, eas=5.0)
    c = tecs.control
    assert c.tas_rate_sp == pytest.approx(1.0, abs=1e-6)
    assert tecs.pitch_setpoint < 0.0 and tecs.throttle_setpoint == 1.0
    assert c.throttle_integ == 0.0


def test_card_without_underspeed_detection_a_slow_aircraft_is_not_undersped():
    """The flare disables underspeed detection (PX4's landing): at 5 m/s the throttle stays TECS's."""
    tecs = stand(eas=5.0)
    tecs.detect_underspeed_enabled = False
    fly(tecs, 0.5, eas=5.0)
    assert tecs.control.ratio_undersped == 0.0 and tecs.throttle_setpoint < 1.0


def test_card_airspeed_less_tecs_takes_the_trim_airspeed_and_holds_its_throttle_integrator():
    """enable_airspeed(false): a sensor stuck at 8 m/s is ignored, the filtered airspeed goes to FW_AIRSPD_TRIM, no
    speed demand, no throttle integration; with the airspeed the same altitude error winds the integrator up."""
    blind = stand(alt=80.0, eas=8.0)
    blind.airspeed_enabled = False
    fly(blind, 60.0, alt=80.0, eas=8.0)
    assert blind.airspeed_filter.speed == pytest.approx(15.0, abs=0.05)
    c = blind.control
    assert c.tas_rate_sp == 0.0 and c.throttle_integ == 0.0 and c.ratio_undersped == 0.0
    seeing = stand(alt=80.0, eas=15.0)
    fly(seeing, 5.0, alt=80.0)
    assert seeing.control.throttle_integ > 0.0


def test_card_the_calibrated_set_point_is_flown_as_the_true_airspeed_it_means_aloft():
    """FW_AIRSPD_* are calibrated: 15 m/s at eas2tas 1.02 is 15.3 m/s true; an aircraft at 15 m/s calibrated has no
    speed error there, one at 14.7 m/s calibrated (15.0 true) is too slow and gets more throttle."""
    tecs = stand(eas2tas=1.02)
    fly(tecs, 1.0, eas2tas=1.02)
    assert tecs.control.tas_rate_sp == 0.0 and tecs.throttle_setpoint == pytest.approx(TRIM, abs=1e-12)
    slow = stand(eas=14.7, eas2tas=1.02)
    fly(slow, 1.0, eas=14.7, eas2tas=1.02)
    assert slow.control.tas_rate_sp == pytest.approx((15.3 - 14.7 * 1.02) / 5.0, abs=1e-9)
    assert slow.throttle_setpoint > TRIM


def test_card_a_step_under_1_ms_changes_nothing_and_a_gap_over_1_s_starts_afresh():
    tecs = stand(alt=80.0)
    t = fly(tecs, 5.0, alt=80.0)
    before = (tecs.pitch_setpoint, tecs.throttle_setpoint, tecs.control.throttle_integ)
    assert before[2] > 0.0
    tecs.update(t + 0.0005, 80.0, 100.0, 15.0, 15.0, 1.0, 0.0, 1.0, TRIM, TRIM, -0.4, 0.4, 3.0, 2.0, 0.0)
    assert (tecs.pitch_setpoint, tecs.throttle_setpoint, tecs.control.throttle_integ) == before
    tecs.update(t + 1.5, 80.0, 100.0, 15.0, 15.0, 1.0, 0.0, 1.0, TRIM, TRIM, -0.4, 0.4, 3.0, 2.0, 0.0)
    assert tecs.control.throttle_integ == 0.0 and tecs.reference.alt == 80.0
    assert tecs.throttle_setpoint == pytest.approx(TRIM, abs=1e-12)


def test_card_trim_throttle_follows_the_airspeed_set_point_the_weight_and_the_air_density(tmp_path):
    """calculateTrimThrottle: FW_THR_ASPD_MIN 0.3 at 10 m/s and FW_THR_TRIM 0.5 at 15 m/s give 0.4 at 12.5 m/s;
    times sqrt(3.0 / 2.5) for WEIGHT_GROSS / WEIGHT_BASE and 1.1 for eas2tas 1.1 (sqrt(rho0 / rho))."""
    f = tmp_path / "p.params"
    f.write_text("1\t1\tFW_THR_ASPD_MIN\t0.3\t9\n")
    call = TecsCall.from_params(ParamStore(f))
    assert call.trim_throttle(0.0, 1.0, 12.5, 1.0) == pytest.approx(0.4)
    assert call.trim_throttle(0.0, 1.0, 15.0, 1.1) == pytest.approx(0.55)
    assert call.trim_throttle(0.0, 1.0, 15.0, 0.9) == pytest.approx(0.5), "never scaled below sea level's density"
    assert call.trim_throttle(0.0, 1.0, 17.5, 1.0) == pytest.approx(0.5), "FW_THR_ASPD_MAX unset: no slope above"
    f.write_text("1\t1\tWEIGHT_BASE\t2.5\t9\n1\t1\tWEIGHT_GROSS\t3.0\t9\n")
    assert TecsCall.from_params(ParamStore(f)).trim_throttle(0.0, 1.0, 15.0, 1.0) == pytest.approx(0.5 * math.sqrt(1.2))
