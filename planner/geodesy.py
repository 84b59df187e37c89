"""ENU ↔ geodetic conversion about one origin per scenario (pymap3d, WGS-84); never hand-rolled."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d


@dataclass(frozen=True)
class GeodeticOrigin:
    """The scenario's reference point: where ENU (0, 0, 0) is."""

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
