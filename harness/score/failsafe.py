"""The score's failsafe section: for each injected fault, when it began, how the vehicle reacted (the modes it
went through and when), whether it came home or landed, fence breaches after the fault and the battery left.

The modes come from what the vehicle transmitted (heard on the aircraft's side of the ground-station link,
`harness.flight.linkproxy`), so a reaction is recorded also while the ground station hears nothing.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from harness.log.reader import Track
from harness.mission.fence import Fence
from harness.score.score import fence_breaches

HOME_MARGIN_M = 30.0
"""Beyond the loiter radius, how close to home counts as home."""
LANDED_AGL_M = 1.0
LANDED_SPEED_M_S = 1.0


def _slice(track: Track, t0: float) -> Track:
    keep = track.t_s >= t0
    return replace(track, **{k: v[keep] for k, v in vars(track).items() if isinstance(v, np.ndarray)})


def failsafe_section(faults: list[dict[str, Any]], modes: list[tuple[float, str]], texts: list[tuple[float, str]],
                     track: Track, home_xy: tuple[float, float], loiter_radius_m: float, fence: Fence | None,
                     battery_pct: float | None) -> list[dict[str, Any]]:
    """One entry per fault that began (`faults`: {kind, text, t_s, end_s}); `modes` the vehicle's mode changes
    and `texts` its status texts, each (sim time, value), as it transmitted them."""
    out = []
    for f in faults:
        t0 = f["t_s"]
        before = [m for t, m in modes if t <= t0]
        flown = before[-1] if before else None
        after = [(t, m) for t, m in modes if t > t0]
        if flown is None and after:  # nothing heard before the fault: the first mode heard is the state, not a change
            flown, after = after[0][1], after[1:]
        rest = _slice(track, t0)
        dist = np.hypot(rest.enu_m[:, 0] - home_xy[0], rest.enu_m[:, 1] - home_xy[1]) if len(rest) else np.array([])
        landed = bool(len(rest) and rest.alt_agl_m[-1] < LANDED_AGL_M and rest.ground_speed_m_s[-1] < LANDED_SPEED_M_S)
        out.append({
            "kind": f["kind"], "fault": f["text"], "fault_t_s": t0, "fault_end_t_s": f.get("end_s"),
            "mode_at_fault": flown,
            "reaction_modes": [{"mode": m, "t_s": t, "after_s": t - t0} for t, m in after],
            "first_reaction_mode": after[0][1] if after else None,
            "time_to_first_reaction_s": after[0][0] - t0 if after else None,
            "reaction_mode": after[-1][1] if after else None,
            "time_to_reaction_s": after[-1][0] - t0 if after else None,
            "status_texts": [{"t_s": t, "text": s} for t, s in texts if t >= t0],
            "reached_home": bool(dist.size and dist.min() <= loiter_radius_m + HOME_MARGIN_M),
            "closest_to_home_m": float(dist.min()) if dist.size else None,
            "landed": landed,
            "fence_breaches_after_fault": fence_breaches(fence, rest),
            "battery_left_pct": battery_pct,
            "stall_wall_s": f.get("stall_wall_s"),
            "injection": f.get("injection"),
            "recovery": f.get("recovery"),
        })
    return out
