"""PX4's NPFG (nonlinear path following guidance, lib/npfg) and fw_pos_control's ways of feeding it.

The law, as PX4 flies it: a look-ahead bearing that turns from the track-error direction to the path tangent
as the vehicle nears the path (within a track-error bound of ground speed × period × damping), an air-velocity
reference from the wind triangle (raised towards FW_AIRSPD_MAX only when the wind is too strong for the
bearing), a lateral acceleration from the angle between the air velocity and that reference, a curvature
feed-forward ramped in near the track, the period adapted to the roll time constant (NPFG_ROLL_TC), and the
roll set-point atan(a / g) limited by FW_R_LIM and slewed at FW_PN_R_SLEW_MAX.

Vectors are (north, east) pairs here, as in PX4's local frame, so that every cross product and sign is
PX4's; `Navigator` converts from the autopilot's ENU. A positive track error is right of the path, a positive
lateral acceleration and roll turn right.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

G = 9.80665
EPSILON = 1.0e-6
FLT_EPSILON = 1.1920929e-07
"""C's FLT_EPSILON, fw_pos_control's threshold for degenerate geometry."""
MIN_RADIUS_M = 0.5
NTE_FRACTION = 0.5
AIRSPEED_BUFFER_M_S = 1.5


def _cross(ax: float, ay: float, bx: float, by: float) -> float:
    return ax * by - ay * bx


def _clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


@dataclass(slots=True)
class NpfgSettings:
    """NPFG's parameters, with PX4's names (fw_path_navigation_params.c)."""

    period_s: float
    damping: float
    period_lb: bool
    period_ub: bool
    track_keeping: bool
    min_ground_speed: bool
    wind_regulation: bool
    ground_speed_min_m_s: float
    track_keeping_ground_speed_max_m_s: float
    roll_time_const_s: float
    switch_distance_multiplier: float
    period_safety_factor: float
    roll_limit_rad: float
    roll_slew_rate_rad_s: float

    @classmethod
    def from_params(cls, p) -> NpfgSettings:
        return cls(
            period_s=max(p["NPFG_PERIOD"], EPSILON), damping=_clamp(p["NPFG_DAMPING"], EPSILON, 1.0),
            period_lb=bool(p["NPFG_LB_PERIOD"]), period_ub=bool(p["NPFG_UB_PERIOD"]),
            track_keeping=bool(p["NPFG_TRACK_KEEP"]), min_ground_speed=bool(p["NPFG_EN_MIN_GSP"]),
            wind_regulation=bool(p["NPFG_WIND_REG"]), ground_speed_min_m_s=p["FW_GND_SPD_MIN"],
            track_keeping_ground_speed_max_m_s=p["NPFG_GSP_MAX_TK"], roll_time_const_s=p["NPFG_ROLL_TC"],
            switch_distance_multiplier=p["NPFG_SW_DST_MLT"], period_safety_factor=p["NPFG_PERIOD_SF"],
            roll_limit_rad=math.radians(p["FW_R_LIM"]), roll_slew_rate_rad_s=math.radians(p["FW_PN_R_SLEW_MAX"]),
        )


class Npfg:
    """One NPFG instance: `guide_to_path` once per control step, then `roll_setpoint` and `airspeed_ref`."""

    def __init__(self, settings: NpfgSettings) -> None:
        self.settings = settings
        self.period_s = settings.period_s
        """The nominal period in force (fw_pos_control sets RWTO_NPFG_PERIOD on the runway, NPFG_PERIOD else)."""
        self.airspeed_nom = 15.0
        self.airspeed_max = 20.0
        self.dt = 0.0
        self.roll_setpoint = 0.0
        self.airspeed_ref = 15.0
        self.track_error_bound = 212.13
        self.signed_track_error = 0.0
        self.lateral_accel = 0.0
        self.bearing = (1.0, 0.0)

    def switch_distance(self, wp_radius: float) -> float:
        """NPFG's waypoint switch distance: the track-error bound times NPFG_SW_DST_MLT, at most wp_radius."""
        return min(wp_radius, self.track_error_bound * self.settings.switch_distance_multiplier)

    # ------------------------------------------------------------------ the law
    def guide_to_path(self, pos: tuple[float, float], ground_vel: tuple[float, float], wind: tuple[float, float],
                      tangent: tuple[float, float], on_path: tuple[float, float], curvature: float) -> None:
        """One evaluation (NPFG::guideToPath): `tangent` is the unit path tangent at `on_path`, the path point
        closest to `pos`; `curvature` is signed (+ turns right)."""
        st = self.settings
        gvn, gve = ground_vel
        wn, we = wind
        tn, te = tangent
        ground_speed = math.hypot(gvn, gve)
        avn, ave = gvn - wn, gve - we
        airspeed = math.hypot(avn, ave)
        wind_speed = math.hypot(wn, we)
        self.signed_track_error = err = _cross(tn, te, pos[0] - on_path[0], pos[1] - on_path[1])
        wind_cross_upt = _cross(wn, we, tn, te)
        wind_dot_upt = wn * tn + we * te
        feas_on_track = self._feasibility(wind_cross_upt, wind_dot_upt, airspeed, wind_speed)
        track_error = abs(err)
        period = self._adapt_period(ground_speed, airspeed, wind_speed, track_error, curvature, feas_on_track)
        p_gain = 4.0 * math.pi * st.damping / period
        self.track_error_bound = _track_error_bound(ground_speed, period * st.damping)
        nte = _clamp(track_error / self.track_error_bound, 0.0, 1.0)
        look_ahead = 0.5 * math.pi * (nte - 1.0) ** 2
        proximity = math.sin(look_ahead) ** 2
        side = -1.0 if err < 0.0 else 1.0
        ca, sa = math.cos(look_ahead), math.sin(look_ahead)
        bn, be = ca * side * te + sa * tn, -ca * side * tn + sa * te  # cos·(toward the path) + sin·tangent
        self.bearing = (bn, be)
        wind_cross_bearing = _cross(wn, we, bn, be)
        wind_dot_bearing = wn * bn + we * be
        feas = self._feasibility(wind_cross_bearing, wind_dot_bearing, airspeed, wind_speed)
        feas_combined = feas * feas_on_track
        min_gsp = self._min_ground_speed(nte, feas_combined)
        rn, re = self._ref_air_velocity(wind, (bn, be), wind_cross_bearing, wind_dot_bearing, wind_speed, min_gsp)
        self.airspeed_ref = math.hypot(rn, re)
        dot_err = avn * rn + ave * re
        cross_err = _cross(avn, ave, rn, re)
        if dot_err < 0.0:
            accel = p_gain * (-airspeed if cross_err < 0.0 else airspeed)
        else:
            accel = p_gain * cross_err / max(self.airspeed_ref, EPSILON)
        accel_ff = self._accel_ff(tangent, ground_vel, wind_dot_upt, wind_cross_upt, airspeed, err, curvature)
        self.lateral_accel = accel + feas_combined * proximity * accel_ff
        self._update_roll()

    def _adapt_period(self, ground_speed: float, airspeed: float, wind_speed: float, track_error: float,
                      curvature: float, feas_on_track: float) -> float:
        st = self.settings
        period = self.period_s
        if not st.period_lb or st.roll_time_const_s <= EPSILON:
            return period
        air_turn_rate = abs(curvature * airspeed)
        wind_factor = (2.0 if wind_speed > airspeed or airspeed < EPSILON
                       else 2.0 * (1.0 - math.sqrt(1.0 - min(1.0, wind_speed / airspeed))))
        lb_zero = self._period_lower_bound(0.0, wind_factor, feas_on_track) * st.period_safety_factor
        lb = self._period_lower_bound(air_turn_rate, wind_factor, feas_on_track) * st.period_safety_factor
        bound = _track_error_bound(ground_speed, lb_zero * st.damping)
        nte = _clamp(track_error / bound, 0.0, 1.0)
        proximity = math.sin(0.5 * math.pi * (nte - 1.0) ** 2) ** 2
        lb = lb * proximity + (1.0 - proximity) * lb_zero
        period = max(lb, period)
        if st.period_ub and air_turn_rate * wind_factor > EPSILON:
            ub = 4.0 * math.pi * st.damping / (air_turn_rate * wind_factor * feas_on_track) \
                if feas_on_track > 0.0 else math.inf
            if math.isfinite(ub) and period > ub:
                period = max(lb, ub) * proximity + (1.0 - proximity) * period
        return period

    def _period_lower_bound(self, air_turn_rate: float, wind_factor: float, feas_on_track: float) -> float:
        st = self.settings
        lb = math.pi * st.roll_time_const_s / st.damping
        if air_turn_rate * wind_factor < EPSILON or st.damping < 0.5:
            return lb
        return 4.0 * math.pi * st.roll_time_const_s * st.damping * feas_on_track + (1.0 - feas_on_track) * lb

    @staticmethod
    def _feasibility(wind_cross_bearing: float, wind_dot_bearing: float, airspeed: float,
                     wind_speed: float) -> float:
        """Continuous bearing feasibility in [0, 1] (NPFG::bearingFeasibility)."""
        w = wind_speed if wind_dot_bearing < 0.0 else abs(wind_cross_bearing)
        return math.sin(0.5 * math.pi * _clamp((airspeed - w) / AIRSPEED_BUFFER_M_S, 0.0, 1.0)) ** 2

    def _min_ground_speed(self, nte: float, feas: float) -> float:
        st = self.settings
        keeping = 0.0
        if st.track_keeping and st.wind_regulation:
            keeping = (1.0 - feas) * st.track_keeping_ground_speed_max_m_s * _clamp(nte / NTE_FRACTION, 0.0, 1.0)
        desired = st.ground_speed_min_m_s if st.min_ground_speed and st.wind_regulation else 0.0
        return max(keeping, desired)

    def _ref_air_velocity(self, wind: tuple[float, float], bearing: tuple[float, float], wind_cross_bearing: float,
                          wind_dot_bearing: float, wind_speed: float, min_gsp: float) -> tuple[float, float]:
        st = self.settings
        nom, vmax = self.airspeed_nom, self.airspeed_max
        if min_gsp > wind_dot_bearing and (st.min_ground_speed or st.track_keeping) and st.wind_regulation:
            airspeed_min = math.hypot(min_gsp - wind_dot_bearing, wind_cross_bearing)
            if airspeed_min > vmax:
                if _is_feasible(wind_cross_bearing, wind_dot_bearing, vmax, wind_speed):
                    return _wind_triangle(wind_cross_bearing, _project(vmax, wind_cross_bearing), bearing)
                return _infeasible_ref(wind, bearing, wind_speed, vmax)
            speed = airspeed_min if airspeed_min > nom else nom
            return _wind_triangle(wind_cross_bearing, _project(speed, wind_cross_bearing), bearing)
        if _is_feasible(wind_cross_bearing, wind_dot_bearing, nom, wind_speed):
            return _wind_triangle(wind_cross_bearing, _project(nom, wind_cross_bearing), bearing)
        if _is_feasible(wind_cross_bearing, wind_dot_bearing, vmax, wind_speed) and st.wind_regulation:
            if wind_dot_bearing <= 0.0:
                return wind
            return _wind_triangle(wind_cross_bearing, 0.0, bearing)
        return _infeasible_ref(wind, bearing, wind_speed, vmax if st.wind_regulation else nom)

    @staticmethod
    def _accel_ff(tangent: tuple[float, float], ground_vel: tuple[float, float], wind_dot_upt: float,
                  wind_cross_upt: float, airspeed: float, track_error: float, curvature: float) -> float:
        """The lateral acceleration that holds a curved path at the closest point (NPFG::lateralAccelFF)."""
        frame_curvature = curvature / max(1.0 - curvature * track_error, abs(curvature) * MIN_RADIUS_M)
        tangent_ground_speed = max(ground_vel[0] * tangent[0] + ground_vel[1] * tangent[1], 0.0)
        speed_ratio = 1.0 + wind_dot_upt / max(_project(airspeed, wind_cross_upt), EPSILON)
        return airspeed * speed_ratio * frame_curvature * tangent_ground_speed

    def _update_roll(self) -> None:
        st = self.settings
        roll = _clamp(math.atan(self.lateral_accel / G), -st.roll_limit_rad, st.roll_limit_rad)
        if self.dt > 0.0 and st.roll_slew_rate_rad_s > 0.0:
            step = st.roll_slew_rate_rad_s * self.dt
            roll = _clamp(roll, self.roll_setpoint - step, self.roll_setpoint + step)
        if math.isfinite(roll):
            self.roll_setpoint = roll

    # ------------------------------------------------------------------ fw_pos_control's navigate* calls
    def navigate_waypoints(self, start: tuple[float, float], end: tuple[float, float], pos: tuple[float, float],
                           ground_vel: tuple[float, float], wind: tuple[float, float]) -> None:
        """Along the segment start → end; to the start first while in front of it beyond the switch distance,
        back to the end once beyond it (FixedwingPositionControl::navigateWaypoints)."""
        sen, see = end[0] - start[0], end[1] - start[1]
        svn, sve = pos[0] - start[0], pos[1] - start[1]
        if math.hypot(sen, see) < FLT_EPSILON:
            self.navigate_waypoint(end, pos, ground_vel, wind)
        elif sen * svn + see * sve < -FLT_EPSILON and math.hypot(svn, sve) > self.switch_distance(500.0):
            self.navigate_waypoint(start, pos, ground_vel, wind)
        elif sen * (pos[0] - end[0]) + see * (pos[1] - end[1]) > FLT_EPSILON:
            self.navigate_waypoint(end, pos, ground_vel, wind)
        else:
            self.navigate_line(start, end, pos, ground_vel, wind)

    def navigate_waypoint(self, waypoint: tuple[float, float], pos: tuple[float, float],
                          ground_vel: tuple[float, float], wind: tuple[float, float]) -> None:
        """Straight to one point (a path through it along the bearing from the vehicle)."""
        dn, de = waypoint[0] - pos[0], waypoint[1] - pos[1]
        d = math.hypot(dn, de)
        if d < FLT_EPSILON:
            return
        self.guide_to_path(pos, ground_vel, wind, (dn / d, de / d), waypoint, 0.0)

    def navigate_line(self, a: tuple[float, float], b: tuple[float, float], pos: tuple[float, float],
                      ground_vel: tuple[float, float], wind: tuple[float, float]) -> None:
        """Along the infinite line through a and b, in the direction a → b."""
        ln, le = b[0] - a[0], b[1] - a[1]
        d = math.hypot(ln, le)
        if d <= FLT_EPSILON:
            return
        tn, te = ln / d, le / d
        along = (pos[0] - a[0]) * tn + (pos[1] - a[1]) * te
        self.guide_to_path(pos, ground_vel, wind, (tn, te), (a[0] + along * tn, a[1] + along * te), 0.0)

    def navigate_loiter(self, center: tuple[float, float], pos: tuple[float, float], radius: float,
                        counter_clockwise: bool, ground_vel: tuple[float, float], wind: tuple[float, float]) -> None:
        """Round the circle (FixedwingPositionControl::navigateLoiter)."""
        direction = -1.0 if counter_clockwise else 1.0
        rn, re = pos[0] - center[0], pos[1] - center[1]
        d = math.hypot(rn, re)
        if d < 0.1:
            gs = math.hypot(*ground_vel)
            un, ue = (1.0, 0.0) if gs < 0.1 else (ground_vel[0] / gs, ground_vel[1] / gs)
        else:
            un, ue = rn / d, re / d
        tangent = (direction * -ue, direction * un)
        on_path = (center[0] + un * radius, center[1] + ue * radius)
        self.guide_to_path(pos, ground_vel, wind, tangent, on_path, direction / radius)


def _track_error_bound(ground_speed: float, time_const: float) -> float:
    if ground_speed > 1.0:
        return ground_speed * time_const
    return 0.5 * time_const * (ground_speed * ground_speed + 1.0)


def _project(airspeed: float, wind_cross_bearing: float) -> float:
    return math.sqrt(max(airspeed * airspeed - wind_cross_bearing * wind_cross_bearing, 0.0))


def _is_feasible(wind_cross_bearing: float, wind_dot_bearing: float, airspeed: float, wind_speed: float) -> bool:
    return abs(wind_cross_bearing) < airspeed and (wind_dot_bearing > 0.0 or wind_speed < airspeed)


def _wind_triangle(wind_cross_bearing: float, airsp_dot_bearing: float,
                   bearing: tuple[float, float]) -> tuple[float, float]:
    bn, be = bearing
    return (airsp_dot_bearing * bn - wind_cross_bearing * be, wind_cross_bearing * bn + airsp_dot_bearing * be)


def _infeasible_ref(wind: tuple[float, float], bearing: tuple[float, float], wind_speed: float,
                    airspeed: float) -> tuple[float, float]:
    k = math.sqrt(max(wind_speed * wind_speed - airspeed * airspeed, 0.0))
    vn, ve = k * bearing[0] - wind[0], k * bearing[1] - wind[1]
    n = math.hypot(vn, ve)
    return (vn / n * airspeed, ve / n * airspeed) if n > 0.0 else (0.0, 0.0)
