"""The local ENU frame (x east, y north, z up, metres) around one geodetic origin, via pymap3d."""

from __future__ import annotations

import pymap3d


class Origin:
    """Geodetic origin of the local frame; fixed at the first position fix, as PX4's EKF origin is."""

    def __init__(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        self.lat_deg = lat_deg
        self.lon_deg = lon_deg
        self.alt_m = alt_m
        self._ecef = pymap3d.geodetic2ecef(lat_deg, lon_deg, alt_m)

    def to_enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """pymap3d's geodetic2enu with the origin's ECEF computed once (this runs every step)."""
        x, y, z = pymap3d.geodetic2ecef(lat_deg, lon_deg, alt_m)
        x0, y0, z0 = self._ecef
        e, n, u = pymap3d.uvw2enu(x - x0, y - y0, z - z0, self.lat_deg, self.lon_deg)
        return float(e), float(n), float(u)

    def to_geodetic(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        lat, lon, alt = pymap3d.enu2geodetic(x, y, z, self.lat_deg, self.lon_deg, self.alt_m)
        return float(lat), float(lon), float(alt)
