"""Flight tests through MAVSDK: PX4's mavsdk_tests verbs on one tester, typed truth rows, the checks on them."""

from harness.tester.tester import AutopilotTester, Seen, Waited, do_item, nav_item
from harness.tester.truth import Truth, TruthRow, leg_cross_track_m, rms

__all__ = ["AutopilotTester", "Seen", "Truth", "TruthRow", "Waited", "do_item", "leg_cross_track_m", "nav_item", "rms"]
