"""Upload parity card: the embedded autopilot answers every upload of the corpus (harness/upload_parity.py) as real
PX4 answered it. PX4's answers are the ones it gave, recorded from a PX4 SITL build (476b5d5594) by
`harness upload-parity --autopilot px4 --record` into docs/px4-upload-parity.json; re-record after changing the
corpus."""

from harness.flight.sitl import Sitl, SitlOptions
from harness.sim.server import SimConfig
from harness.upload_parity import PX4_ANSWERS, RawGcs, corpus, load_answers, run_corpus
from tests.autopilot.sitl import free_instance


def test_card_every_upload_of_the_corpus_gets_the_answer_px4_gave():
    px4 = load_answers(PX4_ANSWERS)
    variants = corpus()
    assert sorted(px4) == sorted(v.name for v in variants), "the recorded PX4 answers are for another corpus"
    assert len(variants) >= 40
    instance = free_instance()
    with Sitl(SitlOptions(SimConfig(instance=instance))) as sitl:
        gcs = RawGcs(instance, sitl.options.sim.home, verdict_wait_s=0.3)  # the check answers with the ACK
        try:
            assert gcs.wait_heartbeat(30.0), "no HEARTBEAT from the embedded autopilot"
            assert gcs.wait_position(30.0, home=False), "no position from the embedded autopilot"
            embedded = run_corpus(gcs, variants)
        finally:
            gcs.close()
    differ = {name: (str(embedded[name]), str(px4[name])) for name in px4 if embedded[name] != px4[name]}
    assert not differ, f"embedded vs PX4: {differ}"
