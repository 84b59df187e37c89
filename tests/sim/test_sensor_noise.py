"""Card: the sensor noise drawn in blocks is the noise drawn step by step, number for number."""

from __future__ import annotations

import numpy as np

from harness.sim.sensors import StandardNormals


def test_blocks_hand_out_the_numbers_of_drawing_a_few_at_a_time_across_block_ends():
    taken = StandardNormals(np.random.default_rng(7), block=50)
    stepwise = np.random.default_rng(7)
    for k in [12, 9, 12, 9, 9] * 40:  # 9 and 12 do not divide 50: every block end splits a step's draw
        assert taken.take(k) == stepwise.standard_normal(k).tolist()


def test_scaled_block_draws_are_numpy_normal_draws_bit_for_bit():
    """The GPS model once drew rng.normal(0, sigma, 3); sigma times a standard normal is the same double."""
    taken = StandardNormals(np.random.default_rng((3, 1)), block=20)
    stepwise = np.random.default_rng((3, 1))
    for _ in range(30):
        assert [0.37 * z for z in taken.take(3)] == stepwise.normal(0.0, 0.37, 3).tolist()
