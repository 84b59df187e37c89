"""The real-PX4 backend: how the harness launches a user's PX4 SITL build, and what it refuses.

The live flight at the end needs a PX4 build (HARNESS_PX4_BUILD=PX4-Autopilot/build/px4_sitl_default)
and is skipped without one; everything else runs everywhere.
"""

import os
from pathlib import Path

import pytest

from harness.cli import main
from harness.flight.sitl import (
    MAJA_PARAMS,
    PX4_BUILD_ENV,
    PX4_MAX_SPEED_FACTOR,
    AutopilotChoice,
    AutopilotProcess,
    SitlOptions,
    px4_build_from,
    px4_params_script,
)
from harness.sim.server import SimConfig
from planner.errors import InputError

PX4_BUILD = os.environ.get(PX4_BUILD_ENV)


def fake_build(root: Path, airframe: str = "1033_jsbsim_rascal") -> Path:
    """The folder layout the harness checks for, with nothing in it that runs."""
    (root / "bin").mkdir(parents=True)
    (root / "bin" / "px4").write_text("")
    (root / "etc" / "init.d-posix" / "airframes").mkdir(parents=True)
    (root / "etc" / "init.d-posix" / "airframes" / airframe).write_text("")
    return root


def test_px4_needs_a_build_folder_from_the_option_or_the_environment(monkeypatch):
    monkeypatch.delenv(PX4_BUILD_ENV, raising=False)
    with pytest.raises(InputError, match="--px4-build DIR or set HARNESS_PX4_BUILD"):
        px4_build_from(None)


def test_px4_build_folder_without_bin_px4_or_the_rascal_airframe_is_refused(tmp_path):
    with pytest.raises(InputError, match="has no bin/px4"):
        px4_build_from(tmp_path)
    other = fake_build(tmp_path / "other", "1030_gazebo-classic_plane")
    with pytest.raises(InputError, match="no jsbsim_rascal airframe"):
        px4_build_from(other)
    good = fake_build(tmp_path / "good")
    assert px4_build_from(good) == good.resolve()


def test_maja_parameters_reach_px4_as_param_set_lines_sourced_after_the_airframe():
    script = px4_params_script(MAJA_PARAMS).splitlines()
    assert script[0] == "#!/bin/sh"
    sets = dict(line.split()[2:4] for line in script if line.startswith("param set "))
    assert sets["FW_AIRSPD_TRIM"] == "15.0" and sets["NAV_LOITER_RAD"] == "85.0"
    assert sets["MIS_TKO_LAND_REQ"] == "1"  # an INT32 is written as an integer, as PX4's param set parses it
    assert sets["SDLOG_PROFILE"] == "1"


@pytest.mark.parametrize("command", ["fly", "compare"])
def test_fly_and_compare_with_a_missing_px4_build_exit_2_with_one_line(command, tmp_path, capsys):
    args = [command, "scenario1", "--px4-build", str(tmp_path / "nope"), "--out", str(tmp_path)]
    if command == "fly":
        args += ["--autopilot", "px4"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a PX4 SITL build folder" in err[0]
    assert not list(tmp_path.glob("*.mcap"))  # refused before anything started


def test_px4_instance_above_9_is_refused_because_px4_shares_its_mavsdk_port_there(tmp_path, capsys):
    assert main(["fly", "scenario1", "--autopilot", "px4", "--instance", "12", "--out", str(tmp_path)]) == 2
    assert "--instance must be in 0..9 for PX4" in capsys.readouterr().err


@pytest.mark.skipif(not PX4_BUILD, reason="needs a PX4 SITL build in HARNESS_PX4_BUILD")
def test_card_real_px4_flies_scenario1_through_the_harness_and_keeps_its_ulog(tmp_path):
    from harness.flight.orchestrator import Flight, FlightOptions
    from harness.log.ulog import read_ulog
    from harness.mission import mission_for_scenario
    from harness.score import score_ulog
    from harness.sim.wind import WindSettings
    from planner.plan import plan_scenario
    from planner.scenario import load_scenario

    scenario = load_scenario("scenario1")
    plan = plan_scenario(scenario)
    mission, fence = mission_for_scenario(scenario, plan)
    options = FlightOptions(WindSettings(0.0, 270.0, seed=1), 1, AutopilotChoice("px4", 3, Path(PX4_BUILD)))
    flight = Flight(scenario, plan, mission, fence, tmp_path, options)
    result = flight.run()
    assert result.completed, result.reason
    s = result.score
    assert s.mission_finished and s.fence_breaches == 0 and s.coverage_ratio["overall"] >= 0.995
    assert s.xte_segments_rms_m <= 2.0 and s.xte_segments_p95_m <= 5.0
    ulog = result.log_path.with_suffix(".ulg")
    assert ulog.is_file() and result.log_path.with_suffix(".autopilot.log").is_file()
    estimate = score_ulog(read_ulog(ulog, plan.origin), plan, mission, fence)
    assert estimate.completed and estimate.mission_finished
    # PX4 publishes a global position only once its EKF is aligned, so compare the time on the path
    assert abs(estimate.path_time_s - s.path_time_s) < 3.0


@pytest.mark.parametrize(("asked", "px4", "embedded"), [
    (None, PX4_MAX_SPEED_FACTOR, None), (20.0, PX4_MAX_SPEED_FACTOR, 20.0), (2.0, 2.0, 2.0)])
def test_real_px4_is_flown_no_faster_than_it_keeps_its_ground_station(asked, px4, embedded):
    """Above 10x real time PX4 misses MAVSDK's 1 Hz heartbeat for COM_DL_LOSS_T (10 s) of its clock and fails safe:
    the simulator paces PX4 to at most PX4_MAX_SPEED_FACTOR; the embedded autopilot runs at what was asked."""
    sim = SimConfig(speed_factor=asked)
    assert SitlOptions(sim, "px4").sim_config().speed_factor == px4
    assert SitlOptions(sim, "embedded").sim_config().speed_factor == embedded


def test_autopilot_process_refuses_an_unknown_autopilot():
    with pytest.raises(InputError, match="unknown autopilot 'ardupilot'"):
        AutopilotProcess("ardupilot", 0)


@pytest.mark.skipif(not PX4_BUILD, reason="needs a PX4 SITL build in HARNESS_PX4_BUILD")
def test_card_compare_flies_scenario1_on_both_autopilots_and_reports_every_fidelity_metric(tmp_path, capsys):
    import json

    from harness.compare import FIDELITY_METRICS

    assert main(["compare", "scenario1", "--instance", "4", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "fidelity to PX4" in out and "embedded track from PX4's over the whole flight" in out
    report = json.loads(next(tmp_path.glob("scenario1-compare-*.json")).read_text())
    assert set(report["fidelity"]) == set(FIDELITY_METRICS)
    for autopilot in ("embedded", "px4"):
        values = report["fidelity_values"][autopilot]
        # the whole flight (from the takeoff to the end) is the path and the climb-out, not the time before arming
        assert values["path_time_s"] < values["whole_flight_time_s"] < report["scores"][autopilot]["flight_time_s"]
    deviation = report["embedded_track_from_px4_track"]
    assert deviation["matched_ratio"] > 0.9
    assert deviation["p95_m"] < 50.0  # the same mission: apart by tens of metres in the climb-out at most
