"""Flight-test card: the per-step ENU conversion (the simulator's truth, the autopilot's position) is pymap3d's."""

from __future__ import annotations

import numpy as np
import pymap3d

from planner.geodesy import THESIS_AIRFIELD, GeodeticOrigin


def test_point_to_enu_gives_pymap3d_geodetic2enu_to_the_last_bit_over_a_survey_area():
    """20,000 points within ±20 km and 0–600 m of four origins (the airfield, the southern and western
    hemispheres, the equator): the float form equals pymap3d's numpy form exactly, so the truth a flight logs
    does not depend on which of them computed it."""
    rng = np.random.default_rng(3)
    origins = [THESIS_AIRFIELD, GeodeticOrigin(-33.9, -70.6, 520.0), GeodeticOrigin(0.0, 0.0, 0.0),
               GeodeticOrigin(64.1, -21.9, 30.0)]
    for o in origins:
        lat = o.lat_deg + rng.uniform(-0.18, 0.18, 5000)
        lon = o.lon_deg + rng.uniform(-0.3, 0.3, 5000)
        alt = o.alt_amsl_m + rng.uniform(-5.0, 600.0, 5000)
        for la, lo, al in zip(lat.tolist(), lon.tolist(), alt.tolist(), strict=True):
            expected = tuple(float(v) for v in pymap3d.geodetic2enu(la, lo, al, o.lat_deg, o.lon_deg, o.alt_amsl_m))
            assert o.point_to_enu(la, lo, al) == expected, (o, la, lo, al)
