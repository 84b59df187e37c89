"""Wind injector: steady wind, cosine gusts and seeded turbulence through JSBSim's atmosphere.

Directions at this edge are compass bearings the wind comes FROM (meteorological), in degrees;
inside, the wind is a NED velocity vector in m/s (where the air moves TO).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from planner.errors import InputError

FT = 0.3048
KT = 0.514444

TURBULENCE_LEVELS = {
    # name: (JSBSim milspec severity index, MIL-F-8785C wind speed at 20 ft in m/s)
    "none": (0, 0.0),
    "light": (3, 15 * KT),
    "moderate": (4, 30 * KT),
    "severe": (6, 45 * KT),
}
"""Severity 3/4/6 are JSBSim's probability-of-exceedance rows for light/moderate/severe."""

TURB_TYPE_MILSPEC = 3


class PropertySink(Protocol):
    def __setitem__(self, prop: str, value: float) -> None: ...


@dataclass(frozen=True)
class CosineGust:
    """One 1-cosine gust (JSBSim's cosine-gust model, local NED frame)."""

    start_s: float
    speed_m_s: float
    from_deg: float
    rise_s: float = 2.0
    hold_s: float = 2.0
    fall_s: float = 2.0
    vertical_m_s: float = 0.0
    """Positive is an updraft."""


@dataclass(frozen=True)
class WindSettings:
    speed_m_s: float = 0.0
    from_deg: float = 0.0
    gusts: tuple[CosineGust, ...] = ()
    turbulence: str = "none"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.turbulence not in TURBULENCE_LEVELS:
            raise InputError(f"turbulence must be one of {sorted(TURBULENCE_LEVELS)}, "
                             f"not {self.turbulence!r}")
        if self.speed_m_s < 0:
            raise InputError(f"wind speed must be >= 0 m/s, not {self.speed_m_s}")


def parse_gust(text: str, from_deg: float) -> CosineGust:
    """A gust as the command line writes it, M/S@T[+S] (default S = 6 s): rise, hold and fall take a third of S
    each, from the wind's direction."""
    try:
        speed, rest = text.split("@")
        start, _, duration = rest.partition("+")
        speed_m_s, start_s, duration_s = float(speed), float(start), float(duration or 6.0)
    except ValueError:
        raise InputError(f"--gust takes M/S@T or M/S@T+S (e.g. 4@120+6), not {text!r}") from None
    if not (0.0 < speed_m_s < 50.0 and start_s >= 0.0 and duration_s > 0.0):
        raise InputError(f"--gust {text!r}: speed must be in (0, 50) m/s, start ≥ 0 s and duration > 0 s")
    third = duration_s / 3.0
    return CosineGust(start_s, speed_m_s, from_deg, third, third, third)


def wind_ned_from(speed_m_s: float, from_deg: float) -> tuple[float, float, float]:
    """Air velocity (NED, m/s) of a wind blowing from the compass bearing `from_deg`."""
    rad = math.radians(from_deg)
    return (-speed_m_s * math.cos(rad), -speed_m_s * math.sin(rad), 0.0)


@dataclass
class WindInjector:
    """Writes the wind settings into JSBSim and fires gusts at their sim times."""

    settings: WindSettings
    _pending: list[CosineGust] = field(default_factory=list)

    def apply(self, fdm: PropertySink) -> None:
        """Set steady wind and turbulence; call once after the FDM's reset, before stepping."""
        s = self.settings
        vn, ve, vd = wind_ned_from(s.speed_m_s, s.from_deg)
        fdm["atmosphere/wind-north-fps"] = vn / FT
        fdm["atmosphere/wind-east-fps"] = ve / FT
        fdm["atmosphere/wind-down-fps"] = vd / FT
        severity, w20_m_s = TURBULENCE_LEVELS[s.turbulence]
        fdm["atmosphere/randomseed"] = s.seed
        if severity:
            fdm["atmosphere/turb-type"] = TURB_TYPE_MILSPEC
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = max(w20_m_s, s.speed_m_s) / FT
            fdm["atmosphere/turbulence/milspec/severity"] = severity
        else:
            fdm["atmosphere/turb-type"] = 0
        self._pending = sorted(s.gusts, key=lambda g: g.start_s)

    def update(self, fdm: PropertySink, time_s: float) -> None:
        """Start every gust whose start time has come; call once per exchange."""
        while self._pending and self._pending[0].start_s <= time_s:
            g = self._pending.pop(0)
            vn, ve, _ = wind_ned_from(g.speed_m_s, g.from_deg)
            vd = -g.vertical_m_s
            mag = math.sqrt(vn * vn + ve * ve + vd * vd)
            if mag == 0.0:
                continue
            fdm["atmosphere/cosine-gust/startup-duration-sec"] = g.rise_s
            fdm["atmosphere/cosine-gust/steady-duration-sec"] = g.hold_s
            fdm["atmosphere/cosine-gust/end-duration-sec"] = g.fall_s
            fdm["atmosphere/cosine-gust/magnitude-ft_sec"] = mag / FT
            fdm["atmosphere/cosine-gust/frame"] = 3
            fdm["atmosphere/cosine-gust/X-velocity-ft_sec"] = vn / mag
            fdm["atmosphere/cosine-gust/Y-velocity-ft_sec"] = ve / mag
            fdm["atmosphere/cosine-gust/Z-velocity-ft_sec"] = vd / mag
            fdm["atmosphere/cosine-gust/start"] = 1
