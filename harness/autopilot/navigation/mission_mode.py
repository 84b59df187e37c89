"""Mission (PX4's mission.cpp for fixed-wing): fly the uploaded items in order. DO items run at once; a
waypoint is reached within the acceptance radius (max of NAV_ACC_RAD and NPFG's switch distance, as PX4 does)
or once past it along its leg, and within NAV_FW_ALT_RAD of its altitude; loiter items circle (unlimited,
for param1 seconds, or down/up to their altitude); takeoff, return and land items fly as those modes do; after
the last item the vehicle circles the last position. (The upload protocol is `harness/autopilot/mission.py`.)"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from harness.autopilot import mission as mp
from harness.autopilot.control import State
from harness.autopilot.modes import NavMode
from harness.autopilot.navigation.base import SEV_INFO, SEV_WARNING, TAKEOFF_CLEARANCE_M, NavigatorMode, Orbit
from harness.autopilot.navigation.land import Approach, fly_approach

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator

mav = mp.mavlink
LOITER_COMMANDS = frozenset(
    {
        mav.MAV_CMD_NAV_LOITER_UNLIM,
        mav.MAV_CMD_NAV_LOITER_TIME,
        mav.MAV_CMD_NAV_LOITER_TO_ALT,
    }
)


@dataclass
class NavItem:
    """A mission item in the local frame: target x, y and z (ENU metres) when it has a position."""

    seq: int
    command: int
    x: float
    y: float
    z: float
    has_position: bool
    param1: float
    param2: float
    param3: float
    param4: float


@dataclass
class MissionProgress:
    """How far the mission has come; a new upload starts it afresh."""

    cur: int = 0
    done: bool = False
    last_item_reached: bool = False
    jumps_done: dict[int, int] = field(default_factory=dict)
    """DO_JUMPs made so far, by the jump item's sequence number (PX4's do_jump_current_count)."""
    done_orbit: Orbit | None = None
    """Where the vehicle circles once the mission is done."""


@dataclass
class ItemProgress:
    """What the current item has done so far; entering an item starts it afresh."""

    arrived_t: float | None = None
    """When a loiter item's circle was reached."""
    approach: Approach | None = None
    """A land item's landing line, fixed at its first step."""


class MissionMode(NavigatorMode):
    """NavMode.MISSION: the uploaded items; `progress` says how far it has come (MISSION_CURRENT)."""

    def __init__(self, nav: Navigator, on_reached: Callable[[int], None], on_current: Callable[[int], None]) -> None:
        super().__init__(nav)
        self._notify_reached = on_reached
        self._on_current = on_current
        self.progress = MissionProgress()
        self.item = ItemProgress()

    # ------------------------------------------------------------------ bookkeeping
    def restart(self) -> None:
        """A new mission was uploaded: from its first item, no jumps made."""
        self.progress = MissionProgress()
        self._on_current(0)

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT: go on from item seq (at once if the mission flies); False if there is none."""
        nav, prog = self.nav, self.progress
        if not 0 <= seq < len(nav.mission):
            return False
        self._set_current(seq)
        prog.done = prog.last_item_reached = False
        if nav.mode == NavMode.MISSION:
            nav.leg_start = (nav.state.x, nav.state.y)
            self._enter_item()
        return True

    def _set_current(self, seq: int) -> None:
        self.progress.cur = seq
        self._on_current(seq)

    def _reached(self, seq: int) -> None:
        if seq == len(self.nav.mission) - 1:
            self.progress.last_item_reached = True
        self._notify_reached(seq)

    def _enter_item(self) -> None:
        """Prepare the current item: run DO items at once, start the item's own progress afresh."""
        nav, prog = self.nav, self.progress
        self.item = ItemProgress()
        while prog.cur < len(nav.mission):
            it = nav.mission[prog.cur]
            if it.command == mav.MAV_CMD_DO_CHANGE_SPEED:
                nav.change_speed(it.param2)
            elif it.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST:
                nav.events.append((nav.state.t, f"camera trigger distance {it.param1:.1f} m"))  # PX4 says nothing
            elif it.command == mav.MAV_CMD_DO_LAND_START:
                pass
            elif it.command == mav.MAV_CMD_DO_JUMP:
                if self._jump(it):
                    continue
            elif it.command not in mp.FLOWN_COMMANDS:
                nav.notify(SEV_WARNING, f"Mission item {it.seq}: command {it.command} not flown here, skipped")
            else:
                return
            self._reached(it.seq)
            self._set_current(prog.cur + 1)
        self._finish()

    def _jump(self, it: NavItem) -> bool:
        """DO_JUMP as PX4's mission does it: to item param1 while fewer than param2 jumps were made from here."""
        target, repeats = int(it.param1), int(it.param2)
        done = self.progress.jumps_done.get(it.seq, 0)
        if done >= repeats:
            return False
        if not 0 <= target < len(self.nav.mission):
            self.nav.notify(SEV_WARNING, f"Mission item {it.seq}: DO_JUMP to item {target}, not in the mission")
            return False
        self.progress.jumps_done[it.seq] = done + 1
        self._set_current(target)
        return True

    def _finish(self) -> None:
        """Done: circle the last item with a position (or where the aircraft is if none has one)."""
        nav, prog = self.nav, self.progress
        if prog.done:
            return
        prog.done = True
        s = nav.state
        last = next((m for m in reversed(nav.mission) if m.has_position), None)
        x, y, z = (last.x, last.y, last.z) if last is not None else (s.x, s.y, s.z)
        prog.done_orbit = Orbit(x, y, z, nav.p["NAV_LOITER_RAD"], True)
        nav.notify(SEV_INFO, "Mission finished, loitering")

    def _advance(self, s: State, reached: NavItem) -> None:
        """On to the next item; its leg starts at the item reached, a takeoff's too (mission.cpp's previous
        set-point is the last current one, and a takeoff's has the item's position: the waypoints the climb
        passed are then passed at once), or where the aircraft is after an item without a position."""
        self._reached(reached.seq)
        self.nav.leg_start = (reached.x, reached.y) if reached.has_position else (s.x, s.y)
        self._set_current(self.progress.cur + 1)
        self._enter_item()

    def _acceptance_radius(self, s: State) -> float:
        """PX4's fixed-wing rule: max(NAV_ACC_RAD, NPFG's switch distance NPFG_SW_DST_MLT x track-error bound
        (ground speed x NPFG_PERIOD x NPFG_DAMPING), at most 500 m). PX4 uses an item's own acceptance
        radius (param2) only for multicopters, so it is ignored here too."""
        p = self.nav.p
        ground_speed = max(math.hypot(s.ve, s.vn), 1.0)
        bound = ground_speed * p["NPFG_PERIOD"] * p["NPFG_DAMPING"]
        return max(p["NAV_ACC_RAD"], min(p["NPFG_SW_DST_MLT"] * bound, 500.0))

    # ------------------------------------------------------------------ the mode
    def on_activation(self) -> None:
        """From the first item if the mission was done (or its current item is gone), else from the current."""
        prog = self.progress
        if prog.done or prog.cur >= len(self.nav.mission):
            self._set_current(0)
            prog.done = prog.last_item_reached = False
        self._enter_item()

    def landing(self) -> bool:
        mission, cur = self.nav.mission, self.progress.cur
        return cur < len(mission) and mission[cur].command == mav.MAV_CMD_NAV_LAND

    def on_touchdown(self) -> None:
        """A land item is reached when the land detector sees the touchdown; the mission is then done."""
        if self.landing():
            self._reached(self.nav.mission[self.progress.cur].seq)
            self._set_current(self.progress.cur + 1)
            self._finish()

    def on_active(self, s: State, dt: float) -> None:
        nav, prog = self.nav, self.progress
        if prog.done or prog.cur >= len(nav.mission):
            self._finish()
            o = prog.done_orbit
            nav.fly_circle(s, o.x, o.y, o.radius, o.clockwise, o.z, dt)
            return
        it = nav.mission[prog.cur]
        cmd = it.command
        if cmd == mav.MAV_CMD_NAV_TAKEOFF:
            self._takeoff_item(s, it, dt)
        elif cmd == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self._return_item(s, it, dt)
        elif cmd == mav.MAV_CMD_NAV_LAND:
            self._land_item(s, it, dt)
        elif not it.has_position:
            self._advance(s, it)
        elif cmd in LOITER_COMMANDS:
            self._loiter_item(s, it, dt)
        else:
            self._waypoint(s, it, dt)

    def takeoff_waypoint(self) -> tuple[float, float] | None:
        """(x, y) of the current item if it is a takeoff with a position: where PX4's mission takeoff heads."""
        mission, cur = self.nav.mission, self.progress.cur
        if cur < len(mission) and mission[cur].command == mav.MAV_CMD_NAV_TAKEOFF and mission[cur].has_position:
            return mission[cur].x, mission[cur].y
        return None

    def _takeoff_item(self, s: State, it: NavItem, dt: float) -> None:
        """PX4's mission takeoff (control_auto_takeoff): from where the launch began along the bearing to the item,
        at the takeoff airspeed, aiming TAKEOFF_CLEARANCE_M above the item; reached once above its altitude
        (mission_block: a fixed-wing takeoff needs the altitude only)."""
        nav = self.nav
        if s.z > it.z:
            self._advance(s, it)
            self.on_active(s, dt)
            return
        line = nav.launch.takeoff_line(s)
        roll_sp, cas = nav.guide_line(s, line.x, line.y, *nav.launch.takeoff_target(line), nav.takeoff_airspeed())
        nav.fly(s, nav.roll_near_ground(roll_sp, s, nav.ground_z), it.z + TAKEOFF_CLEARANCE_M, cas, dt, takeoff=True)

    def _return_item(self, s: State, it: NavItem, dt: float) -> None:
        """Fly home at max(RTL_RETURN_ALT above home, the item's altitude); reached within NAV_LOITER_RAD."""
        nav = self.nav
        hx, hy, hz = nav.home
        if math.hypot(s.x - hx, s.y - hy) <= nav.p["NAV_LOITER_RAD"]:
            self._advance(s, it)
            self.on_active(s, dt)
            return
        z = max(hz + nav.p["RTL_RETURN_ALT"], it.z if it.has_position else hz)
        nav.fly_line(s, *nav.leg_start, hx, hy, z, dt)

    def _land_item(self, s: State, it: NavItem, dt: float) -> None:
        """Land on the line from the leg's start to the item (200 m straight ahead if it has no position)."""
        nav = self.nav
        if self.item.approach is None:
            ax, ay = nav.leg_start
            gz = it.z if it.has_position else nav.ground_z
            bx, by = (
                (it.x, it.y)
                if it.has_position
                else (s.x + 200.0 * math.cos(s.heading), s.y + 200.0 * math.sin(s.heading))
            )
            self.item.approach = Approach(ax, ay, bx, by, gz)
        fly_approach(nav, self.item.approach, s, dt)

    def _waypoint(self, s: State, it: NavItem, dt: float) -> None:
        """Along the leg to the item; reached within the acceptance radius or once past it, at its altitude.
        Past it but off its altitude: circle it until the altitude is right."""
        nav, p = self.nav, self.nav.p
        alt_ok = abs(s.z - it.z) <= p["NAV_FW_ALT_RAD"]
        dist = math.hypot(it.x - s.x, it.y - s.y)
        acc = self._acceptance_radius(s)
        ax, ay = nav.leg_start
        lx, ly = it.x - ax, it.y - ay
        length = math.hypot(lx, ly)
        along = ((s.x - ax) * lx + (s.y - ay) * ly) / length if length > 1e-3 else 0.0
        passed = length > 1e-3 and along >= length
        if (dist <= acc or passed) and alt_ok:
            self._advance(s, it)
            self.on_active(s, dt)
            return
        if passed:
            nav.fly_circle(s, it.x, it.y, p["NAV_LOITER_RAD"], True, it.z, dt)
            return
        nav.fly_line(s, ax, ay, it.x, it.y, it.z, dt)

    def _loiter_item(self, s: State, it: NavItem, dt: float) -> None:
        """Fly to the circle (radius from the item, PX4's sign for the direction), then circle it: for ever
        (never reached, as PX4's is_mission_item_reached has it, so the mission never finishes), for param1
        seconds, or until at the item's altitude."""
        nav, p = self.nav, self.nav.p
        alt_ok = abs(s.z - it.z) <= p["NAV_FW_ALT_RAD"]
        dist = math.hypot(it.x - s.x, it.y - s.y)
        signed = it.param2 if it.command == mav.MAV_CMD_NAV_LOITER_TO_ALT else it.param3  # PX4's radius param
        radius = abs(signed) if signed != 0 else p["NAV_LOITER_RAD"]
        cw = signed >= 0
        if self.item.arrived_t is None:
            if dist <= radius + p["NAV_ACC_RAD"] and (alt_ok or it.command == mav.MAV_CMD_NAV_LOITER_TO_ALT):
                self.item.arrived_t = s.t
            else:
                if dist > 2.0 * radius:
                    nav.fly_line(s, *nav.leg_start, it.x, it.y, it.z, dt)
                else:
                    nav.fly_circle(s, it.x, it.y, radius, cw, it.z, dt)
                return
        done = False
        if it.command == mav.MAV_CMD_NAV_LOITER_TIME:
            done = s.t - self.item.arrived_t >= it.param1
        elif it.command == mav.MAV_CMD_NAV_LOITER_TO_ALT:
            done = alt_ok
        if done:
            self._advance(s, it)
            return
        nav.fly_circle(s, it.x, it.y, radius, cw, it.z, dt)
