"""`harness replay` flight-test cards: a real SITL flight's MCAP, the kept PX4 ULog, and both side by side,
replayed to .rrd and read back with rerun's own dataframe API (rerun.chunk.RrdReader → ChunkStore.reader).

What must hold: every view's entities are there; the sim-time timeline spans the flight; the planned and
flown paths have their point counts; the cross-track error series is the score's own samples; a cut-off
log replays up to its last complete record; bad input is one line and exit 2."""

import shutil
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from mcap.writer import Writer

from harness.cli import main
from harness.log import read_log
from harness.log.reference import load_reference
from harness.log.ulog import read_ulog
from harness.replay import ENTITIES, TIMELINE
from harness.score import score_log, score_ulog, track_matches
from harness.score.footprint import spaced

DATA = Path(__file__).resolve().parents[1] / "data" / "px4"
ULOG = DATA / "scenario1-px4.ulg"
PLAN = DATA / "scenario1-px4.plan.json"
pytestmark = pytest.mark.timeout(1800)
"""The first test here flies scenario 1 (a session fixture) inside its own time budget: seconds on a quiet
machine, about ten minutes on a heavily shared one."""
TIMED = ("map/aircraft", "world/aircraft", "plots/speed/airspeed", "plots/xte/segments", "plots/xte/turns",
         "plots/altitude_error", "events")


class Rrd:
    """An .rrd read back through rerun's dataframe API."""

    def __init__(self, path: Path) -> None:
        self.store = rr.chunk.RrdReader(path).stream().collect()
        self.entities = {c.entity_path for c in self.store.schema().component_columns()}

    def table(self, entity: str, timed: bool = True):
        return self.store.reader(TIMELINE if timed else None, contents=entity).to_arrow_table()

    def times_s(self, entity: str) -> np.ndarray:
        t = self.table(entity).column(TIMELINE).cast("int64").to_numpy()
        return t / 1e9

    def values(self, entity: str, component: str, timed: bool = True) -> list:
        return self.table(entity, timed).column(f"{entity}:{component}").to_pylist()


def replay(tmp_path: Path, *argv: str) -> Rrd:
    out = tmp_path / "replay.rrd"
    assert main(["replay", *argv, "--save", str(out)]) == 0
    return Rrd(out)


ULOG_LACKS = ("world/wind", "plots/wind/speed", "flight_mode")
"""The ULog reader takes no wind estimate and no flight mode from PX4's log (harness/log/ulog.py)."""


def assert_flight(rrd: Rrd, name: str, plan, track, used, matches, xte_rms_m: float, lacks=()) -> None:
    root = f"/{name}"
    missing = {f"{root}/{e}" for e in ENTITIES if e not in lacks} - rrd.entities
    assert not missing, missing
    # the timeline spans the flight: first to last track sample; everything timed lies within
    t_air = rrd.times_s(f"{root}/map/aircraft")
    assert t_air[0] == pytest.approx(track.t_s[0], abs=1e-6) and t_air[-1] == pytest.approx(track.t_s[-1], abs=1e-6)
    assert len(t_air) == len(track)
    for entity in TIMED:
        t = rrd.times_s(f"{root}/{entity}")
        assert t.min() >= track.t_s[0] - 1e-6 and t.max() <= track.t_s[-1] + 1e-6, entity
    # planned path (sampled every 2 m) and flown track, on the map and in 3D
    planned = rrd.values(f"{root}/map/planned_path", "GeoLineStrings:line_strings", timed=False)[0]
    assert len(planned) == 1 and len(planned[0]) == len(plan.points(2.0))
    lat, lon = np.array(planned[0])[[0, -1]].T
    assert np.allclose(plan.origin.to_enu(lat, lon)[:, :2], plan.points(2.0)[[0, -1], :2], atol=0.01)
    flown = rrd.values(f"{root}/map/track", "GeoLineStrings:line_strings", timed=False)[0]
    assert len(flown[0]) == len(track)
    strips = rrd.values(f"{root}/world/track", "LineStrips3D:strips", timed=False)[0]
    assert len(strips) == len(used) - 1
    # the XTE series are the score's samples: same times, same values, the score's RMS
    xte = np.array([m.xte_m for m in matches])
    on = np.array([m.segment for m in matches]) >= 0
    seg_t, seg_v = rrd.times_s(f"{root}/plots/xte/segments"), rrd.values(f"{root}/plots/xte/segments",
                                                                          "Scalars:scalars")
    assert np.allclose(seg_t, track.t_s[used[on]], atol=1e-6)
    assert np.array([v[0] for v in seg_v]) == pytest.approx(xte[on])
    assert np.sqrt(np.mean(np.square([v[0] for v in seg_v]))) == pytest.approx(xte_rms_m)
    turn_v = rrd.values(f"{root}/plots/xte/turns", "Scalars:scalars")
    assert np.array([v[0] for v in turn_v]) == pytest.approx(xte[~on])


@pytest.fixture(scope="module")
def sitl_log(scenario1_calm):
    _, result = scenario1_calm
    assert result.completed, result.reason
    return result.log_path


def mcap_reference(path: Path):
    log = read_log(path)
    used, matches, _ = track_matches(log.plan, log.truth, log.events, log.mission.path_start_seq)
    return log, used, matches


def test_card_a_sitl_flight_replays_with_every_view_and_the_score_xte(sitl_log, tmp_path):
    rrd = replay(tmp_path, str(sitl_log))
    log, used, matches = mcap_reference(sitl_log)
    assert_flight(rrd, sitl_log.stem, log.plan, log.truth, used, matches, score_log(log).xte_segments_rms_m)
    root = f"/{sitl_log.stem}"
    # one row per distinct event time (events at the same sim time share a row in the dataframe view)
    stamps = {m["timestamp"]["sec"] + 1e-9 * m["timestamp"]["nsec"] for m in log.events}
    assert len(rrd.times_s(f"{root}/events")) == len(stamps)
    assert len(rrd.times_s(f"{root}/plots/wind/speed")) == sum(1 for m in log.messages["/sim/wind"]
                                                               if not m["settings"])
    # footprints every 25 m of flown coverage segment, as the score's attitude-aware quads
    on = used[np.array([m.segment for m in matches]) >= 0]
    quads = rrd.values(f"{root}/map/footprints", "GeoLineStrings:line_strings", timed=False)[0]
    assert len(quads) == len(spaced(log.truth.enu_m[on, :2], 25.0))


def test_card_the_px4_ulog_replays_against_its_plan(tmp_path):
    rrd = replay(tmp_path, str(ULOG), "--plan", str(PLAN))
    plan, mission, fence = load_reference(PLAN)
    flight = read_ulog(ULOG, plan.origin)
    used, matches, _ = track_matches(plan, flight.track, flight.events, mission.path_start_seq)
    assert_flight(rrd, ULOG.stem, plan, flight.track, used, matches,
                  score_ulog(flight, plan, mission, fence).xte_segments_rms_m, ULOG_LACKS)
    items = rrd.values(f"/{ULOG.stem}/plots/mission_item", "Scalars:scalars")
    assert items[-1][0] == max(e["data"]["seq"] for e in flight.events) + 1 == mission.path_end_seq + 1


def test_card_embedded_and_px4_side_by_side_on_one_timeline(sitl_log, tmp_path):
    rrd = replay(tmp_path, str(sitl_log), str(ULOG), "--plan", str(PLAN))
    log, used, matches = mcap_reference(sitl_log)
    assert_flight(rrd, sitl_log.stem, log.plan, log.truth, used, matches, score_log(log).xte_segments_rms_m)
    plan, mission, fence = load_reference(PLAN)
    flight = read_ulog(ULOG, plan.origin)
    used, matches, _ = track_matches(plan, flight.track, flight.events, mission.path_start_seq)
    assert_flight(rrd, ULOG.stem, plan, flight.track, used, matches,
                  score_ulog(flight, plan, mission, fence).xte_segments_rms_m, ULOG_LACKS)
    colours = {rrd.values(f"/{n}/plots/xte/segments", "SeriesLines:colors")[0][0] for n in (sitl_log.stem, ULOG.stem)}
    assert len(colours) == 2


def test_card_the_same_log_twice_gets_two_names(sitl_log, tmp_path):
    rrd = replay(tmp_path, str(sitl_log), str(sitl_log), "--from", "100", "--to", "200")
    for name in (sitl_log.stem, f"{sitl_log.stem}-2"):
        t = rrd.times_s(f"/{name}/map/aircraft")
        assert t[0] >= 100.0 and t[-1] <= 200.0 and t[-1] - t[0] > 99.0
        xte = rrd.times_s(f"/{name}/plots/xte/segments")  # matched on the whole track, then cut
        assert len(xte) > 0 and xte.min() >= 100.0 and xte.max() <= 200.0


def test_card_a_log_cut_off_mid_flight_replays_up_to_its_last_complete_record(sitl_log, tmp_path, capsys):
    cut = tmp_path / "cut.mcap"
    data = sitl_log.read_bytes()
    cut.write_bytes(data[: len(data) * 6 // 10])
    log = read_log(cut)
    assert log.truncated and 0 < len(log.truth) < len(read_log(sitl_log).truth)
    rrd = replay(tmp_path, str(cut))
    t = rrd.times_s("/cut/map/aircraft")
    assert len(t) == len(log.truth) and t[-1] == pytest.approx(log.truth.t_s[-1], abs=1e-6)
    assert "cut off" in capsys.readouterr().err


def _foreign_mcap(path: Path) -> None:
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="another-tool")
        s = w.register_schema("sensor_msgs/Imu", "jsonschema", b"{}")
        c = w.register_channel("/imu", "json", s)
        w.add_message(c, log_time=1, data=b"{}", publish_time=1)
        w.finish()


@pytest.mark.parametrize(("make", "argv", "fragment"), [
    (_foreign_mcap, ["{p}.mcap"], "not a flight log of harness fly"),
    (lambda p: p.write_bytes(b"\x00" * 100), ["{p}.mcap"], "not a readable MCAP"),
    (None, ["{p}.mcap"], "no such log"),
    (None, [str(ULOG)], "carries no plan"),
    (None, ["{p}.ulg", "--plan", str(PLAN)], "ULog not found"),
    (None, [str(ULOG), "--plan", "{p}.json"], "plan not found"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, make, argv, fragment):
    stem = tmp_path / "bad"
    if make is not None:
        make(stem.with_suffix(".mcap"))
    argv = [a.replace("{p}", str(stem)) for a in argv]
    assert main(["replay", *argv, "--save", str(tmp_path / "out.rrd")]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and fragment in err[0], err


def test_replay_never_writes_beside_the_log(sitl_log, tmp_path):
    copy = tmp_path / sitl_log.name
    shutil.copyfile(sitl_log, copy)
    before = {p.name for p in tmp_path.iterdir()}
    replay(tmp_path / "out", str(copy))
    assert {p.name for p in tmp_path.iterdir()} == before | {"out"}


@pytest.fixture(scope="module")
def live_flight(scenario1_calm):
    """Scenario 1 in calm air flown with the live observer streaming to an .rrd (as `fly --rerun-save`): the
    session's flight (tests/conftest.py), its recording beside its log."""
    _, result = scenario1_calm
    return result, result.log_path.parent / "live.rrd"


def test_card_fly_rerun_save_streams_the_replays_entities_while_flying(live_flight, tmp_path):
    result, path = live_flight
    assert result.completed, result.reason
    live = Rrd(path)
    log, used, matches = mcap_reference(result.log_path)
    static = ("map/track", "world/track", "map/footprints")  # live: one piece per batch, under <entity>/live/<k>
    missing = {f"/live/{e}" for e in ENTITIES if e not in static} - live.entities
    assert not missing, missing
    for entity in static:
        assert any(e.startswith(f"/live/{entity}/live/") for e in live.entities), entity
    t = live.times_s("/live/map/aircraft")
    assert len(t) == len(log.truth) and t[0] == pytest.approx(log.truth.t_s[0]) and t[-1] == pytest.approx(
        log.truth.t_s[-1])
    # on the coverage segments the live cross-track error is the score's, sample for sample
    on = np.array([m.segment for m in matches]) >= 0
    seg_t = live.times_s("/live/plots/xte/segments")
    seg_v = np.array([v[0] for v in live.values("/live/plots/xte/segments", "Scalars:scalars")])
    assert np.allclose(seg_t, log.truth.t_s[used[on]], atol=1e-6)
    assert seg_v == pytest.approx([m.xte_m for m, o in zip(matches, on, strict=True) if o])
