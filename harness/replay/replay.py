"""Replay flights from their logs into one rerun recording: each flight its own subtree and colour, all on
the shared sim-time timeline; to an .rrd, a web viewer, or a spawned native viewer."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from harness.replay.blueprint import blueprint
from harness.replay.flight import FlightData
from harness.replay.record import FlightRecorder, colour
from planner.errors import InputError

APPLICATION_ID = "coverage-harness"
WEB_PORT = 9090
WEB_GRPC_PORT = 9876


def unique_names(paths: Sequence[Path]) -> list[str]:
    """Entity-safe names from the logs' file names; a repeated name gets -2, -3 …"""
    names: list[str] = []
    for path in paths:
        base = "".join(c if c.isalnum() or c in "-_" else "_" for c in Path(path).stem) or "flight"
        name, k = base, 2
        while name in names:
            name, k = f"{base}-{k}", k + 1
        names.append(name)
    return names


def open_recording(names: Sequence[str], save: Path | None = None, web: bool = False, spawn: bool = False,
                   recording_id: str | None = None) -> rr.RecordingStream:
    """A recording stream with the replay's blueprint, to an .rrd (`save`), a gRPC server with the web viewer
    (`web`), and/or a native viewer started here (`spawn`)."""
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    bp = blueprint(names)
    sinks: list = []
    if save is not None:
        save.parent.mkdir(parents=True, exist_ok=True)
        sinks.append(rr.FileSink(str(save)))
    if web:
        server = rr.GrpcServerSink(bind_ip="127.0.0.1", port=WEB_GRPC_PORT)
        sinks.append(server)
    if spawn:
        try:
            rec.spawn(connect=False)
        except (RuntimeError, OSError) as exc:
            raise InputError(f"could not start a rerun viewer ({exc}); use --save OUT.rrd or --web") from None
        sinks.append(rr.GrpcSink())
    rec.set_sinks(*sinks, default_blueprint=bp)
    if web:
        rr.serve_web_viewer(web_port=WEB_PORT, open_browser=False, connect_to=server.uri)
        print(f"rerun web viewer: http://localhost:{WEB_PORT}/?url={server.uri}", flush=True)
    return rec


def replay(flights: Sequence[FlightData], rec: rr.RecordingStream, t_from_s: float | None = None,
           t_to_s: float | None = None, progress: Callable[[str], None] | None = None) -> None:
    """Send every flight: its static scene, then its track within [t_from_s, t_to_s] as time columns. The
    track is matched whole (capture is at the path's start) and cut afterwards."""
    for i, flight in enumerate(flights):
        if progress:
            progress(flight.name)
        used, matches = flight.matches()
        part = flight.crop(t_from_s, t_to_s)
        first = int(np.searchsorted(flight.track.t_s, part.track.t_s[0]))
        inside = (used >= first) & (used < first + len(part.track))
        recorder = FlightRecorder(rec, flight.name, colour(i))
        recorder.static_scene(part)
        recorder.track(part, used[inside] - first, [m for m, k in zip(matches, inside, strict=True) if k])
    rec.flush()
