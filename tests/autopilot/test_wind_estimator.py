"""Wind-estimate cards (EKF2's wind states, harness/autopilot/wind_estimator.py) with hand-set flight states: where
the estimate starts, that a turn flown with sideslip does not drag it, and that it is held on the ground."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from harness.autopilot.control import State
from harness.autopilot.params import ParamStore
from harness.autopilot.wind_estimator import WindEstimator

MAJA_PARAMS = Path(__file__).resolve().parents[2] / "aircraft" / "maja" / "maja.params"
WIND_NE = (0.0, 5.0)
"""5 m/s from the west (blowing towards east), as the fidelity campaign's 270° conditions."""
TAS = 15.3


def flown(t: float, course_air_rad: float, sideslip_rad: float = 0.0, wind_ne: tuple[float, float] = WIND_NE) -> State:
    """Level flight at TAS with the air-relative velocity along `course_air_rad` (from north, clockwise) and the
    nose `sideslip_rad` to the left of it; ground velocity = air velocity + wind."""
    s = State()
    s.t = t
    s.vn = TAS * math.cos(course_air_rad) + wind_ne[0]
    s.ve = TAS * math.sin(course_air_rad) + wind_ne[1]
    s.vu = 0.0
    s.airspeed = s.airspeed_cas = TAS
    yaw = course_air_rad - sideslip_rad
    s.heading = 0.5 * math.pi - yaw
    s.roll, s.pitch = 0.0, math.radians(2.0)
    return s


def estimator() -> WindEstimator:
    return WindEstimator(ParamStore(MAJA_PARAMS))


def settled(dt: float = 0.04, climb_out_s: float = 60.0) -> tuple[WindEstimator, float]:
    """An estimate after a straight climb-out without sideslip (the reset's 15° sideslip variance fused away):
    the estimator and the time it has reached."""
    w, t = estimator(), 0.0
    while t < climb_out_s:
        w.update(flown(t, math.radians(68.0)), dt, in_air=True)
        t += dt
    return w, t


def test_card_the_estimate_starts_at_the_ground_velocity_less_the_airspeed_along_the_heading():
    w = estimator()
    w.update(flown(10.0, math.radians(68.0)), 0.04, in_air=True)
    assert w.active
    assert w.wind_ne == pytest.approx(WIND_NE, abs=1e-9)


def test_card_a_full_turn_flown_with_five_degrees_of_sideslip_barely_moves_the_estimate():
    """Heading ≠ airflow by 5°: "ground velocity less air velocity along the heading" is then 1.3 m/s off the
    wind; EKF2's airspeed fusion constrains only the airflow's magnitude and its synthetic sideslip (0.3 rad noise)
    is weak, so over a 40 s orbit (9°/s) after a settled climb-out the estimate stays within 0.15 m/s."""
    w, t0 = settled()
    beta = math.radians(5.0)
    dt, rate = 0.04, math.radians(9.0)
    worst, t = 0.0, t0
    while t < t0 + 40.0:
        t += dt
        s = flown(t, math.radians(68.0) + rate * (t - t0), beta)
        s.roll = math.radians(25.0)
        w.update(s, dt, in_air=True)
        worst = max(worst, math.hypot(w.wind_ne[0] - WIND_NE[0], w.wind_ne[1] - WIND_NE[1]))
    naive_error = TAS * 2.0 * math.sin(beta / 2.0)
    assert naive_error > 1.3
    assert worst < 0.15


def test_card_the_estimate_follows_a_wind_change_over_tens_of_seconds_and_is_held_on_the_ground():
    """EKF2_WIND_NSD (0.01 m/s²/√Hz) makes the wind a slow random walk: when the wind drops to calm, 5 s later the
    estimate has not followed (a gust is flown as a disturbance, as PX4 flies it) and after a minute of orbiting it
    is on its way (below 3 m/s); landed, it is frozen."""
    w, t0 = settled()
    dt, rate = 0.04, math.radians(9.0)
    t = t0
    while t < t0 + 5.0:
        t += dt
        w.update(flown(t, rate * (t - t0), wind_ne=(0.0, 0.0)), dt, in_air=True)
    early = math.hypot(*w.wind_ne)
    while t < t0 + 60.0:
        t += dt
        w.update(flown(t, rate * (t - t0), wind_ne=(0.0, 0.0)), dt, in_air=True)
    late = math.hypot(*w.wind_ne)
    assert early > 4.5 and late < 3.0
    w.update(flown(t + dt, 0.0, wind_ne=(3.0, 3.0)), dt, in_air=False)
    assert not w.active and math.hypot(*w.wind_ne) == late


def test_card_ekf2_arsp_thr_0_turns_airspeed_fusion_off_so_the_sideslip_alone_starts_the_estimate_at_zero(tmp_path):
    """PX4's own defaults (EKF2_ARSP_THR 0: no airspeed fusion; EKF2_FUSE_BETA 0: no sideslip fusion) estimate no
    wind at all; with the sideslip alone the estimate starts at zero wind (controlBetaFusion's resetWindToZero)."""
    for beta, active in ((0, False), (1, True)):
        f = tmp_path / f"b{beta}.params"
        f.write_text(f"1\t1\tEKF2_ARSP_THR\t0.0\t9\n1\t1\tEKF2_FUSE_BETA\t{beta}\t6\n")
        w = WindEstimator(ParamStore(f))
        w.update(flown(10.0, math.radians(68.0)), 0.04, in_air=True)
        assert w.active == active and w.wind_ne == (0.0, 0.0)
