"""The go/no-go limits: one TOML file the user can edit (default aircraft/maja/preflight.toml)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from harness.tomlfile import read_toml
from planner.errors import InputError

DEFAULT_LIMITS = Path(__file__).resolve().parents[2] / "aircraft" / "maja" / "preflight.toml"


@dataclass(frozen=True)
class Vehicle:
    min_turn_radius_m: float
    turn_radius_factor: float
    recommended_turn_radius_m: float
    roll_limit_deg: float
    pitch_limit_deg: float
    stall_speed_m_s: float
    mass_kg: float
    max_flight_time_h: float
    max_flight_distance_km: float


@dataclass(frozen=True)
class Battery:
    nominal_wh: float
    cruise_power_w: float
    climb_efficiency: float
    reserve: float


@dataclass(frozen=True)
class Thresholds:
    legal_ceiling_agl_m: float
    ground_speed_margin_m_s: float
    stall_margin: float
    fence_margin_m: float
    thesis_cross_check: str


@dataclass(frozen=True)
class ParameterRules:
    gf_action: list[int]
    nav_dll_act: list[int]
    com_low_bat_act: list[int]
    px4_fw_r_lim_range_deg: list[float]


@dataclass(frozen=True)
class FlightRules:
    directions: int
    xte_segments_p95_m: float
    coverage_min: float
    gust_duration_s: float
    failsafe_faults: list[str]


@dataclass(frozen=True)
class Limits:
    vehicle: Vehicle
    battery: Battery
    limits: Thresholds
    parameters: ParameterRules
    flights: FlightRules
    path: Path


def load_limits(path: Path = DEFAULT_LIMITS) -> Limits:
    """Every section and key must be there (a misspelt key must not silently fall back to a default)."""
    data = read_toml(path, "thresholds file")
    sections: dict[str, Any] = {}
    for f in fields(Limits):
        if f.name == "path":
            continue
        cls = f.type if isinstance(f.type, type) else globals()[f.type]
        table = data.get(f.name)
        if not isinstance(table, dict):
            raise InputError(f"{path}: missing section [{f.name}]")
        names = {g.name for g in fields(cls)}
        missing, unknown = names - table.keys(), table.keys() - names
        if missing or unknown:
            raise InputError(f"{path}: [{f.name}] " + "; ".join(
                ([f"missing {', '.join(sorted(missing))}"] if missing else [])
                + ([f"unknown {', '.join(sorted(unknown))}"] if unknown else [])))
        sections[f.name] = cls(**table)
    limits = Limits(**sections, path=Path(path))
    if not 0.0 <= limits.battery.reserve < 1.0:
        raise InputError(f"{path}: [battery] reserve must be in [0, 1), got {limits.battery.reserve:g}")
    if limits.limits.thesis_cross_check not in ("go", "caution", "no-go"):
        raise InputError(f"{path}: [limits] thesis_cross_check must be go, caution or no-go")
    return limits
