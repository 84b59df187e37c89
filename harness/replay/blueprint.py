"""The layout a replay opens with: map and 3D on the left, time series and events on the right, every
flight's entities in each view (flights are told apart by colour and by their subtree's name)."""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from harness.replay.record import TIMELINE

SERIES = (("cross-track error (m): segments, turns", "plots/xte/**"), ("altitude error (m)", "plots/altitude_error"),
          ("airspeed, ground speed (m/s)", "plots/speed/**"), ("bank, pitch and limits (°)", "plots/attitude/**"),
          ("throttle", "plots/throttle"), ("wind (m/s)", "plots/wind/**"), ("mission item", "plots/mission_item"))


def blueprint(names: Sequence[str]) -> rrb.Blueprint:
    def contents(entity: str) -> list[str]:
        return [f"/{n}/{entity}" for n in names]

    series = [rrb.TimeSeriesView(name=title, origin="/", contents=contents(entity)) for title, entity in SERIES]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.MapView(name="map", origin="/", contents=contents("map/**")),
                rrb.Spatial3DView(name="3D (scenario ENU, m)", origin="/", contents=contents("world/**")),
            ),
            rrb.Vertical(
                rrb.Grid(*series),
                rrb.TextLogView(name="events", origin="/", contents=contents("events")),
                row_shares=[3, 1],
            ),
            column_shares=[1, 1],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="expanded"),
    )
