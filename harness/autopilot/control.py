"""Fixed-wing guidance and control with PX4's structure and parameter names, in plain floats.

- Lateral guidance is PX4's NPFG, in `harness.autopilot.npfg`; its roll set-point comes in here.
- Total-energy control is PX4's TECS, in `harness.autopilot.tecs`; its pitch set-point comes in here.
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
