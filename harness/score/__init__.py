"""Scores of flown tracks against planned Dubins paths: tracking, attitude-aware coverage, energy."""

from harness.score.footprint import coverage, footprints, half_angle_tangents, imaged_area
from harness.score.match import Match, PlanReference, ProgressMatcher
from harness.score.score import Score, match_track, score_log, score_track, score_ulog, track_matches

__all__ = ["Match", "PlanReference", "ProgressMatcher", "Score", "coverage", "footprints", "half_angle_tangents",
           "imaged_area", "match_track", "score_log", "score_track", "score_ulog", "track_matches"]
