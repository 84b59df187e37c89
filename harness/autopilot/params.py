"""PX4-named parameters: loaded from QGC-format files, served over the MAVLink parameter protocol.

Values are kept in PX4's units (degrees for angles, as PX4's FW_* parameters are); the controllers
convert to radians when they read them, so a value set from a ground station means what it means
in PX4.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from planner.errors import InputError

MAV_PARAM_TYPE_INT32 = mavlink.MAV_PARAM_TYPE_INT32
MAV_PARAM_TYPE_REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
_TYPES = {MAV_PARAM_TYPE_INT32, MAV_PARAM_TYPE_REAL32}
DEFAULTS_PATH = Path(__file__).with_name("default.params")


def parse_param_file(path: Path) -> dict[str, tuple[float, int]]:
    """Read `vehicle<TAB>component<TAB>NAME<TAB>VALUE<TAB>TYPE` lines (QGC's format, `#` comments)."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise InputError(f"cannot read parameter file {path}: {exc.strerror}") from exc
    out: dict[str, tuple[float, int]] = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.split()
        if len(fields) != 5:
            raise InputError(
                f"{path}:{lineno}: expected 5 fields (sys comp NAME VALUE TYPE), got {len(fields)}"
            )
        _, _, name, value_s, type_s = fields
        if len(name) > 16:
            raise InputError(f"{path}:{lineno}: parameter name {name!r} is longer than 16 characters")
        try:
            ptype = int(type_s)
            value = float(value_s)
        except ValueError as exc:
            raise InputError(f"{path}:{lineno}: bad value or type in {line!r}") from exc
        if ptype not in _TYPES:
            raise InputError(f"{path}:{lineno}: parameter type {ptype} is not 6 (int32) or 9 (float)")
        if not math.isfinite(value):
            raise InputError(f"{path}:{lineno}: {name} is not a finite number")
        if ptype == MAV_PARAM_TYPE_INT32 and value != int(value):
            raise InputError(f"{path}:{lineno}: {name} is an int32 parameter but has value {value_s}")
        out[name] = (value, ptype)
    return out


def param_values(path: Path) -> dict[str, float]:
    """A parameter file's values by name (without their MAVLink types)."""
    return {name: value for name, (value, _) in parse_param_file(path).items()}


class ParamStore:
    """Ordered parameter table: the defaults shipped with the autopilot, overridden by a file."""

    def __init__(self, path: Path | None = None) -> None:
        self._values = parse_param_file(DEFAULTS_PATH)
        if path is not None:
            self._values.update(parse_param_file(path))
        self._names = sorted(self._values)
        self.version = 0

    def __getitem__(self, name: str) -> float:
        return self._values[name][0]

    def __contains__(self, name: str) -> bool:
        return name in self._values

    def __len__(self) -> int:
        return len(self._names)

    def names(self) -> list[str]:
        return list(self._names)

    def index(self, name: str) -> int:
        return self._names.index(name)

    def entry(self, index: int) -> tuple[str, float, int]:
        name = self._names[index]
        value, ptype = self._values[name]
        return name, value, ptype

    def set(self, name: str, value: float) -> bool:
        """Set a known parameter (int32 values are rounded); False if the name is unknown or not finite."""
        if name not in self._values or not math.isfinite(value):
            return False
        ptype = self._values[name][1]
        self._values[name] = (float(round(value)) if ptype == MAV_PARAM_TYPE_INT32 else float(value), ptype)
        self.version += 1
        return True


def encode_wire(value: float, ptype: int) -> float:
    """PX4 sends int32 parameters byte-wise in PARAM_VALUE's float field (MAVSDK expects that from PX4)."""
    if ptype == MAV_PARAM_TYPE_INT32:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0]
    return value


def decode_wire(wire: float, ptype: int) -> float:
    """Inverse of `encode_wire` for PARAM_SET."""
    if ptype == MAV_PARAM_TYPE_INT32:
        return float(struct.unpack("<i", struct.pack("<f", wire))[0])
    return wire


def parse_override(text: str) -> tuple[str, float]:
    """`NAME=VALUE` from the command line (`--param NPFG_PERIOD=25`)."""
    name, sep, value_s = text.partition("=")
    name = name.strip().upper()
    try:
        value = float(value_s)
    except ValueError:
        value = math.nan
    if not sep or not name or not math.isfinite(value):
        raise InputError(f"--param takes NAME=VALUE with a finite number (e.g. NPFG_PERIOD=25), not {text!r}")
    if len(name) > 16:
        raise InputError(f"--param {text!r}: parameter name {name!r} is longer than 16 characters")
    return name, value


def known_params(base: Path) -> dict[str, tuple[float, int]]:
    """The embedded autopilot's defaults with a parameter file over them (what ParamStore(base) holds)."""
    return {**parse_param_file(DEFAULTS_PATH), **parse_param_file(base)}


def check_override_names(base: Path, overrides: dict[str, float]) -> None:
    """Refuse a name the embedded autopilot does not know (it would ignore it silently)."""
    known = known_params(base)
    for name in overrides:
        if name not in known:
            raise InputError(f"--param {name}: no such parameter in {base.name} or the embedded autopilot's "
                             f"defaults (names are PX4's, e.g. NPFG_PERIOD, NAV_ACC_RAD)")


def write_with_overrides(base: Path, overrides: dict[str, float], out: Path, check_names: bool = True) -> Path:
    """`base` with `overrides` appended (a later line wins in both autopilots: the embedded one's dict update
    and PX4's `param set` script). Types come from `base` or the embedded defaults; a name neither knows is
    refused when `check_names` (the embedded autopilot would ignore it silently), else written as a float."""
    known = known_params(base)
    if check_names:
        check_override_names(base, overrides)
    lines = [base.read_text().rstrip("\n"), "# overrides (--param), written by coverage-harness"]
    for name, value in overrides.items():
        ptype = known.get(name, (0.0, MAV_PARAM_TYPE_REAL32))[1]
        if ptype == MAV_PARAM_TYPE_INT32 and value != int(value):
            raise InputError(f"--param {name}={value:g}: {name} is an int32 parameter")
        text = str(int(value)) if ptype == MAV_PARAM_TYPE_INT32 else f"{value:.6f}"
        lines.append(f"1\t1\t{name}\t{text}\t{ptype}")
    out.write_text("\n".join(lines) + "\n")
    return out
