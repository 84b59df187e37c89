"""PX4 actuator outputs -> Maja surface commands: the one place the index map lives.

The map is PX4 airframe 1033_jsbsim_rascal's output order (PWM_MAIN_FUNCn -> controls[n-1]) with
px4-jsbsim-bridge's scales (configs/rascal.xml): JSBSim property = scale x controls[index].
PX4's allocation for that airframe puts the left aileron (roll torque -0.5) on index 5 and the
right aileron (+0.5) on index 6; like the bridge we read index 5 only and ignore 6 (it mirrors 5)
and the flaps (3, 8). An autopilot that wants to fly the Maja writes:

    controls[5] = -aileron   (aileron > 0 rolls right)
    controls[7] = -elevator  (elevator > 0 is trailing edge down, nose down)
    controls[2] = -rudder    (rudder > 0 is trailing edge left, nose left)
    controls[4] = throttle   (0..1)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink


class ActuatorChannel(NamedTuple):
    index: int
    prop: str
    scale: float
    lo: float
    hi: float


ACTUATOR_MAP: tuple[ActuatorChannel, ...] = (
    ActuatorChannel(2, "fcs/rudder-cmd-norm", -1.0, -1.0, 1.0),
    ActuatorChannel(4, "fcs/throttle-cmd-norm", 1.0, 0.0, 1.0),
    ActuatorChannel(5, "fcs/aileron-cmd-norm", -1.0, -1.0, 1.0),
    ActuatorChannel(7, "fcs/elevator-cmd-norm", -1.0, -1.0, 1.0),
)

MODE_FLAG_SAFETY_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
"""HIL_ACTUATOR_CONTROLS.mode bit that says the vehicle is armed."""


@dataclass(frozen=True)
class SurfaceCommands:
    """Normalised JSBSim commands; throttle is forced to 0 while disarmed (the ESC is off)."""

    aileron: float
    elevator: float
    rudder: float
    throttle: float
    armed: bool


def surfaces_from_controls(controls: list[float] | tuple[float, ...], mode: int) -> SurfaceCommands:
    """Apply ACTUATOR_MAP to one HIL_ACTUATOR_CONTROLS.controls array."""
    values = {}
    for ch in ACTUATOR_MAP:
        raw = float(controls[ch.index]) * ch.scale
        values[ch.prop] = min(max(raw, ch.lo), ch.hi)
    armed = bool(mode & MODE_FLAG_SAFETY_ARMED)
    return SurfaceCommands(
        aileron=values["fcs/aileron-cmd-norm"],
        elevator=values["fcs/elevator-cmd-norm"],
        rudder=values["fcs/rudder-cmd-norm"],
        throttle=values["fcs/throttle-cmd-norm"] if armed else 0.0,
        armed=armed,
    )
