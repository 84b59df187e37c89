"""Scenario 1 with its field swapped for a small one beside home, as a scenario file: for cards that need a whole
mission flown (takeoff, strips, turns, the path's end) but not scenario 1's 5.6 km of it."""

from __future__ import annotations

import json
from pathlib import Path

from planner.scenario import load_scenario

SMALL_FIELD = [[60, 130], [260, 200], [250, 330], [40, 270]]
"""About 200 m × 150 m beside scenario 1's home: a 1.9 km mission, some 130 s of flight."""


def small_field_scenario(folder: Path, field_enu_m: list[list[float]], name: str = "small-field") -> Path:
    """`folder/<name>.json`: scenario 1 (site, start, end, altitude, camera) with `field_enu_m` as its one region."""
    data = json.loads(json.dumps(load_scenario("scenario1").raw))
    data["name"] = name
    data.pop("thesis", None)
    data["regions"][0]["enu_m"] = field_enu_m
    path = folder / f"{name}.json"
    path.write_text(json.dumps(data))
    return path
