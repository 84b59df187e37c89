"""Flight-test cards for the Maja model: flown in JSBSim and checked against physics."""

from __future__ import annotations

import math

import pytest

from harness.sim import characterize as ch


def test_trim_at_15_m_s_exists_with_throttle_below_one():
    t = ch.trim(15.0)
    assert t.airspeed_m_s == pytest.approx(15.0, abs=0.1)
    assert 0.05 < t.throttle < 1.0
    assert -25.0 < t.pitch_deg < 25.0 and abs(t.elevator_norm) < 0.5


def test_stall_is_below_the_10_m_s_minimum_flight_speed():
    v = ch.stall_speed()
    assert 6.0 < v < 10.0


@pytest.mark.parametrize("bank_deg", [30.0])
def test_level_coordinated_turn_radius_matches_v2_over_g_tan_phi(bank_deg):
    t = ch.turn(bank_deg)
    assert t.bank_deg == pytest.approx(bank_deg, abs=0.5)
    expected = t.airspeed_m_s**2 / (9.80665 * math.tan(math.radians(bank_deg)))
    assert t.radius_m == pytest.approx(expected, rel=0.10)


def test_full_throttle_climbs_and_cruise_power_is_a_small_uav_figure():
    assert ch.climb_rate(15.0) > 1.0
    t = ch.trim(15.0)
    assert 30.0 < t.electrical_power_w < 300.0


def test_characterisation_table_lands_between_markers_in_the_readme(tmp_path):
    from harness.commands.aircraft import MARK_END, MARK_START, write_table

    readme = tmp_path / "README.md"
    readme.write_text("# Maja\n\nintro\n")
    write_table(readme, "| a | b |")
    write_table(readme, "| c | d |")
    text = readme.read_text()
    assert text.count(MARK_START) == 1 and text.count(MARK_END) == 1
    assert "| c | d |" in text and "| a | b |" not in text and text.startswith("# Maja\n\nintro")


def test_cli_rejects_an_unknown_aircraft_with_a_one_line_error(capsys):
    from harness.cli import main

    assert main(["aircraft", "rascal"]) == 2
    assert "unknown aircraft 'rascal'" in capsys.readouterr().err


def test_ground_roll_take_off_at_full_throttle_lifts_off_and_climbs():
    from harness.sim.fdm import MajaFdm
    from planner.geodesy import THESIS_AIRFIELD

    fdm = MajaFdm()
    fdm.reset(THESIS_AIRFIELD, 68.0)
    fdm.step(250)
    assert fdm.state().on_ground
    loops = ch.HoldLoops(0.02)
    lift_off_s = None
    for _ in range(50 * 15):
        s = fdm.state()
        rotate = s.airspeed_tas_m_s >= 13.0 or not s.on_ground  # RWTO_AIRSPD_SCL 1.3 x 10 m/s
        ail, elev, rud = loops.surfaces(s, 0.0, math.radians(12.0) if rotate else 0.0)
        fdm.set_controls(ail, elev if rotate else 0.0, rud, 1.0)
        fdm.step(5)
        if lift_off_s is None and fdm.state().alt_agl_m > 1.0:
            lift_off_s = fdm.time_s
    s = fdm.state()
    assert lift_off_s is not None and lift_off_s < 6.0
    assert s.alt_agl_m > 30.0 and abs(math.degrees(s.roll_rad)) < 2.0
    assert math.degrees(s.heading_rad) == pytest.approx(68.0, abs=2.0)
