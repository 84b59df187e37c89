"""The Maja's PX4 parameter file: PX4/QGC format and the thesis's limits under PX4's names."""

from __future__ import annotations

from harness.sim.fdm import AIRCRAFT_DIR


def _params() -> dict[str, tuple[float, int]]:
    out = {}
    for line in (AIRCRAFT_DIR / "maja" / "maja.params").read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        vehicle, component, name, value, typ = line.split("\t")
        assert (vehicle, component) == ("1", "1")
        assert typ in ("6", "9"), f"{name}: type {typ}"
        if typ == "6":
            assert value.lstrip("-").isdigit(), f"{name}: int32 written as {value}"
        out[name] = (float(value), int(typ))
    return out


def test_param_file_carries_the_thesis_limits_under_px4_names():
    p = _params()
    expect = {"FW_AIRSPD_TRIM": 15, "FW_AIRSPD_MIN": 10, "FW_AIRSPD_MAX": 20, "FW_R_LIM": 30,
              "FW_P_LIM_MAX": 25, "FW_P_LIM_MIN": -25, "NAV_LOITER_RAD": 85}
    assert {k: p[k][0] for k in expect} == expect
    for name in ("NAV_ACC_RAD", "NAV_FW_ALT_RAD", "FW_L1_PERIOD", "NPFG_PERIOD", "FW_T_CLMB_MAX",
                 "FW_T_SINK_MIN", "GF_MAX_HOR_DIST", "GF_MAX_VER_DIST", "RTL_RETURN_ALT",
                 "MIS_TAKEOFF_ALT", "FW_CLMBOUT_DIFF"):
        assert p[name][1] == 9, name
    assert p["GF_ACTION"] == (3.0, 6)
