"""ENU ↔ geodetic conversion about one origin per scenario (pymap3d, WGS-84); never hand-rolled."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pymap3d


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
    def _ecef_m(self) -> tuple[float, float, float]:
        return pymap3d.geodetic2ecef(self.lat_deg, self.lon_deg, self.alt_amsl_m)

    def point_to_enu(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> tuple[float, float, float]:
        """One geodetic point → (east, north, up) metres."""
        x, y, z = pymap3d.geodetic2ecef(lat_deg, lon_deg, alt_amsl_m)
        x0, y0, z0 = self._ecef_m
        e, n, u = pymap3d.uvw2enu(x - x0, y - y0, z - z0, self.lat_deg, self.lon_deg)
        return float(e), float(n), float(u)

    def point_to_geodetic(self, east_m: float, north_m: float, up_m: float) -> tuple[float, float, float]:
        """One ENU point → (lat_deg, lon_deg, alt_amsl_m)."""
        lat, lon, alt = pymap3d.enu2geodetic(east_m, north_m, up_m, self.lat_deg, self.lon_deg, self.alt_amsl_m)
        return float(lat), float(lon), float(alt)


THESIS_AIRFIELD = GeodeticOrigin(50.432, 13.807, 300.0)
"""The thesis's reference point (its scenario files' origin): the simulator's default home, the chapter-5
experiments' origin."""
