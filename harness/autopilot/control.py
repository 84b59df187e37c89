"""Fixed-wing guidance and control with PX4's structure and parameter names, in plain floats.

- Lateral guidance is PX4's NPFG, in `harness.autopilot.npfg`; its roll set-point comes in here.
- `Tecs`: total-energy control (PX4's TECS): throttle from the specific total energy rate, pitch
  from the specific energy balance rate (FW_T_* names); its set-point is a calibrated airspeed, limited
  by FW_AIRSPD_MIN / _MAX and flown as the true airspeed it means here (times eas2tas), as in PX4.
- `AttitudeControl`: PX4's fw_att_control cascade: attitude error / FW_R_TC, FW_P_TC gives body rate
  set-points (with the coordinated-turn yaw rate), then rate loops with P, I and feed-forward
  scaled by FW_AIRSPD_TRIM / calibrated airspeed like PX4 (P and I by its square; the coordinated-turn
  yaw rate, too, takes the calibrated airspeed, as fw_att_control does).

Angles inside are radians: roll/pitch are the body Euler angles (roll right, nose up positive),
courses are ENU (counter-clockwise from east); parameters arrive in PX4's units (degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

G = 9.80665
TWO_PI = 2.0 * math.pi


def wrap_pi(a: float) -> float:
    """Angle wrapped into [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


def clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


@dataclass(slots=True)
class State:
    """Vehicle state estimate in the local ENU frame: HIL_STATE_QUATERNION's ground truth, its position
    shifted by the GPS error of the last fix (`state_from_hil`, `Vehicle._gps_error`)."""

    t: float = 0.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    ve: float = 0.0
    vn: float = 0.0
    vu: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    heading: float = 0.0  # ENU yaw of the body x axis
    p: float = 0.0  # body FRD rates, rad/s
    q: float = 0.0
    r: float = 0.0
    airspeed: float = 0.0  # true airspeed, m/s
    airspeed_cas: float = 0.0
    """Calibrated airspeed, m/s: what PX4's controllers regulate and scale with (airspeed_validated's
    calibrated_airspeed_m_s); the airspeed set-points (FW_AIRSPD_*) are calibrated."""

    @property
    def eas2tas(self) -> float:
        """True over calibrated airspeed, as fw_pos_control forms it (1 without a calibrated airspeed)."""
        return clamp(self.airspeed / self.airspeed_cas, 0.9, 2.0) if self.airspeed_cas > 0.0 else 1.0
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0  # AMSL
    valid: bool = False


class Tecs:
    """PX4's TECS reduced to its core: energy-rate set-points, damping, integrators, limits."""

    def __init__(self, p) -> None:
        self.configure(p)
        self.reset()
        self.airspeed_enabled = True
        """False once the airspeed sensor is declared failed: PX4's airspeed-less TECS (TECS.cpp, enable_airspeed):
        the speed taken as its set-point, no speed weight on pitch, no throttle integration, only a positive
        integrator kept."""

    def configure(self, p) -> None:
        """Cache parameters as plain floats (SI); called again whenever a parameter changes."""
        self.alt_tc = max(p["FW_T_ALT_TC"], 0.5)
        self.tas_tc = max(p["FW_T_TAS_TC"], 0.5)
        self.climb_max = p["FW_T_CLMB_MAX"]
        self.sink_min = p["FW_T_SINK_MIN"]
        self.sink_max = p["FW_T_SINK_MAX"]
        self.thr_damp = p["FW_T_THR_DAMP"]
        self.i_thr = p["FW_T_I_GAIN_THR"]
        self.i_pit = p["FW_T_I_GAIN_PIT"]
        self.ptch_damp = p["FW_T_PTCH_DAMP"]
        self.rll2thr = p["FW_T_RLL2THR"]
        self.spdweight = clamp(p["FW_T_SPDWEIGHT"], 0.0, 2.0)
        self.vert_acc = p["FW_T_VERT_ACC"]
        self.thr_trim = p["FW_THR_TRIM"]
        self.thr_max = p["FW_THR_MAX"]
        self.thr_min = p["FW_THR_MIN"]
        self.p_max = math.radians(p["FW_P_LIM_MAX"])
        self.p_min = math.radians(p["FW_P_LIM_MIN"])
        self.as_min = p["FW_AIRSPD_MIN"]
        self.as_max = p["FW_AIRSPD_MAX"]

    def reset(self) -> None:
        self.thr_integ = 0.0
        self.pitch_integ = 0.0
        self.tas_dot = 0.0
        self.last_tas = None
        self.last_pitch_sp = 0.0

    def update(
        self,
        h: float,
        h_dot: float,
        tas: float,
        h_sp: float,
        cas_sp: float,
        roll: float,
        dt: float,
        pitch_min: float | None = None,
        thr_force: float | None = None,
        eas2tas: float = 1.0,
        pitch_max: float | None = None,
    ) -> tuple[float, float]:
        """(pitch set-point rad, throttle 0..1) for height h_sp (m) and calibrated airspeed cas_sp (m/s), at
        true airspeed tas (m/s); the pitch set-point within FW_P_LIM_MIN/MAX narrowed by pitch_min/pitch_max."""
        tas_sp = clamp(cas_sp, self.as_min, self.as_max) * eas2tas
        if not self.airspeed_enabled:
            tas, self.tas_dot, self.last_tas = tas_sp, 0.0, None
        tas = max(tas, 0.1)
        if self.last_tas is not None and dt > 0:
            self.tas_dot += (((tas - self.last_tas) / dt) - self.tas_dot) * min(dt / 0.5, 1.0)
        self.last_tas = tas
        h_dot_sp = clamp((h_sp - h) / self.alt_tc, -self.sink_max, self.climb_max)
        tas_dot_sp = clamp((tas_sp - tas) / self.tas_tc, -0.5 * G, 0.5 * G)
        underspeed = tas < self.as_min * eas2tas
        w_s = (2.0 if underspeed else self.spdweight) if self.airspeed_enabled else 0.0
        w_h = 2.0 - w_s
        ste_rate_sp = G * h_dot_sp + tas * tas_dot_sp
        ste_rate = G * h_dot + tas * self.tas_dot
        ste_max = G * self.climb_max
        ste_min = -G * self.sink_min
        to_thr = 1.0 / (ste_max - ste_min)
        induced = self.rll2thr * (1.0 / max(math.cos(roll), 0.3) - 1.0)
        ste_ff = ste_rate_sp + induced
        if ste_ff >= 0:
            thr_ff = self.thr_trim + (self.thr_max - self.thr_trim) * ste_ff / ste_max
        else:
            thr_ff = self.thr_trim + (self.thr_trim - self.thr_min) * ste_ff / -ste_min
        ste_err = ste_rate_sp - ste_rate
        if self.airspeed_enabled:
            self.thr_integ = clamp(self.thr_integ + ste_err * self.i_thr * to_thr * dt, -0.5, 0.5)
        throttle = thr_ff + ste_err * self.thr_damp * to_thr + (self.thr_integ if self.airspeed_enabled
                                                                 else max(0.0, self.thr_integ))
        if underspeed:
            throttle = self.thr_max
        if thr_force is not None:
            throttle = thr_force
        throttle = clamp(throttle, self.thr_min, self.thr_max)

        seb_rate_sp = w_h * G * h_dot_sp - w_s * tas * tas_dot_sp
        seb_rate = w_h * G * h_dot - w_s * tas * self.tas_dot
        seb_err = seb_rate_sp - seb_rate
        to_pitch = 1.0 / (G * tas)
        p_lo = self.p_min if pitch_min is None else max(self.p_min, pitch_min)
        self.pitch_integ = clamp(
            self.pitch_integ + seb_err * self.i_pit * to_pitch * dt, self.p_min, self.p_max
        )
        pitch_sp = (seb_rate_sp + seb_err * self.ptch_damp) * to_pitch + self.pitch_integ
        max_rate = self.vert_acc / tas
        pitch_sp = clamp(pitch_sp, self.last_pitch_sp - max_rate * dt, self.last_pitch_sp + max_rate * dt)
        pitch_sp = clamp(pitch_sp, p_lo, self.p_max if pitch_max is None else min(self.p_max, pitch_max))
        self.last_pitch_sp = pitch_sp
        return pitch_sp, throttle


class AttitudeControl:
    """Attitude -> body-rate -> surface cascade of PX4's fixed-wing attitude and rate controllers."""

    def __init__(self, p) -> None:
        self.configure(p)
        self.reset()

    def configure(self, p) -> None:
        self.r_tc = max(p["FW_R_TC"], 0.05)
        self.p_tc = max(p["FW_P_TC"], 0.05)
        self.r_rmax = math.radians(p["FW_R_RMAX"])
        self.p_rmax_pos = math.radians(p["FW_P_RMAX_POS"])
        self.p_rmax_neg = math.radians(p["FW_P_RMAX_NEG"])
        self.rr_p, self.rr_i, self.rr_ff, self.rr_imax = (
            p["FW_RR_P"],
            p["FW_RR_I"],
            p["FW_RR_FF"],
            p["FW_RR_IMAX"],
        )
        self.pr_p, self.pr_i, self.pr_ff, self.pr_imax = (
            p["FW_PR_P"],
            p["FW_PR_I"],
            p["FW_PR_FF"],
            p["FW_PR_IMAX"],
        )
        self.yr_p, self.yr_ff = p["FW_YR_P"], p["FW_YR_FF"]
        self.trim_roll, self.trim_pitch, self.trim_yaw = p["TRIM_ROLL"], p["TRIM_PITCH"], p["TRIM_YAW"]
        self.as_trim = p["FW_AIRSPD_TRIM"]
        self.as_min = p["FW_AIRSPD_MIN"]
        self.as_max = p["FW_AIRSPD_MAX"]

    def reset(self) -> None:
        self.roll_integ = 0.0
        self.pitch_integ = 0.0

    def update(
        self,
        s: State,
        roll_sp: float,
        pitch_sp: float,
        dt: float,
        integrate: bool,
        yaw_rate_extra: float = 0.0,
    ) -> tuple[float, float, float]:
        """Normalised (roll, pitch, yaw) torque commands in [-1, 1]: + rolls right, pitches up, yaws right."""
        cas = clamp(s.airspeed_cas, self.as_min, self.as_max)
        scale = self.as_trim / cas
        roll, pitch = s.roll, s.pitch
        sr, cr = math.sin(roll), math.cos(roll)
        sp, cp = math.sin(pitch), math.cos(pitch)
        roll_rate = clamp((roll_sp - roll) / self.r_tc, -self.r_rmax, self.r_rmax)
        pitch_rate = clamp((pitch_sp - pitch) / self.p_tc, -self.p_rmax_neg, self.p_rmax_pos)
        yaw_rate = G * math.tan(clamp(roll, -1.2, 1.2)) * cp / cas + yaw_rate_extra
        p_sp = roll_rate - sp * yaw_rate
        q_sp = cr * pitch_rate + cp * sr * yaw_rate
        r_sp = -sr * pitch_rate + cr * cp * yaw_rate
        ep, eq, er = p_sp - s.p, q_sp - s.q, r_sp - s.r
        if integrate:
            self.roll_integ = clamp(self.roll_integ + ep * self.rr_i * dt, -self.rr_imax, self.rr_imax)
            self.pitch_integ = clamp(self.pitch_integ + eq * self.pr_i * dt, -self.pr_imax, self.pr_imax)
        s2 = scale * scale
        u_roll = (ep * self.rr_p + self.roll_integ) * s2 + self.rr_ff * p_sp * scale + self.trim_roll
        u_pitch = (eq * self.pr_p + self.pitch_integ) * s2 + self.pr_ff * q_sp * scale + self.trim_pitch
        u_yaw = er * self.yr_p * s2 + self.yr_ff * r_sp * scale + self.trim_yaw
        return clamp(u_roll, -1.0, 1.0), clamp(u_pitch, -1.0, 1.0), clamp(u_yaw, -1.0, 1.0)
