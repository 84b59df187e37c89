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

from harness.autopilot.control import AttitudeControl, G, State
from harness.autopilot.geofence import Geofence, point_in_polygon
from harness.autopilot.modes import NavMode, custom_mode, from_px4
from harness.autopilot.navigator import Outputs
from harness.autopilot.npfg import Npfg, NpfgSettings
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


def npfg(dt: float = 0.0, **changes) -> Npfg:
    """PX4's NPFG with PX4's default parameters (NPFG_PERIOD 10 s, damping 0.7, roll time constant 0.5 s)."""
    g = Npfg(NpfgSettings.from_params(ParamStore()))
    for k, v in changes.items():
        setattr(g.settings, k, v)
    g.period_s = g.settings.period_s
    g.airspeed_nom, g.airspeed_max, g.dt = V, 20.0, dt
    return g


NORTH = (1.0, 0.0)
CALM = (0.0, 0.0)


def test_card_npfg_on_the_line_and_aligned_needs_no_turn():
    g = npfg()
    g.navigate_line((0.0, 0.0), (100.0, 0.0), (50.0, 0.0), (V, 0.0), CALM)
    assert g.signed_track_error == 0.0 and g.lateral_accel == pytest.approx(0.0, abs=1e-12)
    assert g.roll_setpoint == pytest.approx(0.0, abs=1e-12) and g.airspeed_ref == pytest.approx(V)


def test_card_npfg_track_error_bound_and_look_ahead_as_px4_defines_them():
    """Bound = ground speed x period x damping = 15 x 10 x 0.7 = 105 m. At 52.5 m right of a northbound line the
    normalised error is 0.5, the look-ahead angle pi/2 x 0.25 = 22.5 deg from the error direction (west): the
    bearing is 67.5 deg left of north, the heading error 67.5 deg, the demand p_gain x V x sin(67.5 deg) to the left
    with p_gain = 4 pi 0.7 / 10."""
    g = npfg()
    g.navigate_line((0.0, 0.0), (100.0, 0.0), (0.0, 52.5), (V, 0.0), CALM)
    assert g.track_error_bound == pytest.approx(105.0)
    assert g.signed_track_error == pytest.approx(52.5), "right of the path is positive"
    la = math.pi / 2 * 0.25
    assert g.bearing == pytest.approx((math.sin(la), -math.cos(la)))
    p_gain = 4 * math.pi * 0.7 / 10.0
    assert g.lateral_accel == pytest.approx(-p_gain * V * math.sin(math.pi / 2 - la))
    assert g.roll_setpoint == pytest.approx(-math.radians(30.0)), "held at FW_R_LIM"


def test_card_npfg_far_from_the_line_heads_straight_at_it_with_the_largest_demand():
    g = npfg()
    g.navigate_line((0.0, 0.0), (100.0, 0.0), (0.0, -500.0), (V, 0.0), CALM)
    assert g.bearing == pytest.approx((0.0, 1.0), abs=1e-12), "beyond the bound: perpendicular to the path"
    assert g.lateral_accel == pytest.approx(4 * math.pi * 0.7 / 10.0 * V)


def test_card_npfg_on_a_circle_asks_for_the_coordinated_turn_of_its_curvature():
    """On a clockwise 80 m circle at 15 m/s in calm air, on track and aligned: the feed-forward V^2 / R is the
    whole demand, roll atan(V^2 / (R g)) = 16.0 deg (inside FW_R_LIM)."""
    g = npfg()
    g.navigate_loiter((0.0, 0.0), (80.0, 0.0), 80.0, False, (0.0, V), CALM)
    assert g.lateral_accel == pytest.approx(V * V / 80.0)
    assert g.roll_setpoint == pytest.approx(math.atan(V * V / 80.0 / G))
    g.navigate_loiter((0.0, 0.0), (80.0, 0.0), 80.0, True, (0.0, -V), CALM)
    assert g.roll_setpoint == pytest.approx(-math.atan(V * V / 80.0 / G)), "counter-clockwise turns left"


def test_card_npfg_in_a_crosswind_crabs_on_the_line_with_no_turn():
    """5 m/s from the west on a northbound line: the reference air velocity points into the wind by asin(5/15)
    and the air velocity that already crabs so (ground track north) needs no lateral acceleration."""
    g = npfg()
    wind = (0.0, 5.0)
    crab = math.asin(5.0 / V)
    air = (V * math.cos(crab), -V * math.sin(crab))
    ground = (air[0] + wind[0], air[1] + wind[1])
    g.navigate_line((0.0, 0.0), (100.0, 0.0), (50.0, 0.0), ground, wind)
    assert g.lateral_accel == pytest.approx(0.0, abs=1e-9)
    assert g.airspeed_ref == pytest.approx(V)


def test_card_npfg_raises_the_airspeed_reference_only_when_the_wind_is_too_strong():
    """18 m/s of headwind against 15 m/s nominal: the bearing is infeasible at 15 and feasible at 20, so the
    reference goes up towards FW_AIRSPD_MAX (wind excess regulation); 5 m/s never raises it."""
    g = npfg()
    g.navigate_line((0.0, 0.0), (100.0, 0.0), (50.0, 0.0), (V - 18.0, 0.0), (-18.0, 0.0))
    assert g.airspeed_ref > V
    g.navigate_line((0.0, 0.0), (100.0, 0.0), (50.0, 0.0), (V - 5.0, 0.0), (-5.0, 0.0))
    assert g.airspeed_ref == pytest.approx(V)


def test_card_npfg_flies_to_the_start_waypoint_first_when_in_front_of_it():
    """PX4's navigateWaypoints: 300 m behind the start of a northbound leg and 200 m east of it, farther than the
    switch distance, the path is the bearing to the start, not the leg's line."""
    g = npfg()
    g.navigate_waypoints((0.0, 0.0), (500.0, 0.0), (-300.0, 200.0), (V, 0.0), CALM)
    assert g.signed_track_error == pytest.approx(0.0, abs=1e-9)
    d = math.hypot(300.0, 200.0)
    assert g.bearing == pytest.approx((300.0 / d, -200.0 / d))
    g.navigate_waypoints((0.0, 0.0), (500.0, 0.0), (100.0, 20.0), (V, 0.0), CALM)
    assert g.signed_track_error == pytest.approx(20.0), "on the leg: its line"


def test_card_npfg_slews_the_roll_set_point_at_fw_pn_r_slew_max():
    g = npfg(dt=0.04)
    g.navigate_line((0.0, 0.0), (100.0, 0.0), (0.0, -500.0), (V, 0.0), CALM)
    assert g.roll_setpoint == pytest.approx(math.radians(90.0) * 0.04), "90 deg/s for 40 ms"


@given(st.floats(0.5, 500.0), st.booleans(), st.floats(-math.pi, math.pi))
def test_card_npfg_parallel_offset_always_turns_towards_the_line(offset, left, line_course):
    un, ue = math.cos(line_course), math.sin(line_course)
    side = 1.0 if left else -1.0  # left of the path: its normal to the left is (ue, -un)
    pos = (ue * offset * side, -un * offset * side)
    g = npfg()
    g.navigate_line((0.0, 0.0), (1000 * un, 1000 * ue), pos, (V * un, V * ue), CALM)
    assert math.copysign(1.0, g.signed_track_error) == -side
    assert math.copysign(1.0, g.lateral_accel) == side, "left of the path turns right"


def test_card_eas2tas_is_true_over_calibrated_airspeed_and_1_without_a_calibrated_one():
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


def test_card_hil_gps_is_decoded_as_pymavlink_decodes_it_field_for_field():
    """The fast path's HIL_GPS carries pymavlink's field names and values, extremes and cut trailing zeros too."""
    tx = MAVLink(None, 1, 200)
    frames = (tx.hil_gps_encode(123456, 3, 504320000, 138070000, 400000, 100, 150, 1500, -20, 1500, 3, 9000, 12, 0, 0)
              .pack(tx)
              + tx.hil_gps_encode(2**40, 3, -504320000, -138070000, -400, 0, 65535, 0, -32768, 32767, 0, 65535, 0, 2,
                                  36000).pack(tx))
    link = SimLink(0, 1)
    link.sock = FakeSocket(frames)
    got = link.receive()
    expected = MAVLink(None).parse_buffer(frames)
    assert [kind for kind, _ in got] == ["HIL_GPS", "HIL_GPS"]
    for (_, fix), msg in zip(got, expected, strict=True):
        assert fix._asdict() == {name: getattr(msg, name) for name in msg.fieldnames}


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
