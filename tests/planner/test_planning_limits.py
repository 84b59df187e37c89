"""What the planner cannot do in bounded time and memory is refused before any work, in one line that
names the limit (never an out-of-memory kill or a silent hour)."""

import json

import pytest

import planner.plan
from harness.cli import main
from planner.search import MAX_BLOCK_BYTES, MAX_COMBINATIONS, MAX_SEGMENTS


def scenario(tmp_path, squares_m, side_m, gap_m=200.0):
    regions = [{"name": f"square {i + 1}", "enu_m": [[x, 0], [x + side_m, 0], [x + side_m, side_m], [x, side_m]]}
               for i, x in enumerate(i * (side_m + gap_m) for i in range(squares_m))]
    data = {"name": "limits", "origin": {"lat_deg": 50.0, "lon_deg": 14.0},
            "start": {"enu_m": [-300, -300], "heading_deg": 90}, "end": {"enu_m": [-300, -400], "heading_deg": 270},
            "altitude_agl_m": 100.0, "footprint_m": 75.0, "regions": regions}
    path = tmp_path / "limits.json"
    path.write_text(json.dumps(data))
    return str(path)


@pytest.fixture
def refused(capsys, monkeypatch):
    """Runs `harness plan` with the searches replaced by a tripwire: a refusal must come before them."""

    def tripwire(*_, **__):
        raise AssertionError("the search started before the refusal")

    for search in ("bounded", "descent", "exhaustive"):
        monkeypatch.setattr(planner.plan, search, tripwire)

    def run(*argv):
        code = main(["plan", *argv, "--no-plan-cache"])
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert code == 2
        assert len(err) == 1, err
        return err[0]

    return run


def test_the_bounded_search_refuses_a_20_km_square_for_the_memory_of_its_dubins_blocks(tmp_path, refused):
    """The default search gives such a square to the descent (tests/planner/test_planning_scale.py)."""
    line = refused(scenario(tmp_path, 1, 20_000.0), "--search", "bounded")
    assert "GiB of Dubins blocks" in line and f"limit is {MAX_BLOCK_BYTES / 2**30:g} GiB" in line


@pytest.mark.parametrize("search", ["auto", "descent", "bounded"])
def test_a_40_km_square_is_refused_for_its_segment_count(tmp_path, refused, search):
    line = refused(scenario(tmp_path, 1, 40_000.0), "--heading-step", "45", "--search", search)
    assert "at least 534 segments" in line and f"at most {MAX_SEGMENTS}" in line


@pytest.mark.parametrize(("search", "regions", "step"), [("bounded", 8, "5"), ("exhaustive", 4, "5")])
def test_too_many_heading_combinations_are_refused(tmp_path, refused, search, regions, step):
    line = refused(scenario(tmp_path, regions, 300.0), "--search", search, "--heading-step", step)
    assert f"the {search} search takes at most {MAX_COMBINATIONS[search]:,}" in line
