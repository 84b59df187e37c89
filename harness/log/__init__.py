"""Flight logs: MCAP with Foxglove schemas, written incrementally, read back as typed tracks."""

from harness.log.reader import FlightLog, Track, read_log
from harness.log.writer import CHANNELS, FlightLogWriter, Telemetry

__all__ = ["CHANNELS", "FlightLog", "FlightLogWriter", "Telemetry", "Track", "read_log"]
