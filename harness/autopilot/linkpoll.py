"""Waiting for the simulator's next step: poll the link a little before sleeping on it.

In lockstep the simulator and the autopilot take turns; the simulator's turn (JSBSim's ten sub-steps, the sensor
models) takes a few hundred microseconds. Sleeping in `select` for it costs more than the wait on a virtual
machine: the simulator's send has to wake a halted vCPU (an interrupt through the hypervisor) and the woken core
comes back slower. Polling the socket meanwhile keeps the core awake (`harness fly scenario3 --wind 5`:
docs/BENCHMARKS.md, session 13).

Only the autopilot polls, a process with one thread. The simulator shares its process with the ground station's
threads (MAVSDK's callbacks, the link proxy, asyncio): a thread polling there keeps the GIL from them for a switch
interval at a time, and the proxy heard the vehicle's status texts half a second of sim time late.

Polling pays only while the simulator has a core of its own. With more flights than cores, or a simulator paced
to a speed factor, the step comes later than the budget and the poll is CPU taken from the processes that should
run; so a poll that runs out makes the next waits sleep at once, twice as many after each further miss (at most
`MAX_SLEEPS`), and each poll the simulator answers halves that number again (a datagram from a ground station
also ends a poll, but says nothing about the simulator: it changes neither). Only the time of the waiting changes,
never what is sent or in which order: the same seed flies the same flight with or without it.
"""

from __future__ import annotations

import select
import socket
import time
from collections.abc import Sequence

POLL_BUDGET_S = 0.001
"""Wall time a wait polls before it sleeps: about twice the simulator's turn (0.3-0.5 ms here)."""
MAX_SLEEPS = 1024
"""Waits that sleep without polling after a run of misses, at most (40 sim seconds at 25 Hz)."""


class LinkPoll:
    """Polls sockets for readability for up to `budget_s` of wall time, backing off while polls go unanswered."""

    def __init__(self, budget_s: float = POLL_BUDGET_S) -> None:
        self.budget_s = budget_s
        self._sleeps_left = 0
        self._sleeps_after_miss = 1

    def ready(self, sim: socket.socket, others: Sequence[socket.socket] = ()) -> list[socket.socket]:
        """The sockets of `sim` (the simulator link) and `others` readable within the budget, polled without
        sleeping; [] when none became readable or polling is backing off: the caller then sleeps in `select` as it
        would without polling."""
        if self.budget_s <= 0.0:
            return []
        if self._sleeps_left:
            self._sleeps_left -= 1
            return []
        socks = [sim, *others]
        deadline = time.perf_counter() + self.budget_s
        while True:
            readable = select.select(socks, [], [], 0.0)[0]
            if readable:
                if sim in readable:
                    self._sleeps_after_miss = max(1, self._sleeps_after_miss // 2)
                return readable
            if time.perf_counter() >= deadline:
                self._sleeps_left = self._sleeps_after_miss
                self._sleeps_after_miss = min(2 * self._sleeps_after_miss, MAX_SLEEPS)
                return []
