"""`harness bench sim` measures the simulator's own code paths: its pieces must keep running on that code (a
renamed reader once broke it unnoticed)."""

from __future__ import annotations

import math

from harness.bench.sim import enu_us, jsbsim_step_us, protocol_us, state_read_us


def test_bench_sim_pieces_run_on_the_simulators_current_code():
    costs = {"jsbsim": jsbsim_step_us(50), "state": state_read_us(50), "enu": enu_us(50), **protocol_us(50)}
    assert set(costs) == {"jsbsim", "state", "enu", "encode_us", "decode_us"}
    assert all(math.isfinite(v) and v > 0 for v in costs.values()), costs
