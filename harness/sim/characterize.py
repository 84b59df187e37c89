"""Measure the Maja model's performance in JSBSim: trim, stall, turns, climb, power and energy.

Each figure comes from flying the model (not from its coefficients) with simple hold loops
(bank, altitude or airspeed on the elevator, airspeed on the throttle, sideslip on the rudder),
the way a flight-test engineer would fly test points. No wind, ISA, at the thesis's field
elevation plus 100 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.sim.fdm import FDM_DT_S, FdmState, MajaFdm
from planner.geodesy import THESIS_AIRFIELD, GeodeticOrigin

G = 9.80665
CONTROL_RATE_HZ = 50
TEST_ALT_AGL_M = 100.0


@dataclass(frozen=True)
class Battery:
    """Assumed pack: the thesis gives no battery; a 4S LiPo of this size fits the Maja's bay."""

    cells: int = 4
    capacity_mah: float = 3300.0
    usable_fraction: float = 0.80
    avionics_w: float = 8.0
    """Pixhawk, GNSS, telemetry radio and camera trigger: drawn on top of propulsion."""

    @property
    def nominal_wh(self) -> float:
        return self.cells * 3.7 * self.capacity_mah / 1000.0

    @property
    def usable_wh(self) -> float:
        return self.nominal_wh * self.usable_fraction


@dataclass(frozen=True)
class TrimPoint:
    airspeed_m_s: float
    throttle: float
    pitch_deg: float
    alpha_deg: float
    elevator_norm: float
    electrical_power_w: float


@dataclass(frozen=True)
class TurnPoint:
    bank_deg: float
    airspeed_m_s: float
    radius_m: float
    theory_radius_m: float
    """v^2 / (g tan(phi)) for the measured true airspeed."""


@dataclass(frozen=True)
class Characterisation:
    mass_kg: float
    wing_area_m2: float
    trim: TrimPoint
    stall_speed_m_s: float
    turns: tuple[TurnPoint, ...]
    best_climb_m_s: float
    best_climb_airspeed_m_s: float
    battery: Battery

    @property
    def energy_wh_per_km(self) -> float:
        p = self.trim.electrical_power_w + self.battery.avionics_w
        return p / self.trim.airspeed_m_s * 1000.0 / 3600.0

    @property
    def endurance_h(self) -> float:
        return self.battery.usable_wh / (self.trim.electrical_power_w + self.battery.avionics_w)

    @property
    def range_km(self) -> float:
        return self.endurance_h * 3600.0 * self.trim.airspeed_m_s / 1000.0


class HoldLoops:
    """Bank, pitch (from altitude or airspeed), throttle (airspeed) and rudder (sideslip) loops.

    Sign conventions are the model's: aileron > 0 rolls right, elevator > 0 pitches nose down,
    rudder > 0 yaws nose left.
    """

    def __init__(self, dt_s: float) -> None:
        self.dt = dt_s
        self.pitch_i = 0.03
        self.thr_i = 0.2
        self.rud_i = 0.0
        self.roll_i = 0.0

    def surfaces(self, s: FdmState, bank_rad: float, pitch_cmd_rad: float) -> tuple[float, float, float]:
        p, q, _ = s.rates_frd_rps
        self.roll_i = float(np.clip(self.roll_i + 1.0 * (bank_rad - s.roll_rad) * self.dt, -0.5, 0.5))
        aileron = 2.0 * (bank_rad - s.roll_rad) + self.roll_i - 0.3 * p
        self.rud_i += -1.0 * s.beta_rad * self.dt
        rudder = -3.0 * s.beta_rad + self.rud_i
        elevator = -(2.0 * (pitch_cmd_rad - s.pitch_rad) - 0.4 * q)
        return aileron, elevator, rudder

    def pitch_for_altitude(self, s: FdmState, alt_cmd_m: float) -> float:
        climb = -s.vel_ned_m_s[2]
        climb_cmd = float(np.clip(0.3 * (alt_cmd_m - s.alt_amsl_m), -2.0, 2.0))
        err = climb_cmd - climb
        self.pitch_i = float(np.clip(self.pitch_i + 0.02 * err * self.dt, -0.3, 0.4))
        return self.pitch_i + 0.05 * err

    def pitch_for_airspeed(self, s: FdmState, v_cmd: float) -> float:
        err = s.airspeed_tas_m_s - v_cmd  # too fast: pitch up
        self.pitch_i = float(np.clip(self.pitch_i + 0.02 * err * self.dt, -0.3, 0.5))
        return self.pitch_i + 0.05 * err

    def throttle_for_airspeed(self, s: FdmState, v_cmd: float) -> float:
        err = v_cmd - s.airspeed_tas_m_s
        self.thr_i = float(np.clip(self.thr_i + 0.05 * err * self.dt, 0.0, 1.0))
        return float(np.clip(self.thr_i + 0.15 * err, 0.0, 1.0))


def _airborne(airspeed_m_s: float) -> tuple[MajaFdm, int]:
    fdm = MajaFdm()
    fdm.reset(THESIS_AIRFIELD, 0.0, airspeed_m_s=airspeed_m_s, alt_agl_m=TEST_ALT_AGL_M, pitch_deg=1.0)
    return fdm, round(1.0 / (CONTROL_RATE_HZ * FDM_DT_S))


def level_flight(airspeed_m_s: float, bank_deg: float = 0.0, settle_s: float = 40.0,
                 measure_s: float = 30.0) -> tuple[list[FdmState], list[tuple[float, float]]]:
    """Fly level at the airspeed and bank; returns the measured states and (throttle, elevator)."""
    fdm, sub = _airborne(airspeed_m_s)
    loops = HoldLoops(sub * FDM_DT_S)
    alt_cmd = fdm.state().alt_amsl_m
    states, cmds = [], []
    n = round((settle_s + measure_s) * CONTROL_RATE_HZ)
    for k in range(n):
        s = fdm.state()
        pitch_cmd = loops.pitch_for_altitude(s, alt_cmd)
        ail, elev, rud = loops.surfaces(s, math.radians(bank_deg), pitch_cmd)
        thr = loops.throttle_for_airspeed(s, airspeed_m_s)
        fdm.set_controls(ail, elev, rud, thr)
        fdm.step(sub)
        if k >= settle_s * CONTROL_RATE_HZ:
            states.append(fdm.state())
            cmds.append((thr, elev))
    return states, cmds


def trim(airspeed_m_s: float = 15.0) -> TrimPoint:
    states, cmds = level_flight(airspeed_m_s)
    return TrimPoint(
        airspeed_m_s=float(np.mean([s.airspeed_tas_m_s for s in states])),
        throttle=float(np.mean([c[0] for c in cmds])),
        pitch_deg=math.degrees(float(np.mean([s.pitch_rad for s in states]))),
        alpha_deg=math.degrees(float(np.mean([s.alpha_rad for s in states]))),
        elevator_norm=float(np.mean([c[1] for c in cmds])),
        electrical_power_w=float(np.mean([s.electrical_power_w for s in states])),
    )


def fit_circle_radius(east: np.ndarray, north: np.ndarray) -> float:
    """Least-squares (Kasa) circle fit of a ground track."""
    a = np.column_stack([2 * east, 2 * north, np.ones_like(east)])
    b = east**2 + north**2
    (cx, cy, c), *_ = np.linalg.lstsq(a, b, rcond=None)
    return float(math.sqrt(c + cx**2 + cy**2))


def turn(bank_deg: float, airspeed_m_s: float = 15.0) -> TurnPoint:
    states, _ = level_flight(airspeed_m_s, bank_deg, settle_s=40.0, measure_s=40.0)
    lat = np.array([s.lat_deg for s in states])
    lon = np.array([s.lon_deg for s in states])
    h = states[0].alt_amsl_m
    east, north, _ = GeodeticOrigin(lat[0], lon[0], h).to_enu(lat, lon, h).T
    v = float(np.mean([s.airspeed_tas_m_s for s in states]))
    phi = float(np.mean([s.roll_rad for s in states]))
    return TurnPoint(
        bank_deg=math.degrees(phi),
        airspeed_m_s=v,
        radius_m=fit_circle_radius(east, north),
        theory_radius_m=v * v / (G * math.tan(phi)),
    )


def stall_speed(decel_m_s2: float = 0.5) -> float:
    """1-g stall speed: slow down at about 1 kt/s holding altitude until lift stops growing.

    The speed at the largest lift coefficient reached is the stall speed (true airspeed).
    """
    fdm, sub = _airborne(14.0)
    loops = HoldLoops(sub * FDM_DT_S)
    alt_cmd = fdm.state().alt_amsl_m
    best_cl, v_at_best = -1.0, float("nan")
    for k in range(round(40.0 * CONTROL_RATE_HZ)):
        t = k / CONTROL_RATE_HZ
        s = fdm.state()
        v_cmd = max(14.0 - decel_m_s2 * max(t - 5.0, 0.0), 3.0)
        ail, elev, rud = loops.surfaces(s, 0.0, loops.pitch_for_altitude(s, alt_cmd))
        fdm.set_controls(ail, elev, rud, loops.throttle_for_airspeed(s, v_cmd))
        fdm.step(sub)
        cl = fdm["aero/maja/CL-alpha"]
        if cl > best_cl:
            best_cl, v_at_best = cl, fdm.state().airspeed_tas_m_s
        elif cl < best_cl - 0.05:
            break
    return v_at_best


def climb_rate(airspeed_m_s: float, settle_s: float = 20.0, measure_s: float = 15.0) -> float:
    """Steady climb rate at full throttle, airspeed held with the elevator."""
    fdm, sub = _airborne(airspeed_m_s)
    loops = HoldLoops(sub * FDM_DT_S)
    loops.pitch_i = 0.15
    climbs = []
    for k in range(round((settle_s + measure_s) * CONTROL_RATE_HZ)):
        s = fdm.state()
        ail, elev, rud = loops.surfaces(s, 0.0, loops.pitch_for_airspeed(s, airspeed_m_s))
        fdm.set_controls(ail, elev, rud, 1.0)
        fdm.step(sub)
        if k >= settle_s * CONTROL_RATE_HZ:
            climbs.append(-fdm.state().vel_ned_m_s[2])
    return float(np.mean(climbs))


def characterise(banks_deg: tuple[float, ...] = (15.0, 25.0, 30.0), battery: Battery | None = None,
                 climb_speeds_m_s: tuple[float, ...] = (11.0, 12.0, 13.0, 14.0, 15.0, 16.0, 18.0)
                 ) -> Characterisation:
    fdm = MajaFdm()
    climbs = {v: climb_rate(v) for v in climb_speeds_m_s}
    v_best = max(climbs, key=lambda v: climbs[v])
    return Characterisation(
        mass_kg=fdm.mass_kg,
        wing_area_m2=fdm.wing_area_m2,
        trim=trim(15.0),
        stall_speed_m_s=stall_speed(),
        turns=tuple(turn(b) for b in banks_deg),
        best_climb_m_s=climbs[v_best],
        best_climb_airspeed_m_s=v_best,
        battery=battery or Battery(),
    )
