"""`harness replay`: flight logs in rerun (map, 3D, time series), afterwards from logs or live while flying.
Reads logs; never flies."""

from harness.replay.flight import FlightData, load_flight
from harness.replay.record import ENTITIES, TIMELINE, FlightRecorder
from harness.replay.replay import replay, unique_names

__all__ = ["ENTITIES", "TIMELINE", "FlightData", "FlightRecorder", "load_flight", "replay", "unique_names"]
