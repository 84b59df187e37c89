"""Card: the sensor noise drawn in blocks is the noise drawn step by step, number for number, and the sensor models
give the samples they gave before."""

from __future__ import annotations

import numpy as np

from harness.sim.fdm import FdmState
from harness.sim.sensors import SensorModel, StandardNormals
from planner.geodesy import THESIS_AIRFIELD


def test_blocks_hand_out_the_numbers_of_drawing_a_few_at_a_time_across_block_ends():
    taken = StandardNormals(np.random.default_rng(7), block=50)
    stepwise = np.random.default_rng(7)
    for k in [12, 9, 12, 9, 9] * 40:  # 9 and 12 do not divide 50: every block end splits a step's draw
        assert taken.take(k) == stepwise.standard_normal(k).tolist()


def test_a_take_longer_than_a_block_gets_all_it_asks_for():
    taken = StandardNormals(np.random.default_rng(2), block=4)
    stepwise = np.random.default_rng(2)
    assert taken.take(3) == stepwise.standard_normal(3).tolist()
    assert taken.take(9) == stepwise.standard_normal(9).tolist()
    assert taken.take(2) == stepwise.standard_normal(2).tolist()


def test_scaled_block_draws_are_numpy_normal_draws_bit_for_bit():
    """The GPS model once drew rng.normal(0, sigma, 3); sigma times a standard normal is the same double."""
    taken = StandardNormals(np.random.default_rng((3, 1)), block=20)
    stepwise = np.random.default_rng((3, 1))
    for _ in range(30):
        assert [0.37 * z for z in taken.take(3)] == stepwise.normal(0.0, 0.37, 3).tolist()


STATE = FdmState(time_s=12.0, lat_deg=50.4327, lon_deg=13.8083, alt_amsl_m=400.0, alt_agl_m=100.0,
                 vel_ned_m_s=(3.0, 14.5, -0.4), quat_wxyz=(1.0, 0.0, 0.0, 0.0), roll_rad=0.2, pitch_rad=0.05,
                 heading_rad=1.3, rates_frd_rps=(0.01, -0.02, 0.15), specific_force_frd_m_s2=(0.3, -0.1, -9.7),
                 airspeed_tas_m_s=15.3, airspeed_cas_m_s=15.0, dynamic_pressure_pa=138.0, alpha_rad=0.04,
                 beta_rad=0.0, pressure_pa=96500.0, temperature_k=287.0, air_density_kgpm3=1.17,
                 wind_ned_m_s=(0.0, 5.0, 0.0), electrical_power_w=120.0, energy_used_j=1000.0, throttle=0.5,
                 on_ground=False)
IMU_AT_C4B46A0 = [
    (0.3010257830175955, -0.05920757379070116, -9.663258367642422, 0.008469078769636998,
     -0.020893908533319343, 0.14841784742089972, 0.04751675349756116, -0.0907331123569291,
     0.4865108114989402, 964.9815267520103, 1.3878327438734974, 409.77670119977194,
     13.845178391992242),
    (0.32041135359822437, -0.10409699001930484, -9.711372957012244, 0.01138933047579276,
     -0.01752645941740966, 0.14939241038791964, 0.04607172842527684, -0.08924958625721935,
     0.4832763589825328, 964.9848561649627, 1.3819749093137474, 409.74786921418337,
     13.816471708815628),
    (0.24238978229645913, -0.12442160991836079, -9.714027926766782, 0.0064203925677032165,
     -0.024477391652189102, 0.1501099134808344, 0.04817179929587273, -0.09108724763475877,
     0.4835298482074094, 965.0038499380875, 1.3835861790359718, 409.58338884724594,
     13.8349994700756),
]
"""SensorModel(11, THESIS_AIRFIELD).imu(STATE) three times, as c4b46a0 (one numpy draw per sample) gave them: accel,
gyro, mag, abs pressure, diff pressure, pressure altitude, temperature."""
GPS_AT_C4B46A0 = [
    (50.4327009890143, 13.808300443934652, 400.077144952382, 2.8491367194376287,
     14.549882054441351, -0.3167033987046163),
    (50.43270033598913, 13.80830027130518, 399.9412631064478, 3.013520939707303,
     14.544814747153898, -0.3302125665282253),
    (50.43270083084584, 13.808301316093937, 399.95645263407346, 2.9114416106747307,
     14.417114867488682, -0.4148095773675482),
]
"""Then .gps(STATE, 0.1) three times: lat, lon, alt, velocity NED."""


def test_the_sensor_models_give_the_samples_they_gave_before_the_noise_came_in_blocks():
    model = SensorModel(11, THESIS_AIRFIELD)
    for expected in IMU_AT_C4B46A0:
        s = model.imu(STATE)
        assert (*s.accel_frd, *s.gyro_frd, *s.mag_frd_gauss, s.abs_pressure_hpa, s.diff_pressure_hpa,
                s.pressure_alt_m, s.temperature_degc) == expected
    for expected in GPS_AT_C4B46A0:
        g = model.gps(STATE, 0.1)
        assert (g.lat_deg, g.lon_deg, g.alt_amsl_m, *g.vel_ned_m_s) == expected
