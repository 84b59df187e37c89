"""Hand-computable cards for the autopilot's pure parts: guidance, TECS, attitude loops, actuator
map, modes, geofence, parameter files and the command line."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink.dialects.v20.common import MAVLink

from harness.autopilot.control import (
    AttitudeControl,
    G,
    State,
    Tecs,
    course_rate_circle,
    course_rate_line,
    roll_for_course_rate,
)
from harness.autopilot.geofence import Geofence, point_in_polygon
from harness.autopilot.modes import NavMode, custom_mode, from_px4
from harness.autopilot.navigator import Outputs
from harness.autopilot.params import (
    MAV_PARAM_TYPE_INT32,
    ParamStore,
    decode_wire,
    encode_wire,
    parse_param_file,
)
from harness.autopilot.simlink import ACTUATOR_MAP, SimLink, controls_for, state_from_hil
from planner.errors import InputError
from tests.autopilot.sitl import REPO

PERIOD, DAMPING, V = 10.0, 0.7, 15.0


class FakeSocket:
    """Bytes as a socket's recv would deliver them (for the decoder card)."""

    def __init__(self, data: bytes) -> None:
        self.data = data

    def recv(self, _n: int) -> bytes:
        data, self.data = self.data, b""
        return data


def test_card_on_the_line_and_aligned_needs_no_turn():
    rate, err = course_rate_line(50.0, 0.0, V, 0.0, 0.0, 0.0, 100.0, 0.0, PERIOD, DAMPING)
    assert rate == pytest.approx(0.0, abs=1e-12) and err == pytest.approx(0.0, abs=1e-12)


def test_card_known_offset_left_of_an_eastbound_line_turns_right_by_the_designed_amount():
    rate, err = course_rate_line(50.0, 10.0, V, 0.0, 0.0, 0.0, 100.0, 0.0, PERIOD, DAMPING)
    omega = 2 * math.pi / PERIOD
    expected = 2 * DAMPING * omega * -math.atan(omega / (2 * DAMPING * V) * 10.0)
    assert err == pytest.approx(10.0)
    assert rate == pytest.approx(expected)
    assert roll_for_course_rate(rate, V, math.radians(30)) > 0  # right turn = positive roll


def test_card_on_a_ccw_circle_the_course_rate_is_the_circle_curvature():
    # at (R, 0) around the origin, flying north (counter-clockwise) at V
    rate = course_rate_circle(80.0, 0.0, 0.0, V, 0.0, 0.0, 80.0, False, PERIOD, DAMPING)
    assert rate == pytest.approx(V / 80.0)
    rate_cw = course_rate_circle(80.0, 0.0, 0.0, -V, 0.0, 0.0, 80.0, True, PERIOD, DAMPING)
    assert rate_cw == pytest.approx(-V / 80.0)


def test_card_coordinated_turn_bank_and_its_limit():
    rate = G * math.tan(math.radians(20)) / V
    assert roll_for_course_rate(-rate, V, math.radians(30)) == pytest.approx(math.radians(20))
    assert roll_for_course_rate(5.0, V, math.radians(30)) == pytest.approx(-math.radians(30))


@given(st.floats(0.5, 500.0), st.booleans(), st.floats(-math.pi, math.pi))
def test_card_parallel_offset_always_turns_towards_the_line(offset, left, line_course):
    ux, uy = math.cos(line_course), math.sin(line_course)
    side = 1.0 if left else -1.0
    px, py = -uy * offset * side, ux * offset * side
    rate, err = course_rate_line(px, py, V * ux, V * uy, 0.0, 0.0, 1000 * ux, 1000 * uy, PERIOD, DAMPING)
    assert math.copysign(1.0, err) == side
    assert math.copysign(1.0, rate) == -side


def test_card_tecs_at_trim_holds_trim_throttle_and_level_pitch_and_climbs_on_demand():
    p = ParamStore()
    tecs = Tecs(p)
    pitch, thr = tecs.update(100.0, 0.0, 15.0, 100.0, 15.0, 0.0, 0.02)
    assert pitch == pytest.approx(0.0, abs=1e-9) and thr == pytest.approx(p["FW_THR_TRIM"])
    tecs.reset()
    for _ in range(200):
        pitch, thr = tecs.update(80.0, 0.0, 15.0, 100.0, 15.0, 0.0, 0.02)
    assert thr > p["FW_THR_TRIM"] and 0.0 < pitch <= math.radians(p["FW_P_LIM_MAX"])


def test_card_tecs_flies_the_calibrated_set_point_as_the_true_airspeed_it_means_aloft():
    """PX4's FW_AIRSPD_* are calibrated airspeeds; fw_pos_control hands TECS the true airspeed set-point
    (times eas2tas): 15 m/s calibrated at eas2tas 1.02 is 15.3 m/s true, so 15.0 true is too slow there."""
    p = ParamStore()
    tecs = Tecs(p)
    pitch, thr = tecs.update(100.0, 0.0, 15.3, 100.0, 15.0, 0.0, 0.02, eas2tas=1.02)
    assert pitch == pytest.approx(0.0, abs=1e-9) and thr == pytest.approx(p["FW_THR_TRIM"])
    tecs.reset()
    _, thr = tecs.update(100.0, 0.0, 15.0, 100.0, 15.0, 0.0, 0.02, eas2tas=1.02)
    assert thr > p["FW_THR_TRIM"]
    assert State(airspeed=15.3, airspeed_cas=15.0).eas2tas == pytest.approx(1.02)
    assert State(airspeed=15.3).eas2tas == 1.0  # no calibrated airspeed: as PX4, 1


def test_card_attitude_loops_are_quiet_at_the_setpoint_and_roll_the_right_way():
    att = AttitudeControl(ParamStore())
    s = State(airspeed=15.0, airspeed_cas=15.0, valid=True)
    assert att.update(s, 0.0, 0.0, 0.02, True) == (0.0, 0.0, 0.0)
    roll_u, pitch_u, _ = att.update(s, math.radians(20), math.radians(5), 0.02, True)
    assert roll_u > 0 and pitch_u > 0


def test_card_actuator_map_drives_the_maja_surfaces_with_the_right_signs():
    controls = controls_for(Outputs(roll=0.5, pitch=0.5, yaw=0.5, throttle=0.7))
    jsbsim = {prop: scale * controls[idx] for idx, prop, scale, _axis, _sign in ACTUATOR_MAP}
    assert jsbsim["fcs/aileron-cmd-norm"] == pytest.approx(0.5)  # > 0 rolls right
    assert jsbsim["fcs/elevator-cmd-norm"] == pytest.approx(-0.5)  # < 0 is nose up
    assert jsbsim["fcs/rudder-cmd-norm"] == pytest.approx(-0.5)  # < 0 is nose right
    assert jsbsim["fcs/throttle-cmd-norm"] == pytest.approx(0.7)
    assert sorted(idx for idx, *_ in ACTUATOR_MAP) == [2, 4, 5, 7]


def test_card_hil_state_quaternion_becomes_enu_radians():
    from planner.geodesy import THESIS_AIRFIELD

    yaw = math.radians(90.0)  # NED yaw 90 deg: nose east
    tx = MAVLink(None, 1, 200)
    frame = tx.hil_state_quaternion_encode(
        7,
        [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)],
        0.0,
        0.0,
        0.1,
        504320000,
        138070000,
        400000,
        0,
        1500,
        -100,
        1500,
        1500,
        0,
        0,
        0,
    ).pack(tx)  # MAVLink 2 truncates the trailing zero accelerations: the decoder must re-pad them
    link = SimLink(0, 1)
    link.sock = FakeSocket(b"\x00garbage" + frame)
    ((kind, msg),) = link.receive()
    assert kind == "HIL_STATE_QUATERNION" and msg[0] == 7
    s = State()
    state_from_hil(msg, THESIS_AIRFIELD, s)
    assert s.heading == pytest.approx(0.0, abs=1e-6)  # ENU: east is 0 (float32 quaternion)
    assert (s.ve, s.vn, s.vu) == pytest.approx((15.0, 0.0, 1.0))
    assert s.z == pytest.approx(100.0, abs=0.01) and s.airspeed == 15.0 and s.airspeed_cas == 15.0


def test_card_px4_custom_modes():
    assert custom_mode(NavMode.MISSION) == (4 << 16) | (4 << 24)
    assert custom_mode(NavMode.HOLD) == (4 << 16) | (3 << 24)
    assert custom_mode(NavMode.MANUAL) == 1 << 16
    assert from_px4(4, 5) == NavMode.RTL and from_px4(4, 2) == NavMode.TAKEOFF and from_px4(8, 0) is None


def test_card_geofence_zones_and_limits():
    square = [(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)]
    assert point_in_polygon(50, 50, square) and not point_in_polygon(150, 50, square)
    fence = Geofence(inclusion_polygons=[square], exclusion_circles=[(50.0, 50.0, 10.0)])
    assert fence.violation(20, 20, 50, (0, 0), 0, 0) is None
    assert fence.violation(150, 20, 50, (0, 0), 0, 0) == "outside inclusion zone"
    assert fence.violation(52, 50, 50, (0, 0), 0, 0) == "inside exclusion zone"
    assert fence.violation(20, 20, 50, (0, 0), 10.0, 0) == "max horizontal distance"
    assert fence.violation(20, 20, 50, (0, 0), 0, 40.0) == "max vertical distance"


def test_card_param_files_override_defaults_and_bad_files_are_input_errors(tmp_path):
    good = tmp_path / "maja.params"
    good.write_text("# Maja\n1\t1\tFW_R_LIM\t28.5\t9\n1\t1\tGF_ACTION\t2\t6\n")
    p = ParamStore(good)
    assert p["FW_R_LIM"] == 28.5 and p["GF_ACTION"] == 2 and p["FW_AIRSPD_TRIM"] == 15.0
    for text, words in [
        ("1\t1\tFW_R_LIM\t28.5\n", "expected 5 fields"),
        ("1\t1\tFW_R_LIM\tabc\t9\n", "bad value"),
        ("1\t1\tGF_ACTION\t2.5\t6\n", "int32"),
        ("1\t1\tFW_R_LIM\t1\t3\n", "type 3"),
        ("1\t1\tFW_R_LIM\tnan\t9\n", "finite"),
    ]:
        bad = tmp_path / "bad.params"
        bad.write_text(text)
        with pytest.raises(InputError, match=words):
            parse_param_file(bad)
    with pytest.raises(InputError, match="cannot read"):
        ParamStore(tmp_path / "missing.params")
    assert decode_wire(encode_wire(7, MAV_PARAM_TYPE_INT32), MAV_PARAM_TYPE_INT32) == 7


def test_card_command_line_rejects_bad_input_with_one_line_and_exit_2(tmp_path):
    run = [sys.executable, "-m", "harness.autopilot"]
    for args in (
        ["--params", str(tmp_path / "none.params")],
        ["--home", "50,13"],
        ["--instance", "-3"],
        ["--instance", "abc"],
        ["--no-such-option"],
    ):
        r = subprocess.run(run + args, cwd=REPO, capture_output=True, text=True, timeout=30)
        assert r.returncode == 2
        assert r.stderr.count("\n") == 1 and r.stderr.startswith("harness.autopilot: error:")
    r = subprocess.run([*run, "--help"], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and "--instance" in r.stdout


def test_card_local_frame_is_pymap3d_geodetic2enu_to_the_last_bit():
    """The autopilot's and the simulator's per-step form (origin's ECEF once) and the planner's array form
    give pymap3d's very numbers: one origin class, whichever side of the wire converts."""
    import pymap3d

    from planner.geodesy import THESIS_AIRFIELD as o

    for lat, lon, alt in [(50.44, 13.80, 420.0), (50.40, 13.85, 250.0)]:
        expected = tuple(float(v) for v in pymap3d.geodetic2enu(lat, lon, alt, 50.432, 13.807, 300.0))
        assert o.point_to_enu(lat, lon, alt) == expected
        assert tuple(o.to_enu(lat, lon, alt).tolist()) == expected
        assert o.point_to_geodetic(*o.point_to_enu(lat, lon, alt)) == pytest.approx((lat, lon, alt))
