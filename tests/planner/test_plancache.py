"""Planned once: a repeated fly/export/plan of the same scenario with the same settings reads the plan back
from the cache instead of planning again; any change of input or settings plans again."""

import dataclasses

import numpy as np
import pytest

from harness.cli import main
from harness.plan.cache import PlanSettings, plan_cached, plan_key
from planner.scenario import load_scenario

COARSE = PlanSettings(step_deg=30.0)


def test_the_second_plan_comes_from_the_cache_and_is_the_same_path(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_PLAN_CACHE", str(tmp_path))
    scenario = load_scenario("scenario1")
    first, hit = plan_cached(scenario, COARSE)
    assert hit is None
    again, hit = plan_cached(scenario, COARSE)
    assert hit is not None and hit.parent == tmp_path
    assert again.total_length_m == pytest.approx(first.total_length_m, abs=1e-6)
    assert again.points(5.0) == pytest.approx(first.points(5.0), abs=1e-5)


def test_changed_settings_or_inputs_plan_again(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_PLAN_CACHE", str(tmp_path))
    scenario = load_scenario("scenario1")
    plan_cached(scenario, COARSE)
    assert plan_cached(scenario, dataclasses.replace(COARSE, no_reentry=True))[1] is None
    assert plan_cached(dataclasses.replace(scenario, turn_radius_m=60.0), COARSE)[1] is None
    assert plan_cached(scenario, COARSE, use_cache=False)[1] is None
    assert len(list(tmp_path.glob("scenario1-*.json"))) == 3


def test_cache_off_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_PLAN_CACHE", "off")
    monkeypatch.chdir(tmp_path)
    assert plan_cached(load_scenario("scenario1"), COARSE)[1] is None
    assert plan_cached(load_scenario("scenario1"), COARSE)[1] is None


def test_harness_plan_says_when_it_read_the_cache_and_no_plan_cache_replans(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HARNESS_PLAN_CACHE", str(tmp_path))
    argv = ["plan", "scenario1", "--heading-step", "30"]
    assert main(argv) == 0
    assert "plan cache" not in capsys.readouterr().err
    assert main(argv) == 0
    assert "plan read from the plan cache" in capsys.readouterr().err
    assert main([*argv, "--no-plan-cache"]) == 0
    assert "plan cache" not in capsys.readouterr().err


def test_a_new_hole_or_no_fly_zone_plans_again(monkeypatch):
    """A plan that ignores a no-fly zone added since must never be read back for the scenario with it."""
    monkeypatch.setenv("HARNESS_PLAN_CACHE", "off")
    scenario = load_scenario("field-pond")
    zone = scenario.no_fly[0]
    moved = dataclasses.replace(zone, vertices=zone.vertices + np.array([10.0, 0.0]))
    wider = dataclasses.replace(zone, margin_m=zone.margin_m + 5.0)
    region = scenario.regions[0]
    keys = {plan_key(scenario, COARSE), plan_key(dataclasses.replace(scenario, no_fly=()), COARSE),
            plan_key(dataclasses.replace(scenario, no_fly=(moved,)), COARSE),
            plan_key(dataclasses.replace(scenario, no_fly=(wider,)), COARSE),
            plan_key(dataclasses.replace(scenario, regions=(dataclasses.replace(region, holes=()),)), COARSE)}
    assert len(keys) == 5

