"""A flight as rerun entities under `/<name>`: map (lat/lon), 3D world (the plan's ENU frame) and time series
on the `sim_time` timeline. Whole tracks go in one columnar `send_columns` call each; the plan, fence and
footprints are static.

Entity tree of one flight (ENTITIES lists the paths):
  map/{regions,fence,planned_path,waypoints,footprints,track}  static GeoLineStrings / GeoPoints
  map/aircraft                                                  GeoPoints over time
  world/{ground,regions,planned_path,track}                     static; track coloured by |cross-track error|
  world/{aircraft,wind}                                         Arrows3D over time (nose direction, wind)
  plots/...                                                     Scalars over time (PLOTS)
  events, flight_mode                                           TextLog over time
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np
import rerun as rr

from harness.autopilot.params import param_values
from harness.flight.sitl import MAJA_PARAMS
from harness.replay.flight import FlightData, site_of
from harness.score import Match, footprints, half_angle_tangents
from harness.score.footprint import spaced

TIMELINE = "sim_time"
XTE_COLOUR_SCALE_M = 5.0
"""The 3D track goes from green (on the path) to red at this cross-track error and beyond."""
ARROW_LENGTH_M = 20.0
WIND_ARROW_S = 4.0
WIND_RGB = (80, 170, 255)
"""The wind arrow is the air's drift in this many seconds (20 m at 5 m/s)."""
FOOTPRINT_EVERY_M = 25.0
"""Camera footprints drawn on the map every this many metres of flown coverage segment (the score takes
one every 2 m; a drawing needs fewer)."""
PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75))
PLOTS = ("xte/segments", "xte/turns", "altitude_error", "speed/airspeed", "speed/ground_speed", "attitude/bank",
         "attitude/bank_limit", "attitude/pitch", "attitude/pitch_limit", "throttle", "wind/speed",
         "mission_item")
UNMATCHED_PLOTS = ("speed/airspeed", "speed/ground_speed", "attitude/bank", "attitude/pitch", "throttle", "wind/speed")
"""The series of a flight without a plan (a `harness sitl` session)."""
ENTITIES = ("map/regions", "map/fence", "map/planned_path", "map/waypoints", "map/footprints", "map/track",
            "map/aircraft", "world/ground", "world/regions", "world/planned_path", "world/track", "world/aircraft",
            "world/wind", "events", "flight_mode", *(f"plots/{p}" for p in PLOTS))


def colour(index: int) -> tuple[int, int, int]:
    return PALETTE[index % len(PALETTE)]


def _shade(rgb: Sequence[int], f: float) -> tuple[int, int, int]:
    """Lighter (f > 0, towards white) or darker (f < 0) version of a colour."""
    return tuple(int(c + (255 - c) * f) if f > 0 else int(c * (1 + f)) for c in rgb)


def time_column(t_s: np.ndarray) -> rr.TimeColumn:
    """Sim seconds as a duration timeline (nanosecond integers: rerun converts float seconds one by one)."""
    return rr.TimeColumn(TIMELINE, duration=np.round(np.asarray(t_s, dtype=float) * 1e9).astype("timedelta64[ns]"))


@functools.cache
def limits() -> dict[str, float]:
    """The Maja's bank and pitch limits (deg) from its parameter file, drawn beside the flown attitude."""
    params = param_values(MAJA_PARAMS)
    return {k: params[k] for k in ("FW_R_LIM", "FW_P_LIM_MAX", "FW_P_LIM_MIN")}


def xte_colours(xte_m: np.ndarray) -> np.ndarray:
    """(n, 3) uint8 green → yellow → red over |xte| / XTE_COLOUR_SCALE_M."""
    f = np.clip(np.abs(xte_m) / XTE_COLOUR_SCALE_M, 0.0, 1.0)
    r = np.clip(2 * f, 0, 1)
    g = np.clip(2 * (1 - f), 0, 1)
    return (np.column_stack([r, g, np.zeros_like(f)]) * 230).astype(np.uint8)


def _closed(xy: np.ndarray) -> np.ndarray:
    return np.vstack([xy, xy[:1]])


class FlightRecorder:
    """Sends one flight's entities to a recording stream, statically and as time columns."""

    def __init__(self, rec: rr.RecordingStream, name: str, rgb: tuple[int, int, int]) -> None:
        self.rec, self.root, self.rgb = rec, f"/{name}", rgb

    def path(self, entity: str) -> str:
        return f"{self.root}/{entity}"

    def _latlon(self, flight: FlightData, xy: np.ndarray) -> np.ndarray:
        return site_of(flight).origin.to_geodetic(xy[:, 0], xy[:, 1])[:, :2]

    def static_site(self, flight: FlightData, extra_xy: np.ndarray | None = None) -> None:
        """Regions, fence and the ground plane under them (and under `extra_xy`, e.g. the planned path)."""
        rec, p, site = self.rec, self.path, site_of(flight)
        regions = [_closed(np.asarray(v, dtype=float)) for _, v in site.regions]
        if regions:
            rec.log(p("map/regions"), rr.GeoLineStrings(lat_lon=[self._latlon(flight, r) for r in regions],
                                                        colors=[(60, 160, 60)], radii=rr.Radius.ui_points(2.0)),
                    static=True)
            rec.log(p("world/regions"), rr.LineStrips3D([np.column_stack([r, np.zeros(len(r))]) for r in regions],
                                                        colors=[(60, 160, 60)], radii=0.8,
                                                        labels=[n for n, _ in site.regions]), static=True)
        corners = [*([] if extra_xy is None else [extra_xy]), *regions]
        if flight.fence is not None:
            fence = _closed(flight.fence.polygon_enu)
            rec.log(p("map/fence"), rr.GeoLineStrings(lat_lon=[self._latlon(flight, fence)], colors=[(220, 40, 40)],
                                                      radii=rr.Radius.ui_points(2.0)), static=True)
            corners.append(fence)
        if not corners:
            return
        lo, hi = np.vstack(corners).min(axis=0), np.vstack(corners).max(axis=0)
        rec.log(p("world/ground"), rr.Boxes3D(centers=[[*(lo + hi) / 2, -0.5]], half_sizes=[[*(hi - lo) / 2, 0.5]],
                                              colors=[(120, 110, 90, 60)], fill_mode="solid"), static=True)

    def static_scene(self, flight: FlightData) -> None:
        """Regions, fence, planned path and mission waypoints on the map and in 3D; series styles; limits.
        Without a plan (a `harness sitl` session: the user flies their own mission) the site and styles only."""
        plan, rec, p = flight.plan, self.rec, self.path
        light = _shade(self.rgb, 0.5)
        if plan is None:
            self.static_site(flight)
        else:
            planned = plan.points(2.0)[:, :2]
            rec.log(p("map/planned_path"), rr.GeoLineStrings(lat_lon=[self._latlon(flight, planned)],
                                                             colors=[light], radii=rr.Radius.ui_points(1.5)),
                    static=True)
            rec.log(p("world/planned_path"), rr.LineStrips3D(
                [np.column_stack([planned, np.full(len(planned), plan.altitude_agl_m)])], colors=[light], radii=0.4),
                static=True)
            self.static_site(flight, planned)
        if flight.mission is not None:
            wp = flight.mission.positions_deg()
            rec.log(p("map/waypoints"), rr.GeoPoints(lat_lon=wp[:, :2], colors=[self.rgb],
                                                     radii=rr.Radius.ui_points(4.0)), static=True)
        styles = {"xte/segments": (self.rgb, "XTE segments"), "xte/turns": (light, "XTE turns"),
                  "altitude_error": (self.rgb, "altitude error"), "speed/airspeed": (self.rgb, "airspeed"),
                  "speed/ground_speed": (light, "ground speed"), "attitude/bank": (self.rgb, "bank"),
                  "attitude/pitch": (light, "pitch"), "throttle": (self.rgb, "throttle"),
                  "wind/speed": (self.rgb, "wind speed"), "mission_item": (self.rgb, "mission item")}
        if plan is None:  # nothing to match: no cross-track or height error, no mission items
            styles = {k: v for k, v in styles.items() if k in UNMATCHED_PLOTS}
        for entity, (rgb, label) in styles.items():
            rec.log(p(f"plots/{entity}"), rr.SeriesLines(colors=[rgb], names=[f"{label} ({self.root[1:]})"]),
                    static=True)
        rec.log(p("plots/attitude/bank_limit"), rr.SeriesLines(colors=[(200, 0, 0)] * 2,
                                                               names=["+FW_R_LIM", "-FW_R_LIM"]), static=True)
        rec.log(p("plots/attitude/pitch_limit"), rr.SeriesLines(colors=[(240, 120, 120)] * 2,
                                                                names=["FW_P_LIM_MAX", "FW_P_LIM_MIN"]), static=True)

    def track(self, flight: FlightData, used: np.ndarray, matches: list[Match], part: str = "") -> None:
        """The flown track: map line, 3D line coloured by XTE, aircraft pose, wind and every series. The static
        lines (track, footprints) go to `<entity><part>`: live, each batch is its own piece (`/live/3`, …)."""
        rec, p, tr = self.rec, self.path, flight.track
        t = time_column(tr.t_s)
        latlon = self._latlon(flight, tr.enu_m)
        rec.log(p(f"map/track{part}"), rr.GeoLineStrings(lat_lon=[latlon], colors=[self.rgb],
                                                         radii=rr.Radius.ui_points(2.5)), static=True)
        rec.send_columns(p("map/aircraft"), indexes=[t], columns=rr.GeoPoints.columns(positions=latlon))
        xte = np.array([m.xte_m for m in matches])
        seg = np.array([m.segment for m in matches], dtype=int)
        if used.size > 0:
            pts = tr.enu_m[used]
            strips = np.stack([pts[:-1], pts[1:]], axis=1)
            rec.log(p(f"world/track{part}"), rr.LineStrips3D(strips, colors=xte_colours(xte[1:]), radii=0.6),
                    static=True)
            on = seg >= 0
            for name, mask in (("xte/segments", on), ("xte/turns", ~on)):
                if mask.any():
                    rec.send_columns(p(f"plots/{name}"), indexes=[time_column(tr.t_s[used[mask]])],
                                     columns=rr.Scalars.columns(scalars=xte[mask]))
            rec.send_columns(p("plots/altitude_error"), indexes=[time_column(tr.t_s[used])],
                             columns=rr.Scalars.columns(scalars=tr.enu_m[used, 2] - flight.plan.altitude_agl_m))
            self._footprints(flight, used, seg, part)
        elif flight.plan is None:  # nothing to match against: the 3D track in the flight's colour
            rec.log(p(f"world/track{part}"), rr.LineStrips3D([tr.enu_m], colors=[self.rgb], radii=0.6), static=True)
        nose = _nose_enu(tr.quat_wxyz) * ARROW_LENGTH_M
        rec.send_columns(p("world/aircraft"), indexes=[t],
                         columns=rr.Arrows3D.columns(origins=tr.enu_m, vectors=nose))
        for name, values in (("speed/airspeed", tr.airspeed_m_s), ("speed/ground_speed", tr.ground_speed_m_s),
                             ("attitude/bank", np.degrees(tr.roll_rad)), ("attitude/pitch", np.degrees(tr.pitch_rad)),
                             ("throttle", tr.throttle)):
            ok = np.isfinite(values)
            if ok.any():
                rec.send_columns(p(f"plots/{name}"), indexes=[time_column(tr.t_s[ok])],
                                 columns=rr.Scalars.columns(scalars=values[ok]))
        lim = limits()
        ends = time_column(tr.t_s[[0, -1]])
        rec.send_columns(p("plots/attitude/bank_limit"), indexes=[ends], columns=rr.Scalars.columns(
            scalars=np.array([[lim["FW_R_LIM"], -lim["FW_R_LIM"]]] * 2).ravel()).partition([2, 2]))
        rec.send_columns(p("plots/attitude/pitch_limit"), indexes=[ends], columns=rr.Scalars.columns(
            scalars=np.array([[lim["FW_P_LIM_MAX"], lim["FW_P_LIM_MIN"]]] * 2).ravel()).partition([2, 2]))
        self.wind(flight.wind_t_s, flight.wind_ned_m_s, tr)
        if len(flight.mission_item_t_s):
            rec.send_columns(p("plots/mission_item"), indexes=[time_column(flight.mission_item_t_s)],
                             columns=rr.Scalars.columns(scalars=flight.mission_item.astype(float)))
        self.events(flight.events)

    def wind(self, t_s: np.ndarray, wind_ned_m_s: np.ndarray, tr) -> None:
        """Wind speed as a series and, in 3D, as an arrow at the aircraft (positions taken at the wind's times)."""
        if not len(t_s):
            return
        rec, p = self.rec, self.path
        speed = np.hypot(wind_ned_m_s[:, 0], wind_ned_m_s[:, 1])
        rec.send_columns(p("plots/wind/speed"), indexes=[time_column(t_s)], columns=rr.Scalars.columns(scalars=speed))
        at = np.column_stack([np.interp(t_s, tr.t_s, tr.enu_m[:, k]) for k in range(3)])
        enu = wind_ned_m_s[:, [1, 0, 2]] * (1.0, 1.0, -1.0) * WIND_ARROW_S
        rec.send_columns(p("world/wind"), indexes=[time_column(t_s)], columns=rr.Arrows3D.columns(
            origins=at, vectors=enu, colors=np.tile(WIND_RGB, (len(t_s), 1))))

    def events(self, events) -> None:
        if not events:
            return
        rec, p = self.rec, self.path
        rec.send_columns(p("events"), indexes=[time_column([e.t_s for e in events])], columns=rr.TextLog.columns(
            text=[f"{e.kind}: {e.message}" for e in events], level=[e.level for e in events]))
        modes = [e for e in events if e.kind == "mode"]
        if modes:
            rec.send_columns(p("flight_mode"), indexes=[time_column([e.t_s for e in modes])],
                             columns=rr.TextLog.columns(text=[e.message for e in modes]))

    def _footprints(self, flight: FlightData, used: np.ndarray, seg: np.ndarray, part: str = "") -> None:
        """Camera footprints (attitude-aware, as the score's coverage) on the coverage segments, as quads."""
        on = used[seg >= 0]
        if on.size == 0:
            return
        tr, plan = flight.track, flight.plan
        on = on[spaced(tr.enu_m[on, :2], FOOTPRINT_EVERY_M)]
        tan_across, tan_along = half_angle_tangents(plan.footprint_m, plan.altitude_agl_m)
        quads = footprints(tr.enu_m[on], tr.quat_wxyz[on], tan_across, tan_along)
        quads = quads[~np.isnan(quads).any(axis=(1, 2))]
        if not len(quads):
            return
        lat_lon = [self._latlon(flight, _closed(q)) for q in quads]
        self.rec.log(self.path(f"map/footprints{part}"), rr.GeoLineStrings(
            lat_lon=lat_lon, colors=[(*_shade(self.rgb, 0.3), 120)], radii=rr.Radius.ui_points(0.7)), static=True)


def _nose_enu(quat_wxyz: np.ndarray) -> np.ndarray:
    """(n, 3) unit vectors of the body x axis (nose) in ENU, from body FRD → NED quaternions."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float).T
    north = 1 - 2 * (y * y + z * z)
    east = 2 * (x * y + w * z)
    down = 2 * (x * z - w * y)
    return np.column_stack([east, north, -down])

