"""PX4's TECS (src/lib/tecs, PX4 476b5d5594) in plain floats: the same laws, parameters (FW_T_*) and order of
operations, written from reading TECS.cpp, VelocitySmoothing.cpp and TrajMath.hpp.

- `AirspeedFilter`: TECSAirspeedFilter, the steady-state Kalman filter of the equivalent airspeed and its rate.
- `VelocitySmoothing`: the jerk-limited trajectory generator PX4's altitude reference model is built on.
- `HeightRateSmoothing`: ManualVelocitySmoothingZ, which smooths a commanded height rate (and locks the height at
  a commanded zero).
- `AltitudeReference`: TECSAltitudeReferenceModel: the altitude set-point approached at most at the target climb /
  sink rate with FW_T_VERT_ACC as the acceleration limit, or a height-rate set-point flown directly.
- `TecsControl`: TECSControl: the specific total energy rate to throttle and the specific energy balance rate
  to pitch, with underspeed detection, integrators, limits and the vertical-acceleration pitch rate limit.
- `Tecs`: class TECS: the time step from time stamps (re-initialised after a gap of more than DT_MAX), the
  airspeed set-point pulled to the minimum while undersped, and the parameters as fw_pos_control sets them.

See docs/px4/tecs-port.md for what is left out. Inside, altitudes are ENU heights in metres, speeds m/s, angles
radians.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from harness.autopilot.control import G, clamp

if TYPE_CHECKING:
    from harness.autopilot.params import ParamStore

FLT_EPSILON = 1.1920929e-07
"""float's epsilon, PX4's threshold; also the floor of the airspeed TECS divides by, where C++ would make an
infinite or NaN pitch set-point of a zero airspeed."""
DT_MIN_S = 0.001
"""TECS::DT_MIN: a shorter step leaves states and outputs as they are."""
DT_MAX_S = 1.0
"""TECS::DT_MAX: after a longer gap TECS initialises afresh instead of integrating over it."""
JERK_MAX = 1000.0
"""TECS's reference-model jerk limit (m/s^3): large, so the altitude reference is acceleration-limited only."""
TAS_ERROR_PERCENTAGE = 0.15
"""TECSControl's tas_error_percentage: the underspeed ramp spans 15 % of the trim airspeed twice below minimum."""


def _sign(v: float) -> int:
    return (v > 0.0) - (v < 0.0)


def max_speed_from_distance(jerk: float, accel: float, distance: float, final_speed: float) -> float:
    """math::trajectory::computeMaxSpeedFromDistance: the fastest speed that still brakes to final_speed within
    distance, with a conservative jerk-limited acceleration ramp."""
    b = 4.0 * accel * accel / jerk
    c = -2.0 * accel * distance - final_speed * final_speed
    return max(0.5 * (-b + math.sqrt(b * b - 4.0 * c)), final_speed)


class AirspeedFilter:
    """TECSAirspeedFilter: a constant-rate model in a steady-state Kalman filter, its gains from the continuous
    Riccati solution times dt; without a usable sensor it is fed the trim airspeed. The rate measured is always
    zero: fw_pos_control's HOTFIX passes zero (the body-x acceleration biased it in tight turns)."""

    __slots__ = ("k00", "k01", "k10", "k11", "speed", "speed_rate")

    def __init__(self) -> None:
        self.speed = 0.0
        self.speed_rate = 0.0
        self.k00 = self.k01 = self.k10 = self.k11 = 0.0

    def set_noise(self, std_speed: float, std_rate: float, std_process: float) -> None:
        """The gains from FW_T_SPD_STD, FW_T_SPD_DEV_STD and FW_T_SPD_PRC_STD (PX4 forms them every step)."""
        n_inv = 1.0 / std_speed
        r_inv = 1.0 / std_rate
        r_q = r_inv * r_inv * std_process
        denom = n_inv + r_q
        common = math.sqrt(std_process * (2.0 * n_inv + r_q))
        self.k00, self.k01 = n_inv * common / denom, r_q / denom
        self.k10, self.k11 = n_inv * n_inv * std_process / denom, r_q * common / denom

    def initialize(self, eas: float) -> None:
        self.speed, self.speed_rate = eas, 0.0

    def update(self, dt: float, eas: float, eas_trim: float, sensor: bool) -> None:
        if not dt > FLT_EPSILON:
            return
        z_speed = eas if sensor and math.isfinite(eas) else eas_trim
        pred_speed = self.speed + dt * self.speed_rate
        pred_rate = self.speed_rate
        i_speed, i_rate = z_speed - pred_speed, -pred_rate
        speed = pred_speed + dt * (self.k00 * i_speed + self.k01 * i_rate)
        rate = pred_rate + dt * (self.k10 * i_speed + self.k11 * i_rate)
        if speed < FLT_EPSILON:  # clip at zero speed, with the rate the innovation that gives zero would give
            speed = 0.0
            i_zero = (-pred_speed / dt - self.k01 * i_rate) / self.k00
            rate = pred_rate + dt * (self.k10 * i_zero + self.k11 * i_rate)
        self.speed, self.speed_rate = speed, rate


class VelocitySmoothing:
    """PX4's VelocitySmoothing (lib/motion_planning) for one axis: jerk-limited velocity changes, the minimum-time
    profile of T1 (jerk), T2 (constant acceleration) and T3 (jerk back to zero acceleration)."""

    __slots__ = ("a", "a0", "direction", "j", "local_time", "max_accel", "max_jerk", "max_vel", "t1", "t2", "t3",
                 "v", "v0", "vel_sp", "x", "x0")

    def __init__(self) -> None:
        self.max_jerk, self.max_accel, self.max_vel = 22.0, 8.0, 6.0
        self.vel_sp = self.t1 = self.t2 = self.t3 = self.local_time = 0.0
        self.direction = 0
        self.reset(0.0, 0.0, 0.0)

    def reset(self, accel: float, vel: float, pos: float) -> None:
        self.j, self.a, self.v, self.x = 0.0, accel, vel, pos
        self.a0, self.v0, self.x0 = accel, vel, pos

    def _t1(self, a0: float, v3: float, j_max: float) -> float:
        delta = 2.0 * a0 * a0 + 4.0 * j_max * v3
        if delta < 0.0:
            return 0.0
        sq = math.sqrt(delta)
        t1_plus, t1_minus = (-a0 + 0.5 * sq) / j_max, (-a0 - 0.5 * sq) / j_max
        t1 = 0.0
        if t1_plus >= 0.0 and a0 / j_max + t1_plus >= 0.0:
            t1 = t1_plus
        elif t1_minus >= 0.0 and a0 / j_max + t1_minus >= 0.0:
            t1 = t1_minus
        accel_t1 = a0 + j_max * t1  # saturateT1ForAccel
        if accel_t1 > self.max_accel:
            t1 = (self.max_accel - a0) / j_max
        elif accel_t1 < -self.max_accel:
            t1 = (-self.max_accel - a0) / j_max
        return max(t1, 0.0)

    def update_durations(self, vel_setpoint: float) -> None:
        """updateDurations: the profile from the present state to vel_setpoint, time restarting at zero."""
        self.vel_sp = clamp(vel_setpoint, -self.max_vel, self.max_vel)
        self.local_time = 0.0
        self.a0, self.v0, self.x0 = self.a, self.v, self.x
        vel_zero_acc = self.v  # computeDirection: where the velocity ends if the acceleration is braked now
        if abs(self.a) > FLT_EPSILON:
            j_zero = -_sign(self.a) * self.max_jerk
            t_zero = -self.a / j_zero
            vel_zero_acc = self.v + self.a * t_zero + 0.5 * j_zero * t_zero * t_zero
        direction = _sign(self.vel_sp - vel_zero_acc) or _sign(self.a)
        self.direction = direction
        if direction == 0:
            self.t1 = self.t2 = self.t3 = 0.0
            return
        j_max = direction * self.max_jerk
        dv = self.vel_sp - self.v
        t1 = self._t1(self.a, dv, j_max)
        t3 = max(self.a / j_max + t1, 0.0)
        t2 = 0.0
        den = self.a + j_max * t1
        if abs(den) > FLT_EPSILON:
            t2 = (-0.5 * t1 * t1 * j_max - t1 * t3 * j_max - t1 * self.a + 0.5 * t3 * t3 * j_max - t3 * self.a
                  + dv) / den
        self.t1, self.t2, self.t3 = t1, max(t2, 0.0), t3

    def _poly(self, j: float, a0: float, v0: float, x0: float, t: float) -> None:
        t2 = t * t
        self.j = j
        self.a = a0 + j * t
        self.v = v0 + a0 * t + 0.5 * j * t2
        self.x = x0 + v0 * t + 0.5 * a0 * t2 + j * t2 * t / 6.0

    def update_traj(self, dt: float) -> None:
        """updateTraj: the state at the profile's local time, dt later."""
        self.local_time += dt
        remain = self.local_time
        jerk = self.direction * self.max_jerk
        t = remain if remain < self.t1 else self.t1
        self._poly(jerk, self.a0, self.v0, self.x0, t)
        remain -= t
        if remain > 0.0 and self.t2 > 0.0:  # a phase of no duration leaves the state as it is
            t = remain if remain < self.t2 else self.t2
            self._poly(0.0, self.a, self.v, self.x, t)
            remain -= t
        if remain > 0.0 and self.t3 > 0.0:
            t = remain if remain < self.t3 else self.t3
            self._poly(-jerk, self.a, self.v, self.x, t)
            remain -= t
        if remain > 0.0:
            self._poly(0.0, 0.0, self.v, self.x, remain)


class HeightRateSmoothing:
    """PX4's ManualVelocitySmoothingZ as TECS uses it: a commanded height rate smoothed at FW_T_VERT_ACC, within
    FW_T_SINK_MAX down and FW_T_CLMB_MAX up; commanding zero while the rate has settled locks the height there."""

    __slots__ = ("a", "accel", "climb_max", "lock_active", "locked", "position_estimate", "sink_max", "traj", "v",
                 "vel_sp_feedback", "x")

    def __init__(self) -> None:
        self.traj = VelocitySmoothing()
        self.a = self.v = self.x = 0.0
        self.accel = self.sink_max = self.climb_max = 0.0
        self.vel_sp_feedback = self.position_estimate = 0.0
        self.lock_active = False
        self.locked = math.nan

    def reset(self, accel: float, vel: float, pos: float) -> None:
        self.traj.reset(accel, vel, pos)
        self.lock_active, self.locked = False, math.nan

    def update(self, dt: float, rate_sp: float) -> None:
        traj = self.traj
        traj.update_traj(dt)
        self.a, self.v, self.x = traj.a, traj.v, traj.x
        traj.max_accel = self.accel  # the same acceleration limit up and down in TECS
        traj.max_vel = self.sink_max if rate_sp < 0.0 else self.climb_max
        if abs(self.v) < 0.1 and abs(self.a) < 0.2 and abs(rate_sp) <= FLT_EPSILON:
            self.lock_active, self.locked = True, self.x
        else:
            if self.lock_active:  # leave the lock at the rate last commanded, continuously
                traj.v = traj.v0 = self.v = self.vel_sp_feedback
                self.lock_active, self.locked = False, math.nan
            traj.x = traj.x0 = self.position_estimate
        traj.update_durations(rate_sp)


class AltitudeReference:
    """TECSAltitudeReferenceModel: for an altitude set-point the reference moves towards it no faster than the
    target climb / sink rate (each within FW_T_CLMB_MAX / FW_T_SINK_MAX) and brakes in time at FW_T_VERT_ACC; for a
    height-rate set-point the smoothed rate is flown directly (`rate_direct`), until a zero rate locks the height."""

    __slots__ = ("rate_direct", "rate_traj", "traj")

    def __init__(self) -> None:
        self.traj = VelocitySmoothing()
        self.rate_traj = HeightRateSmoothing()
        self.rate_direct = math.nan
        """The height rate to fly (m/s), NaN while an altitude is controlled."""

    @property
    def alt(self) -> float:
        return self.traj.x

    @property
    def alt_rate(self) -> float:
        return self.traj.v

    def initialize(self, alt: float, alt_rate: float) -> None:
        alt = alt if math.isfinite(alt) else 0.0
        alt_rate = alt_rate if math.isfinite(alt_rate) else 0.0
        self.traj.reset(0.0, alt_rate, alt)
        self.rate_traj.reset(0.0, alt_rate, alt)

    def update(self, dt: float, alt_sp: float, rate_sp: float, alt: float, alt_rate: float, target_climb: float,
               target_sink: float, vert_acc: float, climb_max: float, sink_max: float) -> None:
        """One step towards alt_sp, or at the height rate rate_sp where that is not NaN."""
        if not dt > FLT_EPSILON:
            return
        alt = alt if math.isfinite(alt) else 0.0
        rt = self.rate_traj
        rt.traj.max_jerk, rt.accel, rt.sink_max, rt.climb_max = JERK_MAX, vert_acc, sink_max, climb_max
        rt.vel_sp_feedback = rate_sp
        control_altitude = True
        if math.isfinite(rate_sp):
            rt.position_estimate = alt
            rt.update(dt, rate_sp)
            alt_sp = rt.locked
            control_altitude = math.isfinite(alt_sp)
        else:
            rt.reset(0.0, alt_rate, alt_sp)
        traj = self.traj
        if control_altitude:
            traj.max_jerk, traj.max_accel = JERK_MAX, vert_acc
            traj.max_vel = climb_max if climb_max > sink_max else sink_max
            delta = alt_sp - traj.x
            rate = (1.0 if delta >= 0.0 else -1.0) * max_speed_from_distance(JERK_MAX, vert_acc, abs(delta), 0.0)
            climb = target_climb if target_climb < climb_max else climb_max
            sink = target_sink if target_sink < sink_max else sink_max
            traj.update_durations(clamp(rate, -sink, climb))
            traj.update_traj(dt)
            self.rate_direct = math.nan
        else:
            traj.v = traj.v0 = rt.v
            traj.x = traj.x0 = alt
            self.rate_direct = rt.v


class TecsControl:
    """TECSControl: throttle from the specific total energy (STE) rate, pitch from the specific energy balance (SEB)
    rate, both with feed-forward, damping and an integrator; parameters are attributes, set by `Tecs`."""

    def __init__(self) -> None:
        self.pitch_integ = 0.0
        self.throttle_integ = 0.0
        self.ste_rate_filtered = 0.0
        self.pitch_setpoint = 0.0
        self.throttle_setpoint = 0.0
        self.ratio_undersped = 0.0
        """How undersped the true airspeed is, 0 (not) to 1 (fully): ramps the throttle to its maximum and the
        pitch weight to speed only."""
        self.alt_rate_sp = 0.0
        self.tas_rate_sp = 0.0
        # parameters (TECSControl::Param), set by Tecs.configure and Tecs.update
        self.sink_max = self.sink_min = self.climb_max = self.vert_acc = 0.0
        self.eas_trim = self.tas_min = self.pitch_max = self.pitch_min = 0.0
        self.thr_trim = self.thr_trim_adjusted = self.thr_max = self.thr_min = 0.0
        self.alt_gain = self.alt_rate_ff = self.tas_gain = 0.0
        self.ste_rate_tc = self.seb_rate_ff = self.speed_weight = self.i_gain_pitch = self.pitch_damping = 0.0
        self.i_gain_thr = self.thr_damping = self.thr_slewrate = self.load_factor_correction = 0.0
        self.load_factor = 1.0
        self.ste_max = self.ste_min = 0.0

    def set_ste_limits(self) -> None:
        """_calculateTotalEnergyRateLimit: the STE rates of full throttle (FW_T_CLMB_MAX) and idle (FW_T_SINK_MIN)."""
        self.ste_max = (self.climb_max if self.climb_max > FLT_EPSILON else FLT_EPSILON) * G
        self.ste_min = -(self.sink_min if self.sink_min > FLT_EPSILON else FLT_EPSILON) * G

    def reset_integrals(self) -> None:
        self.pitch_integ = self.throttle_integ = 0.0

    def _set_points(self, alt_ref: float, alt_ref_rate: float, tas_sp: float, alt: float, tas: float,
                    airspeed: bool, underspeed: bool, rate_direct: float = math.nan) -> tuple[float, float]:
        """The airspeed and altitude loops' rate set-points, then underspeed detection; (SPE, SKE) rate set-points."""
        tas_pos = tas if tas > FLT_EPSILON else FLT_EPSILON
        if airspeed:  # first-order airspeed response, within half the climb / sink energy rates
            self.tas_rate_sp = clamp((tas_sp - tas) * self.tas_gain, 0.5 * self.ste_min / tas_pos,
                                     0.5 * self.ste_max / tas_pos)
        else:
            self.tas_rate_sp = 0.0
        if math.isfinite(rate_direct):  # a height rate is flown directly
            self.alt_rate_sp = rate_direct
        else:
            self.alt_rate_sp = clamp((alt_ref - alt) * self.alt_gain + self.alt_rate_ff * alt_ref_rate,
                                     -self.sink_max, self.climb_max)
        if underspeed:  # ramped in over 15 % of trim below the minimum airspeed less 15 % of trim (both bounds)
            bound = TAS_ERROR_PERCENTAGE * self.eas_trim
            fully = self.tas_min - 2.0 * bound
            fully = fully if fully > 0.0 else 0.0
            starting = self.tas_min - bound
            starting = starting if starting > fully else fully
            span = starting - fully
            self.ratio_undersped = 1.0 - clamp((tas - fully) / (span if span > FLT_EPSILON else FLT_EPSILON),
                                               0.0, 1.0)
        else:
            self.ratio_undersped = 0.0
        return self.alt_rate_sp * G, tas * self.tas_rate_sp

    def _weights(self, airspeed: bool) -> tuple[float, float]:
        """(potential, kinetic) energy weights of the SEB, each at most 1."""
        w = self.speed_weight
        r = self.ratio_undersped
        if r > FLT_EPSILON and airspeed:
            w = 2.0 * r + (1.0 - r) * w
        elif not airspeed:
            w = 0.0
        return clamp(2.0 - w, 0.0, 1.0), clamp(w, 0.0, 1.0)

    def _pitch_output(self, tas_pos: float, seb_sp: float, seb_est: float) -> float:
        correction = (seb_sp - seb_est) * self.pitch_damping + self.seb_rate_ff * seb_sp
        return clamp(correction / (tas_pos * G) + self.pitch_integ, self.pitch_min, self.pitch_max)

    def _ste_rate_sp(self, spe_sp: float, ske_sp: float) -> float:
        sp = spe_sp + ske_sp + self.load_factor_correction * (self.load_factor - 1.0)  # induced drag in turns
        return clamp(sp, self.ste_min, self.ste_max)

    def _throttle_output(self, ste_sp: float, airspeed: bool) -> float:
        if ste_sp >= FLT_EPSILON:
            predicted = self.thr_trim_adjusted + ste_sp * (self.thr_max - self.thr_trim) / self.ste_max
        else:
            predicted = self.thr_trim_adjusted - ste_sp * (self.thr_trim - self.thr_min) / self.ste_min
        thr = (ste_sp - self.ste_rate_filtered) * self.thr_damping / (self.ste_max - self.ste_min) + predicted
        integ = self.throttle_integ
        thr += integ if airspeed or integ > 0.0 else 0.0  # airspeed-less, only a positive integrator is kept
        r = self.ratio_undersped
        thr = r * self.thr_max + (1.0 - r) * thr
        return clamp(thr, self.thr_min, self.thr_max)

    def initialize(self, alt_ref: float, alt_ref_rate: float, tas_sp: float, alt: float, alt_rate: float,
                   tas: float, airspeed: bool, underspeed: bool) -> None:
        """TECSControl::initialize: integrators zeroed, outputs from the set-points without rate limits."""
        self.reset_integrals()
        spe_sp, ske_sp = self._set_points(alt_ref, alt_ref_rate, tas_sp, alt, tas, airspeed, underspeed)
        spe_est = alt_rate * G  # the airspeed rate is zero at initialisation
        w_spe, w_ske = self._weights(airspeed)
        tas_pos = tas if tas > FLT_EPSILON else FLT_EPSILON
        self.pitch_setpoint = self._pitch_output(tas_pos, spe_sp * w_spe - ske_sp * w_ske, spe_est * w_spe)
        self.ste_rate_filtered = spe_est
        self.throttle_setpoint = self._throttle_output(self._ste_rate_sp(spe_sp, ske_sp), airspeed)

    def update(self, dt: float, alt_ref: float, alt_ref_rate: float, rate_direct: float, tas_sp: float, alt: float,
               alt_rate: float, tas: float, tas_rate: float, airspeed: bool, underspeed: bool) -> None:
        """TECSControl::update: the altitude loop on the reference, or the direct height rate where not NaN."""
        if not dt > FLT_EPSILON:
            return
        spe_sp, ske_sp = self._set_points(alt_ref, alt_ref_rate, tas_sp, alt, tas, airspeed, underspeed,
                                          rate_direct)
        spe_est, ske_est = alt_rate * G, tas * tas_rate
        tas_pos = tas if tas > FLT_EPSILON else FLT_EPSILON

        # pitch: the SEB rate
        w_spe, w_ske = self._weights(airspeed)
        seb_sp = spe_sp * w_spe - ske_sp * w_ske
        seb_est = spe_est * w_spe - ske_est * w_ske
        if self.i_gain_pitch > FLT_EPSILON:
            integ_in = (seb_sp - seb_est) * self.i_gain_pitch / (tas_pos * G)
            if self.pitch_setpoint >= self.pitch_max:  # no wind-up into the saturated side
                integ_in = min(integ_in, 0.0)
            elif self.pitch_setpoint <= self.pitch_min:
                integ_in = max(integ_in, 0.0)
            self.pitch_integ += integ_in * dt
        else:
            self.pitch_integ = 0.0
        pitch = self._pitch_output(tas_pos, seb_sp, seb_est)
        step = dt * self.vert_acc / tas_pos  # the vertical acceleration limit as a pitch rate limit
        self.pitch_setpoint = clamp(pitch, self.pitch_setpoint - step, self.pitch_setpoint + step)

        # throttle: the STE rate
        denom = self.ste_rate_tc + dt
        if denom > FLT_EPSILON:
            self.ste_rate_filtered += dt / denom * (spe_est + ske_est - self.ste_rate_filtered)
        ste_sp = self._ste_rate_sp(spe_sp, ske_sp)
        if airspeed:
            if self.i_gain_thr > FLT_EPSILON:
                integ_in = ((ste_sp - self.ste_rate_filtered) * self.i_gain_thr * dt / (self.ste_max - self.ste_min)
                            * (1.0 - self.ratio_undersped))
                if self.throttle_setpoint >= self.thr_max:  # only towards unsaturating
                    integ_in = min(0.0, integ_in)
                elif self.throttle_setpoint <= self.thr_min:
                    integ_in = max(0.0, integ_in)
                self.throttle_integ += integ_in
            else:
                self.throttle_integ = 0.0
        thr = self._throttle_output(ste_sp, airspeed)
        if abs(self.thr_slewrate) > FLT_EPSILON:
            step = dt * (self.thr_max - self.thr_min) * self.thr_slewrate
            thr = clamp(thr, self.throttle_setpoint - step, self.throttle_setpoint + step)
        self.throttle_setpoint = clamp(thr, self.thr_min, self.thr_max)


class Tecs:
    """PX4's class TECS: one `update` per position-control step on the sim clock; `pitch_setpoint` and
    `throttle_setpoint` are its outputs (pitch without FW_PSP_OFF, as in PX4)."""

    def __init__(self, p: ParamStore) -> None:
        self.control = TecsControl()
        self.airspeed_filter = AirspeedFilter()
        self.reference = AltitudeReference()
        self.airspeed_enabled = True
        """False once the airspeed is declared invalid: PX4's airspeed-less TECS (enable_airspeed(false)): the
        filter is fed the trim airspeed, no speed weight on pitch, no throttle integration, only a positive
        throttle integrator kept."""
        self.detect_underspeed_enabled = True
        self.timestamp: float | None = None
        """Sim time of the last update or initialisation (TECS's _update_timestamp); None: never run."""
        self.configure(p)

    def configure(self, p: ParamStore) -> None:
        """fw_pos_control's parameters_update: the FW_T_* (and airspeed, slew) parameters as TECS's setters take
        them; called again whenever a parameter changes."""
        c = self.control
        c.climb_max = self.climb_max = p["FW_T_CLMB_MAX"]
        c.sink_max = self.sink_max = p["FW_T_SINK_MAX"]
        c.sink_min = p["FW_T_SINK_MIN"]
        c.speed_weight = clamp(p["FW_T_SPDWEIGHT"], 0.0, 2.0)  # clamped where PX4 weighs, once here
        c.eas_trim = self.eas_trim = p["FW_AIRSPD_TRIM"]
        self.eas_min = p["FW_AIRSPD_MIN"]
        self.eas_max = p["FW_AIRSPD_MAX"]
        c.thr_damping = p["FW_T_THR_DAMP"]
        c.i_gain_thr = p["FW_T_I_GAIN_THR"]
        c.i_gain_pitch = p["FW_T_I_GAIN_PIT"]
        c.thr_slewrate = p["FW_THR_SLEW_MAX"]
        c.vert_acc = self.vert_acc = p["FW_T_VERT_ACC"]
        c.load_factor_correction = p["FW_T_RLL2THR"]
        c.pitch_damping = p["FW_T_PTCH_DAMP"]
        self.set_altitude_error_time_constant(p["FW_T_ALT_TC"])
        c.alt_rate_ff = p["FW_T_HRATE_FF"]
        c.tas_gain = 1.0 / max(p["FW_T_TAS_TC"], 0.1)
        c.ste_rate_tc = p["FW_T_STE_R_TC"]
        c.seb_rate_ff = p["FW_T_SEB_R_FF"]
        self.airspeed_filter.set_noise(p["FW_T_SPD_STD"], p["FW_T_SPD_DEV_STD"], p["FW_T_SPD_PRC_STD"])
        c.set_ste_limits()

    def set_altitude_error_time_constant(self, tc: float) -> None:
        self.control.alt_gain = 1.0 / max(tc, 0.1)

    @property
    def pitch_setpoint(self) -> float:
        return self.control.pitch_setpoint

    @property
    def throttle_setpoint(self) -> float:
        return self.control.throttle_setpoint

    def initialize(self, t: float, alt: float, alt_rate: float, eas: float, eas2tas: float) -> None:
        """TECS::initialize: reference at the present altitude and rate, filter at the present airspeed."""
        self.reference.initialize(alt, alt_rate)
        self.airspeed_filter.initialize(eas)
        tas = eas * eas2tas
        ref = self.reference
        self.control.initialize(ref.alt, ref.alt_rate, tas, alt, alt_rate, tas, self.airspeed_enabled,
                                self.detect_underspeed_enabled)
        self.timestamp = t

    def update(self, t: float, alt: float, alt_sp: float, eas_sp: float, eas: float, eas2tas: float,
               thr_min: float, thr_max: float, thr_trim: float, thr_trim_adjusted: float, pitch_min: float,
               pitch_max: float, target_climb: float, target_sink: float, alt_rate: float,
               hgt_rate_sp: float = math.nan, landed: bool = False) -> None:
        """TECS::update at sim time t (s): height alt (m) to alt_sp at calibrated airspeed eas_sp (m/s), within
        the throttle and pitch (rad) limits given, climbing / sinking towards alt_sp at the target rates, or at the
        height rate hgt_rate_sp (m/s, up positive) where it is not NaN. Landed, it initialises instead, as
        fw_pos_control does on the ground (with this step's limits, which PX4 has from the ground roll's calls)."""
        c = self.control
        c.tas_min = eas2tas * self.eas_min
        c.pitch_max, c.pitch_min = pitch_max, pitch_min
        c.thr_trim, c.thr_trim_adjusted = thr_trim, thr_trim_adjusted
        c.thr_max, c.thr_min = thr_max, thr_min
        if landed:
            self.initialize(t, alt, alt_rate, eas, eas2tas)
            return
        dt = t - self.timestamp if self.timestamp is not None else 0.0
        if self.timestamp is not None and dt < DT_MIN_S:
            return
        if self.timestamp is None or dt > DT_MAX_S:
            self.initialize(t, alt, alt_rate, eas, eas2tas)
            return
        f = self.airspeed_filter
        f.update(dt, eas, self.eas_trim, self.airspeed_enabled)
        ref = self.reference
        ref.update(dt, alt_sp, hgt_rate_sp, alt, alt_rate, target_climb, target_sink, self.vert_acc, self.climb_max,
                   self.sink_max)
        tas = eas2tas * f.speed
        tas_min, tas_max = eas2tas * self.eas_min, eas2tas * self.eas_max
        tas_sp = eas_sp * eas2tas
        r = c.ratio_undersped  # the last step's: the set-point slides to the minimum airspeed while undersped
        if r > FLT_EPSILON:
            tas_sp = tas_min * r + (1.0 - r) * tas_sp
        tas_sp = clamp(tas_sp, tas_min, tas_max)
        c.update(dt, ref.alt, ref.alt_rate, ref.rate_direct, tas_sp, alt, alt_rate, tas, eas2tas * f.speed_rate,
                 self.airspeed_enabled, self.detect_underspeed_enabled)
        self.timestamp = t
