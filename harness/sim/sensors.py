"""Sensor models: true FDM state -> what PX4 expects in HIL_SENSOR / HIL_GPS, with seeded noise.

PX4 marks a sensor stale when its value repeats, so every sample carries white noise; the GPS
position also wanders (first-order Gauss-Markov) as a real receiver's does. All noise comes from
numpy Generators seeded per run, so a run is reproducible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pygeomag import GeoMag

if TYPE_CHECKING:
    from harness.sim.fdm import FdmState
    from planner.geodesy import GeodeticOrigin

EARTH_RADIUS_M = 6378137.0
NOISE_BLOCK = 1200
"""Standard normals drawn at once (100 exchanges of IMU noise, 133 GPS fixes)."""


@dataclass(frozen=True)
class NoiseSettings:
    """1-sigma noise per sample (defaults close to PX4's Gazebo SITL sensor plugins)."""

    accel_m_s2: float = 0.03
    gyro_rps: float = 0.003
    mag_gauss: float = 0.002
    baro_hpa: float = 0.01
    diff_pressure_hpa: float = 0.005
    temperature_degc: float = 0.05
    gps_walk_m: float = 0.5
    gps_walk_tau_s: float = 60.0
    gps_white_m: float = 0.05
    gps_vel_m_s: float = 0.05


@dataclass(frozen=True)
class ImuSample:
    """HIL_SENSOR fields in PX4's units (m/s^2, rad/s, gauss, hPa, m, degC)."""

    accel_frd: tuple[float, float, float]
    gyro_frd: tuple[float, float, float]
    mag_frd_gauss: tuple[float, float, float]
    abs_pressure_hpa: float
    diff_pressure_hpa: float
    pressure_alt_m: float
    temperature_degc: float


@dataclass(frozen=True)
class GpsSample:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    vel_ned_m_s: tuple[float, float, float]
    eph_m: float
    epv_m: float
    satellites: int


def pressure_altitude_m(pressure_pa: float) -> float:
    """ISA pressure altitude, the formula PX4 itself uses for a barometer."""
    return 44330.77 * (1.0 - (pressure_pa / 101325.0) ** 0.190263)


def earth_field_ned_gauss(lat_deg: float, lon_deg: float, alt_amsl_m: float, year: float) -> np.ndarray:
    """World Magnetic Model field at home; PX4 checks the mag against its own WMM tables."""
    r = GeoMag().calculate(glat=lat_deg, glon=lon_deg, alt=alt_amsl_m / 1000.0, time=year,
                           allow_date_outside_lifespan=True)
    return np.array([r.x, r.y, r.z]) * 1e-5  # nT -> gauss


def ned_to_body(roll: float, pitch: float, yaw: float, v) -> tuple[float, float, float]:
    """NED vector `v` in the body frame (FRD) of a vehicle at these Euler angles (ZYX); plain floats, since it
    runs at every exchange (a 3×3 numpy product costs more in call overhead than in arithmetic)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    vn, ve, vd = (float(x) for x in v)
    return (cp * cy * vn + cp * sy * ve + -sp * vd,
            (sr * sp * cy - cr * sy) * vn + (sr * sp * sy + cr * cy) * ve + sr * cp * vd,
            (cr * sp * cy + sr * sy) * vn + (cr * sp * sy - sr * cy) * ve + cr * cp * vd)


class StandardNormals:
    """A Generator's standard normals handed out a few at a time from blocks drawn at once: the numbers, and their
    order, of drawing them a few at a time (numpy draws a block one value after the other), without a numpy call
    at every exchange on the simulator's serial path."""

    def __init__(self, rng: np.random.Generator, block: int = NOISE_BLOCK) -> None:
        self._rng = rng
        self._block = block
        self._values: list[float] = []
        self._next = 0

    def take(self, k: int) -> list[float]:
        i = self._next
        if i + k > len(self._values):
            left = len(self._values) - i
            self._values = self._values[i:] + self._rng.standard_normal(max(self._block, k - left)).tolist()
            i = 0
        self._next = i + k
        return self._values[i:i + k]


class SensorModel:
    """Noisy IMU/mag/baro/airspeed and GPS samples from the true state."""

    def __init__(self, seed: int, home: GeodeticOrigin, noise: NoiseSettings | None = None,
                 mag_year: float = 2026.0) -> None:
        self.noise = noise or NoiseSettings()
        self._imu_normals = StandardNormals(np.random.default_rng(seed))
        self._gps_normals = StandardNormals(np.random.default_rng((seed, 1)))
        """Its own stream: the GPS wander is then the same function of sim time for a seed whatever the
        exchange rate (25 Hz embedded, 250 Hz PX4), so two autopilots fly through the same GPS error."""
        self._mag_ned = tuple(earth_field_ned_gauss(home.lat_deg, home.lon_deg, home.alt_amsl_m, mag_year).tolist())
        self._gps_walk = (0.0, 0.0, 0.0)
        n = self.noise
        self._imu_sigma = (3 * (n.accel_m_s2,) + 3 * (n.gyro_rps,) + 3 * (n.mag_gauss,)
                           + (n.baro_hpa, n.diff_pressure_hpa, n.temperature_degc))

    def imu(self, state: FdmState) -> ImuSample:
        """One IMU/mag/baro/airspeed sample: 12 noise values, in the order of the fields."""
        w = [z * sigma for z, sigma in zip(self._imu_normals.take(12), self._imu_sigma, strict=True)]
        f, r = state.specific_force_frd_m_s2, state.rates_frd_rps
        mx, my, mz = ned_to_body(state.roll_rad, state.pitch_rad, state.heading_rad, self._mag_ned)
        baro_hpa = state.pressure_pa / 100.0 + w[9]
        return ImuSample(
            accel_frd=(f[0] + w[0], f[1] + w[1], f[2] + w[2]),
            gyro_frd=(r[0] + w[3], r[1] + w[4], r[2] + w[5]),
            mag_frd_gauss=(mx + w[6], my + w[7], mz + w[8]),
            abs_pressure_hpa=baro_hpa,
            diff_pressure_hpa=state.dynamic_pressure_pa / 100.0 + w[10],
            pressure_alt_m=pressure_altitude_m(baro_hpa * 100.0),
            temperature_degc=state.temperature_k - 273.15 + w[11],
        )

    def gps(self, state: FdmState, dt_s: float) -> GpsSample:
        """One fix; `dt_s` is the time since the previous fix (drives the position wander)."""
        n = self.noise
        a = math.exp(-dt_s / n.gps_walk_tau_s)
        z = self._gps_normals.take(9)  # walk, white position error, velocity error: three each
        walk_sigma = n.gps_walk_m * math.sqrt(1 - a * a)
        self._gps_walk = tuple(a * w + walk_sigma * dz for w, dz in zip(self._gps_walk, z[0:3], strict=True))
        err = [w + n.gps_white_m * dz for w, dz in zip(self._gps_walk, z[3:6], strict=True)]
        lat = state.lat_deg + math.degrees(err[0] / EARTH_RADIUS_M)
        lon = state.lon_deg + math.degrees(err[1] / (EARTH_RADIUS_M * math.cos(math.radians(state.lat_deg))))
        vel = tuple(v + n.gps_vel_m_s * dz for v, dz in zip(state.vel_ned_m_s, z[6:9], strict=True))
        return GpsSample(
            lat_deg=lat, lon_deg=lon, alt_amsl_m=state.alt_amsl_m - err[2] * 1.5,
            vel_ned_m_s=vel,
            eph_m=1.0, epv_m=1.5, satellites=12,
        )
