"""Thin JSBSim wrapper for the Maja: SI units and typed state out, imperial units stay inside.

JSBSim works in feet, pounds and slugs; every conversion happens here so the rest of the simulator
side sees metres, newtons, pascals, kelvin and radians only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from planner.geodesy import GeodeticOrigin

PROJECT_ROOT = Path(__file__).resolve().parents[2]
AIRCRAFT_DIR = PROJECT_ROOT / "aircraft"

FT = 0.3048  # m per ft
LBF = 4.4482216152605  # N per lbf
SLUG = 14.59390294  # kg per slug
PSF = 47.88025898  # Pa per lbf/ft^2
SLUG_FT3 = 515.378818  # kg/m^3 per slug/ft^3

FDM_DT_S = 0.004
"""JSBSim integration step (250 Hz, PX4's IMU rate); exchange periods are whole multiples of it."""

GEAR_HEIGHT_M = 0.16
"""CG height above the ground with the gear just touching (gear legs at z = -0.15 m, plus 1 cm)."""


@dataclass(frozen=True)
class FdmState:
    """True vehicle state at one instant (SI, body axes FRD, NED / ENU as named)."""

    time_s: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    alt_agl_m: float
    vel_ned_m_s: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]
    """Rotation body FRD -> local NED (Hamilton, scalar first), as MAVLink uses it."""
    roll_rad: float
    pitch_rad: float
    heading_rad: float
    """Yaw about NED down: 0 = north, clockwise positive."""
    rates_frd_rps: tuple[float, float, float]
    specific_force_frd_m_s2: tuple[float, float, float]
    """What an accelerometer at the CG measures (gravity excluded, reactions included)."""
    airspeed_tas_m_s: float
    airspeed_cas_m_s: float
    dynamic_pressure_pa: float
    alpha_rad: float
    beta_rad: float
    pressure_pa: float
    temperature_k: float
    air_density_kgpm3: float
    wind_ned_m_s: tuple[float, float, float]
    electrical_power_w: float
    energy_used_j: float
    throttle: float
    on_ground: bool

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.vel_ned_m_s[0], self.vel_ned_m_s[1])


def euler_to_quat_wxyz(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """ZYX (yaw, pitch, roll) Euler angles -> Hamilton quaternion body -> NED."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


class MajaFdm:
    """The Maja in JSBSim: initial conditions, actuator commands, sub-stepping, typed state.

    Actuator inputs are JSBSim's normalised commands (-1..1, throttle 0..1); the PX4 actuator index
    map lives in `harness.sim.actuators`, not here, so this class can be flown by any controller.
    """

    def __init__(self, aircraft: str = "maja", dt_s: float = FDM_DT_S) -> None:
        jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner on stdout
        self._fdm = jsbsim.FGFDMExec(str(PROJECT_ROOT), None)
        self._fdm.set_debug_level(0)
        self._fdm.set_aircraft_path("aircraft")
        self._fdm.set_engine_path(f"aircraft/{aircraft}/engine")
        self._fdm.set_systems_path(f"aircraft/{aircraft}/engine")
        if not self._fdm.load_model(aircraft):
            raise RuntimeError(f"JSBSim could not load aircraft {aircraft!r} from {AIRCRAFT_DIR}")
        self._fdm.set_dt(dt_s)
        self.dt_s = dt_s
        self._energy_j = 0.0

    def __getitem__(self, prop: str) -> float:
        """Raw JSBSim property (JSBSim units) for tests and characterisation."""
        return float(self._fdm[prop])

    def __setitem__(self, prop: str, value: float) -> None:
        self._fdm[prop] = value

    def reset(
        self,
        home: GeodeticOrigin,
        heading_deg: float,
        airspeed_m_s: float = 0.0,
        alt_agl_m: float = 0.0,
        pitch_deg: float = 0.0,
        wind_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Place the aircraft: at rest on its gear at home (airspeed 0, AGL 0) or flying level.

        The ground is a flat plane at the home's altitude (JSBSim's terrain elevation). A flying
        start is air-relative: give the steady wind the caller will set in the atmosphere, and the
        aircraft starts at `airspeed_m_s` through the air (no jump in airspeed when the wind comes on).
        """
        f = self._fdm
        f["ic/lat-geod-deg"] = home.lat_deg
        f["ic/long-gc-deg"] = home.lon_deg
        f["ic/terrain-elevation-ft"] = home.alt_amsl_m / FT
        f["ic/h-agl-ft"] = max(alt_agl_m, GEAR_HEIGHT_M) / FT
        f["ic/psi-true-deg"] = heading_deg
        f["ic/phi-deg"] = 0.0
        f["ic/theta-deg"] = pitch_deg
        if airspeed_m_s > 0.0:
            th, psi = math.radians(pitch_deg), math.radians(heading_deg)
            air = (airspeed_m_s * math.cos(th) * math.cos(psi), airspeed_m_s * math.cos(th) * math.sin(psi),
                   -airspeed_m_s * math.sin(th))
            f["ic/vn-fps"] = (air[0] + wind_ned_m_s[0]) / FT
            f["ic/ve-fps"] = (air[1] + wind_ned_m_s[1]) / FT
            f["ic/vd-fps"] = (air[2] + wind_ned_m_s[2]) / FT
        else:
            f["ic/u-fps"] = 0.0
            f["ic/v-fps"] = 0.0
            f["ic/w-fps"] = 0.0
        f["ic/p-rad_sec"] = 0.0
        f["ic/q-rad_sec"] = 0.0
        f["ic/r-rad_sec"] = 0.0
        if not f.run_ic():
            raise RuntimeError("JSBSim rejected the initial conditions")
        self._energy_j = 0.0
        self.set_controls(0.0, 0.0, 0.0, 0.0)

    def set_controls(self, aileron: float, elevator: float, rudder: float, throttle: float) -> None:
        """Normalised surface commands (-1..1) and throttle (0..1); clamped to the servo ranges."""
        f = self._fdm
        f["fcs/aileron-cmd-norm"] = min(max(aileron, -1.0), 1.0)
        f["fcs/elevator-cmd-norm"] = min(max(elevator, -1.0), 1.0)
        f["fcs/rudder-cmd-norm"] = min(max(rudder, -1.0), 1.0)
        f["fcs/throttle-cmd-norm"] = min(max(throttle, 0.0), 1.0)

    def step(self, substeps: int = 1) -> None:
        """Advance JSBSim by `substeps` integration steps, accumulating electrical energy."""
        f = self._fdm
        for _ in range(substeps):
            f.run()
            self._energy_j += self.electrical_power_w() * self.dt_s

    def electrical_power_w(self) -> float:
        return float(self._fdm["systems/propulsion/electric-power-w"])

    @property
    def time_s(self) -> float:
        return float(self._fdm["simulation/sim-time-sec"])

    def state(self) -> FdmState:
        f = self._fdm
        roll, pitch, yaw = f["attitude/phi-rad"], f["attitude/theta-rad"], f["attitude/psi-rad"]
        mass_slug = f["inertia/mass-slugs"]
        fx = f["forces/fbx-total-lbs"] / mass_slug * FT
        fy = f["forces/fby-total-lbs"] / mass_slug * FT
        fz = f["forces/fbz-total-lbs"] / mass_slug * FT
        return FdmState(
            time_s=f["simulation/sim-time-sec"],
            lat_deg=f["position/lat-geod-deg"],
            lon_deg=f["position/long-gc-deg"],
            alt_amsl_m=f["position/h-sl-ft"] * FT,
            alt_agl_m=f["position/h-agl-ft"] * FT,
            vel_ned_m_s=(f["velocities/v-north-fps"] * FT, f["velocities/v-east-fps"] * FT,
                         f["velocities/v-down-fps"] * FT),
            quat_wxyz=euler_to_quat_wxyz(roll, pitch, yaw),
            roll_rad=roll,
            pitch_rad=pitch,
            heading_rad=yaw,
            rates_frd_rps=(f["velocities/p-rad_sec"], f["velocities/q-rad_sec"], f["velocities/r-rad_sec"]),
            specific_force_frd_m_s2=(fx, fy, fz),
            airspeed_tas_m_s=f["velocities/vt-fps"] * FT,
            airspeed_cas_m_s=f["velocities/vc-fps"] * FT,
            dynamic_pressure_pa=f["aero/qbar-psf"] * PSF,
            alpha_rad=f["aero/alpha-rad"],
            beta_rad=f["aero/beta-rad"],
            pressure_pa=f["atmosphere/P-psf"] * PSF,
            temperature_k=f["atmosphere/T-R"] * 5.0 / 9.0,
            air_density_kgpm3=f["atmosphere/rho-slugs_ft3"] * SLUG_FT3,
            wind_ned_m_s=(f["atmosphere/total-wind-north-fps"] * FT, f["atmosphere/total-wind-east-fps"] * FT,
                          f["atmosphere/total-wind-down-fps"] * FT),
            electrical_power_w=self.electrical_power_w(),
            energy_used_j=self._energy_j,
            throttle=f["fcs/throttle-pos-norm"],
            on_ground=bool(f["gear/wow"]),
        )

    @property
    def mass_kg(self) -> float:
        return float(self._fdm["inertia/mass-slugs"]) * SLUG

    @property
    def wing_area_m2(self) -> float:
        return float(self._fdm["metrics/Sw-sqft"]) * FT * FT


