"""The wind estimate NPFG flies with, as PX4's EKF2 makes it: its two wind states alone (EKF2 476b5d5594,
airspeed_fusion.cpp, sideslip_fusion.cpp, covariance.cpp, python/ekf_derivation/derivation.py).

The embedded autopilot flies on the simulator's state, so the velocity and attitude are known; only the wind is
estimated, by EKF2's own model of it: a random walk (process noise EKF2_WIND_NSD, raised by half the climb rate),
corrected by the true airspeed (the magnitude of the air-relative velocity, variance (EKF2_EAS_NOISE · EAS2TAS)²,
innovation gate EKF2_TAS_GATE) at the airspeed selector's 10 Hz and, with EKF2_FUSE_BETA, by a synthetic
zero sideslip (variance EKF2_BETA_NOISE², gate EKF2_BETA_GATE) every 150 ms above 7 m/s of air-relative speed.
It starts when the airspeed fusion does, in the air above EKF2_ARSP_THR: the wind then is the ground velocity less
the true airspeed along the heading, its covariance that of a 15° sideslip and of the airspeed's noise
(resetWindUsingAirspeed). Unlike a low-passed "ground velocity less air velocity along the heading", the airspeed
constrains the wind only along the airflow and the sideslip only weakly across it, so the estimate barely moves
in a turn the Maja flies with sideslip: PX4's stays within a few cm/s of the true wind there (its ULogs of
docs/PX4.md's campaign), where the low-passed one wandered by up to 0.35 m/s."""

from __future__ import annotations

import math

from harness.autopilot.control import State
from harness.autopilot.params import ParamStore

AIRSPEED_PERIOD_S = 0.1
"""airspeed_selector's schedule (10 Hz): how often EKF2 gets a true airspeed to fuse."""
SIDESLIP_PERIOD_S = 0.15
"""EKF2's beta_avg_ft_us: the average time between synthetic sideslip fusions."""
SIDESLIP_MIN_SPEED_M_S = 7.0
"""fuseSideslip only above this air-relative speed."""
INIT_SIDESLIP_VAR = math.radians(15.0) ** 2
INIT_YAW_VAR = math.radians(1.0) ** 2
"""The heading's variance at the reset: the state's attitude is the simulator's, so a small one."""
INITIAL_WIND_VAR = 1.0
"""resetWindToZero's variance (m²/s²): EKF2's initial_wind_uncertainty, set as the variance."""
WIND_NSD_CLIMB_SCALER = 0.5
"""EKF2's wind_vel_nsd_scaler: the process noise grows by this times the height rate (m/s)."""


class WindEstimator:
    """EKF2's wind velocity states (north, east, m/s) and their 2×2 covariance."""

    def __init__(self, params: ParamStore) -> None:
        self.configure(params)
        self.wind_ne = (0.0, 0.0)
        self.active = False
        self._p = [0.0, 0.0, 0.0]
        """The covariance's nn, ne, ee."""
        self._next_airspeed_t = 0.0
        self._next_sideslip_t = 0.0

    def configure(self, p: ParamStore) -> None:
        """Cache the EKF2_* parameters (called again whenever a parameter changes: this runs every step)."""
        self._eas_noise = min(max(p["EKF2_EAS_NOISE"], 0.5), 5.0)
        self._airspeed_threshold = p["EKF2_ARSP_THR"]
        self._airspeed_fused = self._airspeed_threshold > 0.0  # EKF2_ARSP_THR <= 0 turns airspeed fusion off
        self._sideslip_fused = round(p["EKF2_FUSE_BETA"]) == 1
        self._wind_nsd = p["EKF2_WIND_NSD"]
        self._tas_gate = max(p["EKF2_TAS_GATE"], 1.0)
        self._beta_var = p["EKF2_BETA_NOISE"] ** 2
        self._beta_gate = max(p["EKF2_BETA_GATE"], 1.0)

    def _tas_var(self, s: State) -> float:
        """The true airspeed's variance: (EKF2_EAS_NOISE · EAS2TAS)², each within EKF2's bounds."""
        return (self._eas_noise * min(max(s.eas2tas, 0.9), 10.0)) ** 2

    def update(self, s: State, dt: float, in_air: bool) -> None:
        """One step: predict over dt, then fuse what is due. Stops (keeping the last estimate) on the ground."""
        if not in_air:
            self.active = False
            return
        if not self.active:
            if self._airspeed_fused and s.airspeed > self._airspeed_threshold:
                self._reset(s)
            elif self._sideslip_fused and not self._airspeed_fused:
                self._start_at_zero(s)  # controlBetaFusion's resetWindToZero
            return
        q = (self._wind_nsd * (1.0 + WIND_NSD_CLIMB_SCALER * abs(s.vu))) ** 2 * dt
        self._p[0] += q
        self._p[2] += q
        if self._airspeed_fused and s.t >= self._next_airspeed_t:
            self._next_airspeed_t = s.t + AIRSPEED_PERIOD_S
            if s.airspeed > self._airspeed_threshold:
                self._fuse_airspeed(s)
        if self._sideslip_fused and s.t >= self._next_sideslip_t:
            self._next_sideslip_t = s.t + SIDESLIP_PERIOD_S
            self._fuse_sideslip(s)

    def _start(self, s: State, wind_ne: tuple[float, float], covariance: list[float]) -> None:
        self.wind_ne, self._p, self.active = wind_ne, covariance, True
        self._next_airspeed_t = s.t + AIRSPEED_PERIOD_S
        self._next_sideslip_t = s.t + SIDESLIP_PERIOD_S

    def _start_at_zero(self, s: State) -> None:
        """Without airspeed fusion the sideslip starts the estimate: zero wind, variance INITIAL_WIND_VAR."""
        self._start(s, (0.0, 0.0), [INITIAL_WIND_VAR, 0.0, INITIAL_WIND_VAR])

    def _reset(self, s: State) -> None:
        """resetWindUsingAirspeed: the wind from the heading and the true airspeed, P = J R Jᵀ over heading,
        sideslip (15°) and airspeed (the velocity's variance left out: GPS-aided it is centimetres)."""
        psi = 0.5 * math.pi - s.heading  # yaw from north
        c, sn, v = math.cos(psi), math.sin(psi), s.airspeed
        angle_var, tas_var = INIT_YAW_VAR + INIT_SIDESLIP_VAR, self._tas_var(s)
        self._start(s, (s.vn - v * c, s.ve - v * sn), [v * v * sn * sn * angle_var + c * c * tas_var,
                                                       -v * v * sn * c * angle_var + sn * c * tas_var,
                                                       v * v * c * c * angle_var + sn * sn * tas_var])

    def _fuse(self, h_n: float, h_e: float, innovation: float, variance: float, gate: float) -> None:
        """A scalar measurement with Jacobian (h_n, h_e) on the wind; innovation = predicted − observed; rejected
        beyond `gate` standard deviations (EKF2's test ratio above 1)."""
        pnn, pne, pee = self._p
        phn = pnn * h_n + pne * h_e
        phe = pne * h_n + pee * h_e
        innov_var = h_n * phn + h_e * phe + variance
        if innov_var < variance or innovation * innovation > gate * gate * innov_var:
            return
        kn, ke = phn / innov_var, phe / innov_var
        wn, we = self.wind_ne
        self.wind_ne = (wn - kn * innovation, we - ke * innovation)
        self._p = [pnn - kn * phn, pne - kn * phe, pee - ke * phe]

    def _air_velocity_ned(self, s: State) -> tuple[float, float, float]:
        """The velocity through the air (NED) with the wind as estimated."""
        wn, we = self.wind_ne
        return s.vn - wn, s.ve - we, -s.vu

    def _fuse_airspeed(self, s: State) -> None:
        rn, re, rd = self._air_velocity_ned(s)
        predicted = math.sqrt(rn * rn + re * re + rd * rd)
        if predicted < 1e-3:
            return
        self._fuse(-rn / predicted, -re / predicted, predicted - s.airspeed, self._tas_var(s), self._tas_gate)

    def _fuse_sideslip(self, s: State) -> None:
        """Zero sideslip observed: β ≈ v_y / v_x of the air-relative velocity in the body frame (small angles)."""
        rn, re, rd = self._air_velocity_ned(s)
        if math.hypot(rn, re) <= SIDESLIP_MIN_SPEED_M_S:
            return
        psi, th, ph = 0.5 * math.pi - s.heading, s.pitch, s.roll
        cps, sps, cth, sth = math.cos(psi), math.sin(psi), math.cos(th), math.sin(th)
        cph, sph = math.cos(ph), math.sin(ph)
        x_n, x_e, x_d = cth * cps, cth * sps, -sth  # body axes in NED (the rows of the NED → body rotation)
        y_n, y_e, y_d = sph * sth * cps - cph * sps, sph * sth * sps + cph * cps, sph * cth
        bx = x_n * rn + x_e * re + x_d * rd
        by = y_n * rn + y_e * re + y_d * rd
        if abs(bx) < 1e-3:
            return
        # dβ/dwind = -dβ/dv_rel; dβ/dv_rel = (y·bx - x·by) / bx²
        h_n = -(y_n * bx - x_n * by) / (bx * bx)
        h_e = -(y_e * bx - x_e * by) / (bx * bx)
        self._fuse(h_n, h_e, by / bx, self._beta_var, self._beta_gate)
