"""Flight-test cards for the wind injector and the geofence monitor (real JSBSim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.sim.fdm import MajaFdm
from harness.sim.geofence import GeofenceMonitor
from harness.sim.wind import CosineGust, WindInjector, WindSettings, wind_ned_from
from planner.errors import InputError
from planner.geodesy import THESIS_AIRFIELD as HOME


def _gliding_maja(wind: WindSettings, seconds: float, heading_deg: float = 68.0) -> list:
    """Maja released at 15 m/s, 100 m AGL, hands off (it is statically stable), trim throttle."""
    fdm = MajaFdm()
    fdm.reset(HOME, heading_deg, airspeed_m_s=15.0, alt_agl_m=100.0,
              wind_ned_m_s=wind_ned_from(wind.speed_m_s, wind.from_deg))
    inj = WindInjector(wind)
    inj.apply(fdm)
    fdm.set_controls(0.0, 0.0, 0.0, 0.2)
    states = []
    for _ in range(round(seconds * 50)):
        fdm.step(5)
        inj.update(fdm, fdm.time_s)
        states.append(fdm.state())
    return states


def test_wind_from_the_east_blows_west():
    vn, ve, vd = wind_ned_from(5.0, 90.0)
    assert (vn, ve, vd) == pytest.approx((0.0, -5.0, 0.0))
    assert wind_ned_from(5.0, 0.0) == pytest.approx((-5.0, 0.0, 0.0)), "a north wind moves south"


def test_steady_5_m_s_wind_makes_ground_velocity_airspeed_plus_wind_vector():
    from harness.sim.sensors import ned_to_body

    fdm = MajaFdm()
    fdm.reset(HOME, 68.0, airspeed_m_s=15.0, alt_agl_m=100.0, wind_ned_m_s=(0.0, -5.0, 0.0))
    WindInjector(WindSettings(speed_m_s=5.0, from_deg=90.0)).apply(fdm)
    fdm.step(1)
    assert fdm.state().airspeed_tas_m_s == pytest.approx(15.0, abs=0.02), "flying start is air-relative"
    fdm.set_controls(0.0, 0.0, 0.0, 0.2)
    for _ in range(20):  # 20 s gliding hands-off at trim throttle, checked every second
        fdm.step(250)
        s = fdm.state()
        # Air-relative velocity as JSBSim's aerodynamics see it (body axes), rotated to NED.
        uvw_air = np.array([fdm["velocities/u-aero-fps"], fdm["velocities/v-aero-fps"],
                            fdm["velocities/w-aero-fps"]]) * 0.3048
        basis = np.column_stack([ned_to_body(s.roll_rad, s.pitch_rad, s.heading_rad, e) for e in np.eye(3)])
        air_ned = basis.T @ uvw_air
        assert np.linalg.norm(air_ned) == pytest.approx(s.airspeed_tas_m_s, abs=0.02)
        assert np.subtract(s.vel_ned_m_s, air_ned) == pytest.approx([0.0, -5.0, 0.0], abs=0.02), \
            "ground velocity = air velocity + wind (5 m/s from the east blows west)"
        assert s.wind_ned_m_s == pytest.approx((0.0, -5.0, 0.0), abs=1e-6)
    assert abs(s.ground_speed_m_s - s.airspeed_tas_m_s) > 1.0, "ground speed is not airspeed"


def test_turbulence_is_reproducible_for_a_seed_and_differs_for_another():
    def series(seed: int) -> np.ndarray:
        st = _gliding_maja(WindSettings(turbulence="moderate", seed=seed), seconds=10.0)
        return np.array([x.wind_ned_m_s for x in st])

    a, b, c = series(7), series(7), series(8)
    assert np.std(a[:, 0]) > 0.1, "moderate turbulence moves the air"
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_cosine_gust_adds_its_peak_during_the_hold_and_fades_out():
    gust = CosineGust(start_s=2.0, speed_m_s=4.0, from_deg=0.0, rise_s=1.0, hold_s=2.0, fall_s=1.0)
    st = _gliding_maja(WindSettings(gusts=(gust,)), seconds=8.0)
    by_t = {round(x.time_s, 2): x.wind_ned_m_s for x in st}
    assert by_t[1.5] == pytest.approx((0, 0, 0), abs=1e-6)
    assert by_t[4.5][0] == pytest.approx(-4.0, abs=0.05), "4 m/s from the north during the hold"
    assert by_t[7.5] == pytest.approx((0, 0, 0), abs=1e-3)


def test_unknown_turbulence_level_is_bad_input():
    with pytest.raises(InputError, match="turbulence"):
        WindSettings(turbulence="storm")


SQUARE = [(-100.0, -100.0), (100.0, -100.0), (100.0, 100.0), (-100.0, 100.0)]


def test_geofence_reports_a_point_outside_a_square_and_above_the_ceiling():
    fence = GeofenceMonitor(SQUARE, 120.0, HOME)
    assert fence.check_enu(0.0, 0.0, 0.0, 50.0) == []
    out = fence.check_enu(1.0, 150.0, 0.0, 50.0)
    assert [(b.limit, b.time_s, b.east_m) for b in out] == [("polygon", 1.0, 150.0)]
    assert fence.check_enu(1.1, 160.0, 0.0, 50.0) == [], "still outside: no new breach"
    high = fence.check_enu(2.0, 0.0, 0.0, 130.0)
    assert [b.limit for b in high] == ["max_altitude"], "back inside the square, but above 120 m"
    both = fence.check_enu(3.0, 0.0, -101.0, 50.0)
    assert [b.limit for b in both] == ["polygon"]
    assert [b.limit for b in fence.breaches] == ["polygon", "max_altitude", "polygon"]


def test_geofence_from_latlon_matches_the_enu_square():
    corners = [HOME.point_to_geodetic(e, n, 0.0)[:2] for e, n in SQUARE]
    fence = GeofenceMonitor.from_latlon(corners, 120.0, HOME)
    lat, lon, _ = HOME.point_to_geodetic(99.0, 0.0, 0.0)
    assert fence.check(0.0, lat, lon, HOME.alt_amsl_m + 10.0) == []
    lat, lon, _ = HOME.point_to_geodetic(101.0, 0.0, 0.0)
    assert [b.limit for b in fence.check(1.0, lat, lon, HOME.alt_amsl_m + 10.0)] == ["polygon"]


def test_geofence_answers_as_the_exact_test_at_every_step_of_a_weaving_track():
    """A track weaving in and out of the fence and through a no-fly zone, 0.6 m per step (an exchange at 15 m/s),
    with hops that land exactly on the boundary: every step's breaches are those of shapely's exact test."""
    import shapely

    zone = [(20.0, 20.0), (60.0, 20.0), (60.0, 60.0), (20.0, 60.0)]
    fence = GeofenceMonitor(SQUARE, 120.0, HOME, [("barn", zone)])
    square, barn = shapely.Polygon(SQUARE), shapely.Polygon(zone)
    rng = np.random.default_rng(7)
    t = np.arange(6000) * 0.04
    east = 20.0 + 100.0 * np.sin(t / 9.0) + rng.normal(0.0, 0.2, t.size)
    north = 40.0 + 35.0 * np.sin(t / 2.3)
    east[::500], north[::500] = 100.0, 40.0  # on the fence's edge: inside neither the square nor the barn
    was = {"polygon": False, "max_altitude": False, "no-fly zone barn": False}
    expected_all = []
    for i, (e, n) in enumerate(zip(east.tolist(), north.tolist(), strict=True)):
        now = {"polygon": not shapely.contains_xy(square, e, n), "max_altitude": False,
               "no-fly zone barn": bool(shapely.intersects_xy(barn, e, n))}
        expected = [limit for limit, out in now.items() if out and not was[limit]]
        was = now
        expected_all += expected
        assert [b.limit for b in fence.check_enu(float(i), e, n, 50.0)] == expected, f"step {i} at ({e}, {n})"
    assert expected_all.count("polygon") >= 5 and expected_all.count("no-fly zone barn") >= 5


def test_simulator_reports_fence_breach_from_true_state(make_sim, autopilot_for):
    from harness.sim.server import FenceSpec

    small = [HOME.point_to_geodetic(e / 5, n / 5, 0.0)[:2] for e, n in SQUARE]  # +-20 m
    sim = make_sim(fence=FenceSpec(small, 500.0), start_alt_agl_m=100.0, start_airspeed_m_s=15.0,
                   exchange_rate_hz=50)
    ap = autopilot_for(sim)
    controls = [0.0] * 16
    controls[4] = 0.2
    ap.fly_steps(150, controls, mode=129)  # 3 s at 15 m/s: out of a 40 m square
    ev = sim.wait_for_event("fence_breach", 2.0)
    assert ev is not None and ev.breach.limit == "polygon"
    assert math.hypot(ev.breach.east_m, ev.breach.north_m) >= 20.0
    assert ev.time_s < sim.sim_time_s
