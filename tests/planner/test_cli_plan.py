"""`harness plan` as a user runs it: good runs write plan.json and a PNG; bad input is one line, exit 2."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main

SQUARE = [[0, 0], [400, 0], [400, 300], [0, 300]]


def scenario_file(tmp_path, region_rings, **overrides):
    data = {
        "name": "custom",
        "origin": {"lat_deg": 50.0, "lon_deg": 14.0, "alt_amsl_m": 250.0},
        "start": {"enu_m": [-150, -100], "heading_deg": 68},
        "end": {"enu_m": [-200, -120], "heading_deg": 68},
        "altitude_agl_m": 100.0,
        "camera": {"fov_deg": math.degrees(2 * math.atan(75 / 200))},
        "regions": [{"name": f"r{i}", "enu_m": r} for i, r in enumerate(region_rings)],
    }
    data.update(overrides)
    path = tmp_path / f"custom{len(list(tmp_path.glob('custom*.json')))}.json"
    path.write_text(json.dumps(data))
    return str(path)


def run_cli(capsys, *argv):
    code = main(["plan", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def expect_error(capsys, fragment, *argv):
    code, _, err = run_cli(capsys, *argv)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2
    assert len(lines) == 1, err
    assert fragment in lines[0]
    assert "Traceback" not in err


def test_plan_scenario1_prints_the_table_and_writes_json_and_png(tmp_path):
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    proc = subprocess.run(
        [sys.executable, "-m", "harness.cli", "plan", "scenario1", "--out", str(out), "--plot", str(png)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "total length" in proc.stdout and "thesis" in proc.stdout
    assert "search chosen" in proc.stdout and "small enough for the bounded search" in proc.stdout
    plan = json.loads(out.read_text())
    assert plan["total_length_m"] == pytest.approx(5602.5, abs=5)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_executable_exits_with_the_commands_status_and_all_it_printed_into_a_pipe(tmp_path):
    """`harness` leaves without the interpreter's teardown (harness.cli.entry): its exit status is the command's and
    nothing it wrote to a pipe is lost."""
    bad = subprocess.run([sys.executable, "-m", "harness.cli", "plan", "nowhere"], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "harness plan: error: unknown scenario 'nowhere'; known: field-l, field-pond, fields-powerline, "
        "scenario1, scenario2, scenario3"]
    out = tmp_path / "plan.json"
    good = subprocess.run([sys.executable, "-m", "harness.cli", "plan", "scenario1", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert good.returncode == 0, good.stderr
    assert good.stdout.rstrip().endswith("┘")  # the plan table's last line
    last_words = "".join(good.stderr.split())  # rich wraps and folds the long path at the console width
    assert last_words.endswith(f"planwrittento{out}")
    assert json.loads(out.read_text())["total_length_m"] > 0


def test_unknown_scenario_lists_the_known_ones(capsys):
    expect_error(capsys, "known: field-l, field-pond, fields-powerline, scenario1, scenario2, scenario3", "nowhere")


def test_non_convex_region_is_planned_as_it_is_and_convex_hull_plans_its_hull(tmp_path, capsys):
    """Issue 15 changed this: a non-convex region is no longer refused; --convex-hull is the comparison."""
    dent = [[0, 0], [400, 0], [400, 300], [200, 100], [0, 300]]
    path = scenario_file(tmp_path, [dent])
    code, out, _ = run_cli(capsys, path, "--heading-step", "30", "--out", str(tmp_path / "dent.json"))
    assert code == 0 and "total length" in out
    assert json.loads((tmp_path / "dent.json").read_text())["regions"][0]["vertices_enu"] == dent
    code, out, _ = run_cli(capsys, path, "--convex-hull", "--heading-step", "30", "--out", str(tmp_path / "hull.json"))
    assert code == 0 and "total length" in out
    assert len(json.loads((tmp_path / "hull.json").read_text())["regions"][0]["vertices_enu"]) == 4


def test_self_intersecting_region_is_refused(tmp_path, capsys):
    bow = [[0, 0], [400, 300], [400, 0], [0, 300]]
    expect_error(capsys, "self-intersecting", scenario_file(tmp_path, [bow]))


@pytest.mark.parametrize("points", [[[0, 0], [400, 0], [800, 0]], [[0, 0], [400, 0]], [[0, 0], [0, 0], [1, 1]]])
def test_degenerate_region_is_refused(tmp_path, capsys, points):
    expect_error(capsys, "degenerate", scenario_file(tmp_path, [points]))


def test_nan_coordinate_is_refused(tmp_path, capsys):
    path = tmp_path / "nan.json"
    source = Path(scenario_file(tmp_path, [SQUARE])).read_text()
    path.write_text(source.replace("[400, 300]", "[NaN, 300]"))
    expect_error(capsys, "NaN", str(path))


def test_overlapping_regions_are_refused(tmp_path, capsys):
    shifted = [[x + 200, y + 100] for x, y in SQUARE]
    expect_error(capsys, "overlap", scenario_file(tmp_path, [SQUARE, shifted]))


@pytest.mark.parametrize(("flag", "value", "fragment"), [
    ("--turn-radius", "0", "--turn-radius must be a positive"),
    ("--turn-radius", "-85", "--turn-radius must be a positive"),
    ("--footprint", "0", "--footprint must be a positive"),
    ("--footprint", "nan", "--footprint must be a positive"),
    ("--heading-step", "0", "heading step must be in (0°, 90°]"),
    ("--heading-step", "91", "heading step must be in (0°, 90°]"),
    ("--heading-step", "-5", "heading step must be in (0°, 90°]"),
])
def test_bad_planning_parameters_are_refused(capsys, flag, value, fragment):
    expect_error(capsys, fragment, "scenario1", flag, value)


def test_camera_fov_that_gives_no_footprint_is_refused(tmp_path, capsys):
    expect_error(capsys, "fov_deg", scenario_file(tmp_path, [SQUARE], camera={"fov_deg": 0}))


def test_broken_json_is_refused(tmp_path, capsys):
    path = tmp_path / "broken.json"
    path.write_text("{ not json")
    expect_error(capsys, "not valid JSON", str(path))


def test_regions_as_geojson_plan_like_enu(tmp_path, capsys):
    from planner.geodesy import GeodeticOrigin

    origin = GeodeticOrigin(50.0, 14.0, 250.0)
    east, north = np.array(SQUARE, dtype=float).T
    ring = [[lon, lat] for lat, lon, _ in origin.to_geodetic(east, north).tolist()]
    collection = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "field"},
         "geometry": {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}}]}
    results = []
    for i, path in enumerate([scenario_file(tmp_path, [SQUARE]), scenario_file(tmp_path, [], regions=collection)]):
        out = tmp_path / f"plan{i}.json"
        code, _, _ = run_cli(capsys, path, "--heading-step", "15", "--out", str(out))
        assert code == 0
        results.append(json.loads(out.read_text()))
    assert results[1]["total_length_m"] == pytest.approx(results[0]["total_length_m"], abs=0.01)


@pytest.mark.parametrize(("overrides", "fragment"), [
    ({"cruise_speed_m_s": 0}, "'cruise_speed_m_s' must be > 0"),
    ({"cruise_speed_m_s": -15}, "'cruise_speed_m_s' must be > 0"),
    ({"cruise_speed_m_s": float("nan")}, "'cruise_speed_m_s' is not finite"),
    ({"cruise_speed_m_s": "fast"}, "'cruise_speed_m_s' must be a number"),
    ({"turn_radius_m": 0}, "'turn_radius_m' must be > 0"),
    ({"turn_radius_m": float("inf")}, "'turn_radius_m' is not finite"),
    ({"altitude_agl_m": -100}, "altitude_agl_m must be > 0"),
    ({"origin": {"lat_deg": 95.0, "lon_deg": 14.0}}, "is not a latitude in [-90, 90]"),
    ({"origin": 50.0}, "'origin' must be an object"),
    ({"start": [0, 0]}, "'start' must be an object"),
    ({"start": {"enu_m": [0, 0]}}, "missing 'heading_deg'"),
    ({"camera": None}, "'camera' must be an object"),
])
def test_bad_scenario_numbers_and_shapes_are_one_line_errors(tmp_path, capsys, overrides, fragment):
    expect_error(capsys, fragment, scenario_file(tmp_path, [SQUARE], **overrides))


@pytest.mark.parametrize("key", ["origin", "start", "end", "regions", "altitude_agl_m", "camera"])
def test_a_scenario_missing_a_required_key_is_a_one_line_error(tmp_path, capsys, key):
    path = Path(scenario_file(tmp_path, [SQUARE]))
    data = json.loads(path.read_text())
    del data[key]
    path.write_text(json.dumps(data))
    expect_error(capsys, f"missing '{key}'", str(path))


def test_a_plan_file_that_cannot_be_written_is_a_one_line_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    expect_error(capsys, "cannot write", "scenario1", "--heading-step", "30", "--out", str(blocker / "plan.json"))
