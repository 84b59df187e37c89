"""The static checks: aircraft, PX4 parameters, mission, energy and time. Each gives one `Check` line with
its value, threshold, verdict and where the threshold comes from (docs/PREFLIGHT.md has the reasoning)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from pymavlink.dialects.v20 import common as mavlink
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from harness.autopilot.mission import FENCE, FLIGHT_CONTROLLER_MISSION_ITEMS, MISSION, RALLY, Item, check_upload
from harness.mission.fence import zone_crossed
from harness.mission.items import FRAME_MISSION, NAV_LOITER_UNLIM, NAV_TAKEOFF, MissionItem
from harness.mission.source import FlyableMission
from harness.preflight.limits import Limits

GRAVITY_M_S2 = 9.80665
GO, CAUTION, NO_GO, NA = "go", "caution", "no-go", "n/a"
LOITERS = (NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS, mavlink.MAV_CMD_NAV_LOITER_TIME,
           mavlink.MAV_CMD_NAV_LOITER_TO_ALT)
TAKEOFFS = (NAV_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF)
LANDINGS = (mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_VTOL_LAND, mavlink.MAV_CMD_DO_LAND_START)
MIS_TKO_LAND_REQ = {
    0: "no requirement", 1: "a takeoff", 2: "a landing", 3: "a takeoff and a landing",
    4: "both a takeoff and a landing, or neither", 5: "both a takeoff and a landing, or neither (when landed)",
}
"""PX4's MIS_TKO_LAND_REQ values (mission_params.c); 5 behaves as 4 on the ground, where preflight is."""


@dataclass(frozen=True)
class Check:
    group: str
    name: str
    value: str
    threshold: str
    verdict: str
    source: str
    note: str = ""


@dataclass(frozen=True)
class Conditions:
    """The forecast the mission is checked against."""

    wind_m_s: float
    wind_from_deg: float
    gust_m_s: float
    battery_wh: float
    reserve: float
    legal_ceiling_agl_m: float


def home_enu(m: FlyableMission) -> np.ndarray:
    """Home (x, y) about the plan's origin: where the aircraft takes off and returns."""
    lat, lon, _ = m.mission.home_deg
    return m.plan.origin.to_enu(lat, lon)[:2]


def _verdict(ok: bool, fail: str = NO_GO) -> str:
    return GO if ok else fail


def aircraft_checks(m: FlyableMission, params: dict[str, float], c: Conditions, lim: Limits) -> list[Check]:
    v = lim.vehicle
    r = m.plan.turn_radius_m
    trim = params.get("FW_AIRSPD_TRIM", m.plan.cruise_speed_m_s)
    out = []
    margin_r = v.min_turn_radius_m * v.turn_radius_factor
    verdict = NO_GO if r < v.min_turn_radius_m else CAUTION if r < margin_r else GO
    out.append(Check("aircraft", "turn radius", f"{r:.0f} m",
                     f"≥ {v.min_turn_radius_m:g} m (minimum), ≥ {margin_r:g} m (×{v.turn_radius_factor:g}); "
                     f"{v.recommended_turn_radius_m:g} m recommended", verdict, "thesis Table 6.1 and §6.1"))
    roll_lim = min(v.roll_limit_deg, params.get("FW_R_LIM", v.roll_limit_deg))
    ground = trim + c.wind_m_s + c.gust_m_s
    bank = needed_bank_deg(ground, r)
    out.append(Check("aircraft", "bank in the downwind turns", f"{bank:.1f}° at {ground:.1f} m/s ground speed",
                     f"≤ {roll_lim:g}° (Maja {v.roll_limit_deg:g}°, FW_R_LIM {params.get('FW_R_LIM', math.nan):g}°)",
                     _verdict(bank <= roll_lim), "tan φ = (V + W)² / (g·R); thesis Table 6.1",
                     "the track cannot be held in the turns downwind" if bank > roll_lim else ""))
    pitch = needed_pitch_deg(m, params, trim, c.wind_m_s + c.gust_m_s)
    p_lim = min(v.pitch_limit_deg, params.get("FW_P_LIM_MAX", v.pitch_limit_deg))
    out.append(Check("aircraft", "pitch in the steepest climb", f"{pitch:.1f}°", f"≤ {p_lim:g}° (Maja ±"
                     f"{v.pitch_limit_deg:g}°, FW_P_LIM_MAX {params.get('FW_P_LIM_MAX', math.nan):g}°)",
                     _verdict(pitch <= p_lim), "asin(climb rate / V) + FW_PSP_OFF; thesis Table 6.1"))
    upwind = trim - c.wind_m_s - c.gust_m_s
    need = lim.limits.ground_speed_margin_m_s
    out.append(Check("aircraft", "ground speed into the wind", f"{upwind:.1f} m/s", f"≥ {need:g} m/s",
                     _verdict(upwind >= need), "FW_AIRSPD_TRIM − wind − gust",
                     "the Maja cannot make headway upwind" if upwind < need else ""))
    stall_turn = v.stall_speed_m_s / math.sqrt(max(math.cos(math.radians(min(bank, 89.0))), 1e-6))
    ratio = (trim - c.gust_m_s) / stall_turn
    out.append(Check("aircraft", "airspeed margin over stall", f"{ratio:.2f} (stall {stall_turn:.1f} m/s at "
                     f"{bank:.0f}° bank; airspeed FW_AIRSPD_TRIM − gust {trim - c.gust_m_s:.1f} m/s)",
                     f"≥ {lim.limits.stall_margin:g}", _verdict(ratio >= lim.limits.stall_margin),
                     "V_stall/√cos φ; stall 8.46 m/s measured (aircraft/maja/README.md)"))
    return out


def needed_bank_deg(ground_speed_m_s: float, radius_m: float) -> float:
    """Bank for a coordinated turn of `radius_m` over the ground at `ground_speed_m_s`: (V + W)² / (g·tan φ) = R."""
    return math.degrees(math.atan(ground_speed_m_s ** 2 / (GRAVITY_M_S2 * radius_m)))


def needed_pitch_deg(m: FlyableMission, params: dict[str, float], trim: float, wind_m_s: float) -> float:
    """The climb-out at TECS's FW_T_CLMB_MAX (when the mission has a takeoff item), or the steepest leg between
    waypoints flown with a tailwind, as the flight-path angle through the air, plus the trim pitch FW_PSP_OFF."""
    p = m.mission.positions_enu(m.plan.origin)
    d = np.hypot(*np.diff(p[:, :2], axis=0).T)
    dz = np.abs(np.diff(p[:, 2]))
    rates = [float(h * (trim + wind_m_s) / x) for h, x in zip(dz, d, strict=True) if x > 1.0]
    if any(it.command == NAV_TAKEOFF for it in m.mission.items):
        rates.append(params.get("FW_T_CLMB_MAX", 5.0))
    rate = max(rates, default=0.0)
    return math.degrees(math.asin(min(1.0, rate / trim))) + params.get("FW_PSP_OFF", 0.0)


def parameter_checks(m: FlyableMission, params: dict[str, float], c: Conditions, lim: Limits,
                     params_name: str) -> list[Check]:
    v, rules = lim.vehicle, lim.parameters
    out = []

    def value(name: str) -> float | None:
        return params.get(name)

    src = f"{params_name}; PX4 parameter reference"
    r_lim = value("FW_R_LIM")
    lo, hi = rules.px4_fw_r_lim_range_deg
    if r_lim is None:
        out.append(Check("parameters", "FW_R_LIM", "not set (PX4 default 50°)", f"≤ {v.roll_limit_deg:g}° (Maja)",
                         NO_GO, src))
    else:
        inside = lo <= r_lim <= hi
        note = ("within PX4's range" if inside else
                f"outside PX4's documented range {lo:g}..{hi:g}°: PX4 stores the value as set (its parameter "
                f"ranges are metadata; the firmware does not clamp) and limits the roll setpoint to it, but "
                f"QGroundControl's editor flags it; keep the file's {r_lim:g}° to hold the Maja's limit")
        verdict = NO_GO if r_lim > v.roll_limit_deg else GO if inside else CAUTION
        out.append(Check("parameters", "FW_R_LIM", f"{r_lim:g}°", f"≤ {v.roll_limit_deg:g}° (Maja); PX4 accepts "
                         f"{lo:g}..{hi:g}°", verdict, src, note))
    for name, limit in (("FW_P_LIM_MAX", v.pitch_limit_deg), ("FW_P_LIM_MIN", -v.pitch_limit_deg)):
        x = value(name)
        ok = x is not None and (x <= limit if limit > 0 else x >= limit)
        out.append(Check("parameters", name, "not set" if x is None else f"{x:g}°",
                         f"{'≤' if limit > 0 else '≥'} {limit:g}° (Maja)", _verdict(ok), src))
    speeds = [value(n) for n in ("FW_AIRSPD_STALL", "FW_AIRSPD_MIN", "FW_AIRSPD_TRIM", "FW_AIRSPD_MAX")]
    ok = all(s is not None for s in speeds) and speeds[0] < speeds[1] <= speeds[2] <= speeds[3] \
        and speeds[0] >= v.stall_speed_m_s
    shown = " < ".join("?" if s is None else f"{s:g}" for s in speeds)
    out.append(Check("parameters", "airspeeds STALL < MIN ≤ TRIM ≤ MAX", f"{shown} m/s",
                     f"ordered, FW_AIRSPD_STALL ≥ {v.stall_speed_m_s:g} m/s (model's stall)", _verdict(ok), src))
    for name in ("NAV_LOITER_RAD", "RTL_LOITER_RAD"):
        x = value(name)
        out.append(Check("parameters", name, "not set" if x is None else f"{x:g} m",
                         f"≥ {v.min_turn_radius_m:g} m (Maja's minimum turn radius)",
                         _verdict(x is not None and abs(x) >= v.min_turn_radius_m), src))
    ceiling = min(m.fence.max_altitude_m, c.legal_ceiling_agl_m)
    rtl = value("RTL_RETURN_ALT")
    out.append(Check("parameters", "RTL_RETURN_ALT", "not set" if rtl is None else f"{rtl:g} m",
                     f"≤ {ceiling:g} m (fence ceiling, legal limit)", _verdict(rtl is not None and rtl <= ceiling),
                     src, "RTL would climb out of the fence or above the legal limit" if rtl and rtl > ceiling else ""))
    for name, allowed, meaning in (
            ("GF_ACTION", rules.gf_action, {0: "None", 1: "Warning", 2: "Hold", 3: "Return", 4: "Terminate",
                                            5: "Land"}),
            ("NAV_DLL_ACT", rules.nav_dll_act, {0: "Disabled", 1: "Hold", 2: "Return", 3: "Land", 5: "Terminate",
                                                6: "Disarm"}),
            ("COM_LOW_BAT_ACT", rules.com_low_bat_act, {0: "Warning", 2: "Land", 3: "Return, land at emergency"})):
        x = value(name)
        shown = "not set (PX4 default 0)" if x is None else f"{x:g} ({meaning.get(int(x), 'unknown')})"
        out.append(Check("parameters", name, shown, "one of " + ", ".join(f"{a} ({meaning.get(a, '?')})"
                                                                          for a in allowed),
                         _verdict(x is not None and int(x) in allowed), src))
    far = float(np.hypot(*(m.mission.positions_enu(m.plan.origin)[:, :2] - home_enu(m)).T).max())
    hor, ver = value("GF_MAX_HOR_DIST"), value("GF_MAX_VER_DIST")
    top = float(max(it.z for it in m.mission.items if it.frame != FRAME_MISSION))
    out.append(Check("parameters", "GF_MAX_HOR_DIST", "not set" if hor is None else f"{hor:g} m",
                     f"0 (off) or ≥ {far:.0f} m (farthest waypoint from home)",
                     _verdict(hor is None or hor <= 0 or hor >= far), src,
                     "PX4 would take the fence action before the farthest waypoint" if hor and 0 < hor < far else ""))
    out.append(Check("parameters", "GF_MAX_VER_DIST", "not set" if ver is None else f"{ver:g} m",
                     f"0 (off) or ≥ {top:g} m (highest waypoint)", _verdict(ver is None or ver <= 0 or ver >= top),
                     src))
    return out


def _item(it: MissionItem) -> Item:
    return Item(it.seq, it.frame, it.command, it.current, it.autocontinue, it.param1, it.param2, it.param3,
                it.param4, it.x, it.y, it.z, it.mission_type)


def _result_name(code: int) -> str:
    from pymavlink.dialects.v20 import common as mavlink

    return mavlink.enums["MAV_MISSION_RESULT"][code].name


def mission_checks(m: FlyableMission, params: dict[str, float], c: Conditions, lim: Limits) -> list[Check]:
    from pymavlink.dialects.v20 import common as mavlink

    out = []
    problems = []
    for kind, items in (("mission", m.mission.items), ("fence", m.mission.fence_items),
                        ("rally", m.mission.rally_items)):
        mtype = {"mission": MISSION, "fence": FENCE, "rally": RALLY}[kind]
        code, seq = check_upload([_item(it) for it in items], mtype)
        if code != mavlink.MAV_MISSION_ACCEPTED:
            where = f" at {kind} item {seq} ({items[seq].name}, frame {items[seq].frame})" if seq is not None else ""
            problems.append(f"{kind}: {_result_name(code)}{where}")
    out.append(Check("mission", "PX4 accepts the upload", "; ".join(problems) or
                     f"{len(m.mission.items)} mission, {len(m.mission.fence_items)} fence, "
                     f"{len(m.mission.rally_items)} rally items accepted", "MAV_MISSION_ACCEPTED for each plan",
                     _verdict(not problems), "MAVLink mission protocol as PX4 checks it "
                     "(harness/autopilot/mission.py)"))
    count = len(m.mission.items)
    out.append(Check("mission", "fits a flight controller", f"{count} mission items",
                     f"≤ {FLIGHT_CONTROLLER_MISSION_ITEMS}", _verdict(count <= FLIGHT_CONTROLLER_MISSION_ITEMS),
                     "PX4 on NuttX: NUM_MISSIONS_SUPPORTED (SITL holds 65534)"))
    req = int(params.get("MIS_TKO_LAND_REQ", 0))
    commands = [it.command for it in m.mission.items]
    takeoff = any(cmd in TAKEOFFS for cmd in commands)
    land = any(cmd in LANDINGS for cmd in commands)
    ok = {0: True, 1: takeoff, 2: land, 3: takeoff and land, 4: takeoff == land, 5: takeoff == land}.get(req, False)
    out.append(Check("mission", "takeoff and landing (MIS_TKO_LAND_REQ)",
                     f"takeoff {'yes' if takeoff else 'no'}, landing {'yes' if land else 'no'}",
                     f"MIS_TKO_LAND_REQ {req}: {MIS_TKO_LAND_REQ.get(req, 'unknown value')}", _verdict(ok),
                     "PX4 mission feasibility check (mission_params.c)"))
    top = float(max(it.z for it in m.mission.items if it.frame != FRAME_MISSION))
    ceiling = min(m.fence.max_altitude_m, c.legal_ceiling_agl_m)
    out.append(Check("mission", "altitude", f"{top:g} m above home",
                     f"≤ {ceiling:g} m (fence ceiling {m.fence.max_altitude_m:g} m, legal {c.legal_ceiling_agl_m:g} m)",
                     _verdict(top <= ceiling), "scenario fence; --max-agl"))
    out.append(fence_clearance_check(m, params, c, lim))
    out.append(no_fly_check(m))
    return out


def overshoot_m(params: dict[str, float], radius_m: float, ground_speed_m_s: float) -> float:
    """How far a turn flown at the roll limit swings out beyond the planned one: a U-turn of radius
    R_w = (V + W)² / (g·tan φ_lim) instead of R is 2·(R_w − R) wider."""
    bank = math.radians(params.get("FW_R_LIM", 30.0))
    return max(0.0, 2.0 * (ground_speed_m_s ** 2 / (GRAVITY_M_S2 * math.tan(bank)) - radius_m))


def flown_outline(m: FlyableMission) -> shapely.Geometry:
    """Everything the aircraft is meant to fly over: the planned path, the waypoint legs from home, and the loiter
    circles (radius param3, else NAV_LOITER_RAD)."""
    origin = m.plan.origin
    path = m.plan.points(2.0)[:, :2]
    wps = np.vstack([home_enu(m), m.mission.positions_enu(origin)[:, :2]])
    geoms = [LineString(path), LineString(wps)]
    for it in m.mission.items:
        if it.command in LOITERS and it.frame != FRAME_MISSION:
            x, y = origin.to_enu(it.lat_deg, it.lon_deg)[:2]
            radius = abs(it.param3) or m.plan.turn_radius_m
            geoms.append(Point(x, y).buffer(radius, quad_segs=16).exterior)
    return unary_union(geoms)


def fence_clearance_check(m: FlyableMission, params: dict[str, float], c: Conditions, lim: Limits) -> Check:
    trim = params.get("FW_AIRSPD_TRIM", m.plan.cruise_speed_m_s)
    over = overshoot_m(params, m.plan.turn_radius_m, trim + c.wind_m_s + c.gust_m_s)
    need = over + lim.limits.fence_margin_m
    fence = m.fence.polygon
    outline = flown_outline(m)
    outside = outline.difference(fence)
    if outside.is_empty:
        clearance = float(fence.exterior.distance(outline))
        value = f"{clearance:.0f} m"
    else:
        clearance = -_depth(outside, fence)
        value = f"path leaves the fence by up to {-clearance:.0f} m ({outside.length:.0f} m of it outside)"
    return Check("mission", "path inside the fence", value,
                 f"≥ {need:.0f} m (turn overshoot {over:.0f} m + margin {lim.limits.fence_margin_m:g} m)",
                 _verdict(clearance >= need), f"fence: {m.fence.source}",
                 "the fence cuts the path" if clearance < 0 else "")


def _depth(outside: shapely.Geometry, fence: Polygon) -> float:
    pts = shapely.get_coordinates(shapely.segmentize(outside, 5.0))
    return float(max(fence.exterior.distance(Point(p)) for p in pts)) if len(pts) else 0.0


def no_fly_check(m: FlyableMission) -> Check:
    zones = m.fence.exclusions
    if not zones:
        return Check("mission", "no waypoint over a no-fly area", "the mission names no no-fly area", "—", NA,
                     "scenario 'no_fly', .plan exclusion polygons")
    origin = m.plan.origin
    wps = m.mission.positions_enu(origin)[:, :2]
    path = LineString(m.plan.points(2.0)[:, :2])
    hits = []
    for zone in zones:
        poly = zone.polygon
        inside = [i for i, p in enumerate(wps) if poly.contains(Point(p))]
        if inside or path.intersects(poly):
            hits.append(f"{zone.name}: " + (f"waypoints {inside[:5]}" if inside else "the path crosses it"))
    crossed = zone_crossed(m.fence, wps)
    if crossed is not None and not hits:
        hits.append(f"{crossed[1]}: the leg from waypoint {crossed[0]} to {crossed[0] + 1} crosses it")
    return Check("mission", "no waypoint over a no-fly area", "; ".join(hits) or f"clear of {len(zones)} area(s)",
                 "none inside, no leg across", _verdict(not hits), "scenario 'no_fly', .plan exclusion polygons")


@dataclass(frozen=True)
class EnergyEstimate:
    distance_m: float
    time_s: float
    energy_wh: float


def energy_estimate(m: FlyableMission, params: dict[str, float], lim: Limits, wind_m_s: float,
                    wind_from_deg: float) -> EnergyEstimate:
    """Home → takeoff → every waypoint → home at FW_AIRSPD_TRIM through the air: time per leg at its ground
    speed (airspeed vector crabbed to hold the leg), cruise power for that time, plus the climb's potential
    energy at the climb efficiency. The worst of the two directions along the wind is taken."""
    trim = params.get("FW_AIRSPD_TRIM", m.plan.cruise_speed_m_s)
    p = m.mission.positions_enu(m.plan.origin)
    home = home_enu(m)
    pts = np.vstack([[*home, 0.0], p, [*home, p[-1, 2]]])
    legs = np.diff(pts[:, :2], axis=0)
    length = np.hypot(*legs.T)
    worst = None
    for bearing in (wind_from_deg, wind_from_deg + 180.0):
        to = math.radians(bearing + 180.0)  # the air moves towards this compass bearing
        w = wind_m_s * np.array([math.sin(to), math.cos(to)])
        with np.errstate(invalid="ignore", divide="ignore"):
            u = legs / np.where(length > 0, length, 1.0)[:, None]
            along = u @ w
            cross = u[:, 0] * w[1] - u[:, 1] * w[0]
            ground = along + np.sqrt(np.maximum(trim ** 2 - cross ** 2, 0.0))
        if np.any(ground[length > 0] <= 0.1):
            time_s = math.inf
        else:
            time_s = float(np.sum(np.where(length > 0, length / np.maximum(ground, 0.1), 0.0)))
        if worst is None or time_s > worst:
            worst = time_s
    climb_wh = lim.vehicle.mass_kg * GRAVITY_M_S2 * float(p[:, 2].max()) / lim.battery.climb_efficiency / 3600.0
    energy = lim.battery.cruise_power_w * worst / 3600.0 + climb_wh
    return EnergyEstimate(float(length.sum()), worst, energy)


def energy_checks(m: FlyableMission, params: dict[str, float], c: Conditions, lim: Limits) -> list[Check]:
    usable = c.battery_wh * (1.0 - c.reserve)
    out = []
    winds = [("still air", 0.0)] + ([(f"{c.wind_m_s:g} m/s wind", c.wind_m_s)] if c.wind_m_s > 0 else [])
    for label, wind in winds:
        e = energy_estimate(m, params, lim, wind, c.wind_from_deg)
        out.append(Check("energy", f"energy in {label}",
                         f"{e.energy_wh:.1f} Wh ({e.time_s / 60:.1f} min, {e.distance_m / 1000:.2f} km)",
                         f"≤ {usable:.1f} Wh ({c.battery_wh:g} Wh less {c.reserve:.0%} reserve)",
                         _verdict(e.energy_wh <= usable), "cruise power 96.6 W (JSBSim Maja + avionics), "
                         "battery aircraft/maja/preflight.toml", "the mission is longer than the battery allows"
                         if e.energy_wh > usable else ""))
    e = energy_estimate(m, params, lim, c.wind_m_s, c.wind_from_deg)
    t_lim = lim.vehicle.max_flight_time_h * 3600.0 * (1.0 - c.reserve)
    d_lim = lim.vehicle.max_flight_distance_km * 1000.0 * (1.0 - c.reserve)
    fail = lim.limits.thesis_cross_check
    out.append(Check("energy", "time (thesis cross-check)", f"{e.time_s / 60:.1f} min",
                     f"≤ {t_lim / 60:.1f} min ({lim.vehicle.max_flight_time_h:g} h less the reserve)",
                     _verdict(e.time_s <= t_lim, fail), "thesis Table 6.1 max. flight time (measured)"))
    out.append(Check("energy", "distance (thesis cross-check)", f"{e.distance_m / 1000:.2f} km",
                     f"≤ {d_lim / 1000:.1f} km ({lim.vehicle.max_flight_distance_km:g} km less the reserve)",
                     _verdict(e.distance_m <= d_lim, fail), "thesis Table 6.1 max. flight distance"))
    return out
