"""Session-wide: plans are cached in a temporary folder, never in the user's ~/.cache; whole SITL flights
shared by the test modules that read them (flown once per session: `harness fly`'s cards, and the replay's
read-back of their logs and of the live observer's recording).

Run in parallel (`pytest -n 2`, `--dist loadgroup`), each module's tests stay on one worker, so a module's
fixtures (a planned scenario, a flight) are made once, not once per worker; the modules that share the
session's flights are one group."""

import pytest

from harness.flight.orchestrator import Flight, FlightOptions
from harness.flight.sitl import AutopilotChoice
from harness.mission import mission_for_scenario
from harness.sim.wind import WindSettings
from planner.plan import plan_scenario
from planner.scenario import load_scenario
from tests.autopilot.sitl import free_instance

SESSION_FLIGHTS = {"scenario1_calm", "scenario3_wind5"}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    module = {item: item.nodeid.split("::")[0] for item in items}
    sharing = {module[item] for item in items if SESSION_FLIGHTS & set(getattr(item, "fixturenames", ()))}
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group("session-flights" if module[item] in sharing else module[item]))


@pytest.fixture(autouse=True, scope="session")
def _plan_cache_in_a_temporary_folder(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HARNESS_PLAN_CACHE", str(tmp_path_factory.mktemp("plan-cache")))
        yield



def fly(name: str, tmp_path, wind_m_s: float = 0.0, observers=()):
    scenario = load_scenario(name)
    plan = plan_scenario(scenario)
    mission, fence = mission_for_scenario(scenario, plan)
    options = FlightOptions(WindSettings(wind_m_s, 270.0, seed=1), 1, AutopilotChoice(instance=free_instance()))
    flight = Flight(scenario, plan, mission, fence, tmp_path, options, observers=observers)
    return flight, flight.run()


@pytest.fixture(scope="session")
def scenario1_calm(tmp_path_factory):
    """Scenario 1 in calm air, flown with the live rerun observer streaming to `live.rrd` beside its log (as
    `fly --rerun-save`): the replay's live card reads that, so one flight serves the cards of both."""
    from harness.replay.live import LiveRerun
    from harness.replay.record import colour
    from harness.replay.replay import open_recording

    folder = tmp_path_factory.mktemp("s1")
    rec = open_recording(["live"], save=folder / "live.rrd")
    try:
        return fly("scenario1", folder, observers=(LiveRerun(rec, "live", colour(0)),))
    finally:
        rec.disconnect()


@pytest.fixture(scope="session")
def scenario3_wind5(tmp_path_factory):
    return fly("scenario3", tmp_path_factory.mktemp("s3"), wind_m_s=5.0)
