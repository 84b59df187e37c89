"""One flight of a campaign (`FlightSpec`) and the cartesian matrix of them."""

from __future__ import annotations

import hashlib
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from harness.flight.faults import parse_fault
from harness.sim.wind import TURBULENCE_LEVELS, parse_gust
from planner.errors import InputError

CALM_DIR_DEG = 0.0
"""The one direction a calm flight is flown with (in calm air every direction is the same flight)."""


@dataclass(frozen=True)
class FlightSpec:
    """Everything that makes one flight: with the embedded autopilot the same spec flies the same flight."""

    scenario: str
    """A scenario of missions/ by name, or a path to a scenario JSON."""
    wind_m_s: float = 0.0
    wind_dir_deg: float = CALM_DIR_DEG
    """Compass bearing the wind comes from."""
    turbulence: str = "none"
    gust: str = "none"
    """`none` or one 1-cosine gust `M/S@T[+S]` (as `harness fly --gust`)."""
    seed: int = 1
    autopilot: str = "embedded"
    params: tuple[tuple[str, float], ...] = field(default_factory=tuple)
    """PX4 parameter overrides over maja.params, sorted by name."""
    fault: str = "none"
    """`none` or one fault `KIND[=V]@T[+S]` (as `harness fly --fault`)."""

    def __post_init__(self) -> None:
        if self.turbulence not in TURBULENCE_LEVELS:
            raise InputError(f"turbulence must be one of {', '.join(sorted(TURBULENCE_LEVELS))}, "
                             f"not {self.turbulence!r}")
        if not (math.isfinite(self.wind_m_s) and self.wind_m_s >= 0):
            raise InputError(f"wind speed must be a number ≥ 0 m/s, got {self.wind_m_s:g}")
        if self.gust != "none":
            parse_gust(self.gust, self.wind_dir_deg)
        if self.fault != "none":
            object.__setattr__(self, "fault", parse_fault(self.fault).text)
        object.__setattr__(self, "wind_dir_deg", float(self.wind_dir_deg) % 360.0)
        object.__setattr__(self, "params", tuple(sorted((str(n), float(v)) for n, v in self.params)))

    @property
    def label(self) -> str:
        """The flight's name without its parameter overrides (what a baseline is kept under)."""
        gust = "" if self.gust == "none" else "-g" + self.gust.replace("@", "at").replace("+", "for")
        fault = "" if self.fault == "none" else "-f" + self.fault.replace("@", "at").replace("+", "for")
        fault = fault.replace("=", "")
        ap = "" if self.autopilot == "embedded" else f"-{self.autopilot}"
        return (f"{Path(self.scenario).stem}-w{self.wind_m_s:g}-d{self.wind_dir_deg:g}-{self.turbulence}{gust}"
                f"{fault}-s{self.seed}{ap}")

    @property
    def key(self) -> str:
        """Unique name of the flight (its files' stem): the label, and a digest of the overrides if any."""
        if not self.params:
            return self.label
        text = ",".join(f"{n}={v:g}" for n, v in self.params)
        return f"{self.label}-p{hashlib.sha1(text.encode()).hexdigest()[:8]}"

    def params_text(self) -> str:
        return " ".join(f"{n}={v:g}" for n, v in self.params)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["params"] = self.params_text()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> FlightSpec:
        params = tuple((n, float(v)) for n, _, v in (p.partition("=") for p in d.get("params", "").split()))
        return cls(d["scenario"], float(d["wind_m_s"]), float(d["wind_dir_deg"]), d["turbulence"], d["gust"],
                   int(d["seed"]), d["autopilot"], params, d.get("fault", "none"))


def matrix(scenarios: Sequence[str], winds_m_s: Sequence[float] = (0.0,), dirs_deg: Sequence[float] = (270.0,),
           turbulences: Sequence[str] = ("none",), seeds: Sequence[int] = (1,), gusts: Sequence[str] = ("none",),
           autopilots: Sequence[str] = ("embedded",), params: dict[str, float] | None = None,
           faults: Sequence[str] = ("none",)) -> list[FlightSpec]:
    """The cartesian product scenarios × wind × direction × turbulence × gust × fault × seeds × autopilots, in
    that order; a calm flight is flown once (direction CALM_DIR_DEG), not once per direction."""
    if not scenarios:
        raise InputError("a campaign needs at least one scenario")
    overrides = tuple((params or {}).items())
    specs: list[FlightSpec] = []
    for scenario, wind in itertools.product(scenarios, winds_m_s):
        directions = (CALM_DIR_DEG,) if wind == 0 else dirs_deg
        for direction, turbulence, gust, fault, seed, autopilot in itertools.product(
                directions, turbulences, gusts, faults, seeds, autopilots):
            specs.append(FlightSpec(scenario, float(wind), float(direction), turbulence, gust, int(seed),
                                    autopilot, overrides, fault))
    return list(dict.fromkeys(specs))


def parse_values(text: str, name: str, integer: bool = False, wrap: float | None = None) -> list[float]:
    """`a,b,c` or `START:STOP[:STEP]` (STOP included; with `wrap`, values are taken modulo it, so 0:360:45 is
    the eight directions 0…315)."""
    try:
        values: Iterable[float]
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) not in (2, 3):
                raise ValueError
            start, stop, step = parts[0], parts[1], parts[2] if len(parts) == 3 else 1.0
            if not step > 0 or stop < start:
                raise InputError(f"--{name} {text!r}: needs START ≤ STOP and STEP > 0")
            n = math.floor((stop - start) / step + 1e-9)
            values = [start + i * step for i in range(n + 1)]
        else:
            values = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise InputError(f"--{name} takes a list a,b,c or a range START:STOP[:STEP], not {text!r}") from None
    out = [v % wrap if wrap else v for v in values]
    if not out or not all(math.isfinite(v) for v in out):
        raise InputError(f"--{name} {text!r}: no values")
    if integer and any(v != int(v) for v in out):
        raise InputError(f"--{name} {text!r}: values must be whole numbers")
    return list(dict.fromkeys(int(v) if integer else round(v, 6) for v in out))
