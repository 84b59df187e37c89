"""The local ENU frame (x east, y north, z up, metres) around one geodetic origin, via pymap3d."""

from __future__ import annotations

import pymap3d


class Origin:
    """Geodetic origin of the local frame; fixed at the first position fix, as PX4's EKF origin is."""

    def __init__(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        self.lat_deg = lat_deg
        self.lon_deg = lon_deg
        self.alt_m = alt_m

    def to_enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        e, n, u = pymap3d.geodetic2enu(lat_deg, lon_deg, alt_m, self.lat_deg, self.lon_deg, self.alt_m)
        return float(e), float(n), float(u)

    def to_geodetic(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        lat, lon, alt = pymap3d.enu2geodetic(x, y, z, self.lat_deg, self.lon_deg, self.alt_m)
        return float(lat), float(lon), float(alt)
