"""The scenario files against their source: thesis Appendix A, Tables A.1–A.3, read from the thesis text.

Card: every scenario file's reference point, start, end, headings and every polygon vertex equal the
table's computational coordinates, in the table's order; the file's printed lat/lon are the table's; and
the printed lat/lon lie where the file's notes say they lie (the tolerances below quote those notes).
The thesis text is found as shared/thesis/*.txt beside the repository or beside one of its parents
(CI has it at ../shared); without it the test is skipped, except in CI, where it fails.
"""

from __future__ import annotations

import copy
import json
import re
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from planner.geodesy import GeodeticOrigin
from planner.scenario import MISSIONS_DIR
from tests.thesis import thesis_text

_LATLON = r"(\d+\.\d+)N/(\d+\.\d+)E"
_XY = r"\[\s*(-?\d+)\s*,\s*(-?\d+)\s*\]"


@dataclass
class Table:
    """One Appendix A table: printed lat/lon and computational [x, y] of every row."""

    reference: tuple[float, float]
    start: tuple[tuple[float, float], tuple[int, int]]
    end: tuple[tuple[float, float], tuple[int, int]]
    initial_heading_deg: float
    final_heading_deg: float
    polygons: list[list[tuple[tuple[float, float], tuple[int, int]]]]


def parse_table(text: str, label: str) -> Table:
    """Table `label` ("A.1", …) from the thesis text: the lines from its caption to the next blank line
    after the first polygon row."""
    lines = text[text.index(f"Table {label}:"):].splitlines()[1:]
    rows: dict[str, object] = {}
    polygons: list[list] = []
    for line in lines:
        if not line.strip():
            if polygons:
                break
            continue
        key = line.split("\t")[0].strip().rstrip(":")
        point = re.search(_LATLON, line)
        xy = re.search(_XY, line)
        if key.startswith("Polygon"):
            polygons.append([])
        elif key == "" and point and xy:
            polygons[-1].append(((float(point[1]), float(point[2])), (int(xy[1]), int(xy[2]))))
        elif key == "Reference point":
            rows[key] = (float(point[1]), float(point[2]))
        elif key in ("Start coordinates", "End coordinates"):
            rows[key] = ((float(point[1]), float(point[2])), (int(xy[1]), int(xy[2])))
        elif key in ("Initial heading", "Final heading"):
            rows[key] = float(re.search(r"(\d+(?:\.\d+)?)\s*°", line)[1])
    return Table(rows["Reference point"], rows["Start coordinates"], rows["End coordinates"],
                 rows["Initial heading"], rows["Final heading"], polygons)


# How far the printed lat/lon lie from the computational coordinates, as each file's notes state it:
# (what, how the vertices are paired, lowest, highest, the note's words). "row" pairs the table's rows in
# order, "set" pairs them as sets (the table lists them in another order). A stated "N m" holds to ±0.5 m.
STATED = {
    "scenario1": [
        ("start", "row", 21, 21, "start differs by 21 m"),
        ("end", "row", 26, 26, "end by 26 m"),
        ("field", "row", 4, 9, "the polygon vertices by 4-9 m"),
    ],
    "scenario2": [
        ("start", "row", 0, 2, "start agrees within 2 m"),
        ("end", "row", 35, 35, "end differs by 35 m"),
        ("field 1", "set", 2, 5, "same five vertices within 2-5 m"),
        ("field 2", "row", 2, 15, "Field 2 agrees row by row within 2-15 m"),
    ],
    "scenario3": [
        ("start", "row", 24, 24, "start differs by 24 m"),
        ("end", "row", 8, 8, "end by 8 m"),
        ("field 1", "set", 3, 15, "as sets they are the same vertices within 3-15 m"),
        ("field 2", "set", 3, 15, "as sets they are the same vertices within 3-15 m"),
        ("field 3", "row", 3, 22, "field 3 agrees row by row within 3-22 m"),
    ],
}


def offsets_m(origin: GeodeticOrigin, printed: list, computational: np.ndarray, pairing: str) -> np.ndarray:
    """Distances between printed lat/lon (converted about the reference point) and computational points."""
    ll = np.asarray(printed, dtype=float)
    enu = origin.to_enu(ll[:, 0], ll[:, 1])[:, :2]
    if pairing == "row":
        return np.hypot(*(enu - computational).T)
    d = np.hypot(*(enu[:, None, :] - computational[None, :, :]).transpose(2, 0, 1))
    rows, cols = linear_sum_assignment(d)
    return d[rows, cols]


def mismatches(data: dict, table: Table) -> list[str]:
    """Every way a scenario file disagrees with its table (empty when it agrees)."""
    out = []

    def same(what: str, got: object, want: object) -> None:
        if got != want:
            out.append(f"{what}: file {got} ≠ table {want}")

    ref = table.reference
    same("reference point", (data["origin"]["lat_deg"], data["origin"]["lon_deg"]), ref)
    for key, row, heading in (("start", table.start, table.initial_heading_deg),
                              ("end", table.end, table.final_heading_deg)):
        same(f"{key} [x, y]", tuple(data[key]["enu_m"]), row[1])
        same(f"{key} heading", data[key]["heading_deg"], heading)
        same(f"{key} printed lat/lon", tuple(data["thesis"]["printed_latlon"][key]), row[0])
    same("number of polygons", len(data["regions"]), len(table.polygons))
    for region, polygon in zip(data["regions"], table.polygons, strict=False):
        name = region["name"]
        same(f"{name} vertices [x, y]", [tuple(v) for v in region["enu_m"]], [xy for _, xy in polygon])
        same(f"{name} printed lat/lon", [tuple(p) for p in data["thesis"]["printed_latlon"][name]],
             [ll for ll, _ in polygon])
    return out


def latlon_outside_notes(data: dict, name: str) -> list[str]:
    """Every stated offset between printed and computational coordinates that does not hold."""
    origin = GeodeticOrigin(data["origin"]["lat_deg"], data["origin"]["lon_deg"], 0.0)
    printed = data["thesis"]["printed_latlon"]
    regions = {r["name"]: np.asarray(r["enu_m"], dtype=float) for r in data["regions"]}
    out = []
    for what, pairing, lo, hi, words in STATED[name]:
        if not any(words in note for note in data["notes"]):
            out.append(f"the notes no longer say {words!r}")
        if what in ("start", "end"):
            d = offsets_m(origin, [printed[what]], np.asarray([data[what]["enu_m"]], dtype=float), pairing)
        else:
            d = offsets_m(origin, printed[what], regions[what], pairing)
        if d.min() < lo - 0.5 or d.max() > hi + 0.5:
            out.append(f"{what}: printed lat/lon {d.min():.1f}-{d.max():.1f} m from the computational "
                       f"coordinates, the notes say {lo}-{hi} m")
    return out


def scenario_files() -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in sorted(MISSIONS_DIR.glob("scenario*.json"))}


@pytest.mark.parametrize("name", sorted(STATED))
def test_scenario_file_is_its_appendix_a_table_row_by_row(name):
    data = scenario_files()[name]
    table = parse_table(thesis_text(), data["thesis"]["table"])
    assert mismatches(data, table) == []


@pytest.mark.parametrize("name", sorted(STATED))
def test_printed_latlon_lie_where_the_notes_say(name):
    data = scenario_files()[name]
    thesis_text()
    assert latlon_outside_notes(data, name) == []


def test_every_appendix_a_table_has_a_scenario_file():
    text = thesis_text()
    labels = re.findall(r"Table (A\.\d+):", text)
    assert labels == ["A.1", "A.2", "A.3"]
    assert sorted(d["thesis"]["table"] for d in scenario_files().values()) == labels


def test_table_a3_polygon_3_has_seven_rows_in_both_columns():
    polygon = parse_table(thesis_text(), "A.3").polygons[2]
    assert len(polygon) == 7
    assert polygon[0] == ((50.4396, 13.8055), (295, 912))
    assert polygon[-1] == ((50.4416, 13.8094), (569, 1128))


def test_the_check_rejects_scenario3_with_field_3_cut_to_three_vertices():
    """The file before 09c82d8 kept only the first three rows of polygon 3: the check must say so."""
    data = copy.deepcopy(scenario_files()["scenario3"])
    data["regions"][2]["enu_m"] = data["regions"][2]["enu_m"][:3]
    data["thesis"]["printed_latlon"]["field 3"] = data["thesis"]["printed_latlon"]["field 3"][:3]
    found = mismatches(data, parse_table(thesis_text(), "A.3"))
    assert [m.split(":")[0] for m in found] == ["field 3 vertices [x, y]", "field 3 printed lat/lon"]
