"""Synthetic ground truth for log and score tests: FdmState-shaped samples along a given track."""

from __future__ import annotations

import math

import numpy as np

from harness.sim.actuators import SurfaceCommands
from harness.sim.fdm import FdmState, euler_to_quat_wxyz
from harness.sim.server import TruthSample
from planner.geodesy import GeodeticOrigin


def truth_samples(origin: GeodeticOrigin, t_s: np.ndarray, enu_m: np.ndarray, roll_rad: np.ndarray | float = 0.0,
                  power_w: float = 60.0, home_enu_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                  throttle: np.ndarray | float = 0.5) -> list[TruthSample]:
    """Samples at the given times and ENU positions (about `origin`), heading along the track, wings level
    unless `roll_rad`; the samples' own `enu_m` is about a simulator home at `home_enu_m`, as in the sim."""
    t_s = np.asarray(t_s, dtype=float)
    enu_m = np.asarray(enu_m, dtype=float)
    roll = np.broadcast_to(np.asarray(roll_rad, dtype=float), t_s.shape)
    throttle = np.broadcast_to(np.asarray(throttle, dtype=float), t_s.shape)
    d = np.gradient(enu_m[:, :2], axis=0)
    heading = np.mod(np.arctan2(d[:, 0], d[:, 1]), 2 * math.pi)  # compass: 0 north, clockwise
    geo = origin.to_geodetic(enu_m[:, 0], enu_m[:, 1], enu_m[:, 2])
    dt = np.gradient(t_s) if len(t_s) > 1 else np.ones(1)
    vel = np.gradient(enu_m, axis=0) / dt[:, None] if len(t_s) > 1 else np.zeros((1, 3))
    out = []
    for i, t in enumerate(t_s):
        state = FdmState(
            time_s=float(t), lat_deg=float(geo[i, 0]), lon_deg=float(geo[i, 1]), alt_amsl_m=float(geo[i, 2]),
            alt_agl_m=float(enu_m[i, 2]), vel_ned_m_s=(float(vel[i, 1]), float(vel[i, 0]), float(-vel[i, 2])),
            quat_wxyz=euler_to_quat_wxyz(float(roll[i]), 0.0, float(heading[i])), roll_rad=float(roll[i]),
            pitch_rad=0.0, heading_rad=float(heading[i]), rates_frd_rps=(0.0, 0.0, 0.0),
            specific_force_frd_m_s2=(0.0, 0.0, -9.81), airspeed_tas_m_s=15.0, airspeed_cas_m_s=15.0,
            dynamic_pressure_pa=138.0, alpha_rad=0.05, beta_rad=0.0, pressure_pa=100000.0, temperature_k=288.0,
            air_density_kgpm3=1.2, wind_ned_m_s=(0.0, -5.0, 0.0), electrical_power_w=power_w,
            energy_used_j=power_w * float(t), throttle=float(throttle[i]), on_ground=False,
        )
        out.append(TruthSample(state, tuple(float(v) for v in enu_m[i] - np.asarray(home_enu_m)),
                               SurfaceCommands(0.0, 0.0, 0.0, 0.5, True)))
    return out
