"""`harness fly` flight-test cards: plan → MAVSDK mission → SITL (JSBSim Maja, embedded autopilot) →
MCAP → score, end to end with real components; and what must happen on bad input or faults."""

import json
import math
import os
import signal
import threading

import pytest

from harness.cli import main
from harness.compare import whole_flight
from harness.flight.orchestrator import (
    ARM_AT_S,
    AT_REST_GROUND_SPEED_M_S,
    AT_REST_WAIT_MAX_S,
    AT_REST_YAW_RATE_RPS,
    Flight,
    FlightOptions,
    check_wind,
)
from harness.flight.sitl import AutopilotChoice
from harness.log import read_log
from harness.mission import mission_for_scenario
from harness.sim.wind import WindSettings
from planner.errors import InputError
from planner.plan import plan_scenario
from planner.scenario import load_scenario
from tests.autopilot.sitl import free_instance

MAJA = {"FW_AIRSPD_TRIM": 15.0, "FW_R_LIM": 30.0}


def test_card_scenario1_in_calm_air_completes_and_images_the_field(scenario1_calm):
    _, result = scenario1_calm
    s = result.score
    assert result.completed, result.reason
    assert s.mission_finished and s.fence_breaches == 0
    assert s.coverage_ratio["overall"] >= 0.995
    assert s.xte_segments_rms_m <= 2.0 and s.xte_segments_p95_m <= 5.0
    assert s.xte_turns_rms_m <= 5.0
    assert s.bank_max_deg <= 32.0 and abs(s.airspeed_mean_m_s - 15.0) < 1.0
    assert s.altitude_error_rms_m < 2.0


def test_card_scenario3_with_5_m_s_wind_completes_and_images_every_field(scenario3_wind5):
    _, result = scenario3_wind5
    s = result.score
    assert result.completed, result.reason
    assert s.fence_breaches == 0
    assert min(s.coverage_ratio["regions"].values()) >= 0.995
    # the goal at 5 m/s: RMS ≤ 2 m, p95 ≤ 5 m on coverage segments, coverage ≥ 99.5 %
    assert s.xte_segments_rms_m <= 2.0 and s.xte_segments_p95_m <= 5.0
    assert s.xte_turns_rms_m <= 5.0


def test_card_parked_in_a_quartering_tailwind_the_maja_is_launched_only_once_it_stands_still(scenario3_wind5):
    """5 m/s from 270° behind the Maja parked facing 68°: it weathervanes on its gear for seconds. The ground station
    arms once it stands still, as a pilot would and as PX4's estimator waits for, so the launch runs along the
    heading it came to rest on, not along one it swung through."""
    _, result = scenario3_wind5
    track = result.track
    at_arm_at = int(abs(track.t_s - ARM_AT_S).argmin())
    launch = whole_flight(track).start
    yaw_rate = abs(math.remainder(track.heading_rad[launch - 1] - track.heading_rad[launch - 2], math.tau)) / (
        track.t_s[launch - 1] - track.t_s[launch - 2])
    assert track.ground_speed_m_s[at_arm_at] > 1.0, "the precondition: at ARM_AT_S the Maja still swings round"
    assert track.t_s[launch] > ARM_AT_S + 2.0
    assert track.ground_speed_m_s[launch - 1] < AT_REST_GROUND_SPEED_M_S + 0.05
    assert yaw_rate < 2 * AT_REST_YAW_RATE_RPS


def test_the_log_reads_back_with_every_channel_and_monotonic_sim_time(scenario3_wind5):
    _, result = scenario3_wind5
    log = read_log(result.log_path)
    for topic in ("/sim/truth", "/sim/location", "/sim/pose", "/sim/wind", "/gcs/telemetry", "/plan/coverage_plan",
                  "/plan/path", "/plan/mission", "/plan/fence", "/events", "/score"):
        assert log.count(topic) > 0, topic
    assert log.channels["/sim/location"] == "foxglove.LocationFix"
    assert log.channels["/sim/pose"] == "foxglove.PoseInFrame"
    times = log.log_times_ns
    assert (times[1:] >= times[:-1]).all()
    duration = (times.max() - times.min()) / 1e9
    assert log.count("/sim/truth") == pytest.approx(duration * 25, rel=0.02)
    assert {e["name"] for e in log.events} >= {"armed", "mode", "item_reached", "mission_finished"}
    assert log.score["xte_segments_rms_m"] == pytest.approx(result.score.xte_segments_rms_m)


def test_the_flown_mission_is_the_exported_qgc_plan(scenario3_wind5, tmp_path):
    _, result = scenario3_wind5
    out = tmp_path / "scenario3.plan"
    assert main(["export", "scenario3", "--format", "qgc", "--out", str(out)]) == 0
    from harness.mission import read_qgc_plan

    exported = read_qgc_plan(out)
    flown = read_log(result.log_path).mission
    assert [(i.command, i.x, i.y, i.z, i.param1) for i in exported.items] == \
           [(i.command, i.x, i.y, i.z, i.param1) for i in flown.items]


def test_score_json_beside_the_log_has_the_agreed_keys(scenario3_wind5):
    _, result = scenario3_wind5
    data = json.loads(result.log_path.with_suffix(".score.json").read_text())
    for key in ("completed", "xte_segments_rms_m", "xte_segments_p95_m", "xte_segments_max_m", "xte_turns_rms_m",
                "coverage_ratio", "flight_time_s", "energy_wh", "fence_breaches", "wall_time_s", "real_time_factor"):
        assert key in data
    assert result.log_path.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"


def test_gusts_from_the_command_line_blow_from_the_wind_direction():
    from harness.cli import build_parser
    from harness.commands.args import wind_from_args

    args = build_parser().parse_args(["fly", "scenario1", "--wind", "5", "--wind-dir", "90", "--gust", "4@120",
                                      "--gust", "6@300+9"])
    wind = wind_from_args(args)
    assert [(g.speed_m_s, g.start_s, g.from_deg, g.rise_s + g.hold_s + g.fall_s) for g in wind.gusts] == \
           [(4.0, 120.0, 90.0, pytest.approx(6.0)), (6.0, 300.0, 90.0, pytest.approx(9.0))]


def test_wind_the_maja_cannot_fly_is_refused_before_flying():
    plan = plan_scenario(load_scenario("scenario1"))
    with pytest.raises(InputError, match="beyond what the Maja can fly"):
        check_wind(WindSettings(12.0, 0.0), plan, MAJA)
    assert check_wind(WindSettings(5.0, 0.0), plan, MAJA) == []
    assert "wider than the planned" in check_wind(WindSettings(8.0, 0.0), plan, MAJA)[0]


@pytest.mark.parametrize(("argv", "fragment"), [
    (["fly", "nowhere"], "unknown scenario"),
    (["fly", "scenario1", "--wind", "14"], "beyond what the Maja can fly"),
    (["fly", "scenario1", "--turn-radius", "-1"], "--turn-radius must be a positive"),
    (["fly", "scenario1", "--gust", "4at120"], "--gust takes M/S@T"),
    (["fly", "scenario1", "--out", "/proc/no-such-folder/logs"], "cannot create the output folder"),
    (["fly", "scenario1", "--out", "/proc/version"], "cannot create the output folder"),
])
def test_bad_input_is_one_line_and_exit_2_before_any_flight(capsys, monkeypatch, argv, fragment):
    monkeypatch.setenv("HARNESS_PLAN_CACHE", "off")  # no "plan read from the plan cache" notice beside the error
    assert main(argv) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and fragment in err[0]


def test_a_fence_that_does_not_contain_the_plan_is_refused_with_the_offending_point(tmp_path, capsys):
    data = json.loads(json.dumps(load_scenario("scenario1").raw))
    data["fence"] = {"enu_m": [[0, 0], [300, 0], [300, 300], [0, 300]], "max_altitude_m": 150.0}
    path = tmp_path / "fenced.json"
    path.write_text(json.dumps(data))
    assert main(["fly", str(path)]) == 2
    err = capsys.readouterr().err
    assert "outside" in err and "E" in err


def test_the_autopilot_dying_mid_flight_is_reported_and_the_log_is_kept(tmp_path):
    scenario = load_scenario("scenario1")
    plan = plan_scenario(scenario)
    mission, fence = mission_for_scenario(scenario, plan)
    killed = threading.Event()

    def kill_once_airborne(status):
        if status.item >= 3 and not killed.is_set():
            killed.set()
            os.kill(flight_ref[0].autopilot_pid, signal.SIGKILL)

    flight = Flight(scenario, plan, mission, fence, tmp_path, FlightOptions(autopilot=AutopilotChoice(
        instance=free_instance())), status=kill_once_airborne)
    flight_ref = [flight]
    result = flight.run()
    assert killed.is_set()
    assert not result.completed and "autopilot process died" in result.reason
    log = read_log(result.log_path)
    assert log.count("/sim/truth") > 100
    assert any(e["name"] == "error" and "died" in e["message"] for e in log.events)
    assert math.isfinite(result.score.flight_time_s)


def test_card_a_gale_that_turns_the_parked_maja_over_ends_the_flight_at_once_with_px4s_reason(tmp_path):
    """9 m/s from 270° blows the parked Maja onto its back in the first sim second: the autopilot's failure detector
    refuses to arm it (PX4 refuses it the same way, tests/autopilot/test_flight_cards.py), and `harness fly` says so
    with the clock still held at the arming time instead of flying on to its sim timeout; the log is kept."""
    scenario = load_scenario("scenario1")
    plan = plan_scenario(scenario)
    mission, fence = mission_for_scenario(scenario, plan)
    options = FlightOptions(WindSettings(9.0, 270.0, seed=1), 1, AutopilotChoice(instance=free_instance()))
    result = Flight(scenario, plan, mission, fence, tmp_path, options).run()
    assert not result.completed
    assert "never became armable" in result.reason and "Preflight Fail: Attitude failure (roll)" in result.reason
    log = read_log(result.log_path)
    assert log.truth.t_s[-1] <= ARM_AT_S + AT_REST_WAIT_MAX_S, "it gave up on the held clock, not at the sim timeout"
    assert abs(math.degrees(log.truth.roll_rad[-1])) > 150.0, "the precondition: the Maja lies on its back"
    assert any(e["name"] == "error" and "Attitude failure" in e["message"] for e in log.events)
