"""ENU ↔ geodetic conversion about one origin per scenario (pymap3d, WGS-84); never hand-rolled: the per-step
form evaluates pymap3d's own formulas in floats and gives its numbers to the last bit."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pymap3d

_WGS84 = pymap3d.Ellipsoid.from_name("wgs84")


@dataclass(frozen=True)
class GeodeticOrigin:
    """The reference point of a local frame: where ENU (0, 0, 0) is. The scenario's (planner, mission, score),
    the simulator's home and the embedded autopilot's EKF origin (fixed at its first position fix) alike.

    `to_enu` / `to_geodetic` take arrays; `point_to_enu` / `point_to_geodetic` take one point as floats, for
    the loops that convert at every step (the same numbers as pymap3d.geodetic2enu, the origin's ECEF once)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float = 0.0

    def to_enu(self, lat_deg, lon_deg, alt_amsl_m=None) -> np.ndarray:
        """Geodetic → ENU metres, shape (..., 3); altitude defaults to the origin's (a point on the ground)."""
        alt = self.alt_amsl_m if alt_amsl_m is None else alt_amsl_m
        lat_deg, lon_deg, alt = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (lat_deg, lon_deg, alt)))
        e, n, u = pymap3d.geodetic2enu(lat_deg, lon_deg, alt, self.lat_deg, self.lon_deg, self.alt_amsl_m)
        return np.stack(np.broadcast_arrays(e, n, u), axis=-1).astype(float)

    def to_geodetic(self, east_m, north_m, up_m=0.0) -> np.ndarray:
        """ENU metres → [lat_deg, lon_deg, alt_amsl_m]; shape (..., 3)."""
        east_m, north_m, up_m = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (east_m, north_m, up_m)))
        lat, lon, alt = pymap3d.enu2geodetic(east_m, north_m, up_m, self.lat_deg, self.lon_deg, self.alt_amsl_m)
        return np.stack(np.broadcast_arrays(lat, lon, alt), axis=-1).astype(float)

    @functools.cached_property
    def _enu_frame(self) -> tuple[float, ...]:
        """The origin's ECEF and the sines and cosines of its latitude and longitude, as pymap3d computes them."""
        x0, y0, z0 = pymap3d.geodetic2ecef(self.lat_deg, self.lon_deg, self.alt_amsl_m)
        lat0, lon0 = np.radians(self.lat_deg), np.radians(self.lon_deg)
        return tuple(float(v) for v in (x0, y0, z0, np.sin(lat0), np.cos(lat0), np.sin(lon0), np.cos(lon0)))

    def point_to_enu(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> tuple[float, float, float]:
        """One geodetic point → (east, north, up) metres: pymap3d.geodetic2enu's formulas and operation order
        (WGS-84) in plain floats, since the simulator and the autopilot convert at every step and pymap3d's numpy
        calls on scalars cost ten times the arithmetic. The same numbers to the last bit (math's sin and cos are
        libm's, as numpy's are; the hypotenuse stays numpy's, whose libm hypot math.hypot is not): pinned by
        tests/sim/test_geodesy_per_step.py."""
        a, b = _WGS84.semimajor_axis, _WGS84.semiminor_axis
        lat, lon = math.radians(lat_deg), math.radians(lon_deg)
        cos_lat, sin_lat = math.cos(lat), math.sin(lat)
        n = a**2 / float(np.hypot(a * cos_lat, b * sin_lat))
        x0, y0, z0, sin_lat0, cos_lat0, sin_lon0, cos_lon0 = self._enu_frame
        u = (n + alt_amsl_m) * cos_lat * math.cos(lon) - x0
        v = (n + alt_amsl_m) * cos_lat * math.sin(lon) - y0
        w = (n * (b / a) ** 2 + alt_amsl_m) * sin_lat - z0
        t = cos_lon0 * u + sin_lon0 * v
        return (-sin_lon0 * u + cos_lon0 * v, -sin_lat0 * t + cos_lat0 * w, cos_lat0 * t + sin_lat0 * w)

    def point_to_geodetic(self, east_m: float, north_m: float, up_m: float) -> tuple[float, float, float]:
        """One ENU point → (lat_deg, lon_deg, alt_amsl_m)."""
        lat, lon, alt = pymap3d.enu2geodetic(east_m, north_m, up_m, self.lat_deg, self.lon_deg, self.alt_amsl_m)
        return float(lat), float(lon), float(alt)


THESIS_AIRFIELD = GeodeticOrigin(50.432, 13.807, 300.0)
"""The thesis's reference point (its scenario files' origin): the simulator's default home, the chapter-5
experiments' origin."""
