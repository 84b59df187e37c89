"""`harness aircraft NAME`: fly the JSBSim model's test points and write the table to its README."""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import TYPE_CHECKING

from planner.errors import InputError

if TYPE_CHECKING:
    from harness.sim.characterize import Characterisation

MARK_START = "<!-- characterisation:start (written by `harness aircraft maja`) -->"
MARK_END = "<!-- characterisation:end -->"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("aircraft", help="characterise a JSBSim aircraft and write the table to its README")
    p.add_argument("name", help="aircraft folder under aircraft/ (maja)")
    p.add_argument("--no-write", action="store_true", help="print the table only")
    p.set_defaults(run=run)


def table_markdown(c: Characterisation) -> str:
    b = c.battery
    rows = [
        "| quantity | measured in JSBSim | thesis / check |",
        "|---|---|---|",
        f"| mass, wing area | {c.mass_kg:.2f} kg, {c.wing_area_m2:.2f} m² | 2.5 kg empty, 3.0 kg max |",
        f"| trim at {c.trim.airspeed_m_s:.1f} m/s: throttle | {c.trim.throttle:.3f} | < 1 |",
        f"| trim at {c.trim.airspeed_m_s:.1f} m/s: pitch, alpha, elevator | {c.trim.pitch_deg:.2f}°, "
        f"{c.trim.alpha_deg:.2f}°, {c.trim.elevator_norm:+.3f} (norm) | |",
        f"| 1-g stall speed (TAS, 0.5 m/s² deceleration) | {c.stall_speed_m_s:.2f} m/s | below the 10 m/s "
        "minimum flight speed |",
    ]
    for t in c.turns:
        err = (t.radius_m / t.theory_radius_m - 1.0) * 100.0
        rows.append(f"| level coordinated turn at {t.bank_deg:.0f}° bank, {t.airspeed_m_s:.1f} m/s: radius | "
                    f"{t.radius_m:.1f} m | v²/(g·tan φ) = {t.theory_radius_m:.1f} m ({err:+.1f} %) |")
    rows += [
        f"| best climb rate (full throttle) | {c.best_climb_m_s:.2f} m/s "
        f"at {c.best_climb_airspeed_m_s:.0f} m/s | |",
        f"| electrical power at cruise (propulsion) | {c.trim.electrical_power_w:.1f} W | |",
        f"| energy per km (propulsion + {b.avionics_w:.0f} W avionics) | {c.energy_wh_per_km:.2f} Wh/km | |",
        f"| endurance on {b.usable_wh:.1f} Wh usable | {c.endurance_h:.2f} h "
        "| 0.3 h measured (0.5 h expected) |",
        f"| range at cruise | {c.range_km:.1f} km | 16.2 km |",
    ]
    battery = (f"Battery assumption: {b.cells}S LiPo {b.capacity_mah:.0f} mAh "
               f"({b.nominal_wh:.1f} Wh nominal), "
               f"{b.usable_fraction:.0%} usable = {b.usable_wh:.1f} Wh; avionics {b.avionics_w:.0f} W; "
               "motor + ESC efficiency 0.80.")
    return "\n".join([*rows, "", battery])


def write_table(readme: Path, table: str) -> None:
    text = readme.read_text() if readme.exists() else ""
    block = f"{MARK_START}\n{table}\n{MARK_END}"
    if MARK_START in text and MARK_END in text:
        text = re.sub(re.escape(MARK_START) + r".*?" + re.escape(MARK_END), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip() + ("\n\n" if text else "") + "## Characterisation\n\n" + block + "\n"
    readme.write_text(text)


def run(args: argparse.Namespace) -> int:
    from harness.sim.characterize import characterise
    from harness.sim.fdm import AIRCRAFT_DIR

    if args.name != "maja":
        raise InputError(f"unknown aircraft {args.name!r}: only 'maja' has a model in {AIRCRAFT_DIR}")
    table = table_markdown(characterise())
    print(table)
    if not args.no_write:
        readme = AIRCRAFT_DIR / args.name / "README.md"
        write_table(readme, table)
        print(f"\nwritten to {readme}")
    return 0
